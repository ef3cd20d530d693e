#!/usr/bin/env bash
# The query's straight line as the scene condition (reports/learned_planner.md, section 12):
#   bash tools/line_experiment.sh train|variants|sensitivity|all|variants_all|distill|bench
# train:        `line` (ModelConfig.line_points 8) and `control` (without), the same fine-tune of
#               `keypoints_families`, the same data and steps, side by side (one thread each)
# variants:     the paper's loop on the family test split, both
# sensitivity:  how far `line`'s samples move between scenes (tools/bench_scene_sensitivity.py)
# all:          the same pair on every family dataset written so far (--partial), 4,000 steps
# variants_all: the paper's loop, that pair (one evaluation each)
# distill:      the one-step student of the all-data line model (two phases)
# bench:        both default planners with the line pair beside the shipped pair, interleaved per query
# Each step reads the shards written when it runs: a rerun while a dataset grows trains on more.
set -euo pipefail
WHICH=${1:?which step: train, variants, sensitivity, all, variants_all, distill or bench}
export OMP_NUM_THREADS=1
R=runs/line
ALL="data/families_2400x3 data/families_12000x3 data/families_short_6000x3 data/families_clear_8200x3"
pair() {  # pair NAME_SUFFIX STEPS DATA...: line and control side by side
  local suffix=$1 steps=$2; shift 2
  nicol-drake train --data "$@" --partial --out "$R/keypoints_line$suffix" --steps "$steps" --threads 1 \
    --no-point-cloud --line-points 8 --init keypoints_families > "$R/keypoints_line$suffix.log" 2>&1 &
  nicol-drake train --data "$@" --partial --out "$R/keypoints_control$suffix" --steps "$steps" --threads 1 \
    --no-point-cloud --init keypoints_families > "$R/keypoints_control$suffix.log" 2>&1 &
  wait
}
mkdir -p "$R"
case "$WHICH" in
  train) pair "" 3000 data/families_2400x3 data/families_12000x3 ;;
  variants) nicol-drake evaluate --data data/families_2400x3 --out reports/line/variants --variants \
              "line=$R/keypoints_line/final" "control=$R/keypoints_control/final" --shootout rrtconnect \
              --config '{"shootout_queries": 1}' ;;
  sensitivity) python tools/bench_scene_sensitivity.py --checkpoint "$R/keypoints_line/final" --queries 6 --scenes 4 ;;
  all) pair _all 4000 $ALL ;;
  variants_all)  # one run each (the variants are seeded: the rows compare)
    for v in control line; do
      nicol-drake evaluate --data data/families_2400x3 --out "reports/line/variants_all_$v" --variants \
        "${v}_all=$R/keypoints_${v}_all/final" --shootout rrtconnect --config '{"shootout_queries": 1}'
    done ;;
  distill)  # from the teacher's weights, then on from there with a new pool (the shipped student: _b)
    [ -f "$R/keypoints_line_all_1step/config.json" ] || nicol-drake distill --teacher "$R/keypoints_line_all/final" \
      --data $ALL --partial --out "$R/keypoints_line_all_1step" --grasp-pairs 10000 \
      --config '{"pool": 40000, "steps": 3000, "batch_size": 256}'
    nicol-drake distill --teacher "$R/keypoints_line_all/final" --init "$R/keypoints_line_all_1step" --data $ALL \
      --partial --out "$R/keypoints_line_all_1step_b" --grasp-pairs 10000 \
      --config '{"pool": 40000, "steps": 2000, "batch_size": 256, "seed": 1, "lr": 0.00015, "warmup_steps": 50}' ;;
  bench)  # STUDENT=_1step for the first student (reports/line/bench_line.md), _1step_b (bench_line_b.md)
    STUDENT=${STUDENT:-_1step_b}
    PAIR="\"checkpoint\": \"$R/keypoints_line_all/final\", \"diffusion\": {\"student\": \"$R/keypoints_line_all$STUDENT\"}"
    python tools/bench_hybrid.py --data data/families_2400x3 --queries 211 --json "reports/line/bench_line${STUDENT#_1step}.json" \
      --spec 'alone={"name": "diffusion"}' --spec "alone-line={\"name\": \"diffusion\", $PAIR}" \
      --spec 'hybrid={"name": "hybrid"}' --spec "hybrid-line={\"name\": \"hybrid\", $PAIR}" ;;
  *) echo "which step: train, variants, sensitivity, all, variants_all, distill or bench, got $WHICH" >&2; exit 2 ;;
esac
