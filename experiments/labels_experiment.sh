#!/usr/bin/env bash
# Labels from the hybrid (reports/learned_planner.md, section 11), step by step:
#   bash experiments/labels_experiment.sh data|train|variants|bench [SHARDS]
# data:     the third family dataset, its blocked queries labelled by the default hybrid
#           (DatasetConfig.label_planner; resumable, two Ray workers)
# train:    `keypoints_families` fine-tuned STEPS steps on the shards written so far (--partial)
# variants: the paper's loop on the family test split, the shipped model beside the new one
# bench:    the diffusion planner alone, both teachers without a student, interleaved per query
# mixed:    `mixed` (numeric and hybrid labels) fine-tuned, its student distilled, and both default
#           planners with the pair beside the shipped pair, interleaved per query
# control:  the same fine-tune on the numeric labels alone (the second dataset), and the paper's loop
# Figures it regenerates: docs/decisions.md "Labels from the hybrid" (train, variants, control,
# mixed) and "The default changes only for a win in the default planners" (mixed);
# `data` makes data/families_short_6000x3, `variants` the
# keypoints_families row of the paper's-loop table (docs/results.md section paper_loop runs that
# row from the shipped checkpoint). `bench` is report section 11's only. Steps after `train` read
# the run directories runs/labels/keypoints_{short,mixed,numeric_control} that `train`, `mixed` and
# `control` make.
set -euo pipefail
WHICH=${1:?which step: data, train, variants, bench, mixed or control}
DATA=data/families_short_6000x3
RUN=runs/labels/keypoints_short
STEPS=${STEPS:-4000}
export OMP_NUM_THREADS=1
case "$WHICH" in
  data) nicol-drake generate-data --scenes 6000 --plans-per-scene 3 --seed 3 --out "$DATA" --workers 2 --no-progress \
          --config '{"scenes_per_shard": 30, "families": {"tabletop": 0.25, "clutter": 0.25, "shelf": 0.25, "bin": 0.25}, "label_planner": {"name": "hybrid"}}' ;;
  train) nicol-drake train --data "$DATA" --partial --out "$RUN" --steps "$STEPS" --threads 1 --no-point-cloud \
           --init keypoints_families ;;
  variants) nicol-drake evaluate --data data/families_2400x3 --out reports/labels/variants --variants \
              ft3=keypoints_families "short=$RUN/final" --shootout rrtconnect --config '{"shootout_queries": 1}' ;;
  bench) python experiments/bench_hybrid.py --data data/families_2400x3 --queries 211 --json reports/labels/bench_alone.json \
           --spec 'alone-ft3={"name": "diffusion", "diffusion": {"student": null}}' \
           --spec "alone-short={\"name\": \"diffusion\", \"checkpoint\": \"$RUN/final\", \"diffusion\": {\"student\": null}}" ;;
  mixed)
    MIX=runs/labels/keypoints_mixed
    nicol-drake train --data data/families_12000x3 "$DATA" --partial --out "$MIX" --steps 3000 --threads 1 \
      --no-point-cloud --init keypoints_families
    [ -f "${MIX}_1step/config.json" ] || nicol-drake distill --teacher "$MIX/final" --init keypoints_families_1step \
      --data data/families_12000x3 "$DATA" --partial --out "${MIX}_1step" --grasp-pairs 10000 \
      --config '{"pool": 40000, "steps": 2000, "batch_size": 256, "seed": 1, "lr": 0.00015, "warmup_steps": 50}'
    PAIR="\"checkpoint\": \"$MIX/final\", \"diffusion\": {\"student\": \"${MIX}_1step\"}"
    python experiments/bench_hybrid.py --data data/families_2400x3 --queries 211 --json reports/labels/bench_mixed.json \
      --spec 'alone={"name": "diffusion"}' --spec "alone-mixed={\"name\": \"diffusion\", $PAIR}" \
      --spec 'hybrid={"name": "hybrid"}' --spec "hybrid-mixed={\"name\": \"hybrid\", $PAIR}" ;;
  control)
    CTRL=runs/labels/keypoints_numeric_control
    nicol-drake train --data data/families_12000x3 --partial --out "$CTRL" --steps 3000 --threads 1 --no-point-cloud \
      --init keypoints_families
    nicol-drake evaluate --data data/families_2400x3 --out reports/labels/variants_control --variants \
      "control=$CTRL/final" --shootout rrtconnect --config '{"shootout_queries": 1}' ;;
  *) echo "which step: data, train, variants, bench, mixed or control, got $WHICH" >&2; exit 2 ;;
esac
