"""``nicol-drake evaluate``: planners on a dataset's test split, and the report."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from ..errors import ConfigError
from ..evaluation import PAPER_NAMES, SHOOTOUT, VARIANTS, EvalConfig, evaluate
from ..io import parse_json_option
from ..planning import DEFAULT_CHECKPOINT, PlannerSpec
from .common import add_command, check_out_directory, field_names, json_option, load_cameras


def add_parser(subparsers) -> None:
    p = add_command(subparsers, "evaluate", help="evaluate planners on a dataset's test split; write a report")
    p.add_argument("--data", required=True, help="dataset directory (its test split is evaluated)")
    p.add_argument("--out", required=True, help="report directory")
    p.add_argument("--variants", nargs="*", help="variants, named as their checkpoints (fixed_step, keypoints_pc = "
                                                 "the paper's keypoints, keypoints = the paper's ablation, "
                                                 "keypoints_pc_refined, keypoints_refined), or NAME=CHECKPOINT; "
                                                 "default: the shipped ones; --variants alone: none (the shoot-out only)")
    p.add_argument("--shootout", help="comma-separated planners (default: all)")
    p.add_argument("--shootout-checkpoint", default=DEFAULT_CHECKPOINT,
                   help="checkpoint of the learned shoot-out rows (the diffusion and hybrid rows are the planners' "
                        "defaults with it)")
    p.add_argument("--shootout-spec", nargs="*", help='further shoot-out rows, LABEL=JSON of a PlannerSpec, e.g. '
                                                      '\'hybrid-1step={"name": "hybrid", "checkpoint": "runs/student"}\'')
    p.add_argument("--config", help=f"JSON object of EvalConfig fields: {field_names(EvalConfig)}")
    p.add_argument("--perceive", choices=["head", "cameras"],
                   help="every planner plans from what the head camera (or the --cameras) sees of each scene (the "
                        "re-check has the true cuboids); the same as --config '{\"perceive\": \"head\"}'")
    p.add_argument("--cameras", metavar="FILE", help="with --perceive cameras: a YAML/JSON list of cameras as a "
                                                     "scenario's perception.cameras (EvalConfig.cameras)")
    p.add_argument("--unknown", choices=["occupied", "free"], help="with --perceive: the unseen space "
                                                                   "(default occupied)")
    p.add_argument("--look", action="store_true", help="with --perceive: fuse a frame taken earlier with the arm at "
                                                       "robot.LOOK, out of the head camera's view (EvalConfig.look)")
    p.set_defaults(func=run)


def run(args) -> int:
    check_out_directory(args.out)  # before any work: the command writes a directory there
    from ..learning.checkpoint import resolve_checkpoint

    variants = {}
    # by default the variants whose checkpoints are shipped (the others need training first)
    default = [name for name, ckpt in VARIANTS.items() if resolve_checkpoint(ckpt).is_dir()]
    for item in default if args.variants is None else args.variants:  # "--variants" alone: none
        name, _, ckpt = item.partition("=")
        if name not in VARIANTS and not ckpt:
            ours = {paper: v for v, paper in PAPER_NAMES.items()}
            hint = (f" ({name!r} is the paper's name of the variant {ours[name]!r})" if name in ours else "")
            raise ConfigError(f"--variants: unknown variant {name!r}{hint}; expected {list(VARIANTS)} or NAME=CHECKPOINT")
        variants[name] = ckpt or VARIANTS[name]
    given = json_option(args.config, "--config")
    if args.unknown and not args.perceive:
        raise ConfigError("--unknown: given without --perceive")
    if args.look and not args.perceive:
        raise ConfigError("--look: given without --perceive")
    if args.look:
        given = {**given, "look": True}
    if args.perceive:
        for key, value in (("perceive", args.perceive), ("unknown", args.unknown)):
            if value is not None and key in given and given[key] != value:
                raise ConfigError(f"--{key} {value} and --config's {key} {given[key]!r} disagree")
        given = {**given, "perceive": args.perceive, **({"unknown": args.unknown} if args.unknown else {})}
    if (args.perceive == "cameras") != (args.cameras is not None):
        raise ConfigError("--cameras: give it with --perceive cameras (and --perceive cameras with it)")
    if args.cameras:
        given = {**given, "cameras": [dataclasses.asdict(c) for c in load_cameras(args.cameras)]}
    config = EvalConfig.from_dict(given)
    shootout = tuple(args.shootout.split(",")) if args.shootout else SHOOTOUT

    extra = {}
    for item in args.shootout_spec or []:
        label, sep, text = item.partition("=")
        if not (label and sep):
            raise ConfigError(f"--shootout-spec: expected LABEL=JSON, got {item!r}")
        extra[label] = PlannerSpec.from_dict(parse_json_option(text, f"--shootout-spec {label}"),
                                             f"--shootout-spec {label}")
    report = evaluate(args.data, args.out, variants=variants, shootout=shootout,
                      shootout_checkpoint=args.shootout_checkpoint, extra_shootout=extra, config=config)
    print((Path(args.out) / "report.md").read_text())
    return 0 if report["dense_recheck_failures"] == 0 and report["uncertified_successes"] == 0 else 1
