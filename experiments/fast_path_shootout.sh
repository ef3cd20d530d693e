#!/bin/bash
# The shoot-out of reports/learned_planner.md section 8: the hybrid's defaults (student checked
# first, batch 16, one round of partial shortcuts) against its previous defaults (batch 32, every
# round refined, no round), without the round, the diffusion planner alone (its defaults: batch
# 32, refined) and with the hybrid's settings, RRTConnect and AORRTC,
# OMPL seeded, on the first 100 test queries of data/families_2400x3 (76 blocked).
#   bash experiments/fast_path_shootout.sh [OUT]     (about 6 min on the two cores, run it quiet)
# Figures it regenerates: docs/decisions.md "The student's own plans certified first". Its rows are
# superseded defaults: not a section of
# docs/results.md. Rows without a checkpoint plan with today's default pair.
set -euo pipefail
OUT=${1:-reports/fast_path/shootout}
export OMP_NUM_THREADS=1
SEED='"numeric": {"seed": 0}'
PREV='"smooth_rounds": 0, "diffusion": {"batch_size": 32, "check_student": false}'
nicol-drake evaluate --data data/families_2400x3 --out "$OUT" --variants --shootout rrtconnect,aorrtc \
  --config "{\"shootout_queries\": 100, $SEED}" \
  --shootout-spec "hybrid={\"name\": \"hybrid\", $SEED}" "hybrid-previous={\"name\": \"hybrid\", $PREV, $SEED}" \
  "hybrid-smooth0={\"name\": \"hybrid\", \"smooth_rounds\": 0, $SEED}" \
  'diffusion={"name": "diffusion"}' 'diffusion-hybrid-settings={"name": "diffusion", "diffusion": {"batch_size": 16, "check_student": true}}'
