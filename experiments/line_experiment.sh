#!/usr/bin/env bash
# The query's straight line as the scene condition (reports/learned_planner.md, section 12):
#   bash experiments/line_experiment.sh train|variants|sensitivity|all|variants_all|distill|bench
#   bash experiments/line_experiment.sh full|variants_full|sensitivity_full|distill_full|bench_full|tabletop_hard
# train:        `line` (ModelConfig.line_points 8) and `control` (without), the same fine-tune of
#               `keypoints_families`, the same data and steps, side by side (one thread each)
# variants:     the paper's loop on the family test split, both
# sensitivity:  how far `line`'s samples move between scenes (experiments/bench_scene_sensitivity.py)
# all:          the same pair on every family dataset written so far (--partial), 4,000 steps
# variants_all: the paper's loop, that pair (one evaluation each)
# distill:      the one-step student of the all-data line model (two phases)
# bench:        both default planners with the line pair beside the shipped pair, interleaved per query
#               (the rows `alone` and `hybrid`: `keypoints_families`, the default when they ran)
# full:         the `all` pair trained on, 3,000 steps each, on the four family datasets complete
#               (section 13: about 100,900 plans generated in all)
# variants_full, sensitivity_full: as variants_all and sensitivity, that pair
# distill_full: its line model's student, from section 12's line student's weights, a new pool
# bench_full:   as bench, the full pair's line model and student beside the shipped default pair
line: the planner alone|line: the planner alone's settings in the paper's loop on a tabletop-only
#               test set with 52 hard plans (data/tabletop_test_800x3), one shipped pair
# Each step reads the shards written when it runs: a rerun while a dataset grows trains on more.
# Figures it regenerates: docs/decisions.md "The query's straight line as the scene condition"
# (train, variants, all, variants_all, full, variants_full, sensitivity_full), "Students distilled
# in two phases" (distill, bench), "The default pair: keypoints_line" (bench_full, tabletop_hard),
# "Two time measurements, both reported" (bench_full), "The default changes only for a win in the
# default planners" (bench, bench_full). docs/results.md runs bench_full (section interleaved),
# variants_full (paper_loop) and tabletop_hard with the shipped keypoints_line pair named in place
# of the run directories runs/line/keypoints_line_full{/final,_1step} (shipped from them); every
# step but tabletop_hard needs the run directories under runs/line that the earlier steps make.
# `sensitivity` is report section 12's only.
set -euo pipefail
WHICH=${1:?which step: see the header}
export OMP_NUM_THREADS=1
R=runs/line
ALL="data/families_2400x3 data/families_12000x3 data/families_short_6000x3 data/families_clear_8200x3"
FAM='"checkpoint": "keypoints_families"'  # the default pair until section 13 (its student by "auto")
pair() {  # pair NAME_SUFFIX STEPS INIT_LINE INIT_CONTROL DATA...: line and control side by side
  local suffix=$1 steps=$2 init_line=$3 init_control=$4; shift 4
  nicol-drake train --data "$@" --partial --out "$R/keypoints_line$suffix" --steps "$steps" --threads 1 \
    --no-point-cloud --line-points 8 --init "$init_line" > "$R/keypoints_line$suffix.log" 2>&1 &
  nicol-drake train --data "$@" --partial --out "$R/keypoints_control$suffix" --steps "$steps" --threads 1 \
    --no-point-cloud --init "$init_control" > "$R/keypoints_control$suffix.log" 2>&1 &
  wait
}
# the planner alone's settings in the paper's loop (reports/learned_planner.md section 11a)
ALONE='"batch_size": 32, "selection": "shortest", "retreat": 0.2, "retreat_where": "always", "retreat_first": true, "repair_steps": 20, "student": "auto", "attempts": 3'
mkdir -p "$R"
case "$WHICH" in
  train) pair "" 3000 keypoints_families keypoints_families data/families_2400x3 data/families_12000x3 ;;
  variants) nicol-drake evaluate --data data/families_2400x3 --out reports/line/variants --variants \
              "line=$R/keypoints_line/final" "control=$R/keypoints_control/final" --shootout rrtconnect \
              --config '{"shootout_queries": 1}' ;;
  sensitivity) python experiments/bench_scene_sensitivity.py --checkpoint "$R/keypoints_line/final" --queries 6 --scenes 4 ;;
  all) pair _all 4000 keypoints_families keypoints_families $ALL ;;
  full) pair _full 3000 "$R/keypoints_line_all/final" "$R/keypoints_control_all/final" $ALL ;;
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
    python experiments/bench_hybrid.py --data data/families_2400x3 --queries 211 --json "reports/line/bench_line${STUDENT#_1step}.json" \
      --spec "alone={\"name\": \"diffusion\", $FAM}" --spec "alone-line={\"name\": \"diffusion\", $PAIR}" \
      --spec "hybrid={\"name\": \"hybrid\", $FAM}" --spec "hybrid-line={\"name\": \"hybrid\", $PAIR}" ;;
  variants_full)
    for v in control line; do
      nicol-drake evaluate --data data/families_2400x3 --out "reports/line/variants_full_$v" --variants \
        "${v}_full=$R/keypoints_${v}_full/final" --shootout rrtconnect --config '{"shootout_queries": 1}'
    done ;;
  sensitivity_full) python experiments/bench_scene_sensitivity.py --checkpoint "$R/keypoints_line_full/final" --queries 6 \
              --scenes 4 ;;
  distill_full)  # one phase from the line student of section 12 (distilled twice, `distill`; it was shipped as
    # keypoints_line_1step when this ran: the run's config.json records its name and weights), a pool of the new teacher
    nicol-drake distill --teacher "$R/keypoints_line_full/final" --init "$R/keypoints_line_all_1step_b" --data $ALL --partial \
      --out "$R/keypoints_line_full_1step" --grasp-pairs 10000 \
      --config '{"pool": 40000, "steps": 2000, "batch_size": 256, "seed": 2, "lr": 0.00015, "warmup_steps": 50}' ;;
  bench_full)
    PAIR="\"checkpoint\": \"$R/keypoints_line_full/final\", \"diffusion\": {\"student\": \"$R/keypoints_line_full_1step\"}"
    python experiments/bench_hybrid.py --data data/families_2400x3 --queries 211 --json reports/line/bench_line_full.json \
      --spec "alone={\"name\": \"diffusion\", $FAM}" --spec "alone-line={\"name\": \"diffusion\", $PAIR}" \
      --spec "hybrid={\"name\": \"hybrid\", $FAM}" --spec "hybrid-line={\"name\": \"hybrid\", $PAIR}" ;;
  tabletop_hard)  # the test set: nicol-drake generate-data --scenes 800 --plans-per-scene 3 --seed 5 --out
    # data/tabletop_test_800x3 --config '{"scenes_per_shard": 20, "families": {"tabletop": 1.0}, "test_fraction": 0.95, "val_fraction": 0.0}'
    # one shipped pair a run (the variants are seeded: the rows compare): tabletop_hard families|line [OUT]
    V=${2:?tabletop_hard: families or line}
    nicol-drake evaluate --data data/tabletop_test_800x3 --out "${3:-reports/line/tabletop_hard_$V}" --variants \
      "$V=keypoints_$V" --shootout rrtconnect \
      --config "{\"max_queries\": 400, \"shootout_queries\": 1, \"diffusion\": {$ALONE}}" ;;
  *) echo "which step: train, variants, sensitivity, all, variants_all, distill, bench, full, variants_full," \
          "sensitivity_full, distill_full, bench_full or tabletop_hard, got $WHICH" >&2; exit 2 ;;
esac
