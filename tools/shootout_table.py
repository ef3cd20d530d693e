"""The shoot-out table of the learned-planner report from an evaluation's ``report.json``.

Per planner of the shoot-out: success over all its queries, the median time on the blocked ones
and as a multiple of RRTConnect's, the mean and 90th-percentile time over all, the median length
against AORRTC's on the blocked queries both solved, success on the blocked queries of each scene
family, and (for hybrids) how many blocked queries the backup answered. The queries are the
evaluation's own selection (``EvalConfig(seed=...)``) of the dataset the report names.

    python tools/shootout_table.py reports/smoothing/shootout/report.json
"""

from __future__ import annotations

import argparse
import json

import numpy as np

FAMILIES = ("tabletop", "clutter", "shelf", "bin")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("report", help="an evaluation's report.json (with a shoot-out of rrtconnect and aorrtc)")
    ap.add_argument("--seed", type=int, default=0, help="the evaluation's query seed")
    args = ap.parse_args(argv)

    from nicol_drake.evaluation.config import EvalConfig
    from nicol_drake.evaluation.queries import select_queries

    report = json.load(open(args.report))
    shoot = report.get("shootout") or {}
    if "rrtconnect" not in shoot or "aorrtc" not in shoot:
        raise SystemExit(f"{args.report}: its shoot-out has no rrtconnect and aorrtc rows")
    q = select_queries(report["data"], EvalConfig(seed=args.seed))
    n = len(shoot["rrtconnect"]["queries"])
    blocked = np.asarray(q["blocked"][:n], bool)
    family = np.asarray(q["family"][:n])
    base = np.array([r["time"] for r in shoot["rrtconnect"]["queries"]])
    best = shoot["aorrtc"]["queries"]
    print(f"{n} queries ({int(blocked.sum())} blocked) of {report['data']}\n")
    print("| planner | success | median time, blocked (s) | x RRTConnect, blocked | mean time, all (s) | p90, all (s) "
          "| median length / AORRTC, blocked | " + " | ".join(f"blocked: {f} ({int((blocked & (family == f)).sum())})"
                                                        for f in FAMILIES) + " | backups, blocked |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | " + " | ".join("---:" for _ in FAMILIES) + " | ---: |")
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


if __name__ == "__main__":
    main()
