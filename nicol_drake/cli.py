"""The ``nicol-drake`` command: subcommands parse arguments, call the library and print."""

from __future__ import annotations

import argparse
import functools
import json
import logging
import os
import sys
from pathlib import Path

import numpy as np

from .errors import ConfigError, FormatError, NicolDrakeError
from .io import parse_json_option, read_json


def _floats(text: str, name: str, n: int = 8) -> np.ndarray:
    try:
        values = [float(v) for v in text.replace(",", " ").split()]
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{name}: expected {n} numbers, got {text!r}") from exc
    if len(values) != n:
        raise argparse.ArgumentTypeError(f"{name}: expected {n} numbers, got {len(values)} in {text!r}")
    return np.array(values)


def _content_command(argv: list[str], drop: tuple[str, ...]) -> str:
    """The command line without options that do not change what is produced (recorded in
    manifests, which must not depend on, e.g., the number of workers)."""
    out, skip = [], False
    for i, tok in enumerate(argv):
        if skip:
            skip = False
            continue
        name = tok.split("=", 1)[0]
        if name in drop:
            skip = "=" not in tok and name != "--no-progress"
            continue
        out.append(tok)
    return "nicol-drake " + " ".join(out)


def cmd_scene(args) -> int:
    from .scene import SceneSamplingConfig, sample_scene

    config = SceneSamplingConfig.from_dict(parse_json_option(args.config, "--config")) if args.config else None
    scene = sample_scene(np.random.default_rng(args.seed), config)
    scene.save(args.out)
    print(f"wrote {args.out}: {len(scene.cuboids)} cuboids (seed {args.seed})")
    return 0


def cmd_show(args) -> int:
    from .scene import Scene, sample_scene
    from .visualization import write_scene_html

    scene = Scene.load(args.scene) if args.scene else sample_scene(np.random.default_rng(args.seed))
    q = _floats(args.q, "--q") if args.q else None
    out = write_scene_html(scene, q, args.out)
    print(f"wrote {out} ({len(scene.cuboids)} cuboids); open it in a browser")
    return 0


def cmd_generate_data(args) -> int:
    from .data.generate import DatasetConfig, generate_dataset
    from .data.report import format_report

    overrides = parse_json_option(args.config, "--config") if args.config else {}
    if Path(args.out).exists() and not Path(args.out).is_dir():
        raise FormatError(f"--out: {args.out} is a file, expected a dataset directory")
    values = dict(scenes=args.scenes, plans_per_scene=args.plans_per_scene, seed=args.seed, mix=args.mix,
                  scenes_per_shard=args.scenes_per_shard,
                  numeric={"planner": args.planner, "time_budget": args.time_budget, "simplify_time": 5.0})
    if args.restarts is not None:
        values["restarts"] = args.restarts
    if isinstance(overrides, dict) and isinstance(overrides.get("numeric"), dict):
        overrides = {**overrides, "numeric": {**values["numeric"], **overrides["numeric"]}}
    config = DatasetConfig.from_dict({**values, **overrides})
    command = args.command_line or _content_command(args.argv, drop=("--workers", "--ray-address", "--no-progress"))
    manifest = generate_dataset(config, args.out, workers=args.workers, ray_address=args.ray_address,
                                command=command, progress=not args.no_progress)
    c = manifest["counts"]
    print(f"{args.out}: {c['scenes']} scenes, {c['plans']} plans, {c['failures']} planner failures")
    if manifest["complete"]:
        report = json.loads((Path(args.out) / "report.json").read_text())
        print(format_report(report))
    return 0


def cmd_simulate(args) -> int:
    from .systems.closed_loop import plot_joint_trajectories, run_closed_loop

    report = run_closed_loop(args.scenario, meshcat_html=args.meshcat_html, duration=args.duration)
    print(report.summary())
    if args.meshcat_html:
        print(f"wrote {args.meshcat_html}; open it in a browser")
    if args.plot:
        print(f"wrote {plot_joint_trajectories(report, args.plot)}")
    return 0 if report.goal_reached and not report.arm_contact else 1


