"""One shard of a dataset: its scenes (of their families), side-grasp queries and numeric plans,
as arrays (a pure function of the config and the shard index)."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np

from ..collision import CheckerSettings, home_is_free, interpolate_path
from ..errors import ConfigError
from ..planning.numeric import NumericPlanner
from ..planning.registry import PlannerSpec, make_planner
from ..planning.result import PlanResult
from ..robot.ik import SideGraspSampler
from ..scene.families import FAMILY_BLOCKED_FRACTION, family_code, sample_family_scene, scene_family
from . import representations as rep
from .config import DEFAULT_FAMILIES, LABEL_END_SHARE, MAX_CUBOIDS, SPLITS, DatasetConfig, label_weights, scene_split
from .storage import ragged

_worker_cache: dict = {}


def _worker_tools(config: DatasetConfig):
    """A checker, an IK sampler, the scene configs (one per family of ``config.families``) and
    the scene validity test per process (building them costs ~0.3 s)."""
    key = json.dumps(config.to_dict(), sort_keys=True)
    if _worker_cache.get("key") != key:
        checker = CheckerSettings(clearance_floor=config.clearance_floor).make_checker(threads=1)
        base = config.scene
        _worker_cache.update(
            key=key, checker=checker,
            sampler=SideGraspSampler(checker, config.ik),
            scene_configs={name: replace(base, family=name) for name in config.families},
            is_valid=home_is_free)
    return (_worker_cache["checker"], _worker_cache["sampler"], _worker_cache["scene_configs"],
            _worker_cache["is_valid"])


def _label_planner(checker, config: DatasetConfig):
    """The learned planner of ``config.label_planner`` on ``checker``, built once per process."""

    key = (id(checker), json.dumps([config.label_planner, config.label_weights], sort_keys=True))
    if _worker_cache.get("label_key") != key:
        here = label_weights(config.label_planner)
        if here != config.label_weights:
            raise ConfigError(f"label_weights: the label planner's checkpoints here ({here}) are not those the "
                              f"dataset was made with ({config.label_weights})")
        spec = PlannerSpec.from_dict(config.label_planner, "label_planner")
        if "near_contact" not in config.label_planner:
            # labels keep the full floor at the ends (the datasets made before near-contact
            # planning stay reproducible); a query whose end is closer is drawn again
            spec = replace(spec, near_contact=False)
        _worker_cache.update(label_key=key, label_planner=make_planner(spec, checker))
    return _worker_cache["label_planner"]


def plan_query(checker, config: DatasetConfig, q_start, q_goal, direct: bool, seeds):
    """The straight line when it is free; else the shortest of ``len(seeds)`` seeded plans (each
    certified by the planner), or with ``config.label_planner`` that planner's plan (its numeric
    backup seeded with ``seeds[0]``; certified too)."""

    stats = {"planning_time": 0.0, "simplification_time": 0.0, "total_time": 0.0,
             "num_collision_checks": 0, "attempts": 0}
    if direct:
        line = np.vstack([q_start, q_goal])
        return PlanResult("success", line, path=line, planner=config.numeric.planner,
                          statistics={"straight_line": True}), stats
    if config.label_planner is not None:
        planner = _label_planner(checker, config)
        backup = getattr(planner, "numeric", None)
        if backup is not None:
            backup.settings = replace(backup.settings, seed=int(seeds[0]))
        res = None
        for floor in label_floors(checker, config, q_start, q_goal):
            with checker.raised_floor(floor):
                res = planner.plan(q_start, q_goal)
            stats["attempts"] += 1
            stats["total_time"] += res.times["total"]
            stats["simplification_time"] += res.times.get("smoothing", 0.0)
            stats["num_collision_checks"] += int(res.statistics.get("num_collision_checks", 0))
            if res.success and res.certified:
                break
        stats["planning_time"] = stats["total_time"] - stats["simplification_time"]
        stats["label_floor"] = res.clearance_floor
        return (res if res.success and res.certified else None), stats
    found = []
    for seed in seeds:
        settings = replace(config.numeric, seed=int(seed), try_straight_line=False)
        res = NumericPlanner(checker, settings).plan(q_start, q_goal)
        stats["attempts"] += 1
        for name, key in (("planning_time", "planning"), ("simplification_time", "simplification"),
                          ("total_time", "total")):
            stats[name] += res.times[key]
        stats["num_collision_checks"] += res.statistics["num_collision_checks"]
        if not res.success:
            break  # an unsolved query is not retried with other seeds: a new query is drawn
        found.append(res)
    # every success of the numeric planner is certified already
    return (min(found, key=lambda r: r.length) if found else None), stats


def label_floors(checker, config: DatasetConfig, q_start, q_goal) -> list[float]:
    """The clearances (m) a label planner's plan of a blocked query is tried at, in order: with
    ``config.label_clearance``, first ``min(label_clearance, LABEL_END_SHARE x the nearer end's
    clearance)`` where that is above ``config.clearance_floor``; then ``clearance_floor``."""

    floors = [float(config.clearance_floor)]
    if config.label_clearance is not None:
        cap = 2.0 * config.label_clearance
        ends = min(checker.clearance(q_start, cap), checker.clearance(q_goal, cap))
        raised = min(float(config.label_clearance), LABEL_END_SHARE * ends)
        if raised > config.clearance_floor:
            floors.insert(0, raised)
    return floors


def straight_line_free(checker, q_a, q_b) -> bool:
    """Whether the straight segment is certified free (see :meth:`CollisionChecker.certify_paths`)."""
    return checker.check_path(np.array([q_a, q_b]))


def generate_shard(config: DatasetConfig, shard_index: int) -> tuple[dict[str, np.ndarray], dict]:
    """Arrays and a summary of one shard (pure function of config and index).

    Each scene's family comes from :func:`nicol_drake.scene.families.scene_family`; its start and goal
    targets from the family's grasp regions (tabletop and clutter: the side-grasp box), and at
    least the family's share of its queries is wanted blocked
    (:data:`~nicol_drake.scene.families.FAMILY_BLOCKED_FRACTION`, or the mix's share when larger)."""

    checker, grasps, scene_configs, is_valid = _worker_tools(config)
    first = shard_index * config.scenes_per_shard
    last = min(config.scenes, first + config.scenes_per_shard)
    scenes, plans = [], []
    failures = 0
    for scene_index in range(first, last):
        rng = np.random.default_rng(np.random.SeedSequence([config.seed, scene_index]))
        family = scene_family(config.seed, scene_index, config.families)
        family_scene = sample_family_scene(rng, scene_configs[family], is_valid=is_valid)
        scene = family_scene.scene
        checker.set_scene(scene)
        sampler = grasps.with_targets(family_scene.targets())
        blocked_fraction = max(config.effective_blocked_fraction, FAMILY_BLOCKED_FRACTION[family])
        scenes.append((scene_index, scene_split(config.seed, scene_index, config), scene, family))
        for plan_index in range(config.plans_per_scene):
            for _ in range(config.max_query_attempts):
                want_blocked = bool(rng.random() < blocked_fraction)
                start = sampler.sample(rng, 1)[0].q
                goal = sampler.sample(rng, 1)[0].q
                direct = straight_line_free(checker, start, goal)
                redraws = 0
                while want_blocked and direct and redraws < config.max_goal_redraws:
                    goal = sampler.sample(rng, 1)[0].q
                    direct = straight_line_free(checker, start, goal)
                    redraws += 1
                seeds = rng.integers(0, 2**31 - 2, size=config.restarts)
                best, stats = plan_query(checker, config, start, goal, direct, seeds)
                if best is not None:
                    break
                failures += 1
            else:
                continue  # this plan slot stays empty; counted in failures
            plans.append(dict(scene=len(scenes) - 1, start=start, goal=goal, path=best.keypoints,
                              blocked=not direct, wanted_blocked=want_blocked, **stats))
    arrays = _shard_arrays(config, scenes, plans)
    summary = {"shard": shard_index, "scenes": len(scenes), "plans": len(plans), "failures": failures}
    return arrays, summary


def _shard_arrays(config: DatasetConfig, scenes, plans) -> dict[str, np.ndarray]:
    S = len(scenes)
    width = max([MAX_CUBOIDS] + [len(s[2].cuboids) for s in scenes])
    size = np.zeros((S, width, 3))
    trans = np.zeros((S, width, 3))
    rpy = np.zeros((S, width, 3))
    n_cub = np.zeros(S, np.int8)
    for i, (_, _, scene, _) in enumerate(scenes):
        n_cub[i] = len(scene.cuboids)
        for k, c in enumerate(scene.cuboids):
            size[i, k], trans[i, k], rpy[i, k] = c.size, c.translation, c.rpy
    paths = [p["path"] for p in plans]
    dense = [interpolate_path(p, config.dense_step) for p in paths]
    keys = [rep.keypoints(p, config.keypoint_threshold) for p in paths]
    fixed = [rep.fixed_step(p, config.fixed_step) for p in paths]
    arrays = {
        "scenes/index": np.array([s[0] for s in scenes], np.int64),
        "scenes/split": np.array([SPLITS.index(s[1]) for s in scenes], np.int8),
        "scenes/num_cuboids": n_cub, "scenes/size": size, "scenes/translation": trans, "scenes/rpy": rpy,
        **({} if config.families == DEFAULT_FAMILIES else  # the family codes: nicol_drake.scene.families.shard_families
           {"scenes/family": np.array([family_code(s[3]) for s in scenes], np.int8)}),
        "plans/scene": np.array([p["scene"] for p in plans], np.int32),
        "plans/start": np.array([p["start"] for p in plans]).reshape(-1, 8),
        "plans/goal": np.array([p["goal"] for p in plans]).reshape(-1, 8),
        "plans/blocked": np.array([p["blocked"] for p in plans], bool),
        **({} if config.label_clearance is None else  # the clearance each plan was certified at (m)
           {"plans/label_floor": np.array([p.get("label_floor", config.clearance_floor) for p in plans])}),
        "plans/num_keypoints": np.array([len(k) for k in keys], np.int32),
        "plans/length": np.array([float(np.linalg.norm(np.diff(p, axis=0), axis=1).sum()) for p in paths]),
        "plans/angular_distance": np.array([rep.angular_distance(p) for p in paths]),
        "plans/attempts": np.array([p["attempts"] for p in plans], np.int32),
        "timing/planning_time": np.array([p["planning_time"] for p in plans]),
        "timing/simplification_time": np.array([p["simplification_time"] for p in plans]),
        "timing/total_time": np.array([p["total_time"] for p in plans]),
        "timing/num_collision_checks": np.array([p["num_collision_checks"] for p in plans], np.int64),
    }
    for name, values, dtype in (("path", paths, np.float64), ("dense", dense, np.float32),
                                ("keypoints", keys, np.float64), ("fixed_step", fixed, np.float64)):
        flat, offsets = ragged(values, 8, dtype)
        arrays[f"plans/{name}"], arrays[f"plans/{name}_offsets"] = flat, offsets
    return arrays
