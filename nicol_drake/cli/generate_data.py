"""``nicol-drake generate-data``: plan in random scenes and store a sharded dataset (resumable)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..data.config import MIXES
from ..data.generate import DatasetConfig, generate_dataset
from ..data.report import format_report
from ..errors import FormatError
from ..validate import integer
from .common import add_command, content_command, field_names, json_option, seed_type

#: The dataset defaults (``--seed``, ``--planner``, ...): a config of no overrides.
DEFAULTS = DatasetConfig()
WORKERS_HELP = "(0: no Ray, this process; N >= 1: a local Ray with N CPUs)"


def add_parser(subparsers) -> None:
    p = add_command(subparsers, "generate-data", help="plan in random scenes and store a sharded dataset (resumable)")
    p.add_argument("--scenes", type=int, required=True, help="number of scenes (at most 10,000,000)")
    p.add_argument("--plans-per-scene", type=int, required=True, help="plans per scene")
    p.add_argument("--out", required=True, help="dataset directory (resumes when it holds the same config)")
    p.add_argument("--workers", type=int, default=2, help="local Ray CPUs (0: no Ray, this process)")
    p.add_argument("--ray-address", help="join this Ray cluster instead of starting a local one")
    p.add_argument("--planner", default=DEFAULTS.numeric.planner, help="numeric planner of the plans")
    p.add_argument("--time-budget", type=float, default=DEFAULTS.numeric.time_budget, help="seconds per planner call")
    p.add_argument("--restarts", type=int, help="best of this many seeded plans per non-direct query")
    mixes = list(MIXES)
    p.add_argument("--mix", default=DEFAULTS.mix, help=f"query mix: {', '.join(mixes[:-1])} or {mixes[-1]}")
    p.add_argument("--seed", type=seed_type, default=DEFAULTS.seed, help="dataset seed")
    p.add_argument("--scenes-per-shard", type=int, default=DEFAULTS.scenes_per_shard, help="scenes per shard file")
    p.add_argument("--config", help=f"JSON object of further DatasetConfig fields: {field_names(DatasetConfig)}")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--command-line", help=argparse.SUPPRESS)
    p.set_defaults(func=run)


def run(args) -> int:
    integer("--workers", args.workers, low=0, unit=WORKERS_HELP)
    overrides = json_option(args.config, "--config")
    if Path(args.out).exists() and not Path(args.out).is_dir():
        raise FormatError(f"--out: {args.out} is a file, expected a dataset directory")
    values = {"scenes": args.scenes, "plans_per_scene": args.plans_per_scene, "seed": args.seed, "mix": args.mix,
              "scenes_per_shard": args.scenes_per_shard,
              "numeric": {"planner": args.planner, "time_budget": args.time_budget,
                          "simplify_time": DEFAULTS.numeric.simplify_time}}
    if args.restarts is not None:
        values["restarts"] = args.restarts
    if isinstance(overrides, dict) and isinstance(overrides.get("numeric"), dict):
        overrides = {**overrides, "numeric": {**values["numeric"], **overrides["numeric"]}}
    config = DatasetConfig.from_dict({**values, **overrides})
    command = args.command_line or content_command(args.argv, drop=("--workers", "--ray-address", "--no-progress"))
    manifest = generate_dataset(config, args.out, workers=args.workers, ray_address=args.ray_address,
                                command=command, progress=not args.no_progress)
    c = manifest["counts"]
    print(f"{args.out}: {c['scenes']} scenes, {c['plans']} plans, {c['failures']} planner failures")
    if manifest["complete"]:
        report = json.loads((Path(args.out) / "report.json").read_text())
        print(format_report(report))
    return 0