def cmd_train(args) -> int:
    from .training_cli import run_training

    overrides = {k: v for k, v in (("steps", args.steps), ("seed", args.seed), ("device", args.device),
                                   ("threads", args.threads)) if v is not None}
    result = run_training(args.data, args.out, representation=args.representation, refined=args.refined,
                          point_cloud=args.point_cloud, config_file=args.config, encoder_dir=args.encoder,
                          command="nicol-drake " + " ".join(args.argv), overrides=overrides,
                          refined_min_keypoints=args.refined_min_keypoints, init_from=args.init,
                          partial=args.partial, line_points=args.line_points)
    print(f"trained steps {result.start_step}..{result.end_step}; final checkpoint: {result.final_dir}")
    return 0


def cmd_pretrain_encoder(args) -> int:
    from .training_cli import run_pretrain_encoder

    summary = run_pretrain_encoder(args.data, args.out, scenes=args.scenes, steps=args.steps,
                                   batch_size=args.batch_size, num_points=args.num_points, seed=args.seed,
                                   command="nicol-drake " + " ".join(args.argv))
    print(json.dumps({k: v for k, v in summary.items() if k != "mean_point"}, indent=1))
    return 0


def cmd_distill(args) -> int:
    from .training_cli import run_distill

    summary = run_distill(args.teacher, args.data, args.out,
                          parse_json_option(args.config, "--config") if args.config else {},
                          grasp_pairs=args.grasp_pairs, command="nicol-drake " + " ".join(args.argv),
                          partial=args.partial, init=args.init)
    print(json.dumps(summary, indent=1))
    return 0


def _planner_spec(args):
    """The :class:`~nicol_drake.planning.PlannerSpec` of ``--planner``, ``--checkpoint`` and
    ``--planner-config`` (a JSON object of the spec's other fields)."""
    from .planning.registry import PlannerSpec

    extra = parse_json_option(args.planner_config, "--planner-config") if args.planner_config else {}
    if not isinstance(extra, dict):
        raise ConfigError(f"--planner-config: expected a JSON object, got {type(extra).__name__}")
    for key in ("name", "checkpoint"):
        if key in extra:
            raise ConfigError(f"--planner-config: {key!r} is set with --{'planner' if key == 'name' else key}")
    return PlannerSpec.from_dict({"name": args.planner, "checkpoint": args.checkpoint, **extra},
                                 "--planner-config")


def cmd_plan(args) -> int:
    from .io import atomic_write_text
    from .planning.batch import run_plan_queries

    out = Path(args.out)
    if out.is_dir():
        raise FormatError(f"--out: {out} is a directory, expected a file path")
    if args.queries:
        path = Path(args.queries)
        if path.is_dir():
            raise FormatError(f"--queries: {path} is a directory, expected a JSON file")
        queries = read_json(path, "--queries", expect=list)
    else:
        if not (args.scene and args.start and args.goal):
            raise argparse.ArgumentTypeError("--scene, --start and --goal are needed without --queries")
        queries = [{"scene": args.scene, "q_start": _floats(args.start, "--start").tolist(),
                    "q_goal": _floats(args.goal, "--goal").tolist()}]
    done: list[dict] = []
    jsonl = out.suffix == ".jsonl"
    if jsonl:
        atomic_write_text(out, "")

    def write(i, result):
        # results stream out as they finish: a killed batch keeps what it finished
        done.append(result)
        if jsonl:
            with open(out, "a", encoding="utf-8") as f:
                f.write(json.dumps(result) + "\n")
                f.flush()
                os.fsync(f.fileno())
        elif args.queries:
            atomic_write_text(out, json.dumps(done, indent=1))
        print(f"query {i}: {result['status']}" + (f" ({result['planner']}), {len(result['keypoints'])} keypoints, "
              f"length {result['length']:.3f} rad, {result['times']['total']:.3f} s"
              if "planner" in result else f": {result.get('message', '')}"), flush=True)

    results = run_plan_queries(queries, _planner_spec(args), on_result=write, strict=not args.queries)
    if not args.queries and not jsonl:
        atomic_write_text(out, json.dumps(results[0], indent=1))
    return 0 if all(r["status"] == "success" for r in results) else 1


def cmd_evaluate(args) -> int:
    from .evaluation import PAPER_NAMES, SHOOTOUT, VARIANTS, EvalConfig, evaluate

    from .learning.checkpoint import resolve_checkpoint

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
    config = EvalConfig.from_dict(parse_json_option(args.config, "--config") if args.config else {})
    shootout = tuple(args.shootout.split(",")) if args.shootout else SHOOTOUT
    from .planning.registry import PlannerSpec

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


