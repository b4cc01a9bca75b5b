#!/usr/bin/env bash
# The demo itself, given a built skewmag CLI and an output folder.
set -euo pipefail
cli=$1
out=$2
mkdir -p "$out"
echo "== Table II on the simulated standard scenarios (skewmag bench-accuracy --seed 1)"
"$cli" bench-accuracy --seed 1
echo
echo "== Fig. 8: heading of every method on the perturbed turntable"
"$cli" plot --scenario turntable-magnet --seed 1 --out "$out/fig8.svg"
if command -v rsvg-convert >/dev/null 2>&1; then
  rsvg-convert "$out/fig8.svg" -o "$out/fig8.png"
  echo "wrote $out/fig8.svg and $out/fig8.png"
else
  echo "wrote $out/fig8.svg"
fi
