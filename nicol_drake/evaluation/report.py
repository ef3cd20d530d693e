"""The evaluation report as Markdown, and its plots."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..io import atomic_path
from ..robot import ARM_LOWER, ARM_UPPER
from .config import PAPER_NAMES


def _fmt(v, pct=False):
    if v is None or v != v:  # None or NaN: not measured
        return "-"
    return f"{100 * v:.2f}%" if pct else f"{v:.3f}"


def format_markdown(report: dict) -> str:
    lines = [f"Queries: {report['queries']} random test queries ({report['queries_blocked']} blocked, "
             f"{report['queries_direct']} direct) plus every hard test plan ({report['queries_hard']} hard, "
             f"more than four keypoints) for the hard column. Successes not certified: "
             f"{report.get('uncertified_successes', 0)}; failing Drake's re-check at "
             f"{report['config']['recheck_step']:g} rad: {report['dense_recheck_failures']}.", "",
             "| variant (paper's name) | success all | success hard | success blocked | in-batch success, blocked "
             "| length diff mean | var | max | min | inference mean (s) | collision mean (s) | full mean (s) |",
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]

    for name, v in report["variants"].items():
        d, t = v["length_difference"], v["times"]
        label = f"{name} ({PAPER_NAMES[name]})" if name in PAPER_NAMES else name
        in_batch = v.get("in_batch_blocked", {}).get("mean")
        lines.append(f"| {label} | {_fmt(v['success_all']['rate'], True)} | {_fmt(v['success_hard']['rate'], True)} "
                     f"(n={v['success_hard']['n']}) | {_fmt(v['success_blocked']['rate'], True)} | "
                     f"{_fmt(in_batch, True)} | {_fmt(d['mean'])} | "
                     f"{_fmt(d['variance'])} | {_fmt(d['max'])} | {_fmt(d['min'])} | {_fmt(t['inference']['mean'])} | "
                     f"{_fmt(t['collision']['mean'])} | {_fmt(t['total']['mean'])} |")
    families = {f for v in report["variants"].values() for f in v.get("by_family", {})}
    if len(families) > 1:
        lines += ["", "Per scene family (the same queries, split by the family of their scene):", "",
                  "| variant | family | queries | success all | success blocked | success hard |",
                  "| --- | --- | ---: | ---: | ---: | ---: |"]
        for name, v in report["variants"].items():
            for fam, m in v["by_family"].items():
                lines.append(f"| {name} | {fam} | {m['success_all']['n']} | {_fmt(m['success_all']['rate'], True)} | "
                             f"{_fmt(m['success_blocked']['rate'], True)} (n={m['success_blocked']['n']}) | "
                             f"{_fmt(m['success_hard']['rate'], True)} (n={m['success_hard']['n']}) |")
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
        by_family = report.get("shootout_by_family", {})
        if len(by_family) > 1:
            lines += ["", "Shoot-out per scene family:", "",
                      "| planner | family | queries | success | success blocked | median time, blocked (s) | "
                      "median length / best, blocked |", "| --- | --- | ---: | ---: | ---: | ---: | ---: |"]
            for fam, rows in by_family.items():
                for name, s in rows.items():
                    lines.append(f"| {name} | {fam} | {s['n']} | {_fmt(s['success'], True)} | "
                                 f"{_fmt(s.get('success_blocked'), True)} (n={s['n_blocked']}) | "
                                 f"{_fmt(s.get('time_median_blocked'))} | {_fmt(s.get('length_ratio_median_blocked'))} |")
        for name, s in report["shootout"].items():
            if "made_by" in s:
                made = ", ".join(f"{k} {v}" for k, v in s["made_by"].items())
                lines.append(f"\n{name}: plans made by {made}; median time {_fmt(s.get('time_median_vs_rrtconnect'))}x "
                             f"RRTConnect's (blocked queries: {_fmt(s.get('time_median_blocked_vs_rrtconnect'))}x); "
                             f"median length {_fmt(s.get('length_median_vs_aorrtc'))}x AORRTC's on the queries both solved "
                             f"(blocked queries: {_fmt(s.get('length_median_vs_aorrtc_blocked'))}x).")
    return "\n".join(lines) + "\n"


def _save(fig, path: Path) -> None:
    with atomic_path(path, ".png") as tmp:
        fig.savefig(tmp, dpi=120)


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
        _save(fig, out / "in_batch_success.png")
        plt.close(fig)
    if example is not None and example[2]:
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
        _save(fig, out / "batch_joint_space.png")
        plt.close(fig)
