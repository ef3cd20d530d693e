"""The evaluation's metrics. A metric of the variant tables is one function registered with
:func:`variant_metric`: it gets the :class:`Rows` of one variant and returns a JSON-able value,
stored in the report under its name::

    @variant_metric("success_long")
    def _success_long(rows):
        return rows.rate(rows.queries["length"][: rows.n] > 2.0)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..planning.numeric import PLANNERS
from ..scene import SCENE_FAMILIES


def stats(x) -> dict:
    """mean, variance, max, min, median and p90 of ``x`` (``None`` each when empty)."""
    x = np.asarray(x, float)
    if not len(x):
        return {"mean": None, "variance": None, "max": None, "min": None, "median": None, "p90": None}
    return {"mean": float(x.mean()), "variance": float(x.var()), "max": float(x.max()), "min": float(x.min()),
            "median": float(np.median(x)), "p90": float(np.percentile(x, 90))}


@dataclass
class Rows:
    """One variant's results on the first ``n`` queries: ``rows[i]`` is the dict the evaluation
    recorded for query ``i`` (success, status, length, rate, times, planner)."""

    rows: list
    queries: dict

    @property
    def n(self) -> int:
        return len(self.rows)

    @property
    def success(self) -> np.ndarray:
        return np.array([r["success"] for r in self.rows], bool)

    def mask(self, key: str) -> np.ndarray:
        """A boolean query column (``hard``, ``blocked``, ``direct``, ``random``) for these rows."""
        return np.asarray(self.queries[key][: self.n], bool)

    def rate(self, mask) -> dict:
        """Success rate on the queries of ``mask``, and how many there are."""
        mask = np.asarray(mask, bool)
        return {"rate": float(self.success[mask].mean()) if mask.any() else None, "n": int(mask.sum())}


VARIANT_METRICS: dict[str, Callable[[Rows], object]] = {}


def variant_metric(name: str):
    """Register ``fn(rows: Rows) -> value`` as the variant metric ``name``."""
    def register(fn):
        VARIANT_METRICS[name] = fn
        return fn

    return register


@variant_metric("success_all")
def _success_all(r: Rows):
    return r.rate(r.mask("random"))


@variant_metric("success_hard")
def _success_hard(r: Rows):
    return r.rate(r.mask("hard"))


@variant_metric("success_blocked")
def _success_blocked(r: Rows):
    return r.rate(r.mask("blocked") & r.mask("random"))


@variant_metric("success_non_direct")
def _success_non_direct(r: Rows):
    return r.rate(~r.mask("direct") & r.mask("random"))


@variant_metric("in_batch_histogram")
def _in_batch_histogram(r: Rows):
    rates = np.array([row["rate"] for row in r.rows], float)
    hist, edges = np.histogram(rates[~np.isnan(rates)], bins=10, range=(0, 1))
    return {"edges": edges.tolist(), "counts": hist.tolist()}


@variant_metric("in_batch_blocked")
def _in_batch_blocked(r: Rows):
    """The in-batch success rate (the paper's Fig. 7) on the random queries whose straight line is
    blocked: mean, and how many queries had a rate (``selection="shortest"`` measures it)."""
    m = r.mask("blocked") & r.mask("random")
    rates = np.array([row["rate"] for row, k in zip(r.rows, m) if k], float)
    rates = rates[~np.isnan(rates)]
    return {"mean": float(rates.mean()) if rates.size else float("nan"), "n": int(rates.size)}


@variant_metric("length_difference")
def _length_difference(r: Rows):
    ref = r.queries["length"][: r.n]
    return stats([row["length"] - ref[i] for i, row in enumerate(r.rows) if row["success"]])


@variant_metric("times")
def _times(r: Rows):
    return {k: stats([row["times"].get(k, 0.0) for row in r.rows]) for k in ("inference", "collision", "total")}


def variant_metrics(rows, queries) -> dict:
    """Every registered variant metric of ``rows`` (one dict per query) on ``queries``."""
    r = Rows(list(rows), queries)
    return {name: fn(r) for name, fn in VARIANT_METRICS.items()}


def subset(queries: dict, idx) -> dict:
    """The queries ``idx`` (indices into every per-query column); the scenes stay whole."""
    idx = np.asarray(idx, int)
    out = {}
    for key, value in queries.items():
        if key == "scenes":
            out[key] = value
        elif isinstance(value, np.ndarray):
            out[key] = value[idx]
        else:
            out[key] = [value[i] for i in idx]
    return out


def family_indices(queries: dict, n: int) -> dict:
    """family -> indices of the first ``n`` queries in scenes of that family (families in the
    order of :data:`nicol_drake.scene.SCENE_FAMILIES`; datasets without families are tabletop)."""

    fam = np.asarray(queries.get("family", ["tabletop"] * n))[:n]
    if len(fam) < n:
        fam = np.array(["tabletop"] * n)
    names = [f for f in SCENE_FAMILIES if (fam == f).any()] + sorted(set(fam) - set(SCENE_FAMILIES))
    return {f: np.flatnonzero(fam == f) for f in names}


def variant_metrics_by_family(rows, queries) -> dict:
    """:func:`variant_metrics` for each scene family of the queries."""
    rows = list(rows)
    return {f: variant_metrics([rows[i] for i in idx], subset(queries, idx))
            for f, idx in family_indices(queries, len(rows)).items()}


def _median(x) -> float | None:
    return float(np.median(x)) if len(x) else None


def shootout_metrics_by_family(shoot_rows: dict, queries: dict, checkpoint: str | None) -> dict:
    """:func:`shootout_metrics` for each scene family of the queries."""
    n = len(next(iter(shoot_rows.values()), []))
    blocked = np.asarray(queries["blocked"][:n], bool)
    return {f: shootout_metrics({k: [v[i] for i in idx] for k, v in shoot_rows.items()}, blocked[idx], checkpoint)
            for f, idx in family_indices(queries, n).items()}


def shootout_metrics(shoot_rows: dict, blocked, checkpoint: str | None) -> dict:
    """Per planner: success, time (all queries and the blocked ones), path length relative to the
    shortest plan any planner found; for the hybrids, how their plans were made and the issue's
    two targets (median time / RRTConnect's, median per-query length / AORRTC's)."""

    blocked = np.asarray(blocked, bool)
    names = list(shoot_rows)
    lengths = np.array([[r["length"] if r["success"] else np.inf for r in shoot_rows[k]] for k in names])
    times = np.array([[r["times"]["total"] for r in shoot_rows[k]] for k in names])
    best = lengths.min(axis=0)
    out = {}
    for k, name in enumerate(names):
        rows = shoot_rows[name]
        ok = np.isfinite(lengths[k])
        ratio = lengths[k][ok] / np.maximum(best[ok], 1e-9)
        entry = {
            "checkpoint": checkpoint if name.startswith(("diffusion", "hybrid")) else None,
            "success": float(ok.mean()) if len(ok) else None, "n": len(rows), "n_blocked": int(blocked.sum()),
            "success_blocked": float(ok[blocked].mean()) if blocked.any() else None,
            "time_median": _median(times[k]), "time_p90": float(np.percentile(times[k], 90)) if len(rows) else None,
            "time_median_blocked": _median(times[k][blocked]),
            "length_ratio_median": _median(ratio),
            "length_ratio_median_blocked": _median(ratio[blocked[ok]]),
            "length_median": _median(lengths[k][ok]),
            "queries": [{"status": r["status"], "success": bool(r["success"]), "planner": r["planner"],
                         "length": float(r["length"]), "time": float(r["times"]["total"])} for r in rows],
        }
        if name.startswith("hybrid"):
            made_by = [r["planner"] for r in rows if r["success"]]
            entry["made_by"] = {p: made_by.count(p) for p in sorted(set(made_by))}
            entry["numeric_fallbacks"] = sum(p in PLANNERS for p in made_by)
            for ref, key in (("rrtconnect", "time"), ("aorrtc", "length")):
                if ref not in shoot_rows:
                    continue
                j = names.index(ref)
                if key == "time":
                    entry["time_median_vs_rrtconnect"] = float(np.median(times[k]) / np.median(times[j]))
                    if blocked.any():
                        entry["time_median_blocked_vs_rrtconnect"] = (
                            entry["time_median_blocked"] / float(np.median(times[j][blocked])))
                else:
                    both = ok & np.isfinite(lengths[j])
                    rel = lengths[k] / np.maximum(lengths[j], 1e-9)
                    entry["length_median_vs_aorrtc"] = _median(rel[both])
                    entry["length_median_vs_aorrtc_blocked"] = _median(rel[both & blocked])
        out[name] = entry
    return out
