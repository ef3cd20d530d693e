#!/usr/bin/env bash
# Two family datasets together, and a collision term for scene conditioning
# (reports/learned_planner.md, section 7), resumable step by step:
#   experiments/families_mix_experiment.sh
# 1. the second family dataset (12,000 scenes x 3 plans, seed 2), resumed where it stopped; the
#    trainings below read the shards written so far (--partial), so they may start before it ends;
# 2. three models on data/families_2400x3 + data/families_12000x3, one intra-op thread each:
#    - the start/goal model fine-tuned from the shipped keypoints_families (6,000 steps),
#    - the scene-conditioned model (frozen PointNet) fine-tuned from the shipped keypoints_pc,
#      with the denoising loss alone and with the collision term (collision_weight 10), 4,000 steps;
# 3. the network alone on the test split of data/families_2400x3, per family: the shipped
#    start/goal and scene-conditioned models and the three new ones; the scene sensitivity;
# 4. the one-step student of the new start/goal model;
# 5. the shoot-out (OMPL seeded): RRTConnect, AORRTC, the default hybrid, the hybrid with the new
#    model and its student, and the new model alone.
# Figures it regenerates: docs/decisions.md "No collision term in training" (steps 2 and 3) and
# "More family data"; step 1 makes the dataset data/families_12000x3. Step
# 5's shoot-out is of superseded defaults; it needs the run
# directories runs/families_2400x3/keypoints_ft{,_1step} of families_finetune_experiment.sh.
# Step 5 ships its models as keypoints_families{,_1step}, which would replace today's shipped pair
# (a later fine-tune): it runs only with SHIP=1. Not a section of docs/results.md (hours).
set -euo pipefail
RUNS=runs/families_mix
REPORT=reports/families_mix
DATA=(data/families_2400x3 data/families_12000x3)
FAMILIES='"families": {"tabletop": 0.25, "clutter": 0.25, "shelf": 0.25, "bin": 0.25}'
mkdir -p "$RUNS/cfg" "$REPORT"
# step 1 (run it alone, or beside the rest under nice: it takes ~4 h of both cores here)
if [ "${GENERATE:-0}" = 1 ]; then
  nice -n 19 nicol-drake generate-data --scenes 12000 --plans-per-scene 3 --seed 2 --out data/families_12000x3 \
    --workers 2 --no-progress --config "{\"scenes_per_shard\": 30, $FAMILIES}"
fi
python - <<'EOF'
import json
base = json.load(open("models/configs/cpu_small.json"))
base["train"].update(collision_weight=10.0, collision_samples=32)
json.dump(base, open("runs/families_mix/cfg/pc_collision.json", "w"), indent=1)
EOF
nicol-drake train --data "${DATA[@]}" --partial --out "$RUNS/keypoints_ft2" --steps 6000 --threads 1 \
  --no-point-cloud --init keypoints_families &
nicol-drake train --data "${DATA[@]}" --partial --out "$RUNS/keypoints_pc_ft" --steps 4000 --threads 1 \
  --point-cloud --init keypoints_pc &
nicol-drake train --data "${DATA[@]}" --partial --out "$RUNS/keypoints_pc_coll" --steps 4000 --threads 1 \
  --point-cloud --init keypoints_pc --config "$RUNS/cfg/pc_collision.json" &
wait
[ -f "$REPORT/eval/report.json" ] || nicol-drake evaluate --data data/families_2400x3 --out "$REPORT/eval" \
  --config '{"shootout_queries": 0}' \
  --variants keypoints_families=models/checkpoints/keypoints_families keypoints_pc=models/checkpoints/keypoints_pc \
  ft2="$RUNS/keypoints_ft2/final" pc_ft="$RUNS/keypoints_pc_ft/final" pc_coll="$RUNS/keypoints_pc_coll/final"
for ckpt in keypoints_pc "$RUNS/keypoints_pc_ft/final" "$RUNS/keypoints_pc_coll/final"; do
  echo "## $ckpt"; python experiments/bench_scene_sensitivity.py --checkpoint "$ckpt"
done | tee "$REPORT/scene_sensitivity.md"
[ -f "$RUNS/keypoints_ft2_1step/config.json" ] || OMP_NUM_THREADS=1 nicol-drake distill \
  --teacher "$RUNS/keypoints_ft2/final" --data "${DATA[@]}" --partial --out "$RUNS/keypoints_ft2_1step" \
  --grasp-pairs 10000 --config '{"pool": 40000, "steps": 3000, "batch_size": 256}'
# 5. ship the new start/goal model and its student as the default pair, then the shoot-out
#    (OMPL seeded): the new default against the previous one (its run directories) and RRTConnect
if [ "${SHIP:-0}" = 1 ]; then
  python tools/ship_checkpoint.py "$RUNS/keypoints_ft2/final" keypoints_families
  python tools/ship_checkpoint.py "$RUNS/keypoints_ft2_1step" keypoints_families_1step
fi
SEED='"numeric": {"seed": 0}'
PREV="\"checkpoint\": \"runs/families_2400x3/keypoints_ft/final\", \"diffusion\": {\"student\": \"runs/families_2400x3/keypoints_ft_1step\"}"
nicol-drake evaluate --data data/families_2400x3 --out "$REPORT/shootout" --variants --shootout rrtconnect,aorrtc \
  --config "{\"shootout_queries\": 100, $SEED}" \
  --shootout-spec "hybrid={\"name\": \"hybrid\", $SEED}" "hybrid-smooth2={\"name\": \"hybrid\", \"smooth_rounds\": 2, $SEED}" \
  "hybrid-previous={\"name\": \"hybrid\", $PREV, $SEED}" 'diffusion={"name": "diffusion"}' \
  "diffusion-previous={\"name\": \"diffusion\", $PREV}"
