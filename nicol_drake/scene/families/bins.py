"""One or two open bins of thin walls on the table; grasp regions inside each bin and beside it."""

from __future__ import annotations

import math

import numpy as np

from ...robot.model import TABLE_TOP_Z, WORKSPACE_LOWER, WORKSPACE_UPPER
from ..format import Scene
from ..sampling import SceneSamplingConfig
from .common import REGION_MARGIN, FamilyScene, hand_box, inside_workspace, make_region, place

#: How far the palm's bottom reaches below a bin's rim in a grasp inside it (m): the side grasp
#: keeps the forearm about level with the hand, so a deeper hand puts the forearm into the bin's
#: front wall (the IK found no solution for 8 cm in 58 of 60 tries, random initial guesses
#: included).
BIN_GRASP_DEPTH = (0.01, 0.05)


def _aabb_xy(size, centre_xy, yaw) -> tuple[np.ndarray, np.ndarray]:
    c, s = abs(math.cos(yaw)), abs(math.sin(yaw))
    half = np.array([size[0] * c + size[1] * s, size[0] * s + size[1] * c]) / 2
    return np.asarray(centre_xy) - half, np.asarray(centre_xy) + half


def draw(rng, config: SceneSamplingConfig) -> FamilyScene | None:
    """``bin_count`` open boxes: a floor and four walls each; regions inside and beside each."""
    n = int(rng.integers(config.bin_count[0], config.bin_count[1] + 1))
    t = config.bin_wall_thickness
    placed = []  # (size, origin, yaw, aabb)
    for _ in range(n):
        for _ in range(100):
            size = rng.uniform(config.bin_size_lower, config.bin_size_upper)
            yaw = rng.uniform(-config.bin_max_yaw, config.bin_max_yaw)
            lo, hi = _aabb_xy(size, (0.0, 0.0), yaw)
            x_lo, x_hi = config.bin_x_range[0] - lo[0], config.bin_x_range[1] - hi[0]
            y_lo, y_hi = config.bin_y_range[0] - lo[1], config.bin_y_range[1] - hi[1]
            if x_lo > x_hi or y_lo > y_hi:
                continue
            xy = np.array([rng.uniform(x_lo, x_hi), rng.uniform(y_lo, y_hi)])
            box = (xy + lo, xy + hi)
            if all(np.any(np.maximum(box[0] - other[1], other[0] - box[1]) >= config.bin_min_gap)
                   for *_, other in placed):
                placed.append((size, np.r_[xy, TABLE_TOP_Z], yaw, box))
                break
        else:
            return None
    cuboids, regions, weights = [], [], []
    m = REGION_MARGIN
    for k, (size, origin, yaw, _) in enumerate(placed):
        sx, sy, sz = size
        wall = sz - t
        boards = [("floor", (sx, sy, t), (0.0, 0.0, t / 2)),
                  ("front", (t, sy, wall), (-(sx - t) / 2, 0.0, t + wall / 2)),
                  ("back", (t, sy, wall), ((sx - t) / 2, 0.0, t + wall / 2)),
                  ("left", (sx - 2 * t, t, wall), (0.0, -(sy - t) / 2, t + wall / 2)),
                  ("right", (sx - 2 * t, t, wall), (0.0, (sy - t) / 2, t + wall / 2))]
        cuboids += place(f"bin{k}_", origin, yaw, boards)
        hand_lo, hand_hi = hand_box(yaw)
        # inside: the palm between the walls, its bottom BIN_GRASP_DEPTH below the rim
        inner_lo = np.array([-sx / 2 + t, -sy / 2 + t, t])
        inner_hi = np.array([sx / 2 - t, sy / 2 - t, sz])
        lo, hi = inner_lo - hand_lo + m, inner_hi - hand_hi - m
        lo[2] = max(lo[2], sz - hand_lo[2] - BIN_GRASP_DEPTH[1])
        hi[2] = sz - hand_lo[2] - BIN_GRASP_DEPTH[0]
        regions.append(make_region(f"bin{k}_inside", origin, yaw, lo, hi))
        weights.append(1.0)
        # beside: a 10 cm strip along each side, the palm a few cm above the table
        gap, strip = 0.03, 0.10
        z = (-hand_lo[2] + m, -hand_lo[2] + 0.15)
        front, back = -sx / 2 - gap - hand_hi[0], sx / 2 + gap - hand_lo[0]  # nearest hand points
        left, right = -sy / 2 - gap - hand_hi[1], sy / 2 + gap - hand_lo[1]
        sides = {"front": ((front - strip, -sy / 2, z[0]), (front, sy / 2, z[1])),
                 "back": ((back, -sy / 2, z[0]), (back + strip, sy / 2, z[1])),
                 "left": ((-sx / 2, left - strip, z[0]), (sx / 2, left, z[1])),
                 "right": ((-sx / 2, right, z[0]), (sx / 2, right + strip, z[1]))}
        beside = []
        for name, (lo, hi) in sides.items():
            region = make_region(f"bin{k}_beside_{name}", origin, yaw, lo, hi)
            xy = region.corners()[:, :2]
            if (xy >= WORKSPACE_LOWER[:2]).all() and (xy <= WORKSPACE_UPPER[:2]).all():
                beside.append(region)
        regions += beside
        weights += [1.0 / len(beside) for _ in beside]
    if not inside_workspace(cuboids):
        return None
    return FamilyScene(Scene(tuple(cuboids)), "bin", tuple(regions), tuple(weights))
