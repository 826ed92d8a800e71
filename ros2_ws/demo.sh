#!/usr/bin/env bash
# The main job on the built-in simulator. At this stage: reproduce the chapter's model
# figures (Figs. 2.8-2.12 equivalents) and a 3 V step simulation, into an output folder.
# Usage: ros2_ws/demo.sh [OUTPUT_DIR]   (default: out/demo)
set -euo pipefail
WS="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
REPO="$(cd "$WS/.." && pwd)"
OUT="$(mkdir -p "${1:-$REPO/out/demo}" && cd "${1:-$REPO/out/demo}" && pwd)"
"$WS/setup.sh"
export MPLBACKEND=Agg
"$WS/run.sh" ipmc_sim model_figures \
    --parameters "$REPO/config/materials/nafion_pt_table_2_2.yaml" --out "$OUT/model_figures"
"$WS/run.sh" ipmc_sim simulate --config "$REPO/config/simulate_step_3v.yaml" \
    --out "$OUT/step_3v"
echo
echo "demo: figures and summary table in $OUT/model_figures (summary.md)"
echo "demo: 3 V step signals, plot and summary in $OUT/step_3v"
