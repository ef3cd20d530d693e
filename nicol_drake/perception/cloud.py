"""From camera points to the planner's obstacles (:func:`perceive_points`).

1. **Crop** to the workspace box (:attr:`PerceptionSettings.workspace_lower` / ``_upper``).
2. **The table** is known (NICOL's ``plate_link``): points within ``table_margin`` above its top,
   over it, are the table and dropped (the checker has the table exactly).
3. **NICOL's own body**: points within ``self_margin`` of the fixed geometry (torso, frame,
   head, the left arm at rest: exact signed distances) or of the right arm's outer spheres at the
   arm's current configuration are the robot and dropped.
4. **Downsample**: one ball per occupied voxel of ``voxel`` m, at the voxel's centre with radius
   ``voxel * sqrt(3) / 2``: the ball contains its voxel, so every kept point is inside a ball.
5. **What the cameras do not see** (``unknown``): with ``"occupied"`` (the default) each voxel of
   a grid of ``unknown_voxel`` m over the workspace above the table that lies behind an observed
   surface (its depth in a camera beyond the depth seen at its pixel, by up to
   ``unknown_depth``) and that no camera sees in front of a surface is an obstacle too (a ball
   containing the voxel), so the unseen back of a box cannot be hit; voxels at NICOL's body (its
   own shadow) are left out. Pixels without a depth inside an observed region take the nearest
   depth around them (the unknown starts sooner: conservative). ``"free"``: only what was seen.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..configs import dataclass_from_dict
from ..collision.spheres import SphereModel
from ..errors import ConfigError, InputError
from ..robot.model import TABLE_TOP_Z, validate_q
from ..scene.format import _vector3
from ..scene.points import PointSet
from ..validate import integer, number
from .camera import DepthCamera

UNKNOWN_POLICIES = ("occupied", "free")


@dataclass(frozen=True)
class PerceptionSettings:
    """How camera points become obstacles (see the module docstring).

    Attributes:
        voxel: edge of the downsampling voxels (m); each ball's radius is ``voxel * sqrt(3) / 2``.
        workspace_lower, workspace_upper: the box (m, world) points are kept in.
        table_margin: points up to this high above the table top (m) are the table.
        self_margin: points this close to NICOL's body (m) are the robot.
        unknown: ``"occupied"`` or ``"free"`` (what the cameras do not see).
        unknown_depth: how far behind an observed surface unseen space counts as obstacle (m).
        unknown_voxel: edge of the grid of unseen space (m).
        max_points: a perceived set keeps at most this many balls (merged beyond it).
    """

    voxel: float = 0.01
    workspace_lower: tuple = (0.0, -1.0, TABLE_TOP_Z - 0.05)
    workspace_upper: tuple = (1.2, 0.7, 1.6)
    table_margin: float = 0.01
    self_margin: float = 0.02
    unknown: str = "occupied"
    unknown_depth: float = 0.15
    unknown_voxel: float = 0.02
    max_points: int = 100_000

    def __post_init__(self):
        number("perception.voxel", self.voxel, low=0.002, high=0.1, numpy=False, unit="m")
        number("perception.table_margin", self.table_margin, low=0, high=0.1, numpy=False, unit="m")
        number("perception.self_margin", self.self_margin, low=0, high=0.2, numpy=False, unit="m")
        number("perception.unknown_depth", self.unknown_depth, low=0, high=2, numpy=False, unit="m")
        number("perception.unknown_voxel", self.unknown_voxel, low=0.005, high=0.2, numpy=False, unit="m")
        integer("perception.max_points", self.max_points, low=1, high=10_000_000)
        if self.unknown not in UNKNOWN_POLICIES:
            raise ConfigError(f"perception.unknown: expected one of {list(UNKNOWN_POLICIES)}, got {self.unknown!r}")
        for name in ("workspace_lower", "workspace_upper"):
            object.__setattr__(self, name, _vector3(getattr(self, name), f"perception.{name}"))
        if not np.all(np.array(self.workspace_lower) < np.array(self.workspace_upper)):
            raise ConfigError(f"perception.workspace_lower {list(self.workspace_lower)} must be below "
                              f"workspace_upper {list(self.workspace_upper)} on every axis")

    @classmethod
    def from_dict(cls, d) -> "PerceptionSettings":
        return dataclass_from_dict(cls, d, "perception")


@dataclass(frozen=True)
class Observation:
    """One camera's frame: its depth image (H, W) (m; inf or NaN where there is no depth), the
    camera and its pose ``X_WC`` (4, 4)."""

    depth: np.ndarray
    camera: DepthCamera
    X_WC: np.ndarray


@dataclass
class Perceived:
    """What :func:`perceive_points` made: the obstacles (none when nothing was left) and how.

    Attributes:
        sets: the balls: :class:`~nicol_drake.scene.PointSet` s (the observed points; the unseen
            space, with its own radius), empty when nothing was left.
        seen / kept / unknown: camera points in the workspace, points kept after the table and
            self filters, and voxels of unseen space added.
        seconds: the wall time of the conversion.
    """

    sets: tuple
    seen: int
    kept: int
    unknown: int
    seconds: float
    label: str

    @property
    def num_points(self) -> int:
        return sum(len(p) for p in self.sets)

    def describe(self) -> str:
        if not self.sets:
            return f"{self.label}: no obstacles seen (the table alone)"
        return (f"{self.label}, {self.num_points:,} points ({self.kept:,} observed voxels"
                + (f", {self.unknown:,} voxels of unseen space" if self.unknown else "") + ")")


class _Body:
    """NICOL's body for the self filter: the fixed primitives (exact) and the right arm's outer
    spheres at a configuration."""

    def __init__(self):
        self.model = SphereModel.load()

    def distance(self, xyz: np.ndarray, q) -> np.ndarray:
        """(N,) a lower bound of each point's distance to NICOL's body at arm configuration q."""
        m = self.model
        best = np.full(len(xyz), np.inf)
        for t, R, p, prm in zip(m.fixed_type, m.fixed_R, m.fixed_p, m.fixed_param):
            l = (xyz - p) @ R
            if t == 0:
                a = np.abs(l) - prm
                d = np.linalg.norm(np.maximum(a, 0), axis=1) + np.minimum(a.max(axis=1), 0)
            elif t == 1:
                a = np.stack([np.hypot(l[:, 0], l[:, 1]) - prm[0], np.abs(l[:, 2]) - prm[1]], axis=1)
                d = np.linalg.norm(np.maximum(a, 0), axis=1) + np.minimum(a.max(axis=1), 0)
            else:
                d = np.linalg.norm(l, axis=1) - prm[0]
            np.minimum(best, d, out=best)
        if q is not None:
            _, c, r = m.world_spheres(q, "outer")
            for k in range(0, len(r), 64):
                d = np.linalg.norm(xyz[:, None, :] - c[None, k:k + 64], axis=2) - r[None, k:k + 64]
                np.minimum(best, d.min(axis=1), out=best)
        return best


_body = None


def body_distance(xyz, q=None) -> np.ndarray:
    """(N,) a lower bound (m) of each point's distance to NICOL's body (fixed geometry, and the
    right arm's outer spheres at ``q`` when given)."""
    global _body
    if _body is None:
        _body = _Body()
    return _body.distance(np.asarray(xyz, float).reshape(-1, 3), q)


def _voxel_centres(xyz: np.ndarray, voxel: float) -> np.ndarray:
    key = np.floor(xyz / voxel).astype(np.int64)
    key -= key.min(axis=0)
    span = key.max(axis=0) + 1
    flat = (key[:, 0] * span[1] + key[:, 1]) * span[2] + key[:, 2]
    cells = np.unique(flat)
    k = np.column_stack([cells // (span[1] * span[2]), (cells // span[2]) % span[1], cells % span[2]])
    return (k + np.floor(xyz / voxel).astype(np.int64).min(axis=0) + 0.5) * voxel


def _fill_dropouts(depth: np.ndarray, camera: DepthCamera, passes: int = 3) -> np.ndarray:
    """Pixels without a depth take the smallest depth of their 3x3 neighbours (repeated
    ``passes`` times): holes inside an observed region are closed on the near side."""
    d = np.where(np.isfinite(depth) & (depth >= camera.near) & (depth <= camera.far), depth, np.inf)
    for _ in range(passes):
        hole = ~np.isfinite(d)
        if not hole.any():
            break
        pad = np.pad(d, 1, constant_values=np.inf)
        near = np.min([pad[i:i + d.shape[0], j:j + d.shape[1]] for i in range(3) for j in range(3)], axis=0)
        d = np.where(hole, near, d)
    return d


def unknown_voxels(observations, settings: PerceptionSettings, q=None) -> np.ndarray:
    """Centres (M, 3) of the voxels of unseen space that count as obstacle (module docstring)."""
    h = settings.unknown_voxel
    lo = np.array(settings.workspace_lower, float)
    hi = np.array(settings.workspace_upper, float)
    lo[2] = max(lo[2], TABLE_TOP_Z + settings.table_margin)
    axes = [np.arange(lo[i] + h / 2, hi[i], h) for i in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    hidden = np.zeros(len(grid), bool)
    seen_free = np.zeros(len(grid), bool)
    slack = h * math.sqrt(3) / 2  # a voxel partly in front of a surface is not "seen free"
    for ob in observations:
        cam = ob.camera
        fx, fy, cx, cy = cam.intrinsics
        depth = _fill_dropouts(np.asarray(ob.depth, float), cam)
        X = np.asarray(ob.X_WC, float)
        p = (grid - X[:3, 3]) @ X[:3, :3]
        z = p[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            u = np.rint(p[:, 0] * fx / z + cx)
            v = np.rint(p[:, 1] * fy / z + cy)
        inside = (z > cam.near) & (z < cam.far) & (u >= 0) & (u < cam.width) & (v >= 0) & (v < cam.height)
        idx = np.flatnonzero(inside)
        d = depth[v[idx].astype(int), u[idx].astype(int)]
        seen_free[idx[z[idx] + slack < d]] = True
        behind = (z[idx] + slack >= d) & (z[idx] - slack <= d + settings.unknown_depth)
        hidden[idx[behind]] = True
    out = grid[hidden & ~seen_free]
    if len(out):
        out = out[body_distance(out, q) > settings.self_margin + slack]
    return out


def perceive_points(points, settings: PerceptionSettings | None = None, *, q=None, observations=(),
                    label: str = "camera") -> Perceived:
    """The obstacles seen in world-frame camera points (N, 3) with the arm at ``q`` (8,) (``None``:
    the fixed body alone is filtered); ``observations`` (:class:`Observation`) are the depth
    images behind them, needed for ``unknown="occupied"``."""
    t0 = time.perf_counter()
    settings = settings or PerceptionSettings()
    xyz = np.asarray(points, dtype=float)
    if xyz.ndim != 2 or xyz.shape[1] != 3:
        raise InputError(f"points: expected an (N, 3) array, got shape {xyz.shape}")
    if q is not None:
        q = validate_q(q, "q")
    xyz = xyz[np.isfinite(xyz).all(axis=1)]
    lo, hi = np.array(settings.workspace_lower), np.array(settings.workspace_upper)
    xyz = xyz[np.all((xyz >= lo) & (xyz <= hi), axis=1)]
    seen = len(xyz)
    # the table top (plate_link: x 0..1, y -1..1 m) is known
    on_table = (xyz[:, 2] <= TABLE_TOP_Z + settings.table_margin) & (xyz[:, 0] >= 0.0) & (xyz[:, 0] <= 1.0) \
        & (np.abs(xyz[:, 1]) <= 1.0)
    xyz = xyz[~on_table]
    if len(xyz):
        # a coarse voxel first, so the self filter sees each voxel once
        xyz = _voxel_centres(xyz, settings.voxel)
        xyz = xyz[body_distance(xyz, q) > settings.self_margin]
    kept = len(xyz)
    unknown = np.zeros((0, 3))
    if settings.unknown == "occupied" and observations:
        unknown = unknown_voxels(observations, settings, q)
    sets = []
    if len(xyz):
        sets.append(PointSet(xyz, settings.voxel * math.sqrt(3) / 2, label=f"{label} (seen)",
                             max_points=settings.max_points))
    if len(unknown):
        sets.append(PointSet(unknown, settings.unknown_voxel * math.sqrt(3) / 2, label=f"{label} (unseen space)",
                             max_points=settings.max_points))
    return Perceived(tuple(sets), seen, kept, len(unknown), time.perf_counter() - t0, label)


__all__ = ["PerceptionSettings", "Observation", "Perceived", "perceive_points", "unknown_voxels", "body_distance",
           "UNKNOWN_POLICIES"]
