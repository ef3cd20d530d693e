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

import contextlib
import fcntl
import json
import logging
import os
import signal
import socket
import time
from dataclasses import fields
from pathlib import Path

from .. import __version__
from ..errors import ConfigError
from ..io import atomic_write_bytes, atomic_write_json, read_json
from ..validate import integer
from .config import DATASET_FORMAT_VERSION, DEFAULT_FAMILIES, MAX_CUBOIDS, MIXES, SPLITS, DatasetConfig, scene_split
from .reader import iter_shards, load_manifest
from .report import dataset_report
from .shards import generate_shard, plan_query, straight_line_free
from .storage import content_sha256, encode_shard, sha256_bytes, sha256_file

logger = logging.getLogger(__name__)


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


#: Up to this many scenes, a new dataset's splits are counted before it is made (about 0.3 s);
#: more scenes leave a split of even 0.1% empty with a chance below 1e-4.
SPLIT_CHECK_SCENES = 10_000


def _warn_empty_splits(config: DatasetConfig) -> None:
    """Say at once when the dataset's scenes put none in its test (or asked-for validation)
    split: ``evaluate`` and training's validation need their plans."""
    if config.scenes > SPLIT_CHECK_SCENES:
        return
    splits = [scene_split(config.seed, i, config) for i in range(config.scenes)]
    for name, fraction in (("test", config.test_fraction), ("val", config.val_fraction)):
        if fraction > 0 and name not in splits:
            logger.warning("the %d scenes of this dataset put none in the %s split (%s_fraction %s): it will "
                           "have no %s plans; make more scenes (--scenes) or choose another --seed",
                           config.scenes, name, name, fraction, name)


def _manifest(config: DatasetConfig, records: dict[int, dict], command: str) -> dict:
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


def _holds_nothing(out: Path, manifest: dict) -> bool:
    """Whether a manifest lists no finished shard and no shard file is there (a run that failed
    before its first shard, e.g. on a bad setting): a new config may then start over."""
    return not manifest.get("shards") and not any((out / "shards").iterdir())


#: Seconds to wait for a TCP connection to ``--ray-address`` before refusing it.
RAY_CONNECT_TIMEOUT = 3.0


def check_ray_address(address: str | None, timeout: float = RAY_CONNECT_TIMEOUT) -> None:
    """Refuse (ConfigError naming ``--ray-address``) a ``host:port`` address that is malformed or
    where nothing accepts a TCP connection within ``timeout`` s, before ``ray.init`` waits on it;
    ``None``, ``auto``, ``local`` and ``ray://...`` addresses pass unchanged (Ray resolves them)."""
    if address is None or address in ("auto", "local") or "://" in address:
        return
    host, sep, port_text = address.rpartition(":")
    host = host.strip("[]")
    if not (sep and host and port_text.isdigit() and 0 < int(port_text) < 65536):
        raise ConfigError(f"--ray-address: expected HOST:PORT, 'auto' or ray://HOST:PORT, got {address!r}")
    try:
        with socket.create_connection((host, int(port_text)), timeout=timeout):
            pass
    except OSError as exc:
        raise ConfigError(f"--ray-address: nothing accepts a connection at {address} ({exc}); is the Ray "
                          f"cluster's head running there?") from None


LOCK_FILE = ".lock"


@contextlib.contextmanager
def _exclusive(out: Path):
    """Hold ``out/.lock`` (``flock``, exclusive, non-blocking, this process's pid in it) for the
    run; a ConfigError at once when another generate-data holds it."""
    path = out / LOCK_FILE
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            pid = os.pread(fd, 32, 0).decode("ascii", "replace").strip() or "unknown"
            raise ConfigError(f"{out} is being written by another generate-data (pid {pid})") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield
    finally:
        os.close(fd)  # releases the lock


