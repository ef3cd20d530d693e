"""Offline evaluation on the held-out test scenes: the paper's tables for each model variant,
and the planners side by side on the same queries.

Every plan counted as a success must be certified (clearance >= the checker's floor along every
segment) and is then re-checked, independently, by Drake alone at ``recheck_step`` (0.0005 rad);
the report states how many successes were not certified or failed that check (both must be 0:
such a plan is counted as a failure).
"""

from __future__ import annotations

import json
import logging
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from .errors import ConfigError

logger = logging.getLogger(__name__)

#: The paper's Table 2 variants and the shipped/trained checkpoint each uses by default.
VARIANTS = {
    "fixed-step": "fixed_step",
    "keypoints": "keypoints_pc",
    "ablation": "keypoints",
    "keypoints-refined": "keypoints_pc_refined",
    "ablation-refined": "keypoints_refined",
}
SHOOTOUT = ("diffusion-ddpm", "diffusion-ddim", "diffusion-ddim-repair", "hybrid", "hybrid-no-direct", "rrtconnect",
            "prmstar", "aorrtc")
#: Gradient steps of the ``*-repair`` rows (see :mod:`nicol_drake.planning.repair`).
REPAIR_STEPS = 20


@dataclass(frozen=True)
class EvalConfig:
    max_queries: int = 300
    shootout_queries: int = 100
    batch_size: int = 32
    ddim_steps: int = 10
    max_rounds: int = 3
    goal_tolerance: float = 0.1
    numeric_time_budget: float = 1.0
    recheck_step: float = 0.0005
    seed: int = 0

    @classmethod
    def from_dict(cls, d: dict) -> "EvalConfig":
        from .configs import dataclass_from_dict

        return dataclass_from_dict(cls, d, "evaluation config")


def _stats(x) -> dict:
    x = np.asarray(x, float)
    if not len(x):
        return {"mean": None, "variance": None, "max": None, "min": None, "median": None, "p90": None}
    return {"mean": float(x.mean()), "variance": float(x.var()), "max": float(x.max()), "min": float(x.min()),
            "median": float(np.median(x)), "p90": float(np.percentile(x, 90))}


def select_queries(data_dir, config: EvalConfig) -> dict:
    from .data.dataset import load_plans

    plans = load_plans(data_dir, "test")
    n = len(plans["start"])
    if n == 0:
        raise ConfigError(f"{data_dir}: the test split has no plans")
    rng = np.random.default_rng(config.seed)
    sample = rng.permutation(n)[: config.max_queries]
    # every hard test plan is added (they are rare), but "all" rates use the random sample only
    hard = np.flatnonzero(plans["num_keypoints"] >= 5)
    idx = np.concatenate([np.sort(sample), np.setdiff1d(hard, sample)])
    q = {k: plans[k][idx] if isinstance(plans[k], np.ndarray) else [plans[k][i] for i in idx]
         for k in ("scene_index", "start", "goal", "blocked", "num_keypoints", "length", "path")}
    q["scenes"] = plans["scenes"]
    q["direct"] = np.array([len(p) == 2 for p in q["path"]])
    q["hard"] = q["num_keypoints"] >= 5
    q["random"] = np.arange(len(idx)) < len(sample)
    return q


class _Recheck:
    """An independent check of every success: it must be certified, and Drake alone (no sphere
    tier) must find every sample of it free at ``step`` rad."""

    def __init__(self, checker, step):
        self.checker, self.step, self.failed, self.uncertified = checker, step, 0, 0

    def ok(self, res) -> bool:
        if not res.success:
            return False
        if not res.certified:
            self.uncertified += 1
            return False
        if self.checker.check_paths_sampled([res.keypoints], self.step)[0]:
            return True
        self.failed += 1
        return False


def _run(planner, checker, queries, n, recheck: _Recheck):
    rows = []
    for i in range(n):
        checker.set_scene(queries["scenes"][int(queries["scene_index"][i])])
        res = planner.plan(queries["start"][i], queries["goal"][i])
        rows.append({"success": recheck.ok(res), "status": res.status, "length": res.length,
                     "rate": res.in_batch_success_rate, "times": dict(res.times), "planner": res.planner,
                     "candidates": list(getattr(planner, "last_candidates", []) or [])})
    return rows


def variant_metrics(rows, queries) -> dict:
    n = len(rows)
    succ = np.array([r["success"] for r in rows])
    hard, blocked = queries["hard"][:n], queries["blocked"][:n]
    ref = queries["length"][:n]
    diff = np.array([r["length"] - ref[i] for i, r in enumerate(rows) if r["success"]])
    rates = np.array([r["rate"] for r in rows], float)
    hist, edges = np.histogram(rates[~np.isnan(rates)], bins=10, range=(0, 1))

    def rate(mask):
        return {"rate": float(succ[mask].mean()) if mask.any() else None, "n": int(mask.sum())}

    rnd = queries["random"][:n]
    return {
        "success_all": rate(rnd), "success_hard": rate(hard), "success_blocked": rate(blocked & rnd),
        "success_non_direct": rate(~queries["direct"][:n] & rnd),
        "in_batch_histogram": {"edges": edges.tolist(), "counts": hist.tolist()},
        "length_difference": _stats(diff),
        "times": {k: _stats([r["times"].get(k, 0.0) for r in rows]) for k in ("inference", "collision", "total")},
    }


