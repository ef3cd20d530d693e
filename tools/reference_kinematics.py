"""Forward kinematics of the published NICOL description, computed with numpy alone.

This is the independent reference the project's own model is tested against: it reads the
reference URDF from ``../shared/reference/nicol/NICOL.urdf`` (outside the project), composes the
joint transforms itself and never touches Drake. ``python tools/reference_kinematics.py`` writes
``tests/data/reference_fk.json`` (FK of ``r_tool0`` and ``r_laser`` at random right-arm
configurations) and prints the closed-hand finger geometry used to size the hand primitives.
"""

from __future__ import annotations

import argparse
import json
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_URDF = ROOT.parent / "shared" / "reference" / "nicol" / "NICOL.urdf"
ARM_JOINTS = [f"r_joint{i}" for i in range(1, 9)]


def rpy_matrix(rpy):
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = np.cos(r), np.sin(r), np.cos(p), np.sin(p), np.cos(y), np.sin(y)
    Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def axis_angle(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


class ReferenceTree:
    """The kinematic tree of a URDF file: joints keyed by child link."""

    def __init__(self, urdf_path: Path):
        root = ET.parse(urdf_path).getroot()
        self.joint_of_child = {}
        for j in root.findall("joint"):
            origin = j.find("origin")
            xyz = [float(v) for v in origin.get("xyz", "0 0 0").split()] if origin is not None else [0, 0, 0]
            rpy = [float(v) for v in origin.get("rpy", "0 0 0").split()] if origin is not None else [0, 0, 0]
            axis_el = j.find("axis")
            axis = [float(v) for v in axis_el.get("xyz").split()] if axis_el is not None else [1, 0, 0]
            limit = j.find("limit")
            self.joint_of_child[j.find("child").get("link")] = dict(
                name=j.get("name"), type=j.get("type"), parent=j.find("parent").get("link"),
                xyz=np.array(xyz), R=rpy_matrix(rpy), axis=np.array(axis),
                lower=float(limit.get("lower")) if limit is not None and limit.get("lower") else None,
                upper=float(limit.get("upper")) if limit is not None and limit.get("upper") else None,
            )

    def pose(self, link: str, q: dict[str, float]) -> np.ndarray:
        """X_WL as a 4x4 matrix for joint values ``q`` (missing joints are 0)."""
        X = np.eye(4)
        while link in self.joint_of_child:
            j = self.joint_of_child[link]
            T = np.eye(4)
            T[:3, :3] = j["R"]
            T[:3, 3] = j["xyz"]
            if j["type"] in ("revolute", "continuous"):
                M = np.eye(4)
                M[:3, :3] = axis_angle(j["axis"], q.get(j["name"], 0.0))
                T = T @ M
            X = T @ X
            link = j["parent"]
        return X


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--urdf", type=Path, default=DEFAULT_URDF)
    ap.add_argument("--n", type=int, default=64)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=ROOT / "tests" / "data" / "reference_fk.json")
    args = ap.parse_args()
    tree = ReferenceTree(args.urdf)
    joints = {j["name"]: j for j in tree.joint_of_child.values()}
    lower = np.array([joints[n]["lower"] for n in ARM_JOINTS])
    upper = np.array([joints[n]["upper"] for n in ARM_JOINTS])
    rng = np.random.default_rng(args.seed)
    Q = rng.uniform(lower, upper, size=(args.n, 8))
    records = []
    for q in Q:
        qd = dict(zip(ARM_JOINTS, q))
        rec = {"q": q.tolist()}
        for frame in ("r_tool0", "r_laser", "r_palm", "r_link1"):
            X = tree.pose(frame, qd)
            rec[frame] = {"p": X[:3, 3].tolist(), "R": X[:3, :3].tolist()}
        records.append(rec)
    out = {"source": "tools/reference_kinematics.py", "seed": args.seed,
           "joint_names": ARM_JOINTS, "lower": lower.tolist(), "upper": upper.tolist(),
           "samples": records}
    tmp = args.out.with_suffix(".tmp")
    tmp.write_text(json.dumps(out, indent=1))
    os.replace(tmp, args.out)
    print(f"wrote {len(records)} reference FK samples to {args.out}")

    # Closed-hand geometry: finger link origins in the r_palm frame with finger joints closed.
    closed = {j["name"]: j["upper"] for j in tree.joint_of_child.values()
              if j["name"].startswith("r_joint") and j["name"][7:8] in "TIMRL"}
    X_WP = tree.pose("r_palm", {})
    print("closed finger points in r_palm (finger joints at their upper limits):")
    for link in tree.joint_of_child:
        if link.startswith("r_") and link[2:3] in "TIMRL" and link != "r_laser":
            X = np.linalg.inv(X_WP) @ tree.pose(link, closed)
            print(f"  {link:14s} {np.round(X[:3, 3], 4)}")


if __name__ == "__main__":
    main()
