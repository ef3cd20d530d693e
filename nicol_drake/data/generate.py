"""Dataset generation: scenes, side-grasp queries, numeric plans, stored in shards.

Recipe (the paper's, with a difficulty knob): for each scene, sample 3-4 cuboids; for each of
``plans_per_scene`` plans, draw start and goal with the side-grasp IK and plan with the numeric
planner; store the scene, start, goal, the planner's path, the path densified at 0.05 rad, its
keypoints and fixed-step representation, and the planner's statistics.

Query mix: a query is *blocked* when the straight segment from start to goal is in collision.
With the paper's recipe most queries are not. ``blocked_fraction`` sets the share of queries drawn
blocked by rejection (redraw the goal until the straight line collides, up to
``max_goal_redraws``); the named mixes are ``paper`` (0.0: start and goal drawn independently),
``blocked`` (1.0) and ``mixed`` (0.5, the default).

Planner time limits are generous (5 s for a query that RRTConnect solves in milliseconds, 5 s for
a simplification that stops when it converges) so that a loaded machine does not change what is
planned.

Parallelism and determinism: the dataset is cut into shards of ``scenes_per_shard`` consecutive
scenes; every random draw of scene i comes from ``SeedSequence([seed, i])`` and every plan seeds
the planner from it, so the content of a shard does not depend on which worker makes it or how
many there are. Shards run as Ray tasks (a local Ray by default, a cluster with an address); the
driver writes each finished shard atomically with its checksums, so a killed run resumes from the
finished shards.
"""

from __future__ import annotations

import json
import logging
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ConfigError, FormatError
from . import representations as rep
from .storage import (atomic_write_json, content_sha256, encode_shard, ragged, read_shard, sha256_bytes,
                      sha256_file)

logger = logging.getLogger(__name__)

DATASET_FORMAT_VERSION = 1
MIXES = {"paper": 0.0, "mixed": 0.5, "blocked": 1.0}
SPLITS = ("train", "val", "test")
MAX_CUBOIDS = 4


