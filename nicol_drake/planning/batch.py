"""Batches of planning queries (``nicol-drake plan --queries``): each query is read on its own,
so a malformed one is a result with the status ``invalid_input`` instead of the end of the batch."""

from __future__ import annotations

from ..collision import CheckerSettings
from ..errors import ConfigError, InputError, NicolDrakeError
from ..robot import validate_q
from ..scene import Scene
from .registry import PlannerSpec, make_planner


def parse_query(d: dict, where: str):
    """(scene, q_start, q_goal) of a query object ``{"scene": <scene or path>, "q_start", "q_goal"}``;
    a start or goal outside the joint limits is an error naming the joint."""

    if not isinstance(d, dict):
        raise ConfigError(f"{where}: expected an object, got {type(d).__name__}")
    unknown = set(d) - {"scene", "q_start", "q_goal"}
    if unknown:
        raise ConfigError(f"{where}: unknown key(s) {sorted(map(str, unknown))}")
    for key in ("scene", "q_start", "q_goal"):
        if key not in d:
            raise ConfigError(f"{where}: missing key {key!r}")
    scene = Scene.load(d["scene"]) if isinstance(d["scene"], str) else Scene.from_dict(d["scene"])
    try:
        q_start = validate_q(d["q_start"], f"{where}.q_start", check_limits=True)
        q_goal = validate_q(d["q_goal"], f"{where}.q_goal", check_limits=True)
    except InputError:  # a wrong shape, NaN or a joint outside its limits: its own message names it
        raise
    except (TypeError, ValueError) as exc:  # e.g. "q_start": "abc"
        raise ConfigError(f"{where}: q_start and q_goal must be 8 numbers ({exc})") from exc
    return scene, q_start, q_goal


def run_plan_queries(queries: list, spec: PlannerSpec, *, on_result=None, strict: bool = False,
                     checker=None, points=(), perceive=None) -> list[dict]:
    """Plan every query with one planner instance built from ``spec`` (one process serves the
    batch).

    Each query gets its own result: a malformed one (bad scene, wrong shape, NaN, a joint outside
    its limits, unknown keys) ``{"status": "invalid_input", "message": ...}`` unless ``strict``
    (then the error is raised, as for a single query). ``on_result(index, result)`` is called as
    each query finishes (the checker still holding that query's scene), so a caller can write
    results out as they come. ``checker``: the one to
    plan on (default: one built from the default :class:`~nicol_drake.collision.CheckerSettings`).
    ``points``: point sets (:class:`~nicol_drake.scene.PointSet`) added to every query's scene.
    ``perceive(scene, q_start, q_goal) -> (scene, description)``: replaces each query's scene by what is
    planned against (e.g. what a camera sees of it) before planning.
    Each result's ``obstacles`` says what it was planned against (``Scene.describe``).
    """

    checker = CheckerSettings().make_checker() if checker is None else checker
    planner = make_planner(spec, checker)
    results = []
    for i, query in enumerate(queries):
        try:
            scene, q_start, q_goal = parse_query(query, f"queries[{i}]")
        except (NicolDrakeError, FileNotFoundError, IsADirectoryError, UnicodeDecodeError) as exc:
            if strict:
                raise
            result = {"index": i, "status": "invalid_input", "message": str(exc)}
        else:
            scene = scene.with_points(*points)
            described = scene.describe()
            if perceive is not None:
                scene, described = perceive(scene, q_start, q_goal)
            checker.set_scene(scene)
            result = {"index": i, **planner.plan(q_start, q_goal).to_dict(), "obstacles": described}
        results.append(result)
        if on_result is not None:
            on_result(i, result)
    return results


__all__ = ["parse_query", "run_plan_queries"]
