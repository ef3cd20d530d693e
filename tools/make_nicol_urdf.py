"""Write ``models/nicol/nicol.urdf``, the project's own NICOL description.

Kinematics (joint origins, axes, limits) and inertials are NICOL's published numbers; collision
geometry is primitives: the frame, plate, torso and head boxes/cylinders NICOL's description
gives, the arm links from ``models/nicol/link_primitives.json`` (fitted to the real link meshes by
``tools/fit_link_primitives.py``), and hand-sized primitives for the RH8D forearm, wrist and closed
hand. The left arm and head are welded at documented poses. Self-collision filters: adjacent links
and NICOL's never-colliding pairs (``models/nicol/collision_pairs.json``). Run it after changing any
of these inputs; the URDF is committed.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np

from nicol_drake.scene import rpy_to_matrix

ROOT = Path(__file__).resolve().parents[1]
MODEL_DIR = ROOT / "models" / "nicol"
PI, HALF_PI = math.pi, math.pi / 2

# The left arm's welded rest pose (l_joint1..8): upper arm sideways as at home, forearm swung
# outward (+y), so every left-arm link stays at y >= 0.45 m, outside the right arm's workspace.
LEFT_REST = [-1.57, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0]

# Arm joints: name suffix -> (parent, child, xyz, rpy, axis, lower, upper, velocity, effort).
# Identical numbers for both arms; the arms differ in their mount and the limits of joint 1.
ARM_JOINTS = [
    ("joint1", "link1", "link2", (0, 0, 0.126), (0, 0, -HALF_PI), (0, 0, 1), 6.5, 1000),
    ("joint2", "link2", "link3", (0.0, 0.069, 0.033), (0, 0, 0), (0, 1, 0), 6.5, 1000),
    ("joint3", "link3", "link4", (0.03, -0.0115, 0.264), (0, 0, 0), (0, 1, 0), 6.5, 1000),
    ("joint4", "link4", "link5", (0.195, -0.0575, 0.03), (0, 0, 0), (1, 0, 0), 6.5, 1000),
    ("joint5", "link5", "link6", (0.063, 0.045, 0), (0, 0, 0), (0, 1, 0), 6.5, 1000),
    ("joint6", "link6", "forearm", (0.123, -0.045, 0), (HALF_PI, 0, HALF_PI), (0, 0, 1), 6.5, 1000),
    ("joint7", "forearm", "palm_axis", (0, 0, 0.184), (HALF_PI, 0, 0), (0, 0, 1), 10.0, 50),
    ("joint8", "palm_axis", "palm", (0, 0, 0), (0, HALF_PI, 0), (0, 0, 1), 10.0, 50),
]
RIGHT_LOWER = [0.0, -1.5, -2.25, -2.9, -HALF_PI, -PI, -PI / 4, -PI / 4]
RIGHT_UPPER = [2.5, 1.8, 1.5, 2.9, HALF_PI, PI, PI / 4, PI / 4]
LEFT_LOWER = [-2.5] + RIGHT_LOWER[1:]
LEFT_UPPER = [0.0] + RIGHT_UPPER[1:]

# Inertials: link suffix -> (mass kg, com xyz, (ixx, iyy, izz)); principal moments about the com
# with the small rotation and products of inertia of the published values dropped. The hand
# ("palm") carries the palm plus its five closed fingers (0.0456 + 0.077 kg).
INERTIALS = {
    "link1": (0.902296, (0.000001, 0, 0.06092), (0.001343, 0.001345, 0.000397)),
    "link2": (0.985121, (0, 0.000436, 0.032021), (0.001611, 0.000473, 0.001599)),
    "link3": (1.501407, (0.015706, -0.07034, 0.199125), (0.013723, 0.012824, 0.002524)),
    "link4": (1.330903, (0.120352, -0.057519, 0.029683), (0.001287, 0.004298, 0.00473)),
    "link5": (0.449696, (0.057143, -0.002069, 0), (0.000306, 0.000212, 0.00039)),
    "link6": (0.444892, (0.068686, -0.044988, -0.000034), (0.000215, 0.000443, 0.000529)),
    "forearm": (0.785975, (0, 0.002514, 0.080266), (0.001561, 0.001714, 0.000693)),
    "palm_axis": (0.048274, (0, -0.009032, 0), (0.0000093, 0.0000122, 0.000017)),
    "palm": (0.1226, (-0.01, 0.05, 0.0), (0.00012, 0.00008, 0.00012)),
}

# RH8D primitives (no published mesh): sized from the wrist and finger joint origins and erring
# on the side of covering the hand. Frames are NICOL's r_forearm / r_palm_axis / r_palm.
HAND_PRIMITIVES = {
    # forearm: 0.184 m from the joint-6 flange to the wrist axis, about 8.6 cm across.
    "forearm": [{"type": "cylinder", "center": [0, 0, 0.092], "axis": "z", "radius": 0.043, "length": 0.19}],
    # wrist: the two-axis joint block.
    "palm_axis": [{"type": "sphere", "center": [0, 0, 0], "radius": 0.032}],
    # closed hand: palm plate plus curled fingers; finger points with the finger joints at
    # their upper limits span x -0.029..0.0, y 0.02..0.083, z -0.038..0.037 (finger radius ~1 cm).
    "palm": [{"type": "box", "center": [-0.0125, 0.05, 0.0], "size": [0.065, 0.104, 0.100]}],
}

# Fixed robot geometry, from NICOL's description: link -> (parent, xyz, rpy, primitives).
FIXED_LINKS = [
    ("base_link", "world", (0, 0, 0.8), (0, 0, 0),
     [{"type": "box", "center": [-0.0225, 0, 0.5], "size": [0.045, 0.1, 1.0]}]),
    ("chest_collision_link", "base_link", (0.011, 0, 0.4), (0, 0, 0),
     [{"type": "box", "center": [0, 0, 0], "size": [0.02, 0.1, 0.14]}]),
    ("frame_link", "base_link", (0, 0, 0), (0, 0, 0), []),
    ("plate_link", "frame_link", (0, 0, 0), (0, 0, 0),
     [{"type": "box", "center": [0.5, 0, -0.01], "size": [1.0, 2.0, 0.02]}]),
    ("front_left_collision_link", "frame_link", (0.0225, -0.9775, 0.5), (0, 0, 0),
     [{"type": "box", "center": [0, 0, 0], "size": [0.045, 0.045, 1.0]}]),
    ("front_right_collision_link", "frame_link", (0.0225, 0.9775, 0.5), (0, 0, 0),
     [{"type": "box", "center": [0, 0, 0], "size": [0.045, 0.045, 1.0]}]),
    ("rear_left_collision_link", "frame_link", (0.9775, -0.9775, 0.5), (0, 0, 0),
     [{"type": "box", "center": [0, 0, 0], "size": [0.045, 0.045, 1.0]}]),
    ("rear_right_collision_link", "frame_link", (0.9775, 0.9775, 0.5), (0, 0, 0),
     [{"type": "box", "center": [0, 0, 0], "size": [0.045, 0.045, 1.0]}]),
    ("front_collision_link", "frame_link", (0.0225, 0, 0.92), (0, 0, 0),
     [{"type": "box", "center": [0, 0, 0], "size": [0.045, 1.91, 0.045]}]),
    ("rear_collision_link", "frame_link", (0.9775, 0, 0.92), (0, 0, 0),
     [{"type": "box", "center": [0, 0, 0], "size": [0.045, 1.91, 0.045]}]),
    ("left_collision_link", "frame_link", (0.5, -0.9775, 0.92), (0, 0, 0),
     [{"type": "box", "center": [0, 0, 0], "size": [0.91, 0.045, 0.045]}]),
    ("right_collision_link", "frame_link", (0.5, 0.9775, 0.92), (0, 0, 0),
     [{"type": "box", "center": [0, 0, 0], "size": [0.91, 0.045, 0.045]}]),
    ("camera_holder_link", "base_link", (0.9, 0, 1.17), (0, -2.8902652413026098, 0), []),
    ("camera_link", "camera_holder_link", (0.035, 0, 0.04), (0, -HALF_PI, 0), []),
    ("realsense_link", "camera_link", (-0.01, 0.02, 0.0), (0, 0, 0),
     [{"type": "box", "center": [0, -0.02, 0], "size": [0.02005, 0.099, 0.023]}]),
    ("neck_link", "base_link", (0, 0, 0.425), (0, 0, 0),
     [{"type": "cylinder", "center": [0.09, 0, 0.07], "rpy": [0, PI / 4, 0], "radius": 0.038, "length": 0.13}]),
    # head joints welded at zero
    ("tilt_link", "neck_link", (0.187, -0.001, 0.1415), (0, 0, 0),
     [{"type": "box", "center": [0, 0, -0.005], "size": [0.04, 0.042, 0.08]}]),
    ("face_link", "tilt_link", (0.007, 0, 0.0605), (0, 0, 0),
     [{"type": "cylinder", "center": [0.017, 0, 0.115], "radius": 0.128, "length": 0.24}]),
]
MOUNTS = {"r": ((-0.027, -0.0605, 0.373), (HALF_PI, 0, 0)), "l": ((-0.027, 0.0605, 0.373), (-HALF_PI, PI, 0))}
TIP_FRAMES = [  # (name, parent suffix, xyz, rpy)
    ("tool0", "palm", (-0.0011171786, 0.0818708881, -0.0130285291), (0.0838954, -0.08902792, -2.92922802)),
    ("laser", "palm", (-0.00030337, 0.04498324, 0), (0, 0, PI)),
]
LEFT_TOOL0 = ((-0.0011171786, 0.0818708881, 0.0130285291), (-0.0838954, 0.08902792, -2.92922802))


def fmt(v) -> str:
    return " ".join(f"{float(x):.10g}" for x in v)


def matrix_to_rpy(R: np.ndarray) -> tuple[float, float, float]:
    pitch = math.asin(-max(-1.0, min(1.0, R[2, 0])))
    if abs(math.cos(pitch)) > 1e-9:
        return math.atan2(R[2, 1], R[2, 2]), pitch, math.atan2(R[1, 0], R[0, 0])
    return math.atan2(-R[1, 2], R[1, 1]), pitch, 0.0


def axis_angle(axis, angle) -> np.ndarray:
    a = np.asarray(axis, float)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K


def geometry_xml(p: dict) -> tuple[str, str]:
    """(origin rpy, geometry element) for one primitive."""
    rpy = p.get("rpy", [0, 0, 0])
    if p["type"] == "box":
        geom = f'<box size="{fmt(p["size"])}"/>'
    elif p["type"] == "sphere":
        geom = f'<sphere radius="{p["radius"]:.6g}"/>'
    else:  # cylinder along a link axis; URDF cylinders are along z
        rpy = {"x": [0, HALF_PI, 0], "y": [HALF_PI, 0, 0], "z": rpy}[p.get("axis", "z")]
        geom = f'<cylinder radius="{p["radius"]:.6g}" length="{p["length"]:.6g}"/>'
    return fmt(rpy), geom


def link_xml(name: str, prims: list[dict], inertial=None, color="0.7 0.7 0.72 1") -> str:
    lines = [f'  <link name="{name}">']
    if inertial is not None:
        mass, com, moments = inertial
        lines += [
            "    <inertial>",
            f'      <origin xyz="{fmt(com)}" rpy="0 0 0"/>',
            f'      <mass value="{mass:.6g}"/>',
            f'      <inertia ixx="{moments[0]:.6g}" ixy="0" ixz="0" iyy="{moments[1]:.6g}" iyz="0" izz="{moments[2]:.6g}"/>',
            "    </inertial>",
        ]
    for k, p in enumerate(prims):
        rpy, geom = geometry_xml(p)
        origin = f'<origin xyz="{fmt(p["center"])}" rpy="{rpy}"/>'
        lines += [
            f'    <visual name="{name}_visual_{k}">{origin}<geometry>{geom}</geometry>'
            f'<material name="{name}_color"><color rgba="{color}"/></material></visual>',
            f'    <collision name="{name}_collision_{k}">{origin}<geometry>{geom}</geometry></collision>',
        ]
    lines.append("  </link>")
    return "\n".join(lines)


def fixed_joint_xml(name, parent, child, xyz, rpy) -> str:
    return (f'  <joint name="{name}" type="fixed"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{fmt(xyz)}" rpy="{fmt(rpy)}"/></joint>')


def main() -> None:
    arm_prims = json.loads((MODEL_DIR / "link_primitives.json").read_text())["links"]
    pairs = json.loads((MODEL_DIR / "collision_pairs.json").read_text())["pairs"]
    prims = {**arm_prims, **HAND_PRIMITIVES}
    out = ['<?xml version="1.0"?>',
           "<!-- NICOL for nicol_drake. Written by tools/make_nicol_urdf.py: edit that script, not this file. -->",
           '<robot name="nicol" xmlns:drake="http://drake.mit.edu">',
           '  <link name="world"/>']
    for name, parent, xyz, rpy, geoms in FIXED_LINKS:
        color = "0.55 0.42 0.3 1" if name == "plate_link" else "0.3 0.3 0.32 1"
        out.append(link_xml(name, geoms, color=color))
        out.append(fixed_joint_xml(f"joint_{name}", parent, name, xyz, rpy))
    for side in ("r", "l"):
        lower, upper = (RIGHT_LOWER, RIGHT_UPPER) if side == "r" else (LEFT_LOWER, LEFT_UPPER)
        color = "0.85 0.85 0.88 1" if side == "r" else "0.6 0.6 0.64 1"
        xyz, rpy = MOUNTS[side]
        out.append(link_xml(f"{side}_link1", prims["link1"], INERTIALS["link1"], color))
        out.append(fixed_joint_xml(f"{side}_joint_mount", "base_link", f"{side}_link1", xyz, rpy))
        for k, (jn, parent, child, jxyz, jrpy, axis, vel, effort) in enumerate(ARM_JOINTS):
            out.append(link_xml(f"{side}_{child}", prims[child], INERTIALS[child], color))
            if side == "r":
                out.append(
                    f'  <joint name="r_{jn}" type="revolute"><parent link="r_{parent}"/><child link="r_{child}"/>'
                    f'<origin xyz="{fmt(jxyz)}" rpy="{fmt(jrpy)}"/><axis xyz="{fmt(axis)}"/>'
                    f'<limit lower="{lower[k]:.10g}" upper="{upper[k]:.10g}" velocity="{vel}" effort="{effort}"/></joint>')
            else:  # welded at the rest pose: fold the joint rotation into the fixed origin
                R = rpy_to_matrix(jrpy) @ axis_angle(axis, LEFT_REST[k])
                out.append(fixed_joint_xml(f"l_{jn}", f"l_{parent}", f"l_{child}", jxyz, matrix_to_rpy(R)))
        for fname, parent, fxyz, frpy in TIP_FRAMES:
            if side == "l" and fname == "tool0":
                fxyz, frpy = LEFT_TOOL0
            out.append(f'  <link name="{side}_{fname}"/>')
            out.append(fixed_joint_xml(f"{side}_joint_{fname}", f"{side}_{parent}", f"{side}_{fname}", fxyz, frpy))
    # Self-collision filters: one group per link that appears in a pair.
    partners: dict[str, list[str]] = {}
    for a, b in pairs:
        partners.setdefault(a, []).append(b)
        partners.setdefault(b, [])
    for link in sorted(partners):
        out.append(f'  <drake:collision_filter_group name="filter_{link}">')
        out.append(f'    <drake:member link="{link}"/>')
        for other in sorted(set(partners[link])):
            out.append(f'    <drake:ignored_collision_filter_group name="filter_{other}"/>')
        out.append("  </drake:collision_filter_group>")
    out.append("</robot>")
    target = MODEL_DIR / "nicol.urdf"
    tmp = target.with_suffix(".tmp")
    tmp.write_text("\n".join(out) + "\n")
    os.replace(tmp, target)
    print(f"wrote {target} ({len(pairs)} filtered pairs)")


if __name__ == "__main__":
    main()