@dataclass(frozen=True)
class DatasetConfig:
    """Everything that decides a dataset's content (recorded in its manifest)."""

    scenes: int = 100
    plans_per_scene: int = 10
    seed: int = 0
    scenes_per_shard: int = 10
    mix: str = "mixed"
    blocked_fraction: float | None = None  # overrides the mix's value when given
    max_goal_redraws: int = 50
    max_query_attempts: int = 5  # per plan: new queries after planner failures
    test_fraction: float = 0.1
    val_fraction: float = 0.05
    planner: str = "rrtconnect"
    time_budget: float = 5.0
    simplify: bool = True
    simplify_time: float = 5.0  # a safety net: simplification normally stops when it converges
    restarts: int = 3  # best (shortest) of this many seeded plans for a non-direct query
    dense_step: float = 0.05  # step of the stored dense path
    clearance_floor: float = 1e-3  # every stored plan (and the straight line) is certified at this clearance (m)
    keypoint_threshold: float = rep.KEYPOINT_THRESHOLD
    fixed_step: float = rep.FIXED_STEP
    scene_config: dict = field(default_factory=dict)
    ik_config: dict = field(default_factory=dict)

    def __post_init__(self):
        for name in ("scenes", "plans_per_scene", "scenes_per_shard", "restarts", "max_goal_redraws",
                     "max_query_attempts"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ConfigError(f"{name}: expected an integer >= 1, got {v!r}")
        if self.mix not in MIXES:
            raise ConfigError(f"mix: expected one of {sorted(MIXES)}, got {self.mix!r}")
        bf = self.blocked_fraction
        if bf is not None and not 0.0 <= bf <= 1.0:
            raise ConfigError(f"blocked_fraction: expected 0..1, got {bf!r}")
        if not (0 <= self.test_fraction < 1 and 0 <= self.val_fraction < 1
                and self.test_fraction + self.val_fraction < 1):
            raise ConfigError(f"test_fraction/val_fraction: need 0 <= test, val and test + val < 1, got "
                              f"{self.test_fraction}, {self.val_fraction}")
        cf = self.clearance_floor
        if isinstance(cf, bool) or not isinstance(cf, (int, float)) or not (math.isfinite(cf) and cf > 0):
            raise ConfigError(f"clearance_floor: expected a finite number > 0 (m), got {cf!r}")
        from ..numeric_planners import PlannerSettings
        from ..scene import SceneSamplingConfig
        from ..ik import SideGraspConfig

        PlannerSettings(planner=self.planner, time_budget=self.time_budget, simplify=self.simplify)
        SceneSamplingConfig.from_dict(self.scene_config)
        SideGraspConfig.from_dict(self.ik_config)

    @property
    def effective_blocked_fraction(self) -> float:
        return MIXES[self.mix] if self.blocked_fraction is None else float(self.blocked_fraction)

    @property
    def num_shards(self) -> int:
        return math.ceil(self.scenes / self.scenes_per_shard)

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "DatasetConfig":
        from ..configs import dataclass_from_dict

        return dataclass_from_dict(cls, d, "dataset config")


def scene_split(seed: int, scene_index: int, config: DatasetConfig) -> str:
    u = np.random.default_rng(np.random.SeedSequence([seed, scene_index, 7])).random()
    if u < config.test_fraction:
        return "test"
    if u < config.test_fraction + config.val_fraction:
        return "val"
    return "train"


# --- one shard -------------------------------------------------------------------------------
_worker_cache: dict = {}


def _worker_tools(config: DatasetConfig):
    """A checker, an IK sampler and a planner per process (building them costs ~0.3 s)."""
    key = json.dumps(config.to_dict(), sort_keys=True)
    if _worker_cache.get("key") != key:
        from ..collision import CollisionChecker
        from ..ik import SideGraspConfig, SideGraspSampler
        from ..scene import SceneSamplingConfig

        checker = CollisionChecker(threads=1, clearance_floor=config.clearance_floor)
        _worker_cache.update(
            key=key, checker=checker,
            sampler=SideGraspSampler(checker, SideGraspConfig.from_dict(config.ik_config)),
            scene_config=SceneSamplingConfig.from_dict(config.scene_config))
    return _worker_cache["checker"], _worker_cache["sampler"], _worker_cache["scene_config"]


def plan_query(checker, config: DatasetConfig, q_start, q_goal, direct: bool, seeds):
    """The straight line when it is free; else the shortest of ``len(seeds)`` seeded plans (each
    certified by the planner)."""
    from ..numeric_planners import NumericPlanner, PlanResult, PlannerSettings

    stats = {"planning_time": 0.0, "simplification_time": 0.0, "total_time": 0.0,
             "num_collision_checks": 0, "attempts": 0}
    if direct:
        return PlanResult("success", np.vstack([q_start, q_goal]), planner=config.planner, straight_line=True), stats
    found = []
    for seed in seeds:
        settings = PlannerSettings(planner=config.planner, time_budget=config.time_budget,
                                   simplify=config.simplify, simplify_time=config.simplify_time,
                                   seed=int(seed), try_straight_line=False)
        res = NumericPlanner(checker, settings).plan(q_start, q_goal)
        stats["attempts"] += 1
        for name in ("planning_time", "simplification_time", "total_time", "num_collision_checks"):
            stats[name] += getattr(res, name)
        if not res.success:
            break  # an unsolved query is not retried with other seeds: a new query is drawn
        found.append(res)
    # every success of the numeric planner is certified already
    return (min(found, key=lambda r: r.length) if found else None), stats


def straight_line_free(checker, q_a, q_b) -> bool:
    """Whether the straight segment is certified free (see :meth:`CollisionChecker.certify_paths`)."""
    return checker.check_path(np.array([q_a, q_b]))


def generate_shard(config: DatasetConfig, shard_index: int) -> tuple[dict[str, np.ndarray], dict]:
    """Arrays and a summary of one shard (pure function of config and index)."""
    from ..scene import sample_scene

    checker, sampler, scene_config = _worker_tools(config)
    first = shard_index * config.scenes_per_shard
    last = min(config.scenes, first + config.scenes_per_shard)
    blocked_fraction = config.effective_blocked_fraction
    scenes, plans = [], []
    failures = 0
    for scene_index in range(first, last):
        rng = np.random.default_rng(np.random.SeedSequence([config.seed, scene_index]))
        scene = sample_scene(rng, scene_config)
        checker.set_scene(scene)
        scenes.append((scene_index, scene_split(config.seed, scene_index, config), scene))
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
            plans.append(dict(scene=len(scenes) - 1, start=start, goal=goal, path=best.path,
                              blocked=not direct, wanted_blocked=want_blocked, **stats))
    arrays = _shard_arrays(config, scenes, plans)
    summary = {"shard": shard_index, "scenes": len(scenes), "plans": len(plans), "failures": failures}
    return arrays, summary


def _shard_arrays(config: DatasetConfig, scenes, plans) -> dict[str, np.ndarray]:
    from ..collision import interpolate_path

    S = len(scenes)
    size = np.zeros((S, MAX_CUBOIDS, 3))
    trans = np.zeros((S, MAX_CUBOIDS, 3))
    rpy = np.zeros((S, MAX_CUBOIDS, 3))
    n_cub = np.zeros(S, np.int8)
    for i, (_, _, scene) in enumerate(scenes):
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
        "plans/scene": np.array([p["scene"] for p in plans], np.int32),
        "plans/start": np.array([p["start"] for p in plans]).reshape(-1, 8),
        "plans/goal": np.array([p["goal"] for p in plans]).reshape(-1, 8),
        "plans/blocked": np.array([p["blocked"] for p in plans], bool),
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


def _shard_task(config_dict: dict, shard_index: int):
    """Ray task body: generate a shard and return its encoded bytes (the driver writes them)."""
    config = DatasetConfig.from_dict(config_dict)
    t = time.perf_counter()
    arrays, summary = generate_shard(config, shard_index)
    summary["seconds"] = time.perf_counter() - t
    summary["content_sha256"] = content_sha256(arrays)
    return encode_shard(arrays, {"shard": shard_index}), summary


# --- the run ---------------------------------------------------------------------------------
def shard_name(i: int) -> str:
    return f"shard_{i:05d}.zarr.zip"


def _shard_is_complete(out: Path, i: int) -> dict | None:
    """The sidecar record of shard ``i`` when the shard file is present and matches it."""
    side = out / "shards" / (shard_name(i) + ".json")
    path = out / "shards" / shard_name(i)
    if not (side.is_file() and path.is_file()):
        return None
    try:
        record = json.loads(side.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError):
        return None
    if not isinstance(record, dict):
        logger.warning("%s: not a shard record, regenerating", side)
        return None
    if sha256_file(path) != record.get("file_sha256"):
        logger.warning("%s: checksum mismatch, regenerating", path)
        return None
    return record


def _manifest(config: DatasetConfig, records: dict[int, dict], command: str) -> dict:
    from .. import __version__

    done = [records[i] for i in sorted(records)]
    return {
        "format_version": DATASET_FORMAT_VERSION, "nicol_drake_version": __version__,
        "config": config.to_dict(), "seed": config.seed,
        "blocked_fraction": config.effective_blocked_fraction, "command": command,
        "num_shards": config.num_shards, "complete": len(done) == config.num_shards,
        "counts": {"scenes": sum(r["scenes"] for r in done), "plans": sum(r["plans"] for r in done),
                   "failures": sum(r["failures"] for r in done)},
        "shards": [{k: r[k] for k in ("shard", "file", "file_sha256", "content_sha256", "scenes", "plans",
                                      "failures")} for r in done],
    }


def generate_dataset(config: DatasetConfig, out_dir, *, workers: int = 2, ray_address: str | None = None,
                     command: str = "", progress: bool = True) -> dict:
    """Generate (or resume) the dataset in ``out_dir``; returns the manifest.

    ``workers=0`` runs in this process without Ray (for debugging); otherwise a local Ray with
    ``workers`` CPUs is started, or the cluster at ``ray_address`` is joined.
    """
    out = Path(out_dir)
    (out / "shards").mkdir(parents=True, exist_ok=True)
    manifest_path = out / "manifest.json"
    if manifest_path.exists():
        from ..io import read_json

        old = read_json(manifest_path, "manifest")
        if old.get("config") != config.to_dict():
            diff = sorted(k for k in config.to_dict() if old.get("config", {}).get(k) != config.to_dict()[k])
            raise ConfigError(f"{out}: holds a dataset made with another config (differs in {diff}); "
                              "use a new --out or the same settings")
    records = {}
    for i in range(config.num_shards):
        r = _shard_is_complete(out, i)
        if r is not None:
            records[i] = r
    todo = [i for i in range(config.num_shards) if i not in records]
    atomic_write_json(manifest_path, _manifest(config, records, command))
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=config.num_shards, initial=len(records), unit="shard", desc="generate-data",
                   dynamic_ncols=True)
    plans_done, t0 = 0, time.perf_counter()

    def finish(data: bytes, summary: dict) -> None:
        nonlocal plans_done
        i = summary["shard"]
        path = out / "shards" / shard_name(i)
        from .storage import atomic_write_bytes

        atomic_write_bytes(path, data)
        record = {**summary, "file": f"shards/{shard_name(i)}", "file_sha256": sha256_bytes(data)}
        atomic_write_json(out / "shards" / (shard_name(i) + ".json"), record)
        records[i] = record
        atomic_write_json(manifest_path, _manifest(config, records, command))
        plans_done += summary["plans"]
        if bar is not None:
            bar.update(1)
            bar.set_postfix(plans_per_s=f"{plans_done / (time.perf_counter() - t0):.1f}")

    cfg = config.to_dict()
    try:
        if workers == 0 or not todo:
            for i in todo:
                finish(*_shard_task(cfg, i))
        else:
            import ray

            if not ray.is_initialized():
                if ray_address:
                    ray.init(address=ray_address, log_to_driver=False)
                else:
                    ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False,
                             _node_ip_address="127.0.0.1")
            task = ray.remote(num_cpus=1)(_shard_task)
            pending, queue = {}, list(todo)
            limit = max(2 * workers, 2)
            while queue or pending:
                while queue and len(pending) < limit:
                    i = queue.pop(0)
                    pending[task.remote(cfg, i)] = i
                ready, _ = ray.wait(list(pending), num_returns=1)
                for ref in ready:
                    pending.pop(ref)
                    finish(*ray.get(ref))
    finally:
        if bar is not None:
            bar.close()
    manifest = _manifest(config, records, command)
    atomic_write_json(manifest_path, manifest)
    if manifest["complete"]:
        from .report import dataset_report

        report = dataset_report(out)
        atomic_write_json(out / "report.json", report)
    return manifest


def load_manifest(data_dir) -> dict:
    path = Path(data_dir) / "manifest.json"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no dataset manifest (run nicol-drake generate-data first)")
    from ..io import read_json

    manifest = read_json(path, "manifest")
    if manifest.get("format_version") != DATASET_FORMAT_VERSION:
        raise FormatError(f"{path}: format_version {manifest.get('format_version')!r}, expected "
                          f"{DATASET_FORMAT_VERSION}")
    return manifest


def iter_shards(data_dir, *, verify: bool = True):
    """Yield (arrays, record) for each shard of a complete dataset, checksums verified."""
    data_dir = Path(data_dir)
    manifest = load_manifest(data_dir)
    if not manifest.get("complete"):
        raise FormatError(f"{data_dir}: the dataset is incomplete; run the same generate-data command again")
    for record in manifest["shards"]:
        path = data_dir / record["file"]
        if verify and sha256_file(path) != record["file_sha256"]:
            raise FormatError(f"{path}: checksum mismatch (truncated or corrupt shard); run generate-data "
                              "again to regenerate it")
        arrays, _ = read_shard(path)
        yield arrays, record