def cmd_demo(args) -> int:
    from .systems.demo import run_demo

    s = run_demo(args.seed, args.out, planner=args.planner, checkpoint=args.checkpoint)
    t = s["planning_times"]
    print(f"scene: {len(s['scene']['cuboids'])} cuboids (seed {s['seed']}); straight line start->goal "
          f"{'blocked' if s['straight_line_blocked'] else 'free'}")
    print(f"plan: {s['plan_status']} by {s['answered_by']} ({s['planner']}, checkpoint {s['checkpoint']}); "
          f"{s['keypoints']} keypoints, path length {s['path_length']:.3f} rad")
    if t:
        print(f"planning time: total {1e3 * t.get('total', 0):.1f} ms = inference {1e3 * t.get('inference', 0):.1f} ms"
              f" + collision {1e3 * t.get('collision', 0):.1f} ms + numeric {1e3 * t.get('numeric', 0):.1f} ms"
              f" + smoothing {1e3 * t.get('smoothing', 0):.1f} ms")
    print(s["text"])
    print(f"wrote {s['files']['replay']} (Meshcat replay), {s['files']['render']} (rendered plan), "
          f"{s['files']['plot']} (planned vs executed), {Path(args.out) / 'summary.json'}")
    return 0 if s["closed_loop"]["goal_reached"] and not s["closed_loop"]["arm_contact"] else 1


def _planner_names() -> list[str]:
    from .planning.registry import planner_names

    return planner_names()


