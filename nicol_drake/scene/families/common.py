"""What the families share: grasp regions, the hand's extent, placing boards in a turned frame."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...robot.model import WORKSPACE_LOWER, WORKSPACE_UPPER
from ..format import Cuboid, Scene

#: Box around the hand point (``r_laser``) at the side-grasp orientation, world axes (m): the
#: palm with closed fingers (x -0.047..0.057, y -0.020..0.045, z +-0.050) and the forearm's
#: radius (0.043) behind it.
HAND_LOWER = np.array([-0.047, -0.043, -0.050])
HAND_UPPER = np.array([0.057, 0.045, 0.050])
#: How far the forearm is taken into account behind the hand point when a region is turned (m).
FOREARM_BEHIND = 0.12
#: Extra room between the hand's box and a board (m).
REGION_MARGIN = 0.015


def _rz(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class GraspRegion:
    """Hand targets uniform in a box: ``center`` (world, m), ``half_extents`` (its own axes, m),
    turned by ``yaw`` (rad) about z."""

    name: str
    center: tuple[float, float, float]
    half_extents: tuple[float, float, float]
    yaw: float = 0.0

    def sample(self, rng) -> np.ndarray:
        """One target (3,) in the world frame."""
        u = rng.uniform(-1.0, 1.0, 3) * np.asarray(self.half_extents)
        return np.asarray(self.center) + _rz(self.yaw) @ u

    def corners(self) -> np.ndarray:
        """(8, 3) corners in the world frame."""
        signs = np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)], float)
        return np.asarray(self.center) + (signs * np.asarray(self.half_extents)) @ _rz(self.yaw).T


class GraspTargets:
    """``targets(rng) -> p_WH`` (3,): a region drawn by ``weights``, then a point in it."""

    def __init__(self, regions, weights):
        self.regions = tuple(regions)
        w = np.asarray(weights, float)
        self.p = w / w.sum()

    def __call__(self, rng) -> np.ndarray:
        k = int(rng.choice(len(self.regions), p=self.p))
        return self.regions[k].sample(rng)


@dataclass(frozen=True)
class FamilyScene:
    """A sampled scene, its family and where its grasps are (``regions``, drawn by ``weights``;
    empty for tabletop and clutter: the side-grasp box)."""

    scene: Scene
    family: str
    regions: tuple[GraspRegion, ...] = ()
    weights: tuple[float, ...] = ()

    def targets(self) -> GraspTargets | None:
        """The target sampler of the regions, or ``None`` (the side-grasp box)."""
        return GraspTargets(self.regions, self.weights) if self.regions else None


def hand_box(yaw: float) -> tuple[np.ndarray, np.ndarray]:
    """The hand's extent (lower, upper) in a frame turned by ``yaw``: x from the palm, y and z
    from the palm and the forearm up to :data:`FOREARM_BEHIND` behind the hand point."""
    R = _rz(-yaw)

    def extent(lower_x: float):
        lo, hi = HAND_LOWER.copy(), HAND_UPPER.copy()
        lo[0] = lower_x
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        rotated = corners @ R.T
        return rotated.min(0), rotated.max(0)

    palm_lo, palm_hi = extent(HAND_LOWER[0])
    arm_lo, arm_hi = extent(-FOREARM_BEHIND)
    return np.r_[palm_lo[0], arm_lo[1:]], np.r_[palm_hi[0], arm_hi[1:]]


def make_region(name, origin, yaw, lower, upper) -> GraspRegion:
    """A region from local bounds (in the frame at ``origin`` turned by ``yaw``); a bound pair
    that crosses collapses to its midpoint."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    mid = (lower + upper) / 2
    half = np.maximum((upper - lower) / 2, 0.0)
    center = np.asarray(origin) + _rz(yaw) @ mid
    return GraspRegion(name, tuple(float(v) for v in center), tuple(float(v) for v in half), float(yaw))


def place(prefix: str, origin, yaw: float, boards) -> list[Cuboid]:
    """Cuboids from ``(name, size, local centre)`` in the frame at ``origin`` turned by ``yaw``."""
    R = _rz(yaw)
    return [Cuboid(f"{prefix}{name}", tuple(float(v) for v in size),
                   tuple(float(v) for v in np.asarray(origin) + R @ np.asarray(centre)), (0.0, 0.0, float(yaw)))
            for name, size, centre in boards]


def inside_workspace(cuboids) -> bool:
    """Every corner of every cuboid inside the workspace (x, y) and below its top."""
    lo, hi = WORKSPACE_LOWER, WORKSPACE_UPPER
    for c in cuboids:
        k = c.corners()
        if (k[:, :2] < lo[:2] - 1e-9).any() or (k[:, :2] > hi[:2] + 1e-9).any() or (k[:, 2] > hi[2] + 1e-9).any():
            return False
    return True