def evaluate(data_dir, out_dir, *, variants: dict[str, str] | None = None, shootout: tuple = SHOOTOUT,
             shootout_checkpoint: str | None = None, config: EvalConfig | None = None, progress: bool = True) -> dict:
    """Run the evaluation; writes ``report.json``, ``report.md`` and PNG plots to ``out_dir``."""
    from .collision import CollisionChecker
    from .learning.checkpoint import load_checkpoint
    from .numeric_planners import NumericPlanner, PlannerSettings
    from .planning.diffusion import DiffusionPlanner, DiffusionSettings
    from .planning.hybrid import HybridPlanner, NumericAdapter

    config = config or EvalConfig()
    variants = VARIANTS if variants is None else variants
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    queries = select_queries(data_dir, config)
    n = len(queries["start"])
    # every edge and every returned plan is certified; successes are re-checked by Drake alone
    checker = CollisionChecker()
    recheck = _Recheck(CollisionChecker(threads=2, tier="drake"), config.recheck_step)
    ddim = DiffusionSettings(batch_size=config.batch_size, sampler="ddim", steps=config.ddim_steps,
                             max_rounds=config.max_rounds, goal_tolerance=config.goal_tolerance, seed=config.seed)
    rnd = queries["random"]
    report = {"config": asdict(config), "data": str(data_dir), "queries": int(rnd.sum()),
              "queries_hard": int(queries["hard"].sum()), "queries_blocked": int((queries["blocked"] & rnd).sum()),
              "queries_direct": int((queries["direct"] & rnd).sum()), "variants": {}, "shootout": {}}
    models = {}
    example = None
    for name, ckpt in variants.items():
        t = time.perf_counter()
        models[name] = load_checkpoint(ckpt)
        planner = DiffusionPlanner(models[name], checker, ddim)
        rows = _run(planner, checker, queries, n, recheck)
        report["variants"][name] = {"checkpoint": str(ckpt), **variant_metrics(rows, queries),
                                    "seconds": time.perf_counter() - t}
        if example is None:
            pick = next((i for i in range(n) if queries["blocked"][i] and rows[i]["candidates"]), 0)
            example = (name, pick, rows[pick]["candidates"])
        logger.info("variant %s: %s", name, report["variants"][name]["success_all"])
        if progress:
            print(f"[evaluate] {name}: success {report['variants'][name]['success_all']['rate']:.3f} "
                  f"({time.perf_counter() - t:.0f} s)", flush=True)

    m = min(config.shootout_queries, int(rnd.sum()))
    shoot_rows = {}
    if shootout and m:
        ckpt = shootout_checkpoint or next(iter(variants.values()), None)
        model = load_checkpoint(ckpt) if ckpt else None
        numeric = lambda name: NumericPlanner(checker, PlannerSettings(  # noqa: E731
            planner=name, time_budget=config.numeric_time_budget))
        for name in shootout:
            if name.startswith(("diffusion", "hybrid")):
                if model is None:
                    continue
                settings = ddim if name != "diffusion-ddpm" else DiffusionSettings(
                    **{**ddim.to_dict(), "sampler": "ddpm", "steps": DiffusionSettings().steps})
                if name.endswith("-repair"):
                    settings = DiffusionSettings(**{**settings.to_dict(), "repair_steps": REPAIR_STEPS})
                planner = DiffusionPlanner(model, checker, settings)
                if name.startswith("hybrid"):
                    planner = HybridPlanner(planner, numeric("rrtconnect"), smooth=True,
                                            direct_first=name == "hybrid")
            else:
                planner = NumericAdapter(numeric(name))
            t = time.perf_counter()
            shoot_rows[name] = _run(planner, checker, queries, m, recheck)
            if progress:
                print(f"[evaluate] shoot-out {name}: {time.perf_counter() - t:.0f} s", flush=True)
        report["shootout"] = shootout_metrics(shoot_rows, queries["blocked"][:m],
                                              str(ckpt) if model is not None else None)
    report["dense_recheck_failures"] = recheck.failed
    report["uncertified_successes"] = recheck.uncertified
    from .io import atomic_write_text

    atomic_write_text(out / "report.json", json.dumps(report, indent=1))
    atomic_write_text(out / "report.md", format_markdown(report))
    _plots(report, example, out)
    return report


def _median(x) -> float | None:
    return float(np.median(x)) if len(x) else None


