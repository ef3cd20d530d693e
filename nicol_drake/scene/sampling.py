"""How random scenes are drawn (:class:`SceneSamplingConfig`) and cuboids placed on the table."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..configs import dataclass_from_dict
from ..errors import ConfigError
from ..robot.model import TABLE_TOP_Z, WORKSPACE_LOWER, WORKSPACE_UPPER
from ..validate import integer
from .format import SCENE_FAMILIES, Cuboid

#: The most draws ``SceneSamplingConfig.max_attempts`` may ask for (an impossible config fails
#: within seconds instead of running for hours).
MAX_ATTEMPTS = 100_000


@dataclass(frozen=True)
class SceneSamplingConfig:
    """How random scenes are drawn; ``family`` picks the kind of scene (:data:`SCENE_FAMILIES`).

    * ``tabletop`` (the paper: 3 or 4 cuboids, centres >= 30 cm apart): centres uniform in the
      right arm's workspace (``x_range``, ``y_range``); a cuboid rests on the table or, with
      probability ``float_probability``, is lifted by up to ``max_lift`` m. Yaw is uniform.
    * ``clutter``: ``clutter_cuboids`` (6-8) cuboids resting on the table, centres at least
      ``clutter_min_center_distance`` apart in ``clutter_x_range`` x ``clutter_y_range`` (where the
      side grasps reach), yaw uniform.
    * ``shelf``: a shelf of boards ``board_thickness`` thick standing on the table, ``shelf_rows``
      x ``shelf_columns`` compartments (at least two), open towards the robot (-x), its front at
      x in ``shelf_front_x`` and its whole width within ``shelf_y_range``, turned by up to
      ``shelf_max_yaw``. Compartment interiors: ``shelf_cell_width`` (y), ``shelf_cell_height``
      (z), ``shelf_depth`` (x).
    * ``bin``: ``bin_count`` open boxes (a floor and four walls ``bin_wall_thickness`` thick) on
      the table, outer sizes between ``bin_size_lower`` and ``bin_size_upper``, footprints within
      ``bin_x_range`` x ``bin_y_range`` and at least ``bin_min_gap`` apart, turned by up to
      ``bin_max_yaw``.

    The shelf's and bins' defaults keep every board inside the right arm's workspace and their
    compartments where the side-grasp IK reaches (x 0.4-0.75 m, y -0.8..-0.1 m at the table's
    height up to 1.35 m). Sampling redraws until the scene is complete and the validity
    callback accepts it (see :func:`sample_scene`).
    """

    min_cuboids: int = 3
    max_cuboids: int = 4
    size_lower: tuple[float, float, float] = (0.05, 0.05, 0.05)
    size_upper: tuple[float, float, float] = (0.25, 0.25, 0.35)
    x_range: tuple[float, float] = (float(WORKSPACE_LOWER[0]), float(WORKSPACE_UPPER[0]))
    y_range: tuple[float, float] = (float(WORKSPACE_LOWER[1]), float(WORKSPACE_UPPER[1]))
    min_center_distance: float = 0.30
    float_probability: float = 0.25
    max_lift: float = 0.25
    max_attempts: int = 1000
    family: str = "tabletop"
    # clutter
    clutter_cuboids: tuple[int, int] = (6, 8)
    clutter_size_lower: tuple[float, float, float] = (0.05, 0.05, 0.10)
    clutter_size_upper: tuple[float, float, float] = (0.20, 0.20, 0.40)
    clutter_min_center_distance: float = 0.15
    clutter_x_range: tuple[float, float] = (0.30, 0.80)
    clutter_y_range: tuple[float, float] = (-0.80, 0.10)
    # shelf
    board_thickness: float = 0.02
    shelf_rows: tuple[int, int] = (1, 2)
    shelf_columns: tuple[int, int] = (1, 2)
    shelf_cell_width: tuple[float, float] = (0.24, 0.32)
    shelf_cell_height: tuple[float, float] = (0.18, 0.24)
    shelf_depth: tuple[float, float] = (0.24, 0.32)
    shelf_front_x: tuple[float, float] = (0.40, 0.55)
    shelf_y_range: tuple[float, float] = (-0.80, -0.10)
    shelf_max_yaw: float = 0.2
    # bin
    bin_count: tuple[int, int] = (1, 2)
    bin_wall_thickness: float = 0.015
    bin_size_lower: tuple[float, float, float] = (0.22, 0.22, 0.08)
    bin_size_upper: tuple[float, float, float] = (0.34, 0.34, 0.16)
    bin_x_range: tuple[float, float] = (0.35, 0.80)
    bin_y_range: tuple[float, float] = (-0.80, 0.0)
    bin_min_gap: float = 0.05
    bin_max_yaw: float = 0.3

    def __post_init__(self):
        integer("max_attempts", self.max_attempts, low=1, high=MAX_ATTEMPTS, numpy=False)
        if self.family not in SCENE_FAMILIES:
            raise ConfigError(f"family: expected one of {list(SCENE_FAMILIES)}, got {self.family!r}")
        if not 1 <= self.min_cuboids <= self.max_cuboids:
            raise ConfigError(f"min_cuboids/max_cuboids: need 1 <= min <= max, got "
                              f"{self.min_cuboids}, {self.max_cuboids}")
        for name in ("size_lower", "size_upper"):
            if len(getattr(self, name)) != 3 or min(getattr(self, name)) <= 0:
                raise ConfigError(f"{name}: expected 3 positive numbers, got {getattr(self, name)}")
        if any(lo > hi for lo, hi in zip(self.size_lower, self.size_upper)):
            raise ConfigError(f"size_lower: must not exceed size_upper, got {self.size_lower} > {self.size_upper}")
        if not 0 <= self.float_probability <= 1:
            raise ConfigError(f"float_probability: expected 0..1, got {self.float_probability}")
        for name in ("min_center_distance", "max_lift", "clutter_min_center_distance", "shelf_max_yaw",
                     "bin_min_gap", "bin_max_yaw"):
            if not getattr(self, name) >= 0:
                raise ConfigError(f"{name}: expected a number >= 0, got {getattr(self, name)!r}")
        for name in ("board_thickness", "bin_wall_thickness"):
            if not 0 < getattr(self, name) <= 0.05:
                raise ConfigError(f"{name}: expected a board of 0 < thickness <= 0.05 m, got {getattr(self, name)!r}")
        for name in ("clutter_cuboids", "shelf_rows", "shelf_columns", "bin_count"):
            lo, hi = getattr(self, name)
            if not 1 <= lo <= hi:
                raise ConfigError(f"{name}: expected integers 1 <= min <= max, got {getattr(self, name)}")
        if self.shelf_rows[1] * self.shelf_columns[1] < 2:
            raise ConfigError(f"shelf_rows/shelf_columns: a shelf needs at least two compartments, got at most "
                              f"{self.shelf_rows[1]} x {self.shelf_columns[1]}")
        for name in ("x_range", "y_range", "clutter_x_range", "clutter_y_range", "shelf_cell_width",
                     "shelf_cell_height", "shelf_depth", "shelf_front_x", "shelf_y_range", "bin_x_range", "bin_y_range"):
            lo, hi = getattr(self, name)
            if not lo <= hi:
                raise ConfigError(f"{name}: expected min <= max, got {getattr(self, name)}")
        for name in ("shelf_cell_width", "shelf_cell_height", "shelf_depth"):
            if not getattr(self, name)[0] > 0:
                raise ConfigError(f"{name}: expected sizes > 0, got {getattr(self, name)}")
        for lower, upper in (("clutter_size_lower", "clutter_size_upper"), ("bin_size_lower", "bin_size_upper")):
            lo, hi = getattr(self, lower), getattr(self, upper)
            if len(lo) != 3 or len(hi) != 3 or min(lo) <= 0:
                raise ConfigError(f"{lower}: expected 3 positive numbers, got {lo}")
            if any(a > b for a, b in zip(lo, hi)):
                raise ConfigError(f"{lower}: must not exceed {upper}, got {lo} > {hi}")
        if min(self.bin_size_lower) <= 2 * self.bin_wall_thickness:
            raise ConfigError(f"bin_size_lower: every edge must exceed two walls ({2 * self.bin_wall_thickness} m), "
                              f"got {self.bin_size_lower}")

    @classmethod
    def from_dict(cls, d: dict) -> "SceneSamplingConfig":
        return dataclass_from_dict(cls, d, "scene config", tuples=True)


def draw_table_cuboids(rng, counts: tuple[int, int], size_lower, size_upper, min_center_distance: float,
                       x_range, y_range, float_probability: float = 0.0, max_lift: float = 0.0) -> tuple | None:
    """One draw of ``counts[0]..counts[1]`` cuboids resting on the table (or lifted, with
    ``float_probability``, by up to ``max_lift`` m), centres uniform in ``x_range`` x ``y_range``
    and at least ``min_center_distance`` apart, yaw uniform; ``None`` when the centres do not fit
    (200 tries each). The tabletop and clutter families (see :class:`SceneSamplingConfig`)."""
    n = int(rng.integers(counts[0], counts[1] + 1))
    centers_xy: list[np.ndarray] = []
    cuboids = []
    for k in range(n):
        for _ in range(200):
            xy = np.array([rng.uniform(*x_range), rng.uniform(*y_range)])
            if all(np.linalg.norm(xy - c) >= min_center_distance for c in centers_xy):
                break
        else:
            return None
        size = rng.uniform(size_lower, size_upper)
        lift = rng.uniform(0, max_lift) if rng.random() < float_probability else 0.0
        z = TABLE_TOP_Z + size[2] / 2 + lift
        yaw = rng.uniform(-math.pi, math.pi)
        centers_xy.append(xy)
        cuboids.append(Cuboid(f"box{k}", tuple(size), (xy[0], xy[1], z), (0.0, 0.0, yaw)))
    return tuple(cuboids)
