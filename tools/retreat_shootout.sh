#!/bin/bash
# The shoot-out of reports/learned_planner.md section 9: the retreat where it pays. On all 300
# random test queries of data/families_2400x3 (211 blocked), OMPL seeded: RRTConnect, AORRTC,
# the hybrid as it is by default (the retreat first from a covered end: a hand under a shelf's
# board) and without the retreat (its previous default), the diffusion planner alone by default
# (the retreat first from covered ends, after a failure from the others, and repair), without
# repair, and without either (the network as it is).
#   bash tools/retreat_shootout.sh [OUT]     (about 20 min on the two cores, run it quiet)
set -euo pipefail
OUT=${1:-reports/retreat_covered/shootout}
export OMP_NUM_THREADS=1
SEED='"numeric": {"seed": 0}'
nicol-drake evaluate --data data/families_2400x3 --out "$OUT" --variants --shootout rrtconnect,aorrtc \
  --config "{\"shootout_queries\": 300, $SEED}" \
  --shootout-spec "hybrid={\"name\": \"hybrid\", $SEED}" \
  "hybrid-no-retreat={\"name\": \"hybrid\", \"diffusion\": {\"retreat\": 0.0}, $SEED}" \
  'diffusion={"name": "diffusion"}' \
  'diffusion-no-repair={"name": "diffusion", "diffusion": {"repair_steps": 0}}' \
  'diffusion-network-only={"name": "diffusion", "diffusion": {"retreat": 0.0, "repair_steps": 0}}'