def shootout_metrics(shoot_rows: dict, blocked, checkpoint: str | None) -> dict:
    """Per planner: success, time (all queries and the blocked ones), path length relative to the
    shortest plan any planner found; for the hybrids, how their plans were made and the issue's
    two targets (median time / RRTConnect's, median per-query length / AORRTC's)."""
    from .numeric_planners import PLANNERS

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
            "success": float(ok.mean()), "n": len(rows), "n_blocked": int(blocked.sum()),
            "time_median": float(np.median(times[k])), "time_p90": float(np.percentile(times[k], 90)),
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


def _fmt(v, pct=False):
    if v is None:
        return "-"
    return f"{100 * v:.2f}%" if pct else f"{v:.3f}"


def format_markdown(report: dict) -> str:
    lines = [f"Queries: {report['queries']} random test queries ({report['queries_blocked']} blocked, "
             f"{report['queries_direct']} direct) plus every hard test plan ({report['queries_hard']} hard, "
             f"more than four keypoints) for the hard column. Successes not certified: "
             f"{report.get('uncertified_successes', 0)}; failing Drake's re-check at "
             f"{report['config']['recheck_step']:g} rad: {report['dense_recheck_failures']}.", "",
             "| variant | success all | success hard | success blocked | length diff mean | var | max | min | "
             "inference mean (s) | collision mean (s) | full mean (s) |",
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for name, v in report["variants"].items():
        d, t = v["length_difference"], v["times"]
        lines.append(f"| {name} | {_fmt(v['success_all']['rate'], True)} | {_fmt(v['success_hard']['rate'], True)} "
                     f"(n={v['success_hard']['n']}) | {_fmt(v['success_blocked']['rate'], True)} | {_fmt(d['mean'])} | "
                     f"{_fmt(d['variance'])} | {_fmt(d['max'])} | {_fmt(d['min'])} | {_fmt(t['inference']['mean'])} | "
                     f"{_fmt(t['collision']['mean'])} | {_fmt(t['total']['mean'])} |")
    if report["shootout"]:
        first = next(iter(report["shootout"].values()))
        lines += ["", f"Planner shoot-out on the first {first['n']} of those queries ({first.get('n_blocked', '-')} "
                  "blocked), one after another in one process:", "",
                  "| planner | success | median time (s) | p90 time (s) | median time, blocked (s) | "
                  "median length / best | same, blocked |",
                  "| --- | ---: | ---: | ---: | ---: | ---: | ---: |"]
        for name, s in report["shootout"].items():
            lines.append(f"| {name} | {_fmt(s['success'], True)} | {_fmt(s['time_median'])} | {_fmt(s['time_p90'])} | "
                         f"{_fmt(s.get('time_median_blocked'))} | {_fmt(s['length_ratio_median'])} | "
                         f"{_fmt(s.get('length_ratio_median_blocked'))} |")
        for name, s in report["shootout"].items():
            if "made_by" in s:
                made = ", ".join(f"{k} {v}" for k, v in s["made_by"].items())
                lines.append(f"\n{name}: plans made by {made}; median time {_fmt(s.get('time_median_vs_rrtconnect'))}x "
                             f"RRTConnect's (blocked queries: {_fmt(s.get('time_median_blocked_vs_rrtconnect'))}x); "
                             f"median length {_fmt(s.get('length_median_vs_aorrtc'))}x AORRTC's on the queries both solved "
                             f"(blocked queries: {_fmt(s.get('length_median_vs_aorrtc_blocked'))}x).")
    return "\n".join(lines) + "\n"


def _plots(report: dict, example, out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(report["variants"])
    if names:
        fig, axes = plt.subplots(1, len(names), figsize=(3.2 * len(names), 2.8), squeeze=False)
        for ax, name in zip(axes[0], names):
            h = report["variants"][name]["in_batch_histogram"]
            ax.bar(np.array(h["edges"][:-1]) + 0.05, h["counts"], width=0.09)
            ax.set_title(name, fontsize=9)
            ax.set_xlabel("in-batch success rate")
        axes[0][0].set_ylabel("queries")
        fig.tight_layout()
        fig.savefig(out / "in_batch_success.png", dpi=120)
        plt.close(fig)
    if example is not None and example[2]:
        from .robot import ARM_LOWER, ARM_UPPER

        name, qi, cands = example
        fig, axes = plt.subplots(2, 4, figsize=(12, 5), sharex=True)
        for pts, rnd, ok in cands:
            norm = 2 * (pts - ARM_LOWER) / (ARM_UPPER - ARM_LOWER) - 1
            for j, ax in enumerate(axes.flat):
                ax.plot(np.arange(len(pts)), norm[:, j], color="tab:blue" if ok else "tab:red",
                        alpha=0.8 if ok else 0.3, lw=1)
        for j, ax in enumerate(axes.flat):
            ax.set_title(f"r_joint{j + 1}", fontsize=9)
            ax.set_ylim(-1.05, 1.05)
        fig.suptitle(f"{name}: one batch for test query {qi} (blue: collision-free, red: colliding)")
        fig.tight_layout()
        fig.savefig(out / "batch_joint_space.png", dpi=120)
        plt.close(fig)
