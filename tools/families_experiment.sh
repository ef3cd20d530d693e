#!/usr/bin/env bash
# The scene-family experiment behind reports/learned_planner.md, resumable step by step:
#   tools/families_experiment.sh [DATA_DIR] [RUNS_DIR] [REPORT_DIR]
# 1. a dataset mixing the four scene families (400 scenes x 10 plans, a quarter each);
# 2. the PointNet encoder pre-trained on its training scenes;
# 3. the start/goal model and the scene-conditioned model trained on it (the shipped recipe);
# 4. the evaluation on its test split, per family: the shipped checkpoints (tabletop-trained),
#    the family-trained ones, and the one-step student (runs/keypoints_1step, nicol-drake
#    distill) when it exists; the shoot-out with the family-trained start/goal model.
set -euo pipefail
DATA=${1:-data/families_400x10}
RUNS=${2:-runs/families}
REPORT=${3:-reports/families/eval}
STEPS=${STEPS:-4000}
nicol-drake generate-data --scenes 400 --plans-per-scene 10 --seed 1 --out "$DATA" --workers 2 --no-progress \
  --config '{"families": {"tabletop": 0.25, "clutter": 0.25, "shelf": 0.25, "bin": 0.25}}'
[ -f "$RUNS/encoder/encoder.json" ] || nicol-drake pretrain-encoder --data "$DATA" --scenes 1000 --out "$RUNS/encoder" --steps 600
nicol-drake train --data "$DATA" --out "$RUNS/keypoints" --steps "$STEPS" --representation keypoints --no-point-cloud &
nicol-drake train --data "$DATA" --out "$RUNS/keypoints_pc" --steps "$STEPS" --representation keypoints --point-cloud \
  --encoder "$RUNS/encoder" &
wait
VARIANTS=(shipped_keypoints=models/checkpoints/keypoints shipped_keypoints_pc=models/checkpoints/keypoints_pc
          families_keypoints="$RUNS/keypoints/final" families_keypoints_pc="$RUNS/keypoints_pc/final")
EXTRA=()
if [ -d runs/keypoints_1step ]; then
  VARIANTS+=(one_step=runs/keypoints_1step)
  EXTRA=(--shootout-spec 'diffusion-1step={"name": "diffusion", "checkpoint": "runs/keypoints_1step"}'
         'hybrid-1step={"name": "hybrid", "checkpoint": "runs/keypoints_1step"}')
fi
nicol-drake evaluate --data "$DATA" --out "$REPORT" --variants "${VARIANTS[@]}" \
  --shootout-checkpoint "$RUNS/keypoints/final" "${EXTRA[@]}"
