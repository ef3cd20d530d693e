"""Training-step cost of the scene encoders on CPU: no scene (the baseline), the frozen PointNet
(embeddings precomputed, as in training), the voxel encoder trained end to end, and a PointNet
trained end to end. One AdamW step of the shipped recipe's model (batch 128, 4,096-point clouds),
random weights and inputs, ``--threads`` intra-op threads; median of ``--repeats`` steps after
``--warmup``. Prints a Markdown table with each row's ratio to the baseline run beside it.

    python experiments/bench_encoders.py [--repeats 5] [--threads 1] [--skip-pointnet-e2e]
"""

from __future__ import annotations

import argparse
import json

import torch
from common import md_header, median_seconds, pin_threads

from nicol_drake.learning.config import ModelConfig
from nicol_drake.learning.model import KeypointDiffusionModel
from nicol_drake.resources import models_dir


def step_seconds(config: ModelConfig, *, embedded: bool, batch: int, repeats: int, warmup: int) -> float:
    model = KeypointDiffusionModel(config)
    optimizer = torch.optim.AdamW([p for p in model.parameters() if p.requires_grad], 1e-4)
    g = torch.Generator().manual_seed(0)
    start, goal = torch.zeros(batch, 8), torch.zeros(batch, 8)
    target = torch.zeros(batch, config.horizon, 8)
    kw = {}
    if config.use_point_cloud:
        if embedded:
            kw["scene_embedding"] = torch.randn(batch, config.point_cloud_embed_dim, generator=g)
        else:
            kw["point_cloud"] = torch.rand(batch, config.num_points, 3, generator=g)

    def step():
        loss = model.compute_loss(start, goal, target, generator=g, **kw)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()

    return median_seconds(step, repeats, warmup)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--warmup", type=int, default=2)
    ap.add_argument("--batch", type=int, default=128)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--skip-pointnet-e2e", action="store_true", help="leave out the slow end-to-end PointNet row")
    args = ap.parse_args()
    pin_threads(args.threads)
    base = json.loads((models_dir() / "configs" / "cpu_small.json").read_text())["model"]  # the shipped recipe
    rows = [("no scene (baseline)", dict(use_point_cloud=False), False),
            ("frozen PointNet, precomputed embedding", dict(use_point_cloud=True), True),
            ("voxel encoder, end to end", dict(use_point_cloud=True, scene_encoder="voxel", freeze_encoder=False), False)]
    if not args.skip_pointnet_e2e:
        rows.append(("PointNet, end to end", dict(use_point_cloud=True, freeze_encoder=False), False))
    print(f"batch {args.batch}, {args.threads} thread(s), median of {args.repeats} steps")
    print(md_header(["encoder", "s per training step", "x baseline"]))
    baseline = None
    for name, overrides, embedded in rows:
        sec = step_seconds(ModelConfig.from_dict({**base, **overrides}), embedded=embedded, batch=args.batch,
                           repeats=args.repeats, warmup=args.warmup)
        baseline = baseline or sec
        print(f"| {name} | {sec:.3f} | {sec / baseline:.2f} |")


if __name__ == "__main__":
    main()
