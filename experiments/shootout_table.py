"""The shoot-out table of the learned-planner report from an evaluation's ``report.json``.

Per planner of the shoot-out: success over all its queries, the median time on the blocked ones
and as a multiple of RRTConnect's, the mean and 90th-percentile time over all, the median length
against AORRTC's on the blocked queries both solved, success on the blocked queries of each scene
family, and (for hybrids) how many blocked queries the backup answered. The queries are the
evaluation's own selection (``EvalConfig(seed=...)``) of the dataset the report names.

    python experiments/shootout_table.py reports/smoothing/shootout/report.json

``--compare A B`` adds, for two rows: the queries A solves and B does not (with A's times), the
queries neither solves (both times), and the median of A's per-query time over B's on the queries
both solve.
"""

from __future__ import annotations

import argparse
import json

import numpy as np
from common import eval_queries, md_header

from nicol_drake.scene import SCENE_FAMILIES as FAMILIES


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("report", help="an evaluation's report.json (with a shoot-out of rrtconnect and aorrtc)")
    ap.add_argument("--seed", type=int, default=0, help="the evaluation's query seed")
    ap.add_argument("--compare", nargs=2, metavar=("A", "B"), help="two shoot-out rows compared query by query")
    args = ap.parse_args(argv)

    report = json.load(open(args.report))
    shoot = report.get("shootout") or {}
    if "rrtconnect" not in shoot or "aorrtc" not in shoot:
        raise SystemExit(f"{args.report}: its shoot-out has no rrtconnect and aorrtc rows")
    q = eval_queries(report["data"], seed=args.seed)
    n = len(shoot["rrtconnect"]["queries"])
    blocked = np.asarray(q["blocked"][:n], bool)
    family = np.asarray(q["family"][:n])
    base = np.array([r["time"] for r in shoot["rrtconnect"]["queries"]])
    best = shoot["aorrtc"]["queries"]
    print(f"{n} queries ({int(blocked.sum())} blocked) of {report['data']}\n")
    print(md_header(["planner", "success", "median time, blocked (s)", "x RRTConnect, blocked", "mean time, all (s)",
                     "p90, all (s)", "median length / AORRTC, blocked",
                     *(f"blocked: {f} ({int((blocked & (family == f)).sum())})" for f in FAMILIES), "backups, blocked"]))
    for name, entry in shoot.items():
        rows = entry["queries"]
        t = np.array([r["time"] for r in rows])
        ok = np.array([r["success"] for r in rows])
        ratio = [r["length"] / a["length"] for r, a, b in zip(rows, best, blocked) if b and r["success"] and a["success"]]
        per = " | ".join(f"{100 * ok[blocked & (family == f)].mean():.1f}%" for f in FAMILIES)
        backups = sum(1 for r, b in zip(rows, blocked) if b and r["success"] and r["planner"] not in ("diffusion", "direct"))
        print(f"| {name} | {100 * ok.mean():.1f}% | {np.median(t[blocked]):.3f} | {np.median(t[blocked]) / np.median(base[blocked]):.2f} "
              f"| {t.mean():.3f} | {np.percentile(t, 90):.3f} | {np.median(ratio):.3f} | {per} "
              f"| {backups if name.startswith('hybrid') else ''} |")
    if args.compare:
        a_name, b_name = args.compare
        missing = [x for x in args.compare if x not in shoot]
        if missing:
            raise SystemExit(f"--compare: no shoot-out row {missing[0]!r}; rows: {sorted(shoot)}")
        a, b = shoot[a_name]["queries"], shoot[b_name]["queries"]
        only = [(i, x["time"]) for i, (x, y) in enumerate(zip(a, b)) if x["success"] and not y["success"]]
        neither = [(i, x["time"], y["time"]) for i, (x, y) in enumerate(zip(a, b)) if not x["success"] and not y["success"]]
        both = [x["time"] / y["time"] for x, y in zip(a, b) if x["success"] and y["success"]]
        print(f"\n{a_name} against {b_name}: solved by {a_name} only (query: time s): "
              + (", ".join(f"{i}: {t:.2f}" for i, t in only) or "none")
              + f"; solved by neither (query: {a_name} / {b_name} s): "
              + (", ".join(f"{i}: {t:.2f} / {u:.2f}" for i, t, u in neither) or "none")
              + f"; per-query time {a_name} / {b_name}, median over the {len(both)} both solve: "
              + (f"{np.median(both):.2f}" if both else "n/a"))


if __name__ == "__main__":
    main()
