#!/usr/bin/env bash
# The main job on the built-in simulator: start the simulated rig (plant_sim in lockstep,
# controller, recorder, experiment_runner), run the chapter's 60 s PID stair-step experiment
# (+1 mm for 15 s, 0, -1 mm, 0) and leave the bag, its plot and result.json in the output
# folder. The model figures (Figs. 2.8-2.12) are one more command: see the README.
# Usage: ros2_ws/demo.sh [OUTPUT_DIR]   (default: out/demo)
set -euo pipefail
WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
REPO="$(cd "$WS/.." && pwd)"
OUT="$(mkdir -p "${1:-$REPO/out/demo}" && cd "${1:-$REPO/out/demo}" && pwd)"
"$WS/setup.sh"
export MPLBACKEND=Agg
"$WS/rig.sh" "$REPO/config/pid_stairs_1mm.yaml" "$OUT/pid_stairs_1mm"
echo
echo "demo: bag in $OUT/pid_stairs_1mm/bags, plot $OUT/pid_stairs_1mm/experiment.png,"
echo "      J and counts in $OUT/pid_stairs_1mm/result.json, node logs in $OUT/pid_stairs_1mm/logs"
