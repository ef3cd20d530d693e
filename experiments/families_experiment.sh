#!/usr/bin/env bash
# The scene-family experiment behind reports/learned_planner.md, resumable step by step:
#   experiments/families_experiment.sh [DATA_DIR] [RUNS_DIR] [REPORT_DIR]
# 1. a dataset mixing the four scene families (SCENES=300 scenes x 10 plans, a quarter each);
# 2. the PointNet encoder pre-trained on its training scenes;
# 3. the start/goal model and the scene-conditioned model trained on it (the shipped recipe);
# 4. the evaluation on its test split, per family: the shipped checkpoints (tabletop-trained),
#    the family-trained ones and the shipped one-step student alone; the shoot-out with the
#    family-trained start/goal model, plus the shipped teacher with and without its student.
# Figures it regenerates: docs/decisions.md "More scenes, fewer plans per scene" (the 300 x 10
# side), "A frozen PointNet does not earn its place", "The one-step student in the hybrid" (rows
# hybrid-shipped, hybrid-distilled); step 1 makes the dataset data/families_300x10.
# Not a section of docs/results.md (about 40 min of data, then two trainings).
set -euo pipefail
SCENES=${SCENES:-300}
DATA=${1:-data/families_${SCENES}x10}
RUNS=${2:-runs/families}
REPORT=${3:-reports/families/eval}
STEPS=${STEPS:-4000}
nicol-drake generate-data --scenes "$SCENES" --plans-per-scene 10 --seed 1 --out "$DATA" --workers 2 --no-progress \
  --config '{"families": {"tabletop": 0.25, "clutter": 0.25, "shelf": 0.25, "bin": 0.25}}'
[ -f "$RUNS/encoder/encoder.json" ] || nicol-drake pretrain-encoder --data "$DATA" --scenes 1000 --out "$RUNS/encoder" --steps 600
# one intra-op thread each: two trainings side by side with torch's default threads run ~8x slower
nicol-drake train --data "$DATA" --out "$RUNS/keypoints" --steps "$STEPS" --threads 1 --representation keypoints --no-point-cloud &
nicol-drake train --data "$DATA" --out "$RUNS/keypoints_pc" --steps "$STEPS" --threads 1 --representation keypoints --point-cloud \
  --encoder "$RUNS/encoder" &
wait
VARIANTS=(shipped_keypoints=models/checkpoints/keypoints shipped_keypoints_pc=models/checkpoints/keypoints_pc
          families_keypoints="$RUNS/keypoints/final" families_keypoints_pc="$RUNS/keypoints_pc/final")
# the shipped teacher and its shipped one-step student, side by side on the same queries
VARIANTS+=(student_alone=models/checkpoints/keypoints_1step)
EXTRA=(--shootout-spec 'diffusion-shipped={"name": "diffusion", "checkpoint": "keypoints", "diffusion": {"student": null}}'
       'diffusion-distilled={"name": "diffusion", "checkpoint": "keypoints", "diffusion": {"student": "keypoints_1step"}}'
       'hybrid-shipped={"name": "hybrid", "checkpoint": "keypoints", "diffusion": {"student": null}}'
       'hybrid-distilled={"name": "hybrid", "checkpoint": "keypoints", "diffusion": {"student": "keypoints_1step"}}')
nicol-drake evaluate --data "$DATA" --out "$REPORT" --variants "${VARIANTS[@]}" \
  --shootout-checkpoint "$RUNS/keypoints/final" "${EXTRA[@]}"