def generate_dataset(config: DatasetConfig, out_dir, *, workers: int = 2, ray_address: str | None = None,
                     command: str = "", progress: bool = True) -> dict:
    """Generate (or resume) the dataset in ``out_dir``; returns the manifest.

    ``workers=0`` runs in this process without Ray (for debugging); otherwise a local Ray with
    ``workers`` CPUs is started, or the cluster at ``ray_address`` is joined.
    """
    workers = integer("workers", workers, low=0, unit="(0: no Ray, this process; N >= 1: a local Ray with N CPUs)")
    if workers:
        check_ray_address(ray_address)
    out = Path(out_dir)
    (out / "shards").mkdir(parents=True, exist_ok=True)
    with _exclusive(out):
        return _generate(config, out, workers=workers, ray_address=ray_address, command=command, progress=progress)


def _generate(config: DatasetConfig, out: Path, *, workers: int, ray_address: str | None, command: str,
              progress: bool) -> dict:
    manifest_path = out / "manifest.json"
    if manifest_path.exists() and not _holds_nothing(out, read_json(manifest_path, "manifest")):
        old = read_json(manifest_path, "manifest")
        try:  # compared as configs: older manifests store the same settings under flat keys
            theirs, unreadable = DatasetConfig.from_dict(old.get("config")), None
        except ConfigError as exc:
            theirs, unreadable = None, exc
        if theirs is None:
            raise ConfigError(f"{out}: holds a dataset whose config this version cannot read ({unreadable}); "
                              "use a new --out")
        if theirs != config:
            diff = [f"{f.name}: {getattr(theirs, f.name)!r} there, {getattr(config, f.name)!r} asked"
                    for f in fields(DatasetConfig) if getattr(theirs, f.name) != getattr(config, f.name)]
            raise ConfigError(f"{out}: holds a dataset made with another config ({'; '.join(diff)}); "
                              "use a new --out or the same settings")
    _warn_empty_splits(config)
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
    started_ray = False
    old_term = None
    stop: dict = {}  # the SIGTERM seen while the local Ray runs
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
                    # a SIGTERM (kill, a scheduler's stop) ends the run through the finally below,
                    # which stops the local Ray this run started, exit status 143 (Ray's own handlers
                    # exited 1 or aborted); SIGINT does so already (KeyboardInterrupt). After a
                    # SIGKILL, Ray's two agent processes outlive the driver for a minute or two.
                    ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False,
                             _node_ip_address="127.0.0.1")
                    started_ray = True
                    old_term = _note_sigterm(stop)  # after ray.init, which installs its own
            task = ray.remote(num_cpus=1)(_shard_task)
            pending, queue = {}, list(todo)
            limit = max(2 * workers, 2)
            while queue or pending:
                while queue and len(pending) < limit:
                    i = queue.pop(0)
                    pending[task.remote(cfg, i)] = i
                if "signal" in stop:  # leave through the finally below, in plain Python (not inside ray.wait)
                    raise SystemExit(128 + stop["signal"])
                if old_term is not None:  # Ray's core worker may install a C handler of its own later
                    signal.signal(signal.SIGTERM, stop["handler"])
                ready, _ = ray.wait(list(pending), num_returns=1, timeout=0.5)
                for ref in ready:
                    pending.pop(ref)
                    finish(*ray.get(ref))
    finally:
        if bar is not None:
            bar.close()
        if started_ray:
            import ray

            ray.shutdown()
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)
    manifest = _manifest(config, records, command)
    atomic_write_json(manifest_path, manifest)
    if manifest["complete"]:
        report = dataset_report(out)
        atomic_write_json(out / "report.json", report)
    return manifest


def _note_sigterm(stop: dict):
    """Record a SIGTERM in ``stop`` (the loop waiting on Ray checks it every half second and
    leaves through its ``finally``); returns the previous handler, or ``None`` outside the main
    thread (nothing changed)."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        return None

    def note(signum, frame):
        stop["signal"] = signum

    stop["handler"] = note
    return signal.signal(signal.SIGTERM, note)


__all__ = ["DatasetConfig", "generate_dataset", "generate_shard", "plan_query", "straight_line_free", "scene_split",
           "load_manifest", "iter_shards", "shard_name", "SPLITS", "MIXES", "DEFAULT_FAMILIES", "MAX_CUBOIDS",
           "DATASET_FORMAT_VERSION"]
