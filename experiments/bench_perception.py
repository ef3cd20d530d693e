"""Planning from NICOL's head camera against planning on the true cuboids, with the ground truth.

For seeded scenes of the four families and seeded blocked side-grasp queries in them, the hybrid
planner plans each query three ways, side by side: on the true cuboids; from the head camera's
depth image (rendered with the arm at the query's start, ``perceive_depth``) with ``unknown:
occupied`` (the defaults: NICOL's own shadow counts as unseen too); the same with a frame taken
earlier with the arm at ``robot.LOOK`` fused in (``look``); with ``self_shadow: free``; and with
``unknown: free``; ``--cameras`` adds external cameras to the head. Every returned plan is re-checked against the true
cuboids by Drake alone (``tier="drake"``) every 0.0005 rad, and its TOPPRA-timed trajectory
every 1 ms. Per family it prints success, median time (perception included for the camera
rows) and the plans that touch a true cuboid; and the camera frame's costs (render, frame to
obstacles).

Resumable: each query's row is appended to ``--out`` (JSON lines) as it finishes (the last line
of a query counts); a rerun plans only what is missing and prints the table over all of them.

    python experiments/bench_perception.py --scenes 63 --queries 4 --out runs/perception.jsonl
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(__file__))

import numpy as np  # noqa: E402
from common import md_table, pin_threads, quiet_drake  # noqa: E402

#: cuboids: the truth; occupied: the defaults (unseen space and NICOL's own shadow are obstacle);
#: shadow_free: unseen space is obstacle, what NICOL's body hides is free; free: only what is seen;
#: look: the defaults, with a frame taken earlier with the arm at robot.LOOK fused in.
ALL_MODES = MODES = ("cuboids", "occupied", "look", "shadow_free", "free")
SETTINGS = {"occupied": {}, "look": {}, "shadow_free": {"self_shadow": "free"}, "free": {"unknown": "free"}}


def queries_of(scenes: int, per_scene: int, seed: int, first: int = 0):
    from nicol_drake.collision import CollisionChecker, home_is_free
    from nicol_drake.queries import QuerySampler
    from nicol_drake.scene import SCENE_FAMILIES, SceneSamplingConfig, sample_family_scene

    sampler = QuerySampler(CollisionChecker(threads=1))
    for s in range(first, scenes):
        for k, family in enumerate(SCENE_FAMILIES):
            key = seed + 100_000 * k + s
            drawn = sample_family_scene(np.random.default_rng(key),
                                        dataclasses.replace(SceneSamplingConfig(), family=family),
                                        is_valid=home_is_free)
            sampler.set_scene(drawn)
            qs = sampler.sample(np.random.default_rng(key + 1), per_scene, blocked_fraction=1.0)
            yield [(f"{family}-{s}-{j}", family, drawn.scene, q) for j, q in enumerate(qs)]


def ground_truth(truth, keypoints, timed_q, step: float) -> dict:
    from nicol_drake.collision.paths import interpolate_path

    path_ok = bool(truth.check_configs(interpolate_path(np.asarray(keypoints, float), step)).all())
    timed_ok = None if timed_q is None else bool(truth.check_configs(np.asarray(timed_q, float)).all())
    return {"path_touches": not path_ok, "timed_touches": None if timed_ok is None else not timed_ok}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=5, help="seeded scenes per family")
    ap.add_argument("--first-scene", type=int, default=0, help="start at this scene (a second process on the "
                                                               "same --out takes a later range)")
    ap.add_argument("--queries", type=int, default=2, help="blocked side-grasp queries per scene")
    ap.add_argument("--out", default="runs/perception.jsonl", help="JSON lines, one per query (resumable)")
    ap.add_argument("--truth-step", type=float, default=0.0005, help="ground-truth path step (rad)")
    ap.add_argument("--truth-dt", type=float, default=0.001, help="ground-truth trajectory step (s)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--voxel", type=float, default=None, help="PerceptionSettings.voxel (default its default)")
    ap.add_argument("--perception", default="{}", help="JSON of further PerceptionSettings fields, for every mode")
    ap.add_argument("--report", action="store_true", help="print the table of --out and stop")
    ap.add_argument("--modes", default=",".join(ALL_MODES), help="comma-separated, of " + ", ".join(ALL_MODES))
    ap.add_argument("--cameras", default="head", help="'head', or a JSON list of cameras: \"head\" or "
                                                      "{\"name\", \"eye\": [x, y, z], \"target\": [x, y, z]} each")
    args = ap.parse_args(argv)
    global MODES
    MODES = tuple(m for m in ALL_MODES if m in args.modes.split(","))
    pin_threads(1)
    quiet_drake()
    done = {}
    def read():
        if os.path.exists(args.out):
            with open(args.out) as f:
                for line in f:
                    if line.strip():
                        row = json.loads(line)
                        done[row["id"]] = row

    read()
    if not args.report:
        run(args, done)
        read()  # with the rows of any other process on the same file
    report(list(done.values()))
    return 0


def run(args, done: dict) -> None:
    import torch

    from nicol_drake.collision import CollisionChecker
    from nicol_drake.perception import PerceptionSettings
    from nicol_drake.planning import PlannerSpec, make_planner
    from nicol_drake.robot import LOOK
    from nicol_drake.scene import Scene
    from nicol_drake.systems.camera import DepthRenderer, perceive_scene
    from nicol_drake.timing import time_parameterize

    checker = CollisionChecker(threads=1)
    timing_checker = CollisionChecker(threads=1)
    truth = CollisionChecker(threads=1, tier="drake")
    planner = make_planner(PlannerSpec.from_dict({"name": "hybrid"}), checker)
    from nicol_drake.perception import HEAD_CAMERA, DepthCamera

    cams = []
    for c in (["head"] if args.cameras == "head" else json.loads(args.cameras)):
        cams.append(HEAD_CAMERA if c == "head" else DepthCamera.looking_at(c["name"], c["eye"], c["target"]))
    cams = tuple(cams)
    extra = {**({} if args.voxel is None else {"voxel": args.voxel}), **json.loads(args.perception)}
    settings = {m: PerceptionSettings(**SETTINGS[m], **extra) for m in SETTINGS if m in MODES}
    os.makedirs(os.path.dirname(args.out) or ".", exist_ok=True)
    for batch in queries_of(args.scenes, args.queries, args.seed, args.first_scene):
        todo = [b for b in batch if b[0] not in done or any(f"{m}_status" not in done[b[0]] for m in MODES)]
        if not todo:
            continue
        scene = batch[0][2]
        truth.set_scene(scene)
        t = time.perf_counter()
        DepthRenderer(Scene(scene.cuboids), cams)  # (the renderer's build, timed on its own)
        build_s = time.perf_counter() - t
        for qid, family, scene, q in todo:
            row = dict(done.get(qid, {"id": qid, "family": family, "build_s": build_s}))
            for mode in [m for m in MODES if f"{m}_status" not in row]:
                t = time.perf_counter()
                if mode == "cuboids":
                    planned_in, seen = scene, None
                else:
                    t1 = time.perf_counter()
                    seen = perceive_scene(scene, q.q_start, settings[mode], cameras=cams,
                                          earlier=(LOOK,) if mode == "look" else (), focus=(q.q_start, q.q_goal))
                    row[f"{mode}_frame_s"] = time.perf_counter() - t1  # render + frame to obstacles
                    if mode == "free":
                        row["frame_s"] = row[f"{mode}_frame_s"]
                    row[f"{mode}_perceive_s"] = seen.seconds
                    row[f"{mode}_points"] = seen.num_points
                    planned_in = Scene(points=seen.sets)
                checker.set_scene(planned_in)
                timing_checker.set_scene(planned_in)
                torch.manual_seed(0)
                r = planner.plan(q.q_start, q.q_goal)
                row[f"{mode}_s"] = time.perf_counter() - t
                row[f"{mode}_status"] = r.status
                if r.status == "success":
                    timed = time_parameterize(np.asarray(r.keypoints), checker=timing_checker,
                                              floors=r.segment_floors())
                    qs = None
                    if timed.status == "success":
                        ts = np.arange(0.0, timed.duration, args.truth_dt)
                        qs = np.array([timed.trajectory.value(float(x)).ravel() for x in ts])
                    row[f"{mode}_timed"] = timed.status
                    row.update({f"{mode}_{k}": v for k, v in ground_truth(truth, r.keypoints, qs,
                                                                          args.truth_step).items()})
            done[qid] = row
            with open(args.out, "a") as f:
                f.write(json.dumps(row) + "\n")
                f.flush()
                os.fsync(f.fileno())
        print(f"{len(done)} queries done", file=sys.stderr, flush=True)


def report(rows: list[dict]) -> None:
    rows = [r for r in rows if all(f"{m}_status" in r for m in MODES)]
    if not rows:
        print("no queries yet")
        return
    fams = sorted({r["family"] for r in rows}) + ["all"]
    table = []
    for family in fams:
        sel = [r for r in rows if family in ("all", r["family"])]
        line = [family, len(sel)]
        for mode in MODES:
            ok = [r[f"{mode}_status"] == "success" for r in sel]
            line.append(f"{100 * np.mean(ok):.1f}%")
        for mode in MODES:
            line.append(f"{np.median([r[f'{mode}_s'] for r in sel]):.3f}")
        for mode in MODES:
            touch = sum(bool(r.get(f"{mode}_path_touches")) or bool(r.get(f"{mode}_timed_touches")) for r in sel)
            line.append(touch)
        table.append(line)
    names = [m.replace("_", " ") for m in MODES]
    head = ["family", "queries"] + [f"success: {n}" if i == 0 else n for i, n in enumerate(names)] \
        + [f"median s: {n}" if i == 0 else n for i, n in enumerate(names)] \
        + [f"touch a true cuboid: {n}" if i == 0 else n for i, n in enumerate(names)]
    print(md_table(head, table, "lr" + "r" * (3 * len(MODES))))
    for mode in MODES[1:]:
        st = {}
        for r in rows:
            if r[f"{mode}_status"] != "success":
                st[r[f"{mode}_status"]] = st.get(r[f"{mode}_status"], 0) + 1
        print(f"camera ({mode}) failures: " + (", ".join(f"{k} {v}" for k, v in sorted(st.items())) or "none"))
    for mode in MODES[1:]:
        both = [r for r in rows if r["cuboids_status"] == "success" and r[f"{mode}_status"] == "success"]
        if both:
            render = [r.get(f"{mode}_frame_s", r.get("frame_s", 0.0))
                      - (r[f"{mode}_perceive_s"] if f"{mode}_frame_s" in r else r.get("free_perceive_s", 0.0))
                      for r in both]
            total = np.median([r[f"{mode}_s"] / r["cuboids_s"] for r in both])
            planning = np.median([(r[f"{mode}_s"] - g - r[f"{mode}_perceive_s"]) / r["cuboids_s"]
                                  for r, g in zip(both, render)])
            print(f"camera ({mode}) over cuboids, paired median over the {len(both)} queries both solved: "
                  f"{total:.2f}x with the camera frame (render and obstacles), {planning:.2f}x planning alone")
    if "free" in MODES and "occupied" in MODES:
        occluded = sum(r["occupied_status"] == "goal_invalid" and r["free_status"] != "goal_invalid" for r in rows)
        inflated = sum(r["free_status"] == "goal_invalid" and r["cuboids_status"] != "goal_invalid" for r in rows)
        print(f"goals the camera makes unreachable: {occluded} in unseen space (valid with unknown: free), {inflated} "
              f"within the seen voxels' balls (invalid even with unknown: free, valid among the true cuboids)")
    for mode in MODES[1:]:
        frame = [r.get(f"{mode}_frame_s", r.get("frame_s") if mode == "free" else None) for r in rows]
        frame = [f for f in frame if f is not None]
        print(f"camera ({mode}): frame (render + obstacles) median {1e3 * np.median(frame):.1f} ms; to obstacles "
              f"median {1e3 * np.median([r[f'{mode}_perceive_s'] for r in rows]):.1f} ms; balls median "
              f"{int(np.median([r[f'{mode}_points'] for r in rows])):,}" if frame else
              f"camera ({mode}): to obstacles median {1e3 * np.median([r[f'{mode}_perceive_s'] for r in rows]):.1f} "
              f"ms; balls median {int(np.median([r[f'{mode}_points'] for r in rows])):,}")
    print("ground truth: each returned plan's path every 0.0005 rad and its timed trajectory every 1 ms, "
          "against the true cuboids, by Drake alone")


if __name__ == "__main__":
    sys.exit(main())
