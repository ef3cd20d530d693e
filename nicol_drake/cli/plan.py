"""``nicol-drake plan``: one query or a batch of queries, the results as JSON.

A start or goal is 8 joint positions, or a hand pose (``--start-pose``/``--goal-pose``: the
side-grasp hand point ``r_laser`` in the world frame, solved with the side-grasp IK in the
scene); ``--timed`` adds the TOPPRA-timed trajectory of each plan and its certificate.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time
from dataclasses import fields
from pathlib import Path

import numpy as np

from ..collision import CheckerSettings
from ..errors import ConfigError, FormatError, InputError
from ..io import atomic_write_text, check_writable, read_json
from ..planning import DEFAULT_CHECKPOINT, PlannerSpec, planner_names
from ..planning.batch import run_plan_queries
from ..robot import ARM_LOWER, ARM_UPPER, LOOK, validate_q
from ..robot.ik import HAND_FRAME, SideGraspSampler
from ..perception import HEAD_CAMERA, UNKNOWN_POLICIES, PerceptionSettings
from ..scene import Scene, load_points
from ..timing import time_parameterize
from .common import DEFAULT_PLANNER, add_command, floats, load_cameras, planner_spec

#: What a failed plan's status means (printed instead of its empty path).
STATUS_REASONS = {
    "start_invalid": "the start configuration is in collision or outside the joint limits",
    "goal_invalid": "the goal configuration is in collision or outside the joint limits",
    "no_plan_found": "the planner found no plan within its time budget",
    "path_invalid": "the planned path failed its certification (not proven collision-free)",
}
#: A ``.json`` batch's results list is rewritten at most this often (s), and at the end.
JSON_REWRITE_PERIOD = 2.0
#: Radius (m) of a --cloud's balls unless given.
DEFAULT_CLOUD_RADIUS = 0.005
#: Initial guesses of the IK of a hand pose: the nominal posture first, then random ones.
POSE_IK_GUESSES = 20
_POSE_METAVAR = ("X Y Z", "R P Y")


def add_parser(subparsers) -> None:
    p = add_command(subparsers, "plan", help="plan one query or a batch of queries; write JSON results")
    p.add_argument("--scene", help="scene JSON file (one query)")
    pose = (f"a hand pose instead: X Y Z (m) of the side-grasp hand point {HAND_FRAME} in the world frame, "
            f"optionally R P Y (rad, roll pitch yaw; default the side grasp's orientation), solved with the "
            f"side-grasp IK in the scene")
    start = p.add_mutually_exclusive_group()
    start.add_argument("--start", help="start configuration: 8 numbers, comma- or space-separated (rad)")
    start.add_argument("--start-pose", nargs="+", metavar=_POSE_METAVAR, help=f"start as {pose}")
    goal = p.add_mutually_exclusive_group()
    goal.add_argument("--goal", help="goal configuration: 8 numbers (rad)")
    goal.add_argument("--goal-pose", nargs="+", metavar=_POSE_METAVAR, help=f"goal as {pose}")
    p.add_argument("--cloud", action="append", metavar="FILE",
                   help="point obstacles added to every query's scene: a cloud (.npy (N, 3), .ply, .pcd; each point "
                        "a ball of --cloud-radius) or a mesh (.stl, .obj, .off, .glb: points on its surface, the "
                        "sampling gap added to the radius); repeatable. With --cloud, --scene may be left out (the "
                        "table alone)")
    p.add_argument("--cloud-radius", type=float, default=DEFAULT_CLOUD_RADIUS,
                   help="radius (m) of the balls of --cloud's points")
    p.add_argument("--perceive", choices=["head", "cameras"],
                   help="plan from what NICOL's head camera (or the --cameras) sees of each scene (its cuboids "
                        "rendered at the start configuration, turned into point obstacles), not from the cuboids")
    p.add_argument("--cameras", metavar="FILE", help="with --perceive cameras: a YAML/JSON list of cameras as a "
                                                     "scenario's perception.cameras ({name: head}; external ones with "
                                                     "translation and rpy)")
    p.add_argument("--unknown", choices=list(UNKNOWN_POLICIES), help="with --perceive: what the camera does not "
                                                                     "see behind what it saw (default occupied)")
    p.add_argument("--look", action="store_true", help="with --perceive: fuse a frame the cameras took earlier with the "
                                                       "arm at robot.LOOK, out of the head camera's view (the scene "
                                                       "unchanged), so what the arm hides at its start is known")
    p.add_argument("--queries", help="JSON list of {scene, q_start, q_goal}; each query gets its own result "
                                     "(a malformed one the status invalid_input)")
    p.add_argument("--planner", default=DEFAULT_PLANNER, help="planner name: " + ", ".join(planner_names()))
    p.add_argument("--checkpoint", default=None, help=f"checkpoint of a learned planner: a shipped name or a directory "
                                                      f"(default: {DEFAULT_CHECKPOINT}, with its one-step student)")
    other = ", ".join(f.name for f in fields(PlannerSpec) if f.name not in ("name", "checkpoint"))
    p.add_argument("--planner-config", help=f'JSON object of the other PlannerSpec fields ({other}), e.g. '
                                            '\'{"diffusion": {"steps": 4}, "numeric": {"time_budget": 2}}\'')
    p.add_argument("--timed", action="store_true", help="time each plan with TOPPRA: the result's \"timed\" holds "
                                                        "times, q, qd (at the spline's knots, or every --timed-dt "
                                                        "s) and the certificate (certified, clearance_floor); a "
                                                        "plan whose timing fails exits 1")
    p.add_argument("--timed-dt", type=float, help="with --timed: sample the timed trajectory every this many "
                                                  "seconds (default: at the spline's knots)")
    p.add_argument("--out", required=True, help="results file: JSON (with --queries rewritten atomically "
                                                f"every {JSON_REWRITE_PERIOD:g} s and at the end, each result "
                                                "appended at once to OUT.partial.jsonl until then) or, ending in "
                                                ".jsonl, one line per result")
    p.set_defaults(func=run)


# --- hand poses ------------------------------------------------------------------------------
def parse_pose(tokens, option: str) -> tuple[np.ndarray, np.ndarray | None]:
    """(position (3,), rpy (3,) or ``None``) of ``X Y Z [R P Y]`` (separate words, or one with
    commas or spaces)."""
    text = " ".join(tokens)
    try:
        values = [float(v) for v in text.replace(",", " ").split()]
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{option}: expected X Y Z [R P Y] (3 or 6 numbers), got {text!r}") from exc
    if len(values) not in (3, 6):
        raise argparse.ArgumentTypeError(f"{option}: expected X Y Z [R P Y] (3 or 6 numbers), got {len(values)} "
                                         f"in {text!r}")
    if not all(math.isfinite(v) for v in values):
        raise InputError(f"{option}: contains NaN or inf: {values}")
    return np.array(values[:3]), (np.array(values[3:]) if len(values) == 6 else None)


class _CountingChecker:
    """The checker the IK sees: counts the solutions it rejects as colliding."""

    def __init__(self, checker):
        self.model = checker.model
        self._checker = checker
        self.colliding = 0

    def check_config(self, q) -> bool:
        free = bool(self._checker.check_config(q))
        self.colliding += not free
        return free


def solve_pose(checker, position: np.ndarray, rpy: np.ndarray | None, option: str) -> dict:
    """A collision-free configuration whose hand point is at ``position`` with the orientation
    ``rpy`` (``None``: the side grasp's), in ``checker``'s scene; InputError naming ``option``
    when no initial guess gives one."""
    from pydrake.math import RollPitchYaw, RotationMatrix

    counting = _CountingChecker(checker)
    orientation = None if rpy is None else RotationMatrix(RollPitchYaw(rpy))
    sampler = SideGraspSampler(counting, orientation=orientation)
    rng = np.random.default_rng(0)
    for k in range(POSE_IK_GUESSES):
        solution = sampler.solve(position, None if k == 0 else rng.uniform(ARM_LOWER, ARM_UPPER))
        if solution is not None:
            return {"frame": HAND_FRAME, "position": position.tolist(), "rpy": None if rpy is None else rpy.tolist(),
                    "q": solution.q.tolist(), "position_error": solution.position_error,
                    "orientation_error": solution.orientation_error}
    cfg = sampler.config
    where = (f"the hand point {HAND_FRAME} at ({', '.join(f'{v:.3f}' for v in position)}) m, "
             + ("the side-grasp orientation" if rpy is None else f"rpy ({', '.join(f'{v:.3f}' for v in rpy)}) rad"))
    why = (f"{counting.colliding} solution(s) reach the pose but collide" if counting.colliding else
           f"none reaches it within {1e3 * cfg.position_tolerance:g} mm and {cfg.orientation_tolerance:g} rad, "
           f"{cfg.limit_margin:g} rad inside the joint limits")
    raise InputError(f"{option}: no collision-free IK solution for {where} ({POSE_IK_GUESSES} initial guesses: {why})")


# --- timing ----------------------------------------------------------------------------------
def _number(v: float):
    return None if math.isnan(v) else float(v)


def sample_times(timed, dt: float | None) -> np.ndarray:
    """Times of the samples of a successful :class:`~nicol_drake.timing.TimedPlan`: every ``dt``
    seconds (and the end), or where the path passes the spline's knots."""
    duration = timed.duration
    if duration == 0:
        return np.zeros(1)
    if dt is not None:
        times = np.arange(math.floor(duration / dt + 1e-9) + 1) * dt
        return times if duration - times[-1] <= 1e-9 else np.append(times, duration)
    traj = timed.trajectory
    scaling = traj.time_scaling()
    t_grid = np.asarray(scaling.get_segment_times(), float)
    s_grid = scaling.vector_values(t_grid)[0]
    times = np.interp(np.asarray(traj.path().get_segment_times(), float), s_grid, t_grid)  # the knots are grid points
    times[0], times[-1] = 0.0, duration
    return times


def timed_dict(timed, dt: float | None) -> dict:
    """The JSON of a :class:`~nicol_drake.timing.TimedPlan`: its status, certificate and samples."""
    out = {"status": timed.status, "message": timed.message, "duration": _number(timed.duration),
           "certified": bool(timed.certified), "clearance_floor": float(timed.clearance_floor),
           "max_deviation": _number(timed.max_deviation), "dt": dt, "times": [], "q": [], "qd": []}
    if timed.success:
        times = sample_times(timed, dt)
        q, qd, _ = timed.sample(times)
        out.update(times=times.tolist(), q=q.tolist(), qd=qd.tolist())
    return out


# --- the command -----------------------------------------------------------------------------
def _configuration(text: str, option: str) -> list[float]:
    # a joint outside its limits: an error naming the option, the joint and the value
    return validate_q(floats(text, option), option, check_limits=True).tolist()


def summary_line(i: int, result: dict) -> str:
    """The line printed when query ``i`` finishes."""
    status = result["status"]
    if "planner" not in result:
        return f"query {i}: {status}: {result.get('message', '')}"
    if status == "success":
        line = (f"query {i}: {status} ({result['planner']}), {len(result['keypoints'])} keypoints, "
                f"length {result['length']:.3f} rad, {result['times']['total']:.3f} s")
        last = len(result["keypoints"]) - 2
        for seg, floor in result.get("local_floors") or ():
            end = "start's departure" if seg == 0 else "goal's approach" if seg == last else f"segment {seg}"
            line += (f"; near contact: the {end} certified at a local floor of {1e3 * floor:.2f} mm "
                     f"(the rest at {1e3 * result['clearance_floor']:g} mm)")
        return line
    by = f" ({result['planner']})" if result["planner"] else ""
    why = result.get("reason") or STATUS_REASONS.get(status, status)
    return f"query {i}: {status}{by}: {why}, {result['times']['total']:.3f} s"


def run(args) -> int:
    out = Path(args.out)
    if out.is_dir():
        raise FormatError(f"--out: {out} is a directory, expected a file path")
    check_writable(out, "--out")  # a device, FIFO, symlink or missing folder: before any planning
    if args.timed_dt is not None and not args.timed:
        raise ConfigError("--timed-dt: given without --timed")
    if args.timed_dt is not None and not (math.isfinite(args.timed_dt) and args.timed_dt > 0):
        raise ConfigError(f"--timed-dt: expected a number of seconds > 0, got {args.timed_dt!r}")
    poses = {}
    clouds = tuple(load_points(Path(f), args.cloud_radius, field="--cloud") for f in args.cloud or ())
    if args.cloud_radius != DEFAULT_CLOUD_RADIUS and not clouds:
        raise ConfigError("--cloud-radius: given without --cloud")
    checker = CheckerSettings().make_checker() if clouds else None
    for c in clouds:
        far = int((~checker.spheres.reachable(c)).sum())
        print(f"--cloud {c.source or c.label}: {len(c):,} points, balls of {1e3 * c.radius:.3g} mm"
              + (f"; {far:,} of them beyond the arm's reach, left out of the checks" if far else ""))

    if args.unknown is not None and not args.perceive:
        raise ConfigError("--unknown: given without --perceive")
    if args.look and not args.perceive:
        raise ConfigError("--look: given without --perceive")
    if (args.perceive == "cameras") != (args.cameras is not None):
        raise ConfigError("--cameras: give it with --perceive cameras (and --perceive cameras with it)")
    perceive = None
    if args.perceive:
        from ..systems.camera import perceive_scene

        settings = PerceptionSettings(unknown=args.unknown or "occupied")
        cameras = load_cameras(args.cameras) if args.cameras else (HEAD_CAMERA,)

        def perceive(scene, q_start, q_goal):
            seen = perceive_scene(scene, q_start, settings, cameras=cameras, earlier=(LOOK,) if args.look else (),
                                  focus=(q_start, q_goal))
            print(f"--perceive {args.perceive}: {seen.describe()}, {1e3 * seen.seconds:.0f} ms", flush=True)
            return Scene(points=scene.points + seen.sets), seen.describe()

    def load_scene(path):
        scene = Scene() if path is None else Scene.load(path)
        return scene.with_points(*clouds)

    if args.queries:
        if args.start_pose or args.goal_pose:
            raise ConfigError("--start-pose/--goal-pose: for one query (--scene), not with --queries")
        path = Path(args.queries)
        if path.is_dir():
            raise FormatError(f"--queries: {path} is a directory, expected a JSON file")
        queries = read_json(path, "--queries", expect=list)
        spec = planner_spec(args)
    else:
        if not ((args.scene or clouds) and (args.start or args.start_pose) and (args.goal or args.goal_pose)):
            raise argparse.ArgumentTypeError("--scene (or --cloud), --start (or --start-pose) and --goal (or "
                                             "--goal-pose) are needed without --queries")
        q = {"start": _configuration(args.start, "--start") if args.start else None,
             "goal": _configuration(args.goal, "--goal") if args.goal else None}
        wanted = {end: parse_pose(tokens, f"--{end}-pose")
                  for end, tokens in (("start", args.start_pose), ("goal", args.goal_pose)) if tokens}
        spec = planner_spec(args)
        if wanted:
            checker = checker or CheckerSettings().make_checker()
            checker.set_scene(load_scene(args.scene))
            for end, (position, rpy) in wanted.items():
                poses[end] = solve_pose(checker, position, rpy, f"--{end}-pose")
                q[end] = poses[end]["q"]
                print(f"--{end}-pose: q = [{', '.join(f'{v:.4f}' for v in q[end])}] (IK error "
                      f"{1e3 * poses[end]['position_error']:.2f} mm, {poses[end]['orientation_error']:.4f} rad)")
        queries = [{"scene": args.scene if args.scene else {"version": 1, "cuboids": []}, "q_start": q["start"],
                    "q_goal": q["goal"]}]
    done: list[dict] = []
    jsonl = out.suffix == ".jsonl"
    # a .json batch: each result is appended to a .jsonl sidecar at once (a killed batch keeps
    # what it finished) and the .json list rewritten atomically at most every JSON_REWRITE_PERIOD
    # seconds and at the end, when the sidecar goes (rewriting it per result is quadratic)
    sidecar = out.with_name(out.name + ".partial.jsonl") if args.queries and not jsonl else None
    if jsonl:
        atomic_write_text(out, "")
    if sidecar is not None:
        check_writable(sidecar, "--out (its .partial.jsonl sidecar)")
        atomic_write_text(sidecar, "")
    last_rewrite = time.monotonic()

    def time_plan(result) -> dict:
        # the checker run_plan_queries planned on: it holds this query's scene already
        keypoints = np.asarray(result["keypoints"], float)
        floors = None
        if result.get("local_floors"):  # near-contact ends: their segments keep their local floors
            floors = np.full(len(keypoints) - 1, checker.clearance_floor)
            for i, f in result["local_floors"]:
                floors[i] = min(f, checker.clearance_floor)
        return timed_dict(time_parameterize(keypoints, checker=checker, floors=floors), args.timed_dt)

    def write(i, result):
        if poses:
            result["poses"] = poses
        if args.timed and "planner" in result:
            result["timed"] = time_plan(result) if result["status"] == "success" else None
        # results stream out as they finish: a killed batch keeps what it finished
        nonlocal last_rewrite
        done.append(result)
        if jsonl or sidecar is not None:
            with open(out if jsonl else sidecar, "a", encoding="utf-8") as f:
                f.write(json.dumps(result) + "\n")
                f.flush()
                os.fsync(f.fileno())
        if sidecar is not None and time.monotonic() - last_rewrite >= JSON_REWRITE_PERIOD:
            atomic_write_text(out, json.dumps(done, indent=1))
            last_rewrite = time.monotonic()
        print(summary_line(i, result), flush=True)
        if result.get("timed"):
            t = result["timed"]
            print(f"  timed: {t['status']}" + (f", {t['duration']:.3f} s, {len(t['times'])} samples, "
                                               f"{'certified' if t['certified'] else 'NOT certified'} at a floor of "
                                               f"{1e3 * t['clearance_floor']:g} mm" if t["status"] == "success"
                                               else f": {t['message']}"), flush=True)

    checker = CheckerSettings().make_checker() if checker is None else checker  # one for the IK, plans, timing
    results = run_plan_queries(queries, spec, on_result=write, strict=not args.queries, checker=checker,
                               points=clouds, perceive=perceive)
    if not args.queries and not jsonl:
        atomic_write_text(out, json.dumps(results[0], indent=1))
    if sidecar is not None:
        atomic_write_text(out, json.dumps(done, indent=1))
        sidecar.unlink(missing_ok=True)
    if not results:
        print(f"--queries: {args.queries} holds no queries; wrote an empty results file {out}")
    timed_ok = all(r.get("timed") is None or r["timed"]["status"] == "success" for r in results)
    return 0 if all(r["status"] == "success" for r in results) and timed_ok else 1
