"""Smoothers side by side on the hybrid's own unsmoothed plans; prints a table.

The hybrid (its defaults, ``smooth`` off) plans the first ``--queries`` blocked test queries of a
dataset once (cached in ``--plans``, so that every run smooths the same plans); then each smoother
smooths each plan in turn (the order rotated from plan to plan, one process, one checker), and
its result is certified again as a whole (``certify_paths``; a smoother's claim is that it keeps a
certified plan certified: the column counts the failures). Lengths are joint-space lengths (rad)
against ``--reference``'s AORRTC rows (a report of ``nicol-drake evaluate`` whose shoot-out ran
AORRTC on the same query selection, e.g. ``reports/retreat_covered/shootout_g/report.json``) and
against the first smoother's.

    python experiments/bench_smoothing.py --data data/families_2400x3 --queries 211 \\
        --plans /tmp/hybrid_plans.npz --reference reports/retreat_covered/shootout_g/report.json \\
        --smoother 'default=shortcut+partial:1' --smoother 'corner=shortcut+corner:2'

A smoother is ``label=STAGE+STAGE...``: ``shortcut`` (vertex reduction), ``partial:R``
(``partial_shortcuts``, R rounds), ``corner:R[:D[:F/F/F[:G[:freeze]]]]`` (``corner_cuts``,
R rounds, at most D of Drake's steps a cut, these fractions, min_gain G, freeze).
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np
from common import blocked_test_queries, labelled, md_header, query_arguments, set_query_scene, write_json


def _smoother(text: str):
    from nicol_drake.planning.smoothing import corner_cuts, partial_shortcuts, shortcut

    label, body = labelled(text, "--smoother", "STAGE+STAGE")
    stages = []
    for part in body.split("+"):
        name, _, arg = part.partition(":")
        if name == "shortcut":
            stages.append(lambda c, kp: shortcut(c, kp))
        elif name in ("partial", "corner"):
            try:
                rounds, steps, fractions, gain, freeze = (arg.split(":") + ["", "", "", "", ""])[:5]
                rounds, steps, gain = int(rounds or 1), (int(steps) if steps else None), float(gain or 0)
                fractions = tuple(float(f) for f in fractions.split("/")) if fractions else (0.5, 0.25, 0.1)
            except ValueError:
                raise SystemExit(f"--smoother {label}: {part!r}: rounds, Drake steps and fractions must be numbers") from None
            if name == "partial":
                stages.append(lambda c, kp, r=rounds: partial_shortcuts(c, kp, rounds=r))
            else:
                stages.append(lambda c, kp, r=rounds, d=steps, f=fractions, g=gain, z=freeze == "freeze": corner_cuts(
                    c, kp, rounds=r, drake_steps=d, fractions=f, min_gain=g, freeze=z))
        else:
            raise SystemExit(f"--smoother {label}: unknown stage {name!r} (shortcut, partial:R, corner:R)")

    def run(checker, kp):
        for stage in stages:
            kp = stage(checker, kp)
        return kp

    return label, run


def _length(kp) -> float:
    return float(np.linalg.norm(np.diff(kp, axis=0), axis=1).sum())


def main(argv=None) -> None:
    ap = query_arguments(argparse.ArgumentParser(description=__doc__.splitlines()[0]), 211)
    ap.add_argument("--plans", required=True, help="the unsmoothed plans' cache (.npz; written when absent)")
    ap.add_argument("--reference", help="an evaluation report.json with AORRTC shoot-out rows on the same queries")
    ap.add_argument("--smoother", action="append", default=[], help="label=STAGE+STAGE (repeatable)")
    ap.add_argument("--json", help="write every plan's rows here")
    args = ap.parse_args(argv)
    from nicol_drake.collision import CollisionChecker
    from nicol_drake.planning.registry import PlannerSpec, make_planner

    smoothers = [_smoother(s) for s in args.smoother or ["default=shortcut+partial:1"]]
    q, blocked = blocked_test_queries(args)
    checker = CollisionChecker()
    if os.path.exists(args.plans):
        cache = np.load(args.plans, allow_pickle=False)
        idx = [int(i) for i in cache["query"]]
        plans = [cache["keypoints"][cache["offsets"][k]:cache["offsets"][k + 1]] for k in range(len(idx))]
        made = [str(m) for m in cache["planner"]]
    else:
        planner = make_planner(PlannerSpec.from_dict({"name": "hybrid", "smooth": False}), checker)
        idx, plans, made = [], [], []
        for i in blocked:
            set_query_scene(checker, q, i)
            res = planner.plan(q["start"][i], q["goal"][i])
            if res.success:
                idx.append(int(i))
                plans.append(np.asarray(res.keypoints, float))
                made.append(str(res.planner))
        offsets = np.concatenate([[0], np.cumsum([len(p) for p in plans])])
        tmp = args.plans + ".tmp.npz"
        np.savez(tmp, query=np.array(idx), keypoints=np.vstack(plans), offsets=offsets, planner=np.array(made))
        os.replace(tmp, args.plans)
    ref = {}
    if args.reference:
        shoot = json.load(open(args.reference))["shootout"]["aorrtc"]["queries"]
        ref = {i: r["length"] for i, r in enumerate(shoot) if r["success"]}
    rows = {label: [] for label, _ in smoothers}
    for n, (i, kp, m) in enumerate(zip(idx, plans, made)):
        set_query_scene(checker, q, i)
        for label, run in smoothers[n % len(smoothers):] + smoothers[: n % len(smoothers)]:
            t = time.perf_counter()
            out = run(checker, kp)
            dt = time.perf_counter() - t
            cert = checker.certify_paths([out])[0]
            rows[label].append({"query": i, "family": str(q["family"][i]), "planner": m, "time": dt,
                                "length": _length(out), "keypoints": len(out), "certified": bool(cert.certified),
                                "ends": bool(np.allclose(out[0], kp[0]) and np.allclose(out[-1], kp[-1]))})
    first = rows[smoothers[0][0]]
    print(f"{len(idx)} unsmoothed hybrid plans of {len(blocked)} blocked test queries of {args.data}; "
          f"smoothers interleaved per plan\n")
    print(md_header(["smoother", "median time (ms)", "mean (ms)", "p90 (ms)", "median length x AORRTC", "diffusion's",
                     "backup's", f"median x {smoothers[0][0]}", "certified", "ends kept"]))
    for label, rs in rows.items():
        t = 1e3 * np.array([r["time"] for r in rs])

        def vs_ref(sel):
            v = [r["length"] / ref[r["query"]] for r in rs if r["query"] in ref and sel(r)]
            return f"{np.median(v):.3f}" if v else "-"

        rel = np.median([r["length"] / f["length"] for r, f in zip(rs, first)])
        print(f"| {label} | {np.median(t):.1f} | {t.mean():.1f} | {np.percentile(t, 90):.1f} | {vs_ref(lambda r: True)} "
              f"| {vs_ref(lambda r: r['planner'] == 'diffusion')} | {vs_ref(lambda r: r['planner'] != 'diffusion')} "
              f"| {rel:.3f} | {sum(r['certified'] for r in rs)}/{len(rs)} | {sum(r['ends'] for r in rs)}/{len(rs)} |")
    if args.json:
        write_json(args.json, {"data": args.data, "smoothers": args.smoother, "rows": rows})


if __name__ == "__main__":
    main()