class _DefaultsFormatter(argparse.HelpFormatter):
    """Appends "(default: X)" to an option's help when it has a default worth saying."""

    def _get_help_string(self, action):
        text = action.help or ""
        if ("%(default)" not in text and action.default not in (None, False, argparse.SUPPRESS)
                and action.option_strings):
            text += " (default: %(default)s)"
        return text


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="nicol-drake", description=__doc__)
    parser.add_argument("-v", "--verbose", action="store_true", help="log at INFO level")
    sub = parser.add_subparsers(dest="command", required=True)
    add = functools.partial(sub.add_parser, formatter_class=_DefaultsFormatter)  # --help shows defaults

    p = add("scene", help="sample a random scene and write it as JSON")
    p.add_argument("--seed", type=int, default=0, help="random seed of the scene")
    p.add_argument("--out", default="scene.json", help="scene JSON to write")
    p.add_argument("--config", help="JSON object of SceneSamplingConfig fields")
    p.set_defaults(func=cmd_scene)

    p = add("demo", help="plan with the shipped checkpoint, run the closed loop, write a replay")
    p.add_argument("--seed", type=int, default=0, help="seed of the scene and the query")
    p.add_argument("--out", default="demo", help="folder for demo.html, joints.png, summary.json")
    p.add_argument("--planner", default="hybrid", help="planner name")
    p.add_argument("--checkpoint", default=None, help="checkpoint name or directory (default: the planners' "
                                                      "default, keypoints_line)")
    p.set_defaults(func=cmd_demo)

    p = add("show", help="write a Meshcat HTML of NICOL in a scene")
    p.add_argument("--scene", help="scene JSON (default: a scene sampled with --seed)")
    p.add_argument("--seed", type=int, default=0, help="seed of the sampled scene (without --scene)")
    p.add_argument("--q", help="8 joint positions (rad), default home")
    p.add_argument("--out", default="scene.html", help="HTML file to write")
    p.set_defaults(func=cmd_show)

    p = add("generate-data", help="plan in random scenes and store a sharded dataset (resumable)")
    p.add_argument("--scenes", type=int, required=True, help="number of scenes")
    p.add_argument("--plans-per-scene", type=int, required=True, help="plans per scene")
    p.add_argument("--out", required=True, help="dataset directory (resumes when it holds the same config)")
    p.add_argument("--workers", type=int, default=2, help="local Ray CPUs (0: no Ray, this process)")
    p.add_argument("--ray-address", help="join this Ray cluster instead of starting a local one")
    p.add_argument("--planner", default="rrtconnect", help="numeric planner of the plans")
    p.add_argument("--time-budget", type=float, default=5.0, help="seconds per planner call")
    p.add_argument("--restarts", type=int, help="best of this many seeded plans per non-direct query")
    p.add_argument("--mix", default="mixed", help="query mix: paper, mixed or blocked")
    p.add_argument("--seed", type=int, default=0, help="dataset seed")
    p.add_argument("--scenes-per-shard", type=int, default=10, help="scenes per shard file")
    p.add_argument("--config", help="JSON object of further DatasetConfig fields")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--command-line", help=argparse.SUPPRESS)
    p.set_defaults(func=cmd_generate_data)

    p = add("pretrain-encoder", help="pre-train the PointNet encoder as an autoencoder (Chamfer)")
    p.add_argument("--data", help="use this dataset's training scenes (default: freshly sampled scenes)")
    p.add_argument("--out", required=True, help="encoder directory to write")
    p.add_argument("--scenes", type=int, default=2000, help="training scenes used (their point clouds)")
    p.add_argument("--steps", type=int, default=600, help="training steps")
    p.add_argument("--batch-size", type=int, default=16, help="clouds per batch")
    p.add_argument("--num-points", type=int, default=4096, help="points per cloud")
    p.add_argument("--seed", type=int, default=0, help="random seed")
    p.set_defaults(func=cmd_pretrain_encoder)

    p = add("distill", help="distil a checkpoint into a one-step student (few-step sampling)")
    p.add_argument("--teacher", default="keypoints", help="checkpoint to distil (a start/goal model)")
    p.add_argument("--data", required=True, nargs="+", help="dataset(s) whose training samples give the conditions")
    p.add_argument("--partial", action="store_true", help="read the shards written so far of an incomplete dataset")
    p.add_argument("--out", required=True, help="checkpoint directory to write")
    p.add_argument("--grasp-pairs", type=int, default=5000, help="fresh side-grasp start/goal pairs added to the "
                                                                 "dataset's conditions")
    p.add_argument("--init", help="a student checkpoint of the teacher to go on training (with a new --config seed)")
    p.add_argument("--config", help="JSON object of DistillConfig fields (pool, teacher_steps, steps, batch_size, "
                                    "lr, warmup_steps, seed)")
    p.set_defaults(func=cmd_distill)

    p = add("train", help="train the keypoint diffusion model (resumes in --out)")
    p.add_argument("--data", required=True, nargs="+", help="dataset directory (generate-data --out), or several "
                                                            "(their training samples together)")
    p.add_argument("--partial", action="store_true", help="read the shards written so far of a dataset that "
                                                           "is still being generated (the checkpoint records which)")
    p.add_argument("--out", required=True, help="run directory (resumes from its latest checkpoint)")
    p.add_argument("--representation", choices=["keypoints", "fixed-step"], default="keypoints", help="plan representation")
    p.add_argument("--refined", action="store_true", help="train on hard plans only (see --refined-min-keypoints)")
    p.add_argument("--refined-min-keypoints", type=int, default=5,
                   help="keypoints a plan needs to be in the refined subset (5: the paper's > 4)")
    p.add_argument("--point-cloud", action=argparse.BooleanOptionalAction, default=False, help="condition on the scene point cloud")
    p.add_argument("--encoder", help="pre-trained encoder directory (pretrain-encoder --out), or a point-cloud "
                                     "checkpoint whose encoder to take")
    p.add_argument("--init", help="fine-tune: start from this checkpoint's weights (a directory or shipped name, "
                                  "e.g. keypoints; its model config must be the recipe's; a point-cloud model "
                                  "keeps its encoder; a start/goal model grows into a --point-cloud model that "
                                  "starts as it, with --encoder)")
    p.add_argument("--line-points", type=int, help="condition on the query's straight line: ModelConfig.line_points "
                                                   "(configurations from start to goal; with --init a start/goal "
                                                   "model grows into one that starts as it)")
    p.add_argument("--config", default="cpu_small",
                   help="JSON file {\"model\": {ModelConfig fields}, \"train\": {TrainConfig fields}}, or the name "
                        "of a shipped recipe (models/configs/: cpu_small is the shipped checkpoints')")
    p.add_argument("--steps", type=int, help="override TrainConfig.steps")
    p.add_argument("--seed", type=int, help="override TrainConfig.seed")
    p.add_argument("--device", help="torch device (default: CUDA when present, else CPU)")
    p.add_argument("--threads", type=int, help="torch intra-op threads (default: torch's, one per core; 1 for "
                                               "runs side by side)")
    p.set_defaults(func=cmd_train)

    p = add("plan", help="plan one query or a batch of queries; write JSON results")
    p.add_argument("--scene", help="scene JSON file (one query)")
    p.add_argument("--start", help="start configuration: 8 numbers, comma- or space-separated (rad)")
    p.add_argument("--goal", help="goal configuration: 8 numbers (rad)")
    p.add_argument("--queries", help="JSON list of {scene, q_start, q_goal}; each query gets its own result "
                                     "(a malformed one the status invalid_input)")
    p.add_argument("--planner", default="hybrid", help="planner name: " + ", ".join(_planner_names()))
    p.add_argument("--checkpoint", default=None, help="checkpoint of a learned planner: a shipped name or a directory "
                                                      "(default: keypoints_line, with its one-step student)")
    p.add_argument("--planner-config", help='JSON object of the other PlannerSpec fields, e.g. '
                                            '\'{"diffusion": {"steps": 4}, "numeric": {"time_budget": 2}}\'')
    p.add_argument("--out", required=True, help="results file: JSON (rewritten atomically as each query "
                                                "finishes) or, ending in .jsonl, one line per result")
    p.set_defaults(func=cmd_plan)

    p = add("evaluate", help="evaluate planners on a dataset's test split; write a report")
    p.add_argument("--data", required=True, help="dataset directory (its test split is evaluated)")
    p.add_argument("--out", required=True, help="report directory")
    p.add_argument("--variants", nargs="*", help="variants, named as their checkpoints (fixed_step, keypoints_pc = "
                                                 "the paper's keypoints, keypoints = the paper's ablation, "
                                                 "keypoints_pc_refined, keypoints_refined), or NAME=CHECKPOINT; "
                                                 "default: the shipped ones; --variants alone: none (the shoot-out only)")
    p.add_argument("--shootout", help="comma-separated planners (default: all)")
    p.add_argument("--shootout-checkpoint", help="checkpoint of the diffusion and hybrid shoot-out rows (default: the first variant)")
    p.add_argument("--shootout-spec", nargs="*", help='further shoot-out rows, LABEL=JSON of a PlannerSpec, e.g. '
                                                      '\'hybrid-1step={"name": "hybrid", "checkpoint": "runs/student"}\'')
    p.add_argument("--config", help="JSON object of EvalConfig fields")
    p.set_defaults(func=cmd_evaluate)

    p = add("simulate", help="run a closed-loop scenario (plan, time, track) and print a report")
    p.add_argument("--scenario", required=True, help="scenario YAML (or a name in systems/)")
    p.add_argument("--meshcat-html", help="write a Meshcat HTML animation of the run")
    p.add_argument("--plot", help="write a PNG of planned vs executed joint trajectories")
    p.add_argument("--duration", type=float, help="simulated seconds (default: the scenario's)")
    p.set_defaults(func=cmd_simulate)
    return parser


