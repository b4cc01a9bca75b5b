#!/usr/bin/env bash
# The main job: builds skewmag, simulates the standard scenarios on the
# built-in physics simulator, replays every method and prints the Table II
# comparison with the paper's figures beside ours, and writes the Fig. 8-style
# plot (build/default/demo/fig8.svg).
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
cmake --preset default >/dev/null
cmake --build --preset default --target skewmag_cli
exec bash tools/demo-run.sh build/default/tools/skewmag build/default/demo
