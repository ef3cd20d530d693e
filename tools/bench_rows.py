"""Per-family success and per-query ratios from the rows ``tools/bench_hybrid.py --json F`` wrote.

For each planner of the run: the queries it solved per scene family; with ``--against LABEL``,
the median over the queries both solved of its per-query time and plan length divided by that
planner's.

    python tools/bench_rows.py reports/labels/bench_mixed.json --against alone
"""

from __future__ import annotations

import argparse
import json

import numpy as np


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rows", help="the JSON file of a tools/bench_hybrid.py run (--json)")
    ap.add_argument("--against", help="the planner label the ratios are taken against")
    args = ap.parse_args(argv)
    rows = json.load(open(args.rows))["rows"]
    if args.against is not None and args.against not in rows:
        raise SystemExit(f"--against: no planner {args.against!r} in {args.rows}; planners: {sorted(rows)}")
    families = sorted({r["family"] for rs in rows.values() for r in rs})
    ratio_cols = f" | time / {args.against} | length / {args.against} | both solved" if args.against else ""
    print("| planner | " + " | ".join(families) + ratio_cols + " |")
    print("| --- |" + " ---: |" * (len(families) + (3 if args.against else 0)))
    for label, rs in rows.items():
        cells = []
        for f in families:
            ok = [r["success"] for r in rs if r["family"] == f]
            cells.append(f"{sum(ok)} / {len(ok)}")
        if args.against:
            base = rows[args.against]
            both = [(r, b) for r, b in zip(rs, base) if r["success"] and b["success"]]
            cells += [f"{np.median([r['time'] / b['time'] for r, b in both]):.3f}" if both else "n/a",
                      f"{np.median([r['length'] / b['length'] for r, b in both]):.3f}" if both else "n/a", str(len(both))]
        print(f"| {label} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
