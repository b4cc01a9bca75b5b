#!/bin/sh
# The shared object exports exactly the C API: every dynamic symbol it defines
# is a skewmag_* function declared with SKEWMAG_API in a public header, and
# every such declaration is exported. C++ symbols (mangled _Z...) must not leak.
# usage: check_exports.sh LIBSKEWMAG.so INCLUDE_DIR
set -eu
lib=$1
inc=$2
[ -f "$lib" ] || { echo "no such library: $lib"; exit 1; }
tmp=${TMPDIR:-/tmp}/skewmag-exports.$$
trap 'rm -f "$tmp".*' EXIT

# Defined dynamic symbols, without the version suffix; the version node
# itself (an absolute symbol "SKEWMAG_1") is not a function.
nm -D --defined-only "$lib" | awk '$2 != "A" { sub(/@.*/, "", $3); print $3 }' | sort -u > "$tmp.exported"
# Declared functions: "SKEWMAG_API <type> [*]skewmag_name(" in the headers,
# possibly with the name on the line after SKEWMAG_API.
cat "$inc"/skewmag/*.h | tr '\n' ' ' | grep -o 'SKEWMAG_API[^;(]*(' |
  grep -o 'skewmag_[A-Za-z0-9_]*[[:space:]]*($' | tr -d ' (' | sort -u > "$tmp.declared"

status=0
if grep -v '^skewmag_' "$tmp.exported" > "$tmp.foreign"; then
  echo "exported symbols outside the C API:"; sed 's/^/  /' "$tmp.foreign"; status=1
fi
if ! comm -23 "$tmp.exported" "$tmp.declared" > "$tmp.undeclared" || [ -s "$tmp.undeclared" ]; then
  echo "exported but not declared with SKEWMAG_API:"; sed 's/^/  /' "$tmp.undeclared"; status=1
fi
if ! comm -13 "$tmp.exported" "$tmp.declared" > "$tmp.missing" || [ -s "$tmp.missing" ]; then
  echo "declared with SKEWMAG_API but not exported:"; sed 's/^/  /' "$tmp.missing"; status=1
fi
# The dlopen table (struct skewmag_api) has a member for every declared
# function but skewmag_get_api, named without the prefix.
sed -n '/^typedef struct skewmag_api {/,/^} skewmag_api;/p' "$inc/skewmag/skewmag.h" | tr '\n' ' ' |
  grep -o '(\*[a-z0-9_]*)' | tr -d '(*)' | sed 's/^/skewmag_/' | sort -u > "$tmp.table"
grep -v '^skewmag_get_api$' "$tmp.declared" > "$tmp.declared_no_entry"
if ! comm -3 "$tmp.table" "$tmp.declared_no_entry" > "$tmp.tablediff" || [ -s "$tmp.tablediff" ]; then
  echo "skewmag_api table and declarations differ (left: only in the table, right: only declared):"
  sed 's/^/  /' "$tmp.tablediff"; status=1
fi
n=$(wc -l < "$tmp.exported")
[ "$status" -eq 0 ] && echo "exports OK: $n skewmag_* functions, all declared, all in the skewmag_api table, nothing else"
exit $status
