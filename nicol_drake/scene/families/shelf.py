"""A shelf of 2 cm boards on the table, open towards the robot (-x); grasp regions in each compartment and on top."""

from __future__ import annotations

import numpy as np

from ...robot.model import TABLE_TOP_Z, WORKSPACE_UPPER
from ..format import Scene
from ..sampling import SceneSamplingConfig
from .common import REGION_MARGIN, FamilyScene, hand_box, inside_workspace, make_region, place


def draw(rng, config: SceneSamplingConfig) -> FamilyScene | None:
    """Boards of a ``rows`` x ``columns`` shelf; its frame: origin at the footprint's centre on
    the table, x away from the robot (the back board at +x, open at -x)."""
    pairs = [(r, c) for r in range(config.shelf_rows[0], config.shelf_rows[1] + 1)
             for c in range(config.shelf_columns[0], config.shelf_columns[1] + 1) if r * c >= 2]
    rows, cols = pairs[int(rng.integers(len(pairs)))]
    t = config.board_thickness
    w = rng.uniform(*config.shelf_cell_width)
    h = rng.uniform(*config.shelf_cell_height)
    depth = rng.uniform(*config.shelf_depth)
    X, Y, Z = depth + t, cols * w + (cols + 1) * t, rows * h + (rows + 1) * t
    x_front = rng.uniform(*config.shelf_front_x)
    y_lo, y_hi = config.shelf_y_range
    y_c = rng.uniform(y_lo + Y / 2, y_hi - Y / 2) if y_hi - y_lo >= Y else None
    yaw = rng.uniform(-config.shelf_max_yaw, config.shelf_max_yaw)
    if y_c is None:
        return None
    origin = np.array([x_front + X / 2, y_c, TABLE_TOP_Z])
    boards = [(f"board{k}", (depth, Y - 2 * t, t), (-t / 2, 0.0, k * (h + t) + t / 2)) for k in range(rows + 1)]
    boards += [("side_left", (depth, t, Z), (-t / 2, -(Y - t) / 2, Z / 2)),
               ("side_right", (depth, t, Z), (-t / 2, (Y - t) / 2, Z / 2)),
               ("back", (t, Y, Z), ((X - t) / 2, 0.0, Z / 2))]
    boards += [(f"divider{r}_{j}", (depth, t, h), (-t / 2, -Y / 2 + j * (w + t) + t / 2, t + r * (h + t) + h / 2))
               for r in range(rows) for j in range(1, cols)]
    cuboids = place("shelf_", origin, yaw, boards)
    if not inside_workspace(cuboids):
        return None
    hand_lo, hand_hi = hand_box(yaw)
    m = REGION_MARGIN
    regions = []
    for r in range(rows):
        for j in range(cols):
            lo = np.array([-X / 2, -Y / 2 + t + j * (w + t), t + r * (h + t)])
            hi = np.array([X / 2 - t, lo[1] + w, lo[2] + h])
            regions.append(make_region(f"cell{r}_{j}", origin, yaw, lo - hand_lo + m, hi - hand_hi - m))
    top_lo = np.array([-X / 2 - hand_lo[0], -Y / 2 - hand_lo[1], Z - hand_lo[2] + m])
    top_hi = np.array([X / 2 - hand_hi[0], Y / 2 - hand_hi[1], Z - hand_lo[2] + 0.08])
    top_hi[2] = min(top_hi[2], WORKSPACE_UPPER[2] - TABLE_TOP_Z)
    if top_hi[2] > top_lo[2]:
        regions.append(make_region("top", origin, yaw, top_lo, top_hi))
    return FamilyScene(Scene(tuple(cuboids)), "shelf", tuple(regions), tuple(1.0 for _ in regions))
