#!/bin/bash
# The shoot-out of reports/learned_planner.md section 9f: the hybrid's first round of 8 plans (24
# more from the start when none survives) against section 9c's default (16 at once) and the
# default before the retreat, with RRTConnect and AORRTC, OMPL seeded, on all 300 random test
# queries of data/families_2400x3 (211 blocked).
#   bash tools/retreat_shootout_b.sh [OUT]     (about 12 min on the two cores, run it quiet)
set -euo pipefail
OUT=${1:-reports/retreat_covered/shootout_b}
export OMP_NUM_THREADS=1
SEED='"numeric": {"seed": 0}'
nicol-drake evaluate --data data/families_2400x3 --out "$OUT" --variants --shootout rrtconnect,aorrtc \
  --config "{\"shootout_queries\": 300, $SEED}" \
  --shootout-spec "hybrid={\"name\": \"hybrid\", $SEED}" \
  "hybrid-batch16={\"name\": \"hybrid\", \"diffusion\": {\"batch_size\": 16, \"first_batch\": 16}, $SEED}" \
  "hybrid-no-retreat={\"name\": \"hybrid\", \"diffusion\": {\"batch_size\": 16, \"first_batch\": 16, \"retreat\": 0.0}, $SEED}"
