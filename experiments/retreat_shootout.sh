#!/bin/bash
# The shoot-outs of reports/learned_planner.md section 9, on all 300 random test queries of
# data/families_2400x3 (211 blocked), OMPL seeded, RRTConnect and AORRTC beside:
#   bash experiments/retreat_shootout.sh 9c [OUT]   the retreat where it pays: the hybrid with the retreat
#       first from covered ends (a hand under a shelf's board; batch 16 at once, 9c's default) and
#       without it, the diffusion planner alone with the retreat and repair (its defaults), without
#       repair, and without either                        (about 20 min on the two cores, run it quiet)
#   bash experiments/retreat_shootout.sh 9f [OUT]   the hybrid's first round of 8 plans, 24 more when none
#       survives (the default), against 9c's batch of 16 at once and the default before the retreat
#                                                          (about 12 min)
#   bash experiments/retreat_shootout.sh 9g [OUT]   the retreat 0.2 m: the hybrid and the diffusion planner
#       alone, each beside its 9f settings (retreat 0.15 m)   (about 13 min)
#   bash experiments/retreat_shootout.sh 10 [OUT]   section 10's defaults (corner cuts; the models trained on
#       the whole second family dataset): the hybrid and the diffusion planner alone, beside 9g's
#       (about 15 min)
#   bash experiments/retreat_shootout.sh 11 [OUT]   section 11's defaults (the diffusion planner alone makes up
#       to three attempts): the hybrid and the diffusion planner alone, beside section 10's planner
#       alone (one attempt)                                 (about 13 min)
#   bash experiments/retreat_shootout.sh 12 [OUT]   section 12: the hybrid and the diffusion planner alone with
#       section 12's defaults (`keypoints_families`) and with `keypoints_line` and its student (note: the
#       line pair was retrained in section 13, so a rerun plans with the new one)   (about 15 min)
#   bash experiments/retreat_shootout.sh 13 [OUT]   section 13: the hybrid and the diffusion planner alone with the
#       default pair (`keypoints_line` since section 13) and with `keypoints_families`, the previous default
#                                                          (about 15 min)
# The rows of 9c-9g pin the pair and the smoothing they were made with (section 10 changed both),
# and every row before section 11 one attempt.
# Rows without a checkpoint (10, 11, 13's "hybrid" and "diffusion") plan with today's default pair:
# keypoints_families until section 13, keypoints_line since.
# Figures they regenerate: 13, docs/results.md section shootout (`make results SECTIONS=shootout`
# runs it) and docs/decisions.md "Straight line, network, backup", "The default pair:
# keypoints_line", "Two time measurements, both reported"; 9c, "Repair in the planner alone, not in
# the hybrid" and "Retreat only where the hand is covered, and first"; 9f, "A cheap first round: 8
# of 32"; 9g, "Retreat distance 0.2 m"; 11, "Three attempts in the planner alone"; 10 and 12 only
# report sections 10 and 12 (superseded). 9c-9g and 10 need the run directories
# runs/families_mix/keypoints_ft2{/final,_1step} (families_mix_experiment.sh); 11-13 only shipped
# checkpoints. All need data/families_2400x3.
set -euo pipefail
WHICH=${1:?which shoot-out: 9c, 9f, 9g, 10, 11, 12 or 13}
SEED='"numeric": {"seed": 0}'
# 9c-9g ran the pair shipped before section 10 (ft2 and its student; their run directories) and,
# in the hybrid, one round of shortcuts inside segments without corner cuts: their rows pin both
CK='"checkpoint": "runs/families_mix/keypoints_ft2/final"'
ST='"student": "runs/families_mix/keypoints_ft2_1step"'
S9='"smooth_rounds": 1, "corner_rounds": 0'
B16='"batch_size": 16, "first_batch": 16, '
R15='"retreat": 0.15, '  # the retreat distance of 9c and 9f (0.2 m since 9g)
ONE='"attempts": 1'  # the diffusion planner alone's attempts before section 11
# a row of 9c-9g: label, planner, then the diffusion settings beside the previous student
old() {
  local extra=""
  [ "$2" = hybrid ] && extra=", $S9, $SEED"
  echo "$1={\"name\": \"$2\", $CK, \"diffusion\": {${3:-}$ONE, $ST}$extra}"
}
case "$WHICH" in
  9c) OUT=${2:-reports/retreat_covered/shootout}
      ROWS=("$(old hybrid hybrid "$B16$R15")" "$(old hybrid-no-retreat hybrid "$B16\"retreat\": 0.0, ")"
            "$(old diffusion diffusion "$R15")" "$(old diffusion-no-repair diffusion "$R15\"repair_steps\": 0, ")"
            "$(old diffusion-network-only diffusion '"retreat": 0.0, "repair_steps": 0, ')") ;;
  9f) OUT=${2:-reports/retreat_covered/shootout_b}
      ROWS=("$(old hybrid hybrid "$R15")" "$(old hybrid-batch16 hybrid "$B16$R15")"
            "$(old hybrid-no-retreat hybrid "$B16\"retreat\": 0.0, ")") ;;
  9g) OUT=${2:-reports/retreat_covered/shootout_g}
      ROWS=("$(old hybrid hybrid)" "$(old hybrid-retreat0.15 hybrid "$R15")"
            "$(old diffusion diffusion)" "$(old diffusion-retreat0.15 diffusion "$R15")") ;;
  10) OUT=${2:-reports/smoothing/shootout}
      ROWS=("hybrid={\"name\": \"hybrid\", $SEED}" "$(old hybrid-9g hybrid)"
            "diffusion={\"name\": \"diffusion\", \"diffusion\": {$ONE}}" "$(old diffusion-9g diffusion)") ;;
  11) OUT=${2:-reports/attempts/shootout}
      ROWS=("hybrid={\"name\": \"hybrid\", $SEED}" 'diffusion={"name": "diffusion"}'
            "diffusion-10={\"name\": \"diffusion\", \"diffusion\": {$ONE}}") ;;
  12) OUT=${2:-reports/line/shootout}  # section 12's defaults (keypoints_families) and keypoints_line's pair
      LINE='"checkpoint": "keypoints_line"'; FAM='"checkpoint": "keypoints_families"'
      ROWS=("hybrid={\"name\": \"hybrid\", $FAM, $SEED}" "hybrid-line={\"name\": \"hybrid\", $LINE, $SEED}"
            "diffusion={\"name\": \"diffusion\", $FAM}" "diffusion-line={\"name\": \"diffusion\", $LINE}") ;;
  13) OUT=${2:-reports/shipped/shootout}  # the default pair and the previous default pair
      FAM='"checkpoint": "keypoints_families"'
      ROWS=("hybrid={\"name\": \"hybrid\", $SEED}" "hybrid-families={\"name\": \"hybrid\", $FAM, $SEED}"
            'diffusion={"name": "diffusion"}' "diffusion-families={\"name\": \"diffusion\", $FAM}") ;;
  *) echo "which shoot-out: 9c, 9f, 9g, 10, 11, 12 or 13, got $WHICH" >&2; exit 2 ;;
esac
export OMP_NUM_THREADS=1
nicol-drake evaluate --data data/families_2400x3 --out "$OUT" --variants --shootout rrtconnect,aorrtc \
  --config "{\"shootout_queries\": 300, $SEED}" --shootout-spec "${ROWS[@]}"