def _printable(exc) -> str:
    """The message, with what a terminal cannot print (lone surrogates from bad input) escaped."""
    return str(exc).encode("utf-8", "backslashreplace").decode("utf-8")


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    # Drake's own INFO lines (context allocation, "Meshcat listening" although nothing listens
    # for a static HTML file) only with -v
    if not args.verbose:  # a filter, since pydrake sets the logger's level when it is imported
        logging.getLogger("drake").addFilter(lambda record: record.levelno >= logging.WARNING)
    try:
        return args.func(args)
    except argparse.ArgumentTypeError as exc:
        parser.error(str(exc))
    except (NicolDrakeError, FileNotFoundError, IsADirectoryError, NotADirectoryError, PermissionError) as exc:
        print(f"nicol-drake {args.command}: error: {_printable(exc)}", file=sys.stderr)
        return 2
    except Exception as exc:  # a bug, not bad input: one line, the traceback with -v
        if args.verbose:
            raise
        print(f"nicol-drake {args.command}: unexpected error {type(exc).__name__}: {_printable(exc)} "
              f"(run with -v for the traceback)", file=sys.stderr)
        return 1


def entry_point() -> None:
    """The console script: ``main``, then a fast exit when OMPL was loaded (its nanobind
    bindings print pages of harmless "leaked type" warnings at interpreter shutdown)."""
    code = main()
    if "ompl" in sys.modules:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    sys.exit(code)


if __name__ == "__main__":
    entry_point()
