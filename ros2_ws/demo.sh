#!/usr/bin/env bash
# The main job on the built-in simulator (chapter sections 2.4.4-2.4.6):
#  1. auto-tune the PID by IFT on the simulated rig at 1.5 mm (5 iterations of a normal and a
#     gradient experiment from Kp 1000, Ki 500, Kd 0), one progress line per experiment;
#  2. compare the gain-scheduled controller (the schedule fitted on this rig,
#     config/schedule_simulated_rig.yaml, cut-offs 300 and 500 um) against that PID on a
#     random stair step and the chapter's four sinusoids.
# Leaves bags, plots, tuning.json and report.md in the output folder. The model figures
# (Figs. 2.8-2.12) and the full sweep (Table 2.3) are one command each: see the README.
# Usage: ros2_ws/demo.sh [OUTPUT_DIR]   (default: out/demo)
set -euo pipefail
WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
REPO="$(cd "$WS/.." && pwd)"
OUT="$(mkdir -p "${1:-$REPO/out/demo}" && cd "${1:-$REPO/out/demo}" && pwd)"
"$WS/setup.sh"
export MPLBACKEND=Agg
rm -rf "$OUT/tune/ift_state"      # a new demo tunes from the initial gains again
"$WS/rig.sh" "$REPO/config/ift_tune_1p5mm.yaml" "$OUT/tune" --job tune
echo
"$WS/rig.sh" "$REPO/config/gs_vs_pid.yaml" "$OUT/gs_vs_pid" --job compare \
    -- --pid-from "$OUT/tune/tuning.json"
echo
echo "demo: tuning   $OUT/tune/tuning.json, $OUT/tune/tuning.png (bags in $OUT/tune/bags)"
echo "      GS vs PID $OUT/gs_vs_pid/report.md and one plot per reference (bags in"
echo "      $OUT/gs_vs_pid/bags); node logs under logs/ in each"
