#!/usr/bin/env bash
# Builds and runs every test: the default (release) build with the whole
# suite (C++ tests, ABI checks, bindings, DDS on loopback, embedded build),
# then the suite under AddressSanitizer + UndefinedBehaviorSanitizer, the
# threads test under ThreadSanitizer, and a short libFuzzer run.
# usage: tools/test.sh [default|asan-ubsan|tsan|fuzz ...]   (no argument: all)
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
# A rustup toolchain (cargo, rustfmt for bindgen's output) when the image has one.
[ -d "$HOME/.cargo/bin" ] && export PATH="$HOME/.cargo/bin:$PATH"

presets=("$@")
[ ${#presets[@]} -gt 0 ] || presets=(default asan-ubsan tsan fuzz)
for p in "${presets[@]}"; do
  echo "=== workflow preset: $p"
  cmake --workflow --preset "$p"
done
echo "=== all test presets passed: ${presets[*]}"
