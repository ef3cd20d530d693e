#!/usr/bin/env bash
# Train every model variant of the evaluation on a generated dataset, then copy the two shipped
# checkpoints into models/checkpoints/. Resumable: run it again after a kill and each step
# continues (training resumes from its latest checkpoint; finished runs are skipped).
#   experiments/train_all.sh DATA_DIR RUNS_DIR [STEPS] [STEPS_OTHER]
# STEPS: the two shipped models; STEPS_OTHER: the other evaluation variants.
# SKIP_SHIPPED=1 keeps models/checkpoints/{keypoints,keypoints_pc} as they are and trains only
# the other variants (the evaluation then scores the shipped files themselves).
# Figures: none of its own; step 2 of experiments/pipeline.sh (docs/decisions.md "Keypoints over
# fixed steps; no refined subsets"); 4,000 steps of cpu_small take about 5 minutes each.
set -euo pipefail
DATA=${1:?dataset directory}
RUNS=${2:?runs directory}
STEPS=${3:-4000}
STEPS_OTHER=${4:-$STEPS}
CONFIG=cpu_small  # models/configs/cpu_small.json
mkdir -p "$RUNS"
[ -f "$RUNS/encoder/encoder.json" ] || nicol-drake pretrain-encoder --scenes 1000 --out "$RUNS/encoder" --steps 600
run() {  # name, steps, extra args...; a finished run is a no-op (train resumes or returns)
  local name=$1 steps=$2; shift 2
  nicol-drake train --data "$DATA" --out "$RUNS/$name" --config "$CONFIG" --steps "$steps" "$@"
}
if [ "${SKIP_SHIPPED:-0}" != 1 ]; then
  run keypoints "$STEPS" --representation keypoints --no-point-cloud
  run keypoints_pc "$STEPS" --representation keypoints --point-cloud --encoder "$RUNS/encoder"
  for name in keypoints keypoints_pc; do
    rm -rf "models/checkpoints/$name.tmp" && mkdir -p "models/checkpoints/$name.tmp"
    cp "$RUNS/$name/final/config.json" "$RUNS/$name/final/model.safetensors" "models/checkpoints/$name.tmp/"
    cp "$DATA/manifest.json" "models/checkpoints/$name.tmp/dataset_manifest.json"
    rm -rf "models/checkpoints/$name" && mv "models/checkpoints/$name.tmp" "models/checkpoints/$name"
  done
fi
# Refined subsets drop the direct (2-keypoint) plans: with shortcut plans only ~1% of plans have
# more than four keypoints (the paper's threshold), too few to train on (see README).
run keypoints_refined "$STEPS_OTHER" --representation keypoints --refined --refined-min-keypoints 3 --no-point-cloud
run keypoints_pc_refined "$STEPS_OTHER" --representation keypoints --refined --refined-min-keypoints 3 --point-cloud --encoder "$RUNS/encoder"
run fixed_step "$STEPS_OTHER" --representation fixed-step --no-point-cloud
echo "trained all variants in $RUNS; shipped models/checkpoints/{keypoints,keypoints_pc}"
