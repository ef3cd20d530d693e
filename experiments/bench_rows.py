"""Per-family success and per-query ratios from the rows ``experiments/bench_hybrid.py --json F`` wrote.

For each planner of the run: the queries it solved per scene family; with ``--against LABEL``,
the median over the queries both solved of its per-query time and plan length divided by that
planner's.

    python experiments/bench_rows.py reports/labels/bench_mixed.json --against alone
"""

from __future__ import annotations

import argparse
import json

from common import md_header, md_row, paired_median_ratio


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rows", help="the JSON file of an experiments/bench_hybrid.py run (--json)")
    ap.add_argument("--against", help="the planner label the ratios are taken against")
    args = ap.parse_args(argv)
    rows = json.load(open(args.rows))["rows"]
    if args.against is not None and args.against not in rows:
        raise SystemExit(f"--against: no planner {args.against!r} in {args.rows}; planners: {sorted(rows)}")
    families = sorted({r["family"] for rs in rows.values() for r in rs})
    ratio_cols = [f"time / {args.against}", f"length / {args.against}", "both solved"] if args.against else []
    print(md_header(["planner", *families, *ratio_cols]))
    for label, rs in rows.items():
        cells = []
        for f in families:
            ok = [r["success"] for r in rs if r["family"] == f]
            cells.append(f"{sum(ok)} / {len(ok)}")
        if args.against:
            (t, both), (length, _) = (paired_median_ratio(rs, rows[args.against], key) for key in ("time", "length"))
            cells += [f"{t:.3f}" if both else "n/a", f"{length:.3f}" if both else "n/a", str(both)]
        print(md_row([label, *cells]))


if __name__ == "__main__":
    main()
