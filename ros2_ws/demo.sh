#!/usr/bin/env bash
# The main job on the built-in simulator (chapter sections 2.4.4-2.4.6):
#  1. auto-tune the PID by IFT on the simulated rig at 1.5 mm (5 iterations of a normal and a
#     gradient experiment from Kp 1000, Ki 500, Kd 0), one progress line per experiment;
#  2. compare the gain-scheduled controller (the schedule fitted on this rig,
#     config/schedule_simulated_rig.yaml, cut-offs 300 and 500 um) against that PID on a
#     random stair step and the chapter's four sinusoids.
#  3. the rotary joint (section 2.4.1) holding 0.02 rad, its loop on the joint's angle with
#     the gains IFT found on it (config/rotary_joint_hold_0p02rad.yaml);
#  4. the four-strip stepper motor (section 2.3.4) through one turn without pause, its
#     program checked on the motor's model first (config/stepper_motor_4.yaml);
#  5. after the day on the rig: index every bag, analyse the runs (figures per set-point
#     change, plots, the IFT session), and calibrate the model on the GS-vs-PID bags,
#     predicting the tuning bags held out.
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
rm -rf "$OUT/tune/bags" "$OUT/gs_vs_pid/bags" "$OUT/joint/bags" "$OUT/stepper/bags" \
    "$OUT/analysis" "$OUT/calibration"                          # its own runs only
"$WS/rig.sh" "$REPO/config/ift_tune_1p5mm.yaml" "$OUT/tune" --job tune
echo
"$WS/rig.sh" "$REPO/config/gs_vs_pid.yaml" "$OUT/gs_vs_pid" --job compare \
    -- --pid-from "$OUT/tune/tuning.json"
echo
"$WS/rig.sh" "$REPO/config/rotary_joint_hold_0p02rad.yaml" "$OUT/joint"
echo
"$WS/rig.sh" "$REPO/config/stepper_motor_4.yaml" "$OUT/stepper" --job run_stepper
echo
"$WS/run.sh" ipmc_control index "$OUT" > "$OUT/index.txt"
"$WS/run.sh" ipmc_control analyze "$OUT/gs_vs_pid/bags" "$OUT/tune" "$OUT/stepper/bags" \
    --out "$OUT/analysis"
holdout=()
for bag in "$OUT"/tune/bags/*/; do holdout+=(--holdout "$bag"); done
recordings=()
for bag in "$OUT"/gs_vs_pid/bags/*/; do recordings+=(--recording "$bag"); done
"$WS/run.sh" ipmc_identification calibrate "${recordings[@]}" "${holdout[@]}" --out "$OUT/calibration" \
    --initial "$REPO/config/materials/nafion_pt_chapter_rig.yaml"   # the rig's own material
echo
echo "demo: tuning   $OUT/tune/tuning.json, $OUT/tune/tuning.png (bags in $OUT/tune/bags)"
echo "      GS vs PID $OUT/gs_vs_pid/report.md and one plot per reference (bags in"
echo "      $OUT/gs_vs_pid/bags); node logs under logs/ in each"
echo "      joint    $OUT/joint/result.json, $OUT/joint/experiment.png (the rotary joint's"
echo "      angle held at 0.02 rad; bag in $OUT/joint/bags)"
echo "      stepper  $OUT/stepper/result.json, $OUT/stepper/stepper.png (four strips, one"
echo "      turn in 8 steps; bag in $OUT/stepper/bags)"
echo "      index    $OUT/index.txt, $OUT/index.json, $OUT/index.csv"
echo "      analysis $OUT/analysis/analysis.md; calibration $OUT/calibration/report.md"
