"""Figures of the sphere model (``models/nicol/spheres.json``) for ``models/README.md``: spheres
per body, the volume of their union over the primitives' volume (Monte Carlo), and the fraction
of uniformly random configurations (no obstacles) that the sphere tier proves free, against
Drake's free fraction. Run: ``python tools/report_spheres.py [--n 20000]``."""

from __future__ import annotations

import argparse
import json

import numpy as np

from nicol_drake.collision import CollisionChecker
from nicol_drake.collision.spheres import FREE, SphereModel
from nicol_drake.resources import models_dir
from nicol_drake.robot import ARM_LOWER, ARM_UPPER


def _inside_primitive(part, pts) -> np.ndarray:
    X = np.asarray(part["X_BG"])
    local = (pts - X[:3, 3]) @ X[:3, :3]
    if part["type"] == "box":
        return np.all(np.abs(local) <= np.asarray(part["half"]), axis=1)
    if part["type"] == "cylinder":
        return (np.hypot(local[:, 0], local[:, 1]) <= part["radius"]) & (np.abs(local[:, 2]) <= part["half_length"])
    return np.linalg.norm(local, axis=1) <= part["radius"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=20000)
    ap.add_argument("--samples", type=int, default=400_000)
    args = ap.parse_args()
    data = json.loads((models_dir() / "nicol" / "spheres.json").read_text())
    model = SphereModel.load()
    rng = np.random.default_rng(0)
    print(f"excess {data['excess']} m; {len(model.outer_radius)} outer spheres, {len(model.inner_radius)} inner")
    print("| body | primitives | outer spheres | inner spheres | union of outer spheres / primitives (volume) |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for k, body in enumerate(model.bodies):
        parts = [p for p in data["moving_primitives"] if p["body"] == body]
        sel = model.outer_body == k
        c, r = model.outer_center[sel], model.outer_radius[sel]
        lo, hi = (c - r[:, None]).min(0), (c + r[:, None]).max(0)
        pts = rng.uniform(lo, hi, size=(args.samples, 3))
        box = float(np.prod(hi - lo))
        in_spheres = np.zeros(len(pts), bool)
        for ci, ri in zip(c, r):
            in_spheres |= np.sum((pts - ci) ** 2, axis=1) <= ri * ri
        in_prims = np.zeros(len(pts), bool)
        for p in parts:
            in_prims |= _inside_primitive(p, pts)
        print(f"| {body} | {len(parts)} | {int(sel.sum())} | {int((model.inner_body == k).sum())} | "
              f"{in_spheres.sum() * box / max(in_prims.sum() * box, 1e-12):.2f} |")
    checker = CollisionChecker()
    Q = rng.uniform(ARM_LOWER, ARM_UPPER, size=(args.n, 8))
    verdict = checker.spheres.classify(Q)
    drake = np.asarray(checker.drake_checker.CheckConfigsCollisionFree(list(Q)), bool)
    sphere_free = verdict == FREE
    print(f"random configurations (no obstacles, {args.n}, seed 0): Drake free {drake.mean():.2%}, sphere tier "
          f"proves free {sphere_free.mean():.2%} ({sphere_free.sum() / max(drake.sum(), 1):.1%} of Drake's); "
          f"sphere-free but Drake-colliding: {int(np.sum(sphere_free & ~drake))}")


if __name__ == "__main__":
    main()
