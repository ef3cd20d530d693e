#!/usr/bin/env bash
# More scenes, fewer plans per scene, and fine-tuning (reports/learned_planner.md, section 5),
# resumable step by step:
#   experiments/families_finetune_experiment.sh [DATA_DIR] [RUNS_DIR] [REPORT_DIR]
# 1. a dataset of the four scene families, a quarter each: SCENES=2400 scenes x PLANS=3 plans
#    (2.4x the plans and 8x the scenes of section 3's 300 x 10);
# 2. three models (the shipped recipe, 4,000 steps, one intra-op thread each, two at a time): the
#    start/goal model fine-tuned from the shipped `keypoints` (--init), the start/goal model from
#    scratch, and the scene-conditioned model with the voxel encoder trained end to end
#    (models/configs/cpu_small_voxel.json), from scratch;
# 3. the evaluation on the test split, per family: the shipped checkpoints and the three new ones;
# 4. the one-step student of the fine-tuned start/goal model (nicol-drake distill);
# 5. the shoot-out on the test split (section 6c): RRTConnect, AORRTC, the default hybrid with and
#    without its options, the hybrid of the tabletop model, the previous default, the network alone.
# Figures it regenerates: docs/decisions.md "More scenes, fewer plans per scene", "An end-to-end
# encoder: the voxel grid, and it lost", "Fine-tuning over training from scratch", "The shortest
# certified candidate first" (step 5, rows hybrid-keypoints, hybrid-previous). Step 1 is the
# dataset data/families_2400x3 that most sections of docs/results.md need (57 min; `make results`
# runs the same command). Not itself a section of docs/results.md.
set -euo pipefail
SCENES=${SCENES:-2400}
PLANS=${PLANS:-3}
DATA=${1:-data/families_${SCENES}x${PLANS}}
RUNS=${2:-runs/families_${SCENES}x${PLANS}}
REPORT=${3:-reports/families_${SCENES}x${PLANS}}
STEPS=${STEPS:-4000}
FAMILIES='"families": {"tabletop": 0.25, "clutter": 0.25, "shelf": 0.25, "bin": 0.25}'
nicol-drake generate-data --scenes "$SCENES" --plans-per-scene "$PLANS" --seed 1 --out "$DATA" --workers 2 \
  --no-progress --config "{\"scenes_per_shard\": 30, $FAMILIES}"
# one intra-op thread each: two trainings side by side with torch's default threads run ~8x slower
nicol-drake train --data "$DATA" --out "$RUNS/keypoints_ft" --steps "$STEPS" --threads 1 --no-point-cloud --init keypoints &
nicol-drake train --data "$DATA" --out "$RUNS/keypoints_voxel" --steps "$STEPS" --threads 1 --point-cloud \
  --config models/configs/cpu_small_voxel.json &
wait -n
nicol-drake train --data "$DATA" --out "$RUNS/keypoints" --steps "$STEPS" --threads 1 --no-point-cloud &
wait
[ -f "$REPORT/eval/report.json" ] || nicol-drake evaluate --data "$DATA" --out "$REPORT/eval" --config '{"shootout_queries": 0}' \
  --variants shipped_keypoints=models/checkpoints/keypoints shipped_keypoints_pc=models/checkpoints/keypoints_pc \
  finetuned_keypoints="$RUNS/keypoints_ft/final" scratch_keypoints="$RUNS/keypoints/final" \
  scratch_keypoints_voxel="$RUNS/keypoints_voxel/final"
[ -f "$RUNS/keypoints_ft_1step/config.json" ] || OMP_NUM_THREADS=2 nicol-drake distill --teacher "$RUNS/keypoints_ft/final" \
  --data "$DATA" --out "$RUNS/keypoints_ft_1step" --grasp-pairs 10000 --config '{"pool": 40000, "steps": 3000, "batch_size": 256}'
# the shoot-out of reports/learned_planner.md section 6c (OMPL seeded; "hybrid" is the default
# planner, i.e. the shipped keypoints_families + keypoints_families_1step)
SEED='"numeric": {"seed": 0}'
nicol-drake evaluate --data "$DATA" --out "$REPORT/shootout_fast" --variants --shootout rrtconnect,aorrtc \
  --config "{\"shootout_queries\": 100, $SEED}" \
  --shootout-spec "hybrid={\"name\": \"hybrid\", $SEED}" "hybrid-smooth2={\"name\": \"hybrid\", \"smooth_rounds\": 2, $SEED}" \
  "hybrid-check-student={\"name\": \"hybrid\", \"diffusion\": {\"check_student\": true}, $SEED}" \
  "hybrid-keypoints={\"name\": \"hybrid\", \"checkpoint\": \"keypoints\", $SEED}" \
  "hybrid-previous={\"name\": \"hybrid\", \"checkpoint\": \"keypoints\", \"diffusion\": {\"traced\": false, \"selection\": \"shortest\"}, $SEED}" \
  'diffusion={"name": "diffusion"}'
