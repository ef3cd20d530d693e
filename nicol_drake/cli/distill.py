"""``nicol-drake distill``: distil a checkpoint into a one-step student (few-step sampling)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..collision import CheckerSettings
from ..collision.line_features import feature_dim, line_features
from ..collision.spheres import SphereTier
from ..data.dataset import PlanDataset
from ..learning.students import TEACHER_KEY, weights_sha256
from ..robot.ik import SideGraspSampler
from .common import (
    LazyText,
    add_command,
    command_line,
    dataset_names,
    field_names,
    json_option,
    shards_read,
    write_manifest,
)


def _distill_fields() -> str:
    from ..learning.distill import DistillConfig  # loads torch: only when --help prints it

    return field_names(DistillConfig)


def add_parser(subparsers) -> None:
    p = add_command(subparsers, "distill", help="distil a checkpoint into a one-step student (few-step sampling)")
    p.add_argument("--teacher", default="keypoints", help="checkpoint to distil (a start/goal model)")
    p.add_argument("--data", required=True, nargs="+", help="dataset(s) whose training samples give the conditions")
    p.add_argument("--partial", action="store_true", help="read the shards written so far of an incomplete dataset")
    p.add_argument("--out", required=True, help="checkpoint directory to write")
    p.add_argument("--grasp-pairs", type=int, default=5000, help="fresh side-grasp start/goal pairs added to the "
                                                                 "dataset's conditions")
    p.add_argument("--init", help="a student checkpoint of the teacher to go on training (with a new --config seed)")
    config = p.add_argument("--config", help="JSON object of DistillConfig fields: %(fields)s")
    config.fields = LazyText(_distill_fields)
    p.set_defaults(func=run)


def run(args) -> int:
    summary = run_distill(args.teacher, args.data, args.out, json_option(args.config, "--config"),
                          grasp_pairs=args.grasp_pairs, command=command_line(args),
                          partial=args.partial, init=args.init)
    print(json.dumps(summary, indent=1))
    return 0


def run_distill(teacher: str, data_dir, out_dir, overrides: dict, *, grasp_pairs: int = 0, command: str = "",
                partial: bool = False, init: str | None = None) -> dict:
    """Distil ``teacher`` on the (start, goal) conditions of ``data_dir``'s training samples, plus
    ``grasp_pairs`` fresh side-grasp start/goal pairs (the first round's conditions, beyond the
    dataset's); ``init``: a student checkpoint of ``teacher`` to go on training."""
    import torch

    from ..learning.checkpoint import load_checkpoint, resolve_checkpoint
    from ..learning.distill import DistillConfig, distill

    config = DistillConfig.from_dict(overrides)
    model = load_checkpoint(teacher)
    start_from = load_checkpoint(init) if init else None  # a bad --init fails before the data is read
    mc = model.config
    train = PlanDataset(data_dir, "train", representation="keypoints", partial=partial)
    starts, goals = train.start, train.goal
    if grasp_pairs:
        sampler = SideGraspSampler(CheckerSettings().make_checker())
        q = np.array([s.q for s in sampler.sample(np.random.default_rng(config.seed), 2 * grasp_pairs)])
        starts = np.concatenate([starts, q[0::2]]).astype(np.float32)
        goals = np.concatenate([goals, q[1::2]]).astype(np.float32)
    lines = None
    if mc.line_points:
        def lines(idx):  # the pool's conditions only; the grasp pairs, drawn without a scene, in the robot-only scene

            idx = np.asarray(idx)
            out = np.empty((len(idx), feature_dim(mc.line_points)), np.float32)
            mine = idx < len(train)
            out[mine] = train.line_features_of(idx[mine], mc.line_points, mc.line_cap)
            if (~mine).any():
                out[~mine] = line_features(SphereTier(threads=1), starts[idx[~mine]], goals[idx[~mine]],
                                           mc.line_points, mc.line_cap)
            return out
    torch.manual_seed(config.seed)
    summary = distill(model, starts, goals, out_dir, config, init=start_from, lines=lines,
                      extra={"teacher": str(resolve_checkpoint(teacher)),
                             TEACHER_KEY: weights_sha256(resolve_checkpoint(teacher)), "init": str(resolve_checkpoint(init)) if init else None, "dataset": dataset_names(train),
                             "dataset_manifest_hash": train.manifest_hash, "grasp_pairs": grasp_pairs,
                             "conditions": len(starts), "command": command,
                             **({"dataset_shards": shards_read(train)} if partial else {})})
    write_manifest(Path(out_dir), train)  # beside the checkpoint (after it is written: not in its seal)
    return summary
