#!/bin/sh
# Writes the ABI of a shared object as libabigail XML, limited to what the
# public headers declare. One place for the options, so the stored baseline
# and the check read a library the same way.
#   --exported-interfaces-only: only the exported C functions and the types
#     they reach; without it abidw walks all of Eigen's debug info (minutes,
#     tens of MB) although no Eigen type crosses the C ABI.
#   --headers-dir + --drop-private-types: only types declared in include/skewmag.
#   --short-locs, --no-corpus-path, --no-comp-dir-path, hash type ids: no
#     machine paths and stable ids, so a regenerated baseline diffs cleanly.
# usage: abi_dump.sh LIB.so INCLUDE_DIR/skewmag OUT.abi
set -eu
[ $# -eq 3 ] || { echo "usage: $0 LIB.so HEADERS_DIR OUT.abi" >&2; exit 2; }
exec abidw --exported-interfaces-only --drop-private-types --headers-dir "$2" \
  --short-locs --no-corpus-path --no-comp-dir-path --type-id-style hash \
  --out-file "$3" "$1"
