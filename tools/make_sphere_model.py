"""Write ``models/nicol/spheres.json``: NICOL's conservative sphere model, from the Drake model.

Everything is read from the project's own Drake model (``models/nicol/nicol.urdf`` loaded by
:class:`nicol_drake.collision.CollisionChecker`): the right arm's joints (origins, axes), every
collision primitive of the 8 moving bodies, the fixed NICOL geometry and Drake's own filtered
collision matrix. Then, per moving primitive:

* **outer spheres** (they contain the primitive, by construction): the primitive is cut into a
  grid of cells and each cell gets its circumscribed sphere (a cylinder's slabs get either one
  sphere on the axis through the slab's rim, or cells of a square grid that meet the disc). The
  grid is the one with the fewest spheres whose *excess* -- sphere radius minus half the cell's
  smallest side, how far a sphere can bulge past the primitive -- is at most ``--excess``;
* **inner spheres** (they lie inside the primitive): spheres of the primitive's smallest
  half-extent along its medial line or plane. They prove a collision: an inner sphere that
  overlaps an obstacle means the primitive does.

Fixed geometry (torso, frame bars, table plate, head, left arm, ``r_link1``) is kept exactly as
boxes, cylinders and spheres in the world frame. Run from the repository root:
``python tools/make_sphere_model.py [--excess 0.01]``; ``python tools/report_spheres.py`` prints
the figures of ``models/README.md``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math

import numpy as np

from nicol_drake.collision import CollisionChecker
from nicol_drake.io import atomic_write_text
from nicol_drake.resources import models_dir
from nicol_drake.robot import ARM_JOINT_NAMES, HOME


def _shape(shape) -> dict:
    from pydrake.geometry import Box, Cylinder, Sphere

    if isinstance(shape, Box):
        return {"type": "box", "half": [shape.width() / 2, shape.depth() / 2, shape.height() / 2]}
    if isinstance(shape, Cylinder):
        return {"type": "cylinder", "radius": shape.radius(), "half_length": shape.length() / 2}
    if isinstance(shape, Sphere):
        return {"type": "sphere", "radius": shape.radius()}
    raise ValueError(f"unsupported collision shape {type(shape).__name__}")


def extract(checker: CollisionChecker) -> dict:
    """Joints, moving primitives (body frames), fixed primitives (world frame) and the filter."""
    from pydrake.multibody.tree import BodyIndex

    plant = checker.model.plant
    inspector = checker.model.scene_graph.model_inspector()
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, HOME)
    joints, moving = [], []
    for name in ARM_JOINT_NAMES:
        joint = plant.GetJointByName(name)
        X_PF = joint.frame_on_parent().GetFixedPoseInBodyFrame().GetAsMatrix4()
        X_CM = joint.frame_on_child().GetFixedPoseInBodyFrame().GetAsMatrix4()
        if not np.allclose(X_CM, np.eye(4)):
            raise ValueError(f"{name}: the child frame is expected to be the child body's frame")
        joints.append({"name": name, "parent": joint.parent_body().name(), "child": joint.child_body().name(),
                       "X_PF": X_PF.tolist(), "axis": list(map(float, joint.revolute_axis()))})
        moving.append(joint.child_body().name())
    base = plant.GetBodyByName(joints[0]["parent"])
    X_WBase = plant.EvalBodyPoseInWorld(context, base).GetAsMatrix4()
    filtered = checker.drake_checker.GetFilteredCollisionMatrix()
    bodies = {plant.get_body(BodyIndex(i)).name(): i for i in range(plant.num_bodies())}
    parts, fixed = [], []
    for i in range(plant.num_bodies()):
        body = plant.get_body(BodyIndex(i))
        for gid in plant.GetCollisionGeometriesForBody(body):
            item = _shape(inspector.GetShape(gid))
            X_BG = inspector.GetPoseInFrame(gid).GetAsMatrix4()
            item["body"] = body.name()
            if body.name() in moving:
                item["X_BG"] = X_BG.tolist()
                parts.append(item)
            else:
                X_WB = plant.EvalBodyPoseInWorld(context, body).GetAsMatrix4()
                item["X_WG"] = (X_WB @ X_BG).tolist()
                # which moving bodies Drake checks this fixed body against
                item["checked_against"] = [m for m in moving if filtered[i, bodies[m]] == 0]
                fixed.append(item)
    self_pairs = [[a, b] for a, b in itertools.combinations(moving, 2) if filtered[bodies[a], bodies[b]] == 0]
    scene_against = [m for m in moving if filtered[bodies["world"], bodies[m]] == 0]
    return {"X_WBase": X_WBase.tolist(), "base_body": base.name(), "joints": joints, "moving_bodies": moving,
            "moving_primitives": parts, "fixed_primitives": fixed, "self_pairs": self_pairs,
            "scene_checked_against": scene_against}


# --- covering ----------------------------------------------------------------------------------
def _grid(half, counts):
    """Cell centres and the cell size of a grid of ``counts`` cells over the box ``[-half, half]``."""
    axes = [(-h + (2 * h / n) * (np.arange(n) + 0.5)) for h, n in zip(half, counts)]
    centres = np.array(list(itertools.product(*axes))).reshape(-1, len(half))
    return centres, 2 * np.asarray(half) / np.asarray(counts)


def box_outer(half, excess: float, max_cells: int = 30):
    """Circumscribed spheres of the cells of the grid with the fewest cells whose excess is within
    ``excess``; returns centres (n, 3), radii (n,)."""
    best = None
    for counts in itertools.product(range(1, max_cells + 1), repeat=3):
        cell = 2 * np.asarray(half) / np.asarray(counts)
        r = 0.5 * float(np.linalg.norm(cell))
        e = r - 0.5 * float(cell.min())
        n = int(np.prod(counts))
        key = (e > excess, n if e <= excess else e, e)
        if best is None or key < best[0]:
            best = (key, counts)
    centres, cell = _grid(half, best[1])
    return centres, np.full(len(centres), 0.5 * float(np.linalg.norm(cell)))


def cylinder_outer(radius, half_length, excess: float, max_cells: int = 12):
    """Spheres containing a z-axis cylinder: ``nz`` slabs, each covered either by one sphere on
    the axis (radius to the slab's rim) or by the circumscribed spheres of an ``m x m`` grid's
    cells that meet the disc."""
    best = None
    for nz in range(1, 4 * max_cells + 1):
        t = 2 * half_length / nz
        zs = -half_length + t * (np.arange(nz) + 0.5)
        for m in range(1, max_cells + 1):
            if m == 1:
                r = math.hypot(radius, t / 2)
                e = r - min(radius, t / 2)
                xy = np.zeros((1, 2))
                rs = np.array([r])
            else:
                c = 2 * radius / m
                g = -radius + c * (np.arange(m) + 0.5)
                xy = np.array([(x, y) for x in g for y in g
                               # the cell meets the disc: its nearest point is within the radius
                               if math.hypot(max(abs(x) - c / 2, 0), max(abs(y) - c / 2, 0)) < radius])
                r = 0.5 * math.sqrt(2 * c * c + t * t)
                e = r - 0.5 * min(c, t)
                rs = np.full(len(xy), r)
            n = len(xy) * nz
            key = (e > excess, n if e <= excess else e, e)
            if best is None or key < best[0]:
                centres = np.array([(x, y, z) for z in zs for x, y in xy])
                best = (key, centres, np.tile(rs, nz))
    return best[1], best[2]


def _medial_positions(extent: float, r: float, cap: int = 3) -> np.ndarray:
    """Centres along ``[-(extent - r), extent - r]``, at most ``2 r`` apart (at most ``cap``)."""
    span = max(extent - r, 0.0)
    n = min(cap, int(math.ceil(span / r)) + 1) if span > 0 else 1
    return np.linspace(-span, span, n) if n > 1 else np.zeros(1)


def box_inner(half):
    half = np.asarray(half, float)
    r = float(half.min())
    k = int(np.argmin(half))
    axes = [np.zeros(1) if i == k else _medial_positions(half[i], r) for i in range(3)]
    centres = np.array(list(itertools.product(*axes)))
    return centres, np.full(len(centres), r)


def cylinder_inner(radius, half_length):
    if half_length >= radius:
        zs = _medial_positions(half_length, radius)
        return np.column_stack([np.zeros_like(zs), np.zeros_like(zs), zs]), np.full(len(zs), radius)
    r = half_length
    ring = radius - r
    pts = [(0.0, 0.0)]
    if ring > 0:
        n = max(3, min(8, int(math.ceil(2 * math.pi * ring / (2 * r)))))
        pts += [(ring * math.cos(a), ring * math.sin(a)) for a in np.linspace(0, 2 * math.pi, n, endpoint=False)]
    pts = np.array(pts)
    return np.column_stack([pts, np.zeros(len(pts))]), np.full(len(pts), r)


def cover(part: dict, excess: float):
    """(outer centres, outer radii, inner centres, inner radii) of one primitive, in its body frame."""
    if part["type"] == "box":
        oc, orad = box_outer(part["half"], excess)
        ic, irad = box_inner(part["half"])
    elif part["type"] == "cylinder":
        oc, orad = cylinder_outer(part["radius"], part["half_length"], excess)
        ic, irad = cylinder_inner(part["radius"], part["half_length"])
    else:
        oc = ic = np.zeros((1, 3))
        orad = irad = np.array([part["radius"]])
    X = np.asarray(part["X_BG"])
    to_body = lambda c: c @ X[:3, :3].T + X[:3, 3]  # noqa: E731
    # a little slack for rounding of the centres and radii written to JSON
    return to_body(oc), orad + 1e-7, to_body(ic), irad - 1e-7


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--excess", type=float, default=0.01,
                    help="largest bulge (m) of an outer sphere past its primitive (default 0.01)")
    ap.add_argument("--out", default=str(models_dir() / "nicol" / "spheres.json"))
    args = ap.parse_args()
    data = extract(CollisionChecker(threads=1))
    outer, inner = [], []
    for index, part in enumerate(data["moving_primitives"]):
        oc, orad, ic, irad = cover(part, args.excess)
        outer += [{"body": part["body"], "primitive": index, "center": c.round(7).tolist(), "radius": round(float(r), 7)}
                  for c, r in zip(oc, orad)]
        inner += [{"body": part["body"], "primitive": index, "center": c.round(7).tolist(), "radius": round(float(r), 7)}
                  for c, r in zip(ic, irad)]
    data.update(note="NICOL's conservative sphere model (m, body frames); written by tools/make_sphere_model.py",
                excess=args.excess, outer_spheres=outer, inner_spheres=inner)
    atomic_write_text(args.out, json.dumps(data, indent=1) + "\n")
    print(f"{len(outer)} outer spheres, {len(inner)} inner spheres, {len(data['fixed_primitives'])} fixed "
          f"primitives, {len(data['self_pairs'])} checked moving pairs -> {args.out}")


if __name__ == "__main__":
    main()
