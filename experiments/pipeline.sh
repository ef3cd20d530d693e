#!/usr/bin/env bash
# The whole pipeline behind the README's figures, resumable step by step:
#   experiments/pipeline.sh [DATA_DIR] [RUNS_DIR] [REPORT_DIR]
# The keypoints and ablation variants are scored from models/checkpoints/ (the shipped files, which
# train_all.sh refreshes unless SKIP_SHIPPED=1); the other variants from RUNS_DIR.
# Figures it regenerates: docs/decisions.md "Keypoints over fixed steps; no refined subsets" (the
# paper's Table 2 on data/nicol_2000x10) and the evaluation step behind "Straight line, network,
# backup" (its figures were measured before certified checking: rerun before quoting). Not a section of docs/results.md (hours: the 51 min dataset, then the
# trainings). Note: train_all.sh overwrites models/checkpoints/{keypoints,keypoints_pc} unless
# SKIP_SHIPPED=1.
set -euo pipefail
DATA=${1:-data/nicol_2000x10}
RUNS=${2:-runs}
REPORT=${3:-reports/eval}
nicol-drake generate-data --scenes 2000 --plans-per-scene 10 --out "$DATA" --workers 2 --seed 0
bash experiments/train_all.sh "$DATA" "$RUNS" "${STEPS:-5000}" "${STEPS_OTHER:-3000}"
nicol-drake evaluate --data "$DATA" --out "$REPORT" \
  --variants fixed_step="$RUNS/fixed_step/final" keypoints_pc=models/checkpoints/keypoints_pc \
             keypoints=models/checkpoints/keypoints keypoints_pc_refined="$RUNS/keypoints_pc_refined/final" \
             keypoints_refined="$RUNS/keypoints_refined/final" \
  --shootout-checkpoint models/checkpoints/keypoints
