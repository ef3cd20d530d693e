"""What the benchmarks in ``experiments/`` share: one place for what each of them wrote again.

A script here imports it as ``from common import ...`` (Python puts a script's own folder first on
``sys.path``, so this works from the repository root, ``python experiments/bench_x.py``, and from
inside the folder, ``cd experiments && python bench_x.py``). Nothing here is imported by the
package or the tests; the heavy modules (torch, Drake, the planners) are imported inside the
functions that need them.

- planner specs given on the command line: :func:`labelled`, :func:`planner_spec`;
- scenes and queries: a family's scene (:func:`family_scene`); the evaluation's selection of a dataset's test split (:func:`eval_queries`), its
  blocked ones (:func:`blocked_queries`, with the options that pick them: :func:`query_arguments`,
  :func:`blocked_test_queries`, :func:`family_arguments`), a query's scene
  (:func:`set_query_scene`), and seeded blocked side-grasp queries in one scene
  (:func:`side_grasp_queries`);
- output: Markdown tables (:func:`md_header`, :func:`md_row`, :func:`md_table`), JSON rows written
  atomically (:func:`write_json`);
- ratios against a baseline run side by side (:func:`ratio`, :func:`ratios`,
  :func:`paired_median_ratio`);
- timing: best-of rates (:func:`best_rate`), medians after a warm-up (:func:`median_seconds`),
  per-query times (:func:`query_times`), and a loaded machine (:func:`busy`);
- threads and logging: :func:`pin_threads`, :func:`quiet_drake`.
"""

from __future__ import annotations

import argparse
import json
import logging
import multiprocessing as mp
import os
import statistics
import time
from collections.abc import Callable, Iterable, Sequence
from contextlib import contextmanager
from pathlib import Path

import numpy as np

# ---------------------------------------------------------------------------------------------
# threads and logging


def pin_threads(n: int | None) -> None:
    """Pin the intra-op threads to ``n``: ``OMP_NUM_THREADS`` / ``MKL_NUM_THREADS`` for anything
    started from here (and OpenMP runtimes not loaded yet), and torch's own pool when torch is
    importable. ``None`` leaves the defaults."""
    if n is None:
        return
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = str(n)
    try:
        import torch
    except ImportError:  # the collision benchmarks need no torch
        return
    torch.set_num_threads(n)


def quiet_drake() -> None:
    """Drake's INFO lines (context allocation and the like) off: warnings and errors only."""
    logging.getLogger("drake").setLevel(logging.WARNING)


# ---------------------------------------------------------------------------------------------
# planner specs


def labelled(text: str, option: str, what: str = "JSON") -> tuple[str, str]:
    """``label=BODY`` split into its label and body; a missing label or ``=`` exits with a message
    naming ``option``."""
    label, sep, body = text.partition("=")
    if not sep or not label:
        raise SystemExit(f"{option}: expected label={what}, got {text!r}")
    return label, body


def planner_spec(text: str, option: str = "--spec"):
    """``label=JSON`` (a :class:`~nicol_drake.planning.registry.PlannerSpec` mapping) as
    ``(label, PlannerSpec)``; bad JSON or an unknown key exits with a message naming the label."""
    from nicol_drake.planning.registry import PlannerSpec

    label, body = labelled(text, option)
    try:
        return label, PlannerSpec.from_dict(json.loads(body))
    except json.JSONDecodeError as e:
        raise SystemExit(f"{option} {label}: not JSON ({e})") from None


# ---------------------------------------------------------------------------------------------
# queries


def eval_queries(data: str, seed: int = 0, max_queries: int | None = None) -> dict:
    """The evaluation's own query selection of ``data``'s test split (``nicol-drake evaluate``
    with ``EvalConfig(seed=seed)``, and ``max_queries`` when given): its first ``q["random"].sum()``
    entries are the seeded random sample, the hard plans follow."""
    from nicol_drake.evaluation.config import EvalConfig
    from nicol_drake.evaluation.queries import select_queries

    config = EvalConfig(seed=seed) if max_queries is None else EvalConfig(seed=seed, max_queries=max_queries)
    return select_queries(data, config)


def blocked_queries(q: dict, n: int | None = None, family: str | None = None) -> list[int]:
    """The indices of the first ``n`` (all with ``None``) random queries of a selection whose
    straight line is blocked, of one scene ``family`` when given."""
    idx = [i for i in range(int(q["random"].sum()))
           if q["blocked"][i] and (family is None or str(q["family"][i]) == family)]
    return idx if n is None else idx[:n]


def set_query_scene(checker, q: dict, i: int) -> None:
    """Set query ``i``'s scene of a selection on the checker."""
    checker.set_scene(q["scenes"][int(q["scene_index"][i])])


def family_scene(rng, family: str):
    """A :class:`~nicol_drake.scene.FamilyScene` of ``family`` drawn from ``rng`` with the default
    sampling settings, NICOL at HOME collision-free in it (the scene the benchmarks plan in)."""
    import dataclasses

    from nicol_drake.collision import home_is_free
    from nicol_drake.scene import SceneSamplingConfig, sample_family_scene

    return sample_family_scene(rng, dataclasses.replace(SceneSamplingConfig(), family=family), is_valid=home_is_free)


