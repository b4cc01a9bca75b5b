#!/bin/sh
# Stores the ABI of a released commit as the baseline that ctest's abi.baseline
# compares every build against (docs/abi.md, "Updating the baseline").
# Builds libskewmag at COMMIT from a clean export (git archive, so the working
# tree and the index are untouched) with the default preset, dumps it with
# abi_dump.sh and writes test/abi/skewmag-<VERSION>.abi, VERSION being that
# commit's project(VERSION). Run it once per release that keeps the major;
# on a major bump remove the previous major's baselines (docs/abi.md).
# usage: test/abi/update_baseline.sh COMMIT      (e.g. v1.1.0, or 7d8c159 for 1.0.0)
# env:   SKEWMAG_ABI_WORK  scratch directory (default ${TMPDIR:-/tmp}/skewmag-abi-<commit>);
#                          kept, so a second run only relinks
set -eu
[ $# -eq 1 ] || { echo "usage: $0 COMMIT" >&2; exit 2; }
here=$(cd "$(dirname "$0")" && pwd)
repo=$(git -C "$here" rev-parse --show-toplevel)
commit=$(git -C "$repo" rev-parse --verify "$1^{commit}")
short=$(git -C "$repo" rev-parse --short "$commit")
work=${SKEWMAG_ABI_WORK:-${TMPDIR:-/tmp}/skewmag-abi-$short}

mkdir -p "$work/src"
git -C "$repo" archive "$commit" | tar -x -C "$work/src"
version=$(sed -n 's/^project(skewmag VERSION \([0-9][0-9.]*\).*/\1/p' "$work/src/CMakeLists.txt")
[ -n "$version" ] || { echo "no project(skewmag VERSION ...) at $short" >&2; exit 1; }

start=$(date +%s)
# The default preset's compiler and flags (RelWithDebInfo: -O2 -g), as CI
# builds the library it checks; only the shared library is built.
(cd "$work/src" && cmake --preset default -B "$work/build" \
   -DSKEWMAG_BUILD_TESTS=OFF -DSKEWMAG_BUILD_TOOLS=OFF -DSKEWMAG_BUILD_BENCHMARKS=OFF >/dev/null &&
 cmake --build "$work/build" --target skewmag -j2 >/dev/null)
built=$(date +%s)
lib=$(find "$work/build/src" -name "libskewmag.so.$version" | head -n 1)
[ -n "$lib" ] || { echo "libskewmag.so.$version not built in $work/build" >&2; exit 1; }

out="$here/skewmag-$version.abi"
sh "$here/abi_dump.sh" "$lib" "$work/src/include/skewmag" "$out"
done_=$(date +%s)
echo "baseline $out: skewmag $version at $short, $(wc -c < "$out") bytes," \
  "$(grep -c '<elf-symbol ' "$out") exported functions; build $((built - start)) s, abidw $((done_ - built)) s"
