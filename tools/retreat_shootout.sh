#!/bin/bash
# The shoot-out of reports/learned_planner.md section 9: the retreat where it pays. On all 300
# random test queries of data/families_2400x3 (211 blocked), OMPL seeded: RRTConnect, AORRTC,
# the hybrid without a retreat (its previous default) and with the retreat first from a covered
# end (a hand under a shelf's board), the diffusion planner alone with its retreat after a
# failure (its previous default), with the retreat first from covered ends, and with repair too.
#   bash tools/retreat_shootout.sh [OUT]     (about 15 min on the two cores, run it quiet)
set -euo pipefail
OUT=${1:-reports/retreat_covered/shootout}
export OMP_NUM_THREADS=1
SEED='"numeric": {"seed": 0}'
COVERED='"retreat": 0.15, "retreat_where": "covered", "retreat_first": true'
nicol-drake evaluate --data data/families_2400x3 --out "$OUT" --variants --shootout rrtconnect,aorrtc \
  --config "{\"shootout_queries\": 300, $SEED}" \
  --shootout-spec "hybrid-no-retreat={\"name\": \"hybrid\", \"diffusion\": {\"retreat\": 0.0}, $SEED}" \
  "hybrid-covered-first={\"name\": \"hybrid\", \"diffusion\": {$COVERED}, $SEED}" \
  'diffusion-retreat-after={"name": "diffusion", "diffusion": {"retreat": 0.15, "retreat_where": "always", "retreat_first": false}}' \
  'diffusion-retreat-first={"name": "diffusion", "diffusion": {"retreat": 0.15, "retreat_where": "always", "retreat_first": true}}' \
  'diffusion-retreat-first-repair={"name": "diffusion", "diffusion": {"retreat": 0.15, "retreat_where": "always", "retreat_first": true, "repair_steps": 20}}'
