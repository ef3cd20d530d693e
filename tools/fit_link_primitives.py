"""Fit collision primitives to the OpenManipulator-P link meshes and report their coverage.

For each of ``r_link1``..``r_link6`` the mesh (read from ``../shared``, never copied into the
project) is cut into slabs along one link-frame axis; each slab gets the smallest axis-aligned
box or axis-aligned cylinder that holds all of its surface points plus a small pad. The axis and
the cut positions are chosen by dynamic programming to minimise the summed volume, and the
number of slabs is the smallest whose volume is within ``--slack`` of the best with up to
``--max-pieces``. Only the resulting sizes and positions (rounded to 0.1 mm) are written, to
``models/nicol/link_primitives.json``; ``tools/make_nicol_urdf.py`` turns them into the URDF.

``--report`` measures an existing file instead: the fraction of fresh surface samples of each
mesh that lie inside the primitives (the model must cover >= 99%).
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
MESH_DIR = ROOT.parent / "shared" / "reference" / "open_manipulator_p" / "meshes"
OUT = ROOT / "models" / "nicol" / "link_primitives.json"


def load_mesh(i: int):
    import trimesh

    mesh = trimesh.load(MESH_DIR / f"link{i}.stl")
    mesh.apply_scale(0.001)  # the meshes are in millimetres
    return mesh


def surface_points(mesh, n: int, seed: int) -> np.ndarray:
    import trimesh

    pts, _ = trimesh.sample.sample_surface(mesh, n, seed=seed)
    return np.asarray(pts)


# Axis of the joint that turns each link about its own frame origin. Near that axis a link is a
# rounded hub; a box there sweeps its corners into the parent link, so a cylinder on the joint
# axis is preferred for a slab (chosen while its volume is within HUB_PREFERENCE of a box's).
HUB_AXIS = {3: 1, 4: 1, 5: 0, 6: 1}
HUB_PREFERENCE = 1.8


def smallest_primitive(pts: np.ndarray, pad: float, hub_axis: int | None = None) -> dict:
    lo, hi = pts.min(0) - pad, pts.max(0) + pad
    center = (lo + hi) / 2
    best = {"type": "box", "center": center, "size": hi - lo, "volume": float(np.prod(hi - lo))}
    if hub_axis is not None:
        others = [k for k in range(3) if k != hub_axis]
        radius = float(np.sqrt((pts[:, others] ** 2).sum(1)).max()) + pad
        length = float(hi[hub_axis] - lo[hub_axis])
        volume = np.pi * radius**2 * length
        if volume < HUB_PREFERENCE * best["volume"]:
            hub_center = np.zeros(3)
            hub_center[hub_axis] = center[hub_axis]
            # scored as a box of equal cost so that the DP keeps choosing it
            best = {"type": "cylinder", "center": hub_center, "axis": "xyz"[hub_axis], "radius": radius,
                    "length": length, "volume": volume / HUB_PREFERENCE}
    for axis in range(3):
        others = [k for k in range(3) if k != axis]
        radius = float(np.sqrt(((pts[:, others] - center[others]) ** 2).sum(1)).max()) + pad
        length = float(hi[axis] - lo[axis])
        volume = np.pi * radius**2 * length
        if volume < best["volume"]:
            best = {"type": "cylinder", "center": center, "axis": "xyz"[axis],
                    "radius": radius, "length": length, "volume": volume}
    return best


def split_at_gaps(pts: np.ndarray, min_gap: float = 0.005) -> list[np.ndarray]:
    """Split a slab's points where their projection on some axis has an empty gap >= ``min_gap``
    (a fork's two arms, say); the axis with the smallest total bounding volume wins."""
    best, best_vol = [pts], float(np.prod(np.ptp(pts, axis=0)))
    for axis in range(3):
        order = np.sort(pts[:, axis])
        cuts = np.flatnonzero(np.diff(order) >= min_gap)
        if not cuts.size:
            continue
        bounds = np.concatenate([[-np.inf], (order[cuts] + order[cuts + 1]) / 2, [np.inf]])
        parts = [pts[(pts[:, axis] > a) & (pts[:, axis] <= b)] for a, b in zip(bounds[:-1], bounds[1:])]
        vol = sum(float(np.prod(np.ptp(p, axis=0))) for p in parts)
        if vol < best_vol:
            best, best_vol = parts, vol
    return best


def slab_primitives(pts: np.ndarray, pad: float, hub_axis: int | None) -> list[dict] | None:
    """The primitives of one slab: one per gap-separated part; ``volume`` summed on the first."""
    if not len(pts):
        return None
    prims = [smallest_primitive(p, pad, hub_axis) for p in split_at_gaps(pts)]
    return prims


def fit_link(pts: np.ndarray, max_pieces: int, bins: int, pad: float, slack: float,
             hub_axis: int | None = None) -> list[dict]:
    candidates = []  # (volume, pieces)
    for axis in range(3):
        edges = np.linspace(pts[:, axis].min(), pts[:, axis].max(), bins + 1)
        b = np.clip(np.searchsorted(edges, pts[:, axis], side="right") - 1, 0, bins - 1)
        cost = {}
        for i in range(bins):
            for j in range(i + 1, bins + 1):
                sel = (b >= i) & (b < j)
                cost[i, j] = slab_primitives(pts[sel], pad, hub_axis)
        vol = lambda c: 0.0 if c is None else sum(p["volume"] for p in c)  # noqa: E731
        best = np.full((max_pieces + 1, bins + 1), np.inf)
        back = {}
        best[0, 0] = 0.0
        for k in range(1, max_pieces + 1):
            for j in range(1, bins + 1):
                for i in range(j):
                    v = best[k - 1, i] + vol(cost[i, j])
                    if v < best[k, j]:
                        best[k, j], back[k, j] = v, i
            pieces, j = [], bins
            for kk in range(k, 0, -1):
                i = back[kk, j]
                if cost[i, j] is not None:
                    pieces.extend(cost[i, j][::-1])
                j = i
            candidates.append((best[k, bins], len(pieces), pieces[::-1]))
    overall = min(c[0] for c in candidates)
    ok = [c for c in candidates if c[0] <= overall * (1 + slack)]
    return min(ok, key=lambda c: (c[1], c[0]))[2]


def inside(prims: list[dict], pts: np.ndarray, tol: float = 1e-6) -> np.ndarray:
    mask = np.zeros(len(pts), bool)
    for p in prims:
        c = np.asarray(p["center"])
        if p["type"] == "box":
            half = np.asarray(p["size"]) / 2
            mask |= np.all(np.abs(pts - c) <= half + tol, axis=1)
        else:
            axis = "xyz".index(p["axis"])
            others = [k for k in range(3) if k != axis]
            radial = np.sqrt(((pts[:, others] - c[others]) ** 2).sum(1))
            mask |= (radial <= p["radius"] + tol) & (np.abs(pts[:, axis] - c[axis]) <= p["length"] / 2 + tol)
    return mask


def rounded(p: dict) -> dict:
    r = lambda v: [round(float(x), 4) for x in v]  # noqa: E731
    out = {"type": p["type"], "center": r(p["center"])}
    if p["type"] == "box":
        out["size"] = r(np.ceil(np.asarray(p["size"]) * 1e4) / 1e4)
    else:
        out.update(axis=p["axis"], radius=float(np.ceil(p["radius"] * 1e4) / 1e4),
                   length=float(np.ceil(p["length"] * 1e4) / 1e4))
    return out


def report(prims_by_link: dict) -> None:
    print(f"{'link':8s} {'pieces':>6s} {'coverage':>9s} {'volume/hull':>12s}")
    for i in range(1, 7):
        mesh = load_mesh(i)
        prims = prims_by_link[f"link{i}"]
        pts = surface_points(mesh, 200_000, seed=1234)
        cover = inside(prims, pts).mean()
        vol = sum(np.prod(p["size"]) if p["type"] == "box" else np.pi * p["radius"] ** 2 * p["length"]
                  for p in prims)
        print(f"link{i:<4d} {len(prims):6d} {100 * cover:8.2f}% {vol / mesh.convex_hull.volume:12.2f}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--report", action="store_true", help="only measure the existing primitives")
    ap.add_argument("--max-pieces", type=int, default=4)
    ap.add_argument("--bins", type=int, default=40)
    ap.add_argument("--pad", type=float, default=0.001, help="m added around each slab's points")
    ap.add_argument("--slack", type=float, default=0.05)
    args = ap.parse_args()
    if not args.report:
        fitted = {}
        for i in range(1, 7):
            mesh = load_mesh(i)
            pts = np.vstack([mesh.vertices, surface_points(mesh, 60_000, seed=i)])
            fitted[f"link{i}"] = [rounded(p) for p in fit_link(pts, args.max_pieces, args.bins, args.pad, args.slack, HUB_AXIS.get(i))]
        doc = {"note": "collision primitives of the OpenManipulator-P links in NICOL's r_linkN frames (m); "
                       "written by tools/fit_link_primitives.py", "pad_m": args.pad, "links": fitted}
        tmp = OUT.with_suffix(".tmp")
        tmp.write_text(json.dumps(doc, indent=1))
        os.replace(tmp, OUT)
        print(f"wrote {OUT}")
    report(json.loads(OUT.read_text())["links"])


if __name__ == "__main__":
    main()