def side_grasp_queries(checker, n: int, seed: int = 0) -> list[tuple[np.ndarray, np.ndarray]]:
    """``n`` seeded side-grasp queries (start, goal) in the checker's scene whose straight line is
    blocked (not certified free)."""
    from nicol_drake.robot.ik import SideGraspSampler

    rng = np.random.default_rng(seed)
    sampler = SideGraspSampler(checker)
    out = []
    while len(out) < n:
        a, b = (s.q for s in sampler.sample(rng, 2))
        if not checker.check_path(np.array([a, b])):
            out.append((a, b))
    return out


def query_arguments(ap: argparse.ArgumentParser, queries: int, data: str | None = None) -> argparse.ArgumentParser:
    """Add the options that pick a dataset's blocked test queries: ``--data`` (required unless a
    default is given), ``--queries`` (how many), ``--seed`` (the evaluation's query seed)."""
    ap.add_argument("--data", required=data is None, default=data, help="a dataset directory (its test split)")
    ap.add_argument("--queries", type=int, default=queries, help="blocked queries to plan")
    ap.add_argument("--seed", type=int, default=0, help="the evaluation's query seed")
    return ap


def family_arguments(description: str) -> argparse.ArgumentParser:
    """The options of the family experiments (``diagnose_failures.py``, ``retreat_experiment.py``):
    :func:`query_arguments` (``data/families_2400x3``, 20 queries) and ``--family``."""
    ap = query_arguments(argparse.ArgumentParser(description=description), 20, "data/families_2400x3")
    ap.add_argument("--family", default="shelf")
    return ap


def blocked_test_queries(args: argparse.Namespace) -> tuple[dict, list[int]]:
    """The evaluation's selection of ``args.data``'s test split (``args.seed``) and the indices of
    its first ``args.queries`` blocked queries (of ``args.family`` where the options have one);
    Drake's INFO logging off."""
    quiet_drake()
    q = eval_queries(args.data, seed=args.seed)
    return q, blocked_queries(q, args.queries, getattr(args, "family", None))


# ---------------------------------------------------------------------------------------------
# output


def md_header(columns: Sequence[str], align: str | None = None) -> str:
    """A Markdown table's header and rule. ``align`` has a letter a column, ``l`` (``---``) or
    ``r`` (``---:``); by default the first column left, the others right."""
    align = align or "l" + "r" * (len(columns) - 1)
    if len(align) != len(columns):
        raise ValueError(f"{len(columns)} columns but align {align!r}")
    return md_row(columns) + "\n|" + "".join(" ---: |" if a == "r" else " --- |" for a in align)


def md_row(cells: Iterable) -> str:
    """One Markdown table row of these cells (each written with ``str``)."""
    return "| " + " | ".join(str(c) for c in cells) + " |"


def md_table(columns: Sequence[str], rows: Iterable[Iterable], align: str | None = None) -> str:
    """A whole Markdown table (see :func:`md_header`)."""
    return "\n".join([md_header(columns, align)] + [md_row(r) for r in rows])


def write_json(path, obj, indent: int | None = None) -> None:
    """Write ``obj`` as JSON atomically: a temporary file beside ``path``, then renamed onto it (a
    run killed while writing leaves the previous file)."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "w") as f:
        json.dump(obj, f, indent=indent)
    os.replace(tmp, path)


# ---------------------------------------------------------------------------------------------
# ratios against a baseline


def ratio(value: float, base: float) -> float:
    """``value / base``; NaN where the baseline is 0 or NaN."""
    return value / base if base and np.isfinite(base) else float("nan")


def ratios(values: Sequence[float], base: int = 0) -> list[float]:
    """Each value over the baseline row's (the ``base``-th, the first by default)."""
    return [ratio(v, values[base]) for v in values]


def paired_median_ratio(rows: Sequence[dict], base_rows: Sequence[dict], key: str,
                        ok: str = "success") -> tuple[float, int]:
    """The median over the queries both runs solved (``row[ok]``; rows of the same queries, in the
    same order) of ``row[key] / base[key]``, and how many such queries there were (NaN, 0 where
    none)."""
    both = [r[key] / b[key] for r, b in zip(rows, base_rows) if r[ok] and b[ok]]
    return (float(np.median(both)) if both else float("nan")), len(both)


# ---------------------------------------------------------------------------------------------
# timing


def best_rate(fn: Callable[[], object], n: int, repeats: int = 3) -> float:
    """``n`` items over the best of ``repeats`` timed calls of ``fn``: items per second."""
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return n / best


def median_seconds(fn: Callable[[], object], repeats: int, warmup: int = 1) -> float:
    """The median time (s) of ``repeats`` calls of ``fn`` after ``warmup`` untimed ones."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return float(statistics.median(times))


def query_times(planner, queries: Iterable[tuple[np.ndarray, np.ndarray]]) -> list[float]:
    """The wall time (s) of ``planner.plan(start, goal)`` for each query, in turn."""
    times = []
    for a, b in queries:
        t = time.perf_counter()
        planner.plan(a, b)
        times.append(time.perf_counter() - t)
    return times


def _spin(stop) -> None:
    x = 0
    while not stop.is_set():
        for _ in range(100_000):
            x += 1


@contextmanager
def busy(processes: int, settle: float = 0.5):
    """A loaded machine for the ``with`` block: ``processes`` processes spinning on the CPU
    (pure Python, one core each), started ``settle`` s before the block and stopped after it."""
    stop = mp.Event()
    procs = [mp.Process(target=_spin, args=(stop,), daemon=True) for _ in range(processes)]
    for p in procs:
        p.start()
    try:
        time.sleep(settle if processes else 0.0)
        yield
    finally:
        stop.set()
        for p in procs:
            p.join()
