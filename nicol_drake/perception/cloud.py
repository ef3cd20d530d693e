"""From camera points to the planner's obstacles (:func:`perceive_points`).

1. **Crop** to the workspace box (:attr:`PerceptionSettings.workspace_lower` / ``_upper``).
2. **The table** is known (NICOL's ``plate_link``): points within ``table_margin`` above its top,
   over it, are the table and dropped (the checker has the table exactly).
3. **NICOL's own body**: points within ``self_margin`` of the fixed geometry (torso, frame,
   head, the left arm at rest: exact signed distances) or of the right arm's outer spheres at the
   arm's current configuration are the robot and dropped (NICOL's visual-only parts, such as the
   frame's far posts, are kept as obstacles).
4. **Downsample**: one ball per occupied voxel of ``voxel`` m, at the voxel's centre with radius
   ``voxel * sqrt(3) / 2``: the ball contains its voxel, so every kept point is inside a ball.
5. **What the cameras do not see** (``unknown``): with ``"occupied"`` (the default) each voxel of
   a grid of ``unknown_voxel`` m over the workspace above the table that lies behind an observed
   surface (its depth in a camera beyond the depth seen at its pixel, by up to
   ``unknown_depth``: by default all the way) and that no camera sees in front of a surface is
   an obstacle too (a ball containing the voxel), so the unseen back of a box cannot be hit;
   the voxels next to NICOL's body are left out (``self_margin``), and with
   ``self_shadow="free"`` so is all that NICOL's body hides (behind its pixels; by default that
   counts as unseen space too). A pixel without a depth takes the nearest depth within
   :data:`DROPOUT_REACH` pixels (a hole inside an observed region: the unknown starts sooner,
   conservative). ``"free"``: only what was seen.
6. **Finer near the arm** (``focus_clearance``): the balls that come near the arm at the
   ``focus`` configurations (a query's start and goal) are made of finer voxels -- the seen
   points' of ``focus_voxel``, the unseen space an octree down to ``focus_unknown_voxel``, each
   child kept where it is unseen itself -- and so is the unseen space next to the arm at its
   current configuration, where it stops.

Steps 1-4 run in one compiled pass over the pixels (:func:`perceive_depth`) or the points
(:func:`perceive_points`); step 5 in one over the grid's voxels per camera.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..collision.spheres import SphereModel
from ..configs import dataclass_from_dict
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
        table_margin: points up to this high above the table top (m) are the table. Below the
            voxel's edge, the voxel of an object's lowest centimetre is still marked (the voxels
            start at the table top), so an object resting on the table is covered down to it;
            with depth noise it must grow to the noise.
        self_margin: points this close to NICOL's body (m) are the robot. NICOL's rendered
            points lie within 1 mm of its outer spheres; an obstacle nearer than the margin to
            the arm at the configuration seen is lost, so keep it to the depth noise. The unseen
            space stops this far (and a fine voxel's half-diagonal) from the arm at its current
            configuration, and this far and a coarse voxel's from NICOL's fixed body: a checker
            padding above it makes the arm's start collide with its own surroundings (plan from a
            camera without padding).
        unknown: ``"occupied"`` or ``"free"`` (what the cameras do not see).
        unknown_depth: how far behind an observed surface unseen space counts as obstacle (m;
            the default: all of it, to the camera's far plane, inside the workspace).
        self_shadow: what NICOL's own body hides from the cameras: ``"occupied"`` (the default:
            counted as unseen space, so the arm can leave only into space a camera saw free, or
            that its own body filled) or ``"free"`` (assumed free: a box the arm hides is not
            there for the planner; measured to let 1 plan in 1,008 touch a box the arm hid).
        unknown_voxel: edge of the grid of unseen space (m).
        max_points: a perceived set keeps at most this many balls (merged beyond it).
        focus_clearance: every ball that comes within this distance (m) of the arm's outer
            spheres at the ``focus`` configurations (a query's start and goal) is made of finer
            voxels: the seen points' of ``focus_voxel``, the unseen space's divided (halved
            while it divides) down to ``focus_unknown_voxel`` (0: off). A hand grasping next to
            an object is a few millimetres from it, and a coarse ball reaches up to
            ``voxel * sqrt(3)`` beyond the surface it covers.
        focus_voxel, focus_unknown_voxel: the finest voxels' edges (m); the unseen one divides
            ``unknown_voxel`` (rounded to the nearest divisor).
    """

    voxel: float = 0.01
    workspace_lower: tuple = (0.0, -1.0, TABLE_TOP_Z - 0.05)
    workspace_upper: tuple = (1.2, 0.7, 1.6)
    table_margin: float = 0.004
    self_margin: float = 0.005
    unknown: str = "occupied"
    unknown_depth: float = 3.0
    unknown_voxel: float = 0.02
    max_points: int = 100_000
    self_shadow: str = "occupied"
    focus_clearance: float = 0.015
    focus_voxel: float = 0.0025
    focus_unknown_voxel: float = 0.005

    def __post_init__(self):
        number("perception.focus_clearance", self.focus_clearance, low=0, high=0.5, numpy=False, unit="m")
        number("perception.focus_voxel", self.focus_voxel, low=0.001, high=0.1, numpy=False, unit="m")
        number("perception.focus_unknown_voxel", self.focus_unknown_voxel, low=0.002, high=self.unknown_voxel,
               numpy=False, unit="m")
        number("perception.voxel", self.voxel, low=0.002, high=0.1, numpy=False, unit="m")
        number("perception.table_margin", self.table_margin, low=0, high=0.1, numpy=False, unit="m")
        number("perception.self_margin", self.self_margin, low=0, high=0.2, numpy=False, unit="m")
        number("perception.unknown_depth", self.unknown_depth, low=0, high=50, numpy=False, unit="m")
        number("perception.unknown_voxel", self.unknown_voxel, low=0.005, high=0.2, numpy=False, unit="m")
        integer("perception.max_points", self.max_points, low=1, high=10_000_000)
        if self.self_shadow not in UNKNOWN_POLICIES[::-1]:
            raise ConfigError(f"perception.self_shadow: expected 'free' or 'occupied', got {self.self_shadow!r}")
        if self.unknown not in UNKNOWN_POLICIES:
            raise ConfigError(f"perception.unknown: expected one of {list(UNKNOWN_POLICIES)}, got {self.unknown!r}")
        for name in ("workspace_lower", "workspace_upper"):
            object.__setattr__(self, name, _vector3(getattr(self, name), f"perception.{name}"))
        if not np.all(np.array(self.workspace_lower) < np.array(self.workspace_upper)):
            raise ConfigError(f"perception.workspace_lower {list(self.workspace_lower)} must be below "
                              f"workspace_upper {list(self.workspace_upper)} on every axis")

    @classmethod
    def from_dict(cls, d, what: str = "perception") -> "PerceptionSettings":
        return dataclass_from_dict(cls, d, what)


@dataclass(frozen=True)
class Observation:
    """One camera's frame: its depth image (H, W) (m; inf or NaN where there is no depth), the
    camera, its pose ``X_WC`` (4, 4), and the arm's configuration ``q`` (8,) when it was taken
    (``None``: the ``q`` the frame is perceived with).

    Frames taken at other arm configurations fuse as a map of a static scene: each frame's own
    arm is filtered at its own ``q``, and space any frame saw in front of a surface is free, so
    what the arm hid in one frame is known from another (say, one taken with the arm at
    :data:`~nicol_drake.robot.LOOK`, out of the head camera's view)."""

    depth: np.ndarray
    camera: DepthCamera
    X_WC: np.ndarray
    q: np.ndarray | None = None


@dataclass
class Perceived:
    """What :func:`perceive_points` made: the obstacles (none when nothing was left) and how.

    Attributes:
        sets: the balls: :class:`~nicol_drake.scene.PointSet` s (the observed points; the unseen
            space, with its own radius), empty when nothing was left.
        seen / kept / unknown: camera points in the workspace, seen voxels kept after the table
            and self filters, and voxels of unseen space added.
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


def _kernels():
    from . import kernels

    return kernels


#: The table top's footprint (plate_link, m): points over it up to ``table_margin`` above its
#: top are the table.
TABLE_LO, TABLE_HI = np.array([0.0, -1.0]), np.array([1.0, 1.0])


def _grid(settings: PerceptionSettings, voxel: float, above_table: bool = False):
    lo = np.array(settings.workspace_lower, float)
    hi = np.array(settings.workspace_upper, float)
    if above_table:
        lo[2] = max(lo[2], TABLE_TOP_Z + settings.table_margin)
    dims = np.maximum(1, np.ceil((hi - lo) / voxel)).astype(np.int64)
    return lo, dims


def _cells(grid: np.ndarray, lo: np.ndarray, voxel: float) -> np.ndarray:
    return (np.column_stack(np.nonzero(grid)) + 0.5) * voxel + lo


@lru_cache(maxsize=1)
def _fixed_radii() -> np.ndarray:
    """Bounding radii of NICOL's fixed primitives (about their centres)."""
    m = SphereModel.load()
    fr = np.array([np.linalg.norm(prm) if t == 0 else (np.hypot(prm[0], prm[1]) if t == 1 else prm[0])
                   for t, prm in zip(m.fixed_type, m.fixed_param)], float) * (1 + 1e-9) + 1e-9
    fr.setflags(write=False)
    return fr


def _body_arrays(q):
    """The self filter's geometry: NICOL's fixed primitives (with bounding radii) and the arm's
    outer spheres at ``q``, grouped by body with each body's bounding sphere."""
    m = SphereModel.load()
    fr = _fixed_radii()
    if q is None:
        c, r, b = np.zeros((0, 3)), np.zeros(0), np.zeros(0, np.int64)
    else:
        b, c, r = m.world_spheres(q, "outer")
        order = np.argsort(b, kind="stable")
        b, c, r = b[order], c[order], r[order]
    groups = np.unique(b)
    gstart = np.searchsorted(b, np.append(groups, np.iinfo(np.int64).max)).astype(np.int64) if len(b) else \
        np.zeros(1, np.int64)
    gc = np.array([c[b == g].mean(axis=0) for g in groups]).reshape(-1, 3)
    gr = np.array([np.max(np.linalg.norm(c[b == g] - gc[k], axis=1) + r[b == g]) for k, g in enumerate(groups)])
    c_ = np.ascontiguousarray
    return (m.fixed_type, m.fixed_R, m.fixed_p, m.fixed_param, fr, c_(c), c_(r), c_(gc),
            c_(gr.reshape(-1) * (1 + 1e-9) + 1e-9), gstart)


def _arm_arrays(qs):
    """:func:`_body_arrays` of the arm's outer spheres at every configuration of ``qs``
    together, without NICOL's fixed geometry (the focus region's geometry)."""
    parts = [_body_arrays(q) for q in qs]
    fixed = tuple(np.ascontiguousarray(a[:0]) for a in parts[0][:5])
    starts, offset = [], 0
    for p in parts:
        starts.append(p[9][:-1] + offset)
        offset += len(p[5])
    cat = [np.ascontiguousarray(np.concatenate([p[i] for p in parts])) for i in (5, 6, 7, 8)]
    return fixed + tuple(cat) + (np.append(np.concatenate(starts), offset).astype(np.int64),)


def _near(xyz: np.ndarray, margin: float, arrays) -> np.ndarray:
    """bool (N,): points within ``margin`` of the geometry ``arrays`` (:func:`_arm_arrays`)."""
    if not len(xyz):
        return np.zeros(0, bool)
    return ~_kernels().away_from_body(np.ascontiguousarray(xyz, dtype=float), float(margin), *arrays)


def _rasterise(cells, boxes, lo, dims, voxel) -> None:
    for a, b in boxes:
        i0 = np.clip(np.floor((a - lo) / voxel).astype(int), 0, dims)
        i1 = np.clip(np.floor((b - lo) / voxel).astype(int) + 1, 0, dims)
        if np.all(i1 > i0):
            cells[i0[0]:i1[0], i0[1]:i1[1], i0[2]:i1[2]] = True


@lru_cache(maxsize=4)
def _fixed_cells(lo: tuple, dims: tuple, voxel: float, margin: float) -> np.ndarray:
    m = SphereModel.load()
    boxes = []
    for t, R, p, prm in zip(m.fixed_type, m.fixed_R, m.fixed_p, m.fixed_param):
        half = prm if t == 0 else (np.array([prm[0], prm[0], prm[1]]) if t == 1 else np.full(3, prm[0]))
        ext = np.abs(R) @ half + margin
        boxes.append((p - ext, p + ext))
    cells = np.zeros(dims, bool)
    _rasterise(cells, boxes, np.array(lo), np.array(dims), voxel)
    cells.setflags(write=False)
    return cells


def _arm_cells(lo, dims, voxel: float, qs, margin: float, cells: np.ndarray | None = None) -> np.ndarray:
    """bool grid (``cells``, marked in place, or a new one): the voxels a point within ``margin``
    of the arm at any of ``qs`` may lie in (one box per moving body, around its outer spheres)."""
    cells = np.zeros(tuple(int(d) for d in dims), bool) if cells is None else cells
    for q in qs:
        b, c, r = SphereModel.load().world_spheres(q, "outer")
        boxes = [((c[b == k] - r[b == k, None]).min(0) - margin, (c[b == k] + r[b == k, None]).max(0) + margin)
                 for k in np.unique(b)]
        _rasterise(cells, boxes, lo, dims, voxel)
    return cells


def _body_cells(lo, dims, voxel: float, q, margin: float) -> np.ndarray:
    """bool grid: the voxels a point within ``margin`` of NICOL's body may lie in (each fixed
    primitive's and each of the arm's outer spheres' bounding box, grown by the margin)."""
    cells = _fixed_cells(tuple(lo), tuple(int(d) for d in dims), float(voxel), float(margin)).copy()
    return cells if q is None else _arm_cells(lo, dims, voxel, [q], margin, cells)


def _away(xyz: np.ndarray, q, margin: float) -> np.ndarray:
    """bool (N,): points farther than ``margin`` from NICOL's body (its fixed geometry exact,
    the right arm's outer spheres at ``q``) (compiled)."""
    if not len(xyz):
        return np.zeros(0, bool)
    return _kernels().away_from_body(np.ascontiguousarray(xyz, dtype=float), float(margin), *_body_arrays(q))


@lru_cache(maxsize=4)
def _grid_centres(lo: tuple, dims: tuple, voxel: float) -> np.ndarray:
    out = _cells(np.ones(dims, bool), np.array(lo), voxel)
    out.setflags(write=False)
    return out


def _shadow_masks(observations, settings: PerceptionSettings, q, robot_masks) -> list:
    """Per frame, bool (H, W): the pixels whose unseen space is not counted (what NICOL's own
    body hides, with ``self_shadow="free"``; else none)."""
    out = []
    if settings.self_shadow == "free" and robot_masks is None:
        flo, fdims = _grid(settings, settings.voxel)
    for k, ob in enumerate(observations):
        depth = np.ascontiguousarray(ob.depth, dtype=np.float64)
        if settings.self_shadow == "free" and robot_masks is not None:
            robot = robot_masks[len(robot_masks) - len(observations) + k]
        elif settings.self_shadow == "free":  # NICOL's pixels, from a marking pass of their own
            cam = ob.camera
            fx, fy, cx, cy = cam.intrinsics
            X = np.asarray(ob.X_WC, float)
            q_ob = q if ob.q is None else ob.q
            cells = _body_cells(flo, fdims, settings.voxel, q_ob, settings.self_margin)
            robot = np.zeros(depth.shape, bool)
            _kernels().mark_depth(depth, 1, fx, fy, cx, cy, cam.near, cam.far, np.ascontiguousarray(X[:3, :3]),
                                  np.ascontiguousarray(X[:3, 3]), flo, settings.voxel, fdims,
                                  TABLE_TOP_Z + settings.table_margin, TABLE_LO, TABLE_HI,
                                  np.zeros(tuple(fdims), bool), cells, settings.self_margin, *_body_arrays(q_ob),
                                  robot, *_no_focus())
        else:
            robot = np.zeros(depth.shape, bool)
        out.append(robot)
    return out


def _unseen(centres: np.ndarray, observations, masks, settings: PerceptionSettings, slack: float) -> np.ndarray:
    """bool (M,): the voxels (centres, half-diagonal ``slack``) that some frame sees behind a
    surface and none sees in front of one."""
    hidden = np.zeros(len(centres), bool)
    seen_free = np.zeros(len(centres), bool)
    if not len(centres):
        return hidden
    centres = np.ascontiguousarray(centres, dtype=float)
    for ob, robot in zip(observations, masks):
        cam = ob.camera
        fx, fy, cx, cy = cam.intrinsics
        X = np.asarray(ob.X_WC, float)
        _kernels().classify_unseen(centres, np.ascontiguousarray(ob.depth, dtype=np.float64), fx, fy, cx, cy,
                                   cam.near, cam.far, np.ascontiguousarray(X[:3, :3]), np.ascontiguousarray(X[:3, 3]),
                                   slack, settings.unknown_depth, DROPOUT_REACH, robot, hidden, seen_free)
    return hidden & ~seen_free


def _splits(n: int) -> list:
    """``n`` as factors: 2s first, then the rest (a voxel divided into ``n`` per axis)."""
    out = []
    while n % 2 == 0 and n > 2:
        out.append(2)
        n //= 2
    return out + ([n] if n > 1 else [])


def _unknown(observations, settings: PerceptionSettings, q=None, robot_masks=None, focus=None):
    """``[(centres (M, 3), edge), ...]``: the voxels of unseen space that count as obstacle,
    coarsest first; near the ``focus`` geometry (:func:`_arm_arrays`, ``focus_clearance``) and
    next to the arm at ``q`` divided into finer ones."""
    h = settings.unknown_voxel
    lo, dims = _grid(settings, h, above_table=True)
    centres = _grid_centres(tuple(lo), tuple(dims), h)
    slack = h * math.sqrt(3) / 2  # a voxel partly in front of a surface is not "seen free"
    masks = _shadow_masks(observations, settings, q, robot_masks)
    out = centres[_unseen(centres, observations, masks, settings, slack)]
    # The unseen space stops a coarse voxel short of NICOL's fixed body (what it hides next to
    # itself is its own shadow) and self_margin plus a voxel's half-diagonal short of the arm
    # at q, so the arm's start stays free. Near the arm the voxels are refined (below), so the
    # gap left next to it is a fine voxel's, not a coarse one's: a box the arm hides from every
    # camera a centimetre from it still blocks.
    out = out[_away(out, None, settings.self_margin + slack)]
    arm = None if q is None else _arm_arrays([q])
    near_arm = (lambda c, half: _near(c, settings.self_margin + half, arm)) if arm is not None else \
        (lambda c, half: np.zeros(len(c), bool))
    eps = settings.focus_clearance
    levels, edge = [], h
    for n in _splits(max(1, round(h / settings.focus_unknown_voxel))):
        if not len(out):
            break
        # An octree: a voxel whose ball comes within focus_clearance of the arm at the focus,
        # or within self_margin of the arm at q, is divided, level by level, into the children
        # that are unseen themselves (what a camera saw in front of a surface is cut away).
        half = edge * math.sqrt(3) / 2
        split = near_arm(out, half)
        if focus is not None and eps > 0:
            split |= _near(out, half + eps, focus)
        levels.append((out[~split], edge))
        edge /= n
        offsets = (np.stack(np.meshgrid(*[np.arange(n)] * 3, indexing="ij"), -1).reshape(-1, 3) + 0.5) * edge \
            - edge * n / 2
        kids = (out[split][:, None, :] + offsets[None]).reshape(-1, 3)
        kids = kids[_away(kids, None, settings.self_margin + slack)]
        out = kids[_unseen(kids, observations, masks, settings, edge * math.sqrt(3) / 2)]
    levels.append((out[~near_arm(out, edge * math.sqrt(3) / 2)], edge))
    return levels


def unknown_voxels(observations, settings: PerceptionSettings, q=None, robot_masks=None) -> np.ndarray:
    """Centres (M, 3) of the voxels of unseen space that count as obstacle (module docstring);
    with ``self_shadow="free"`` not what NICOL's own body (at ``q``) hides."""
    return _unknown(list(observations), settings, q, robot_masks)[0][0]


#: A pixel without a depth takes the nearest depth within this many pixels (a hole inside an
#: observed region; the unseen space then starts at the near side).
DROPOUT_REACH = 3


def _focus_arrays(focus, settings: PerceptionSettings):
    if focus is None or not len(focus) or settings.focus_clearance <= 0:
        return None
    return _arm_arrays([validate_q(f, f"focus[{k}]") for k, f in enumerate(focus)])


@lru_cache(maxsize=1)
def _no_focus():
    """:func:`~.kernels.mark_depth`'s focus arguments, off."""
    return (False, np.zeros((1, 1, 1), bool), 0.0, *_arm_arrays([np.zeros(8)]), np.zeros((1, 3)), np.zeros(1, np.int64))


def _focus_reach(settings: PerceptionSettings) -> float:
    """Points this close to the arm at the focus get fine voxels: a coarse ball holding a point
    farther stays ``focus_clearance`` away from the arm."""
    return float(settings.focus_clearance + settings.voxel * math.sqrt(3))


def _fine_centres(points, lo: np.ndarray, voxel: float) -> np.ndarray:
    if points is None or not len(points):
        return np.zeros((0, 3))
    keys = np.unique(np.floor((points - lo) / voxel).astype(np.int64), axis=0)
    return (keys + 0.5) * voxel + lo


def _finish(grid, lo, settings, q, observations, seen, label, t0, robot_masks=None, focus=None,
            focus_points=None) -> Perceived:
    xyz = _cells(grid, lo, settings.voxel)  # NICOL's own points were left out point by point
    fine = np.zeros((0, 3))
    if focus is not None:
        # focus_points: the points within eps + 2 r of the focus (fine voxels); a coarse
        # voxel whose centre is within eps + r holds only such points, and any other coarse
        # ball stays eps away from the arm at the focus.
        fine = _fine_centres(focus_points, lo, settings.focus_voxel)
        xyz = xyz[~_near(xyz, settings.focus_clearance + settings.voxel * math.sqrt(3) / 2, focus)]
    parts = [(xyz, settings.voxel, "seen"), (fine, settings.focus_voxel, "seen, near the ends")]
    unknown = 0
    if settings.unknown == "occupied" and observations:
        for k, (c, edge) in enumerate(_unknown(list(observations), settings, q, robot_masks, focus)):
            parts.append((c, edge, "unseen space" if k == 0 else f"unseen space, {1e3 * edge:g} mm near the ends"))
            unknown += len(c)
    sets = tuple(PointSet(pts, edge * math.sqrt(3) / 2, label=f"{label} ({what})", max_points=settings.max_points)
                 for pts, edge, what in parts if len(pts))
    return Perceived(sets, seen, len(xyz) + len(fine), unknown, time.perf_counter() - t0, label)


def perceive_points(points, settings: PerceptionSettings | None = None, *, q=None, observations=(),
                    label: str = "camera", focus=()) -> Perceived:
    """The obstacles seen in world-frame camera points (N, 3) with the arm at ``q`` (8,) (``None``:
    the fixed body alone is filtered); ``observations`` (:class:`Observation`) are the depth
    images behind them, needed for ``unknown="occupied"``; ``focus``: configurations (a query's
    start and goal) near whose arm the balls are fine (``PerceptionSettings.focus_clearance``)."""
    t0 = time.perf_counter()
    settings = settings or PerceptionSettings()
    xyz = np.asarray(points, dtype=float)
    if xyz.ndim != 2 or xyz.shape[1] != 3:
        raise InputError(f"points: expected an (N, 3) array, got shape {xyz.shape}")
    if q is not None:
        q = validate_q(q, "q")
    lo, dims = _grid(settings, settings.voxel)
    grid = np.zeros(tuple(dims), bool)
    cells = _body_cells(lo, dims, settings.voxel, q, settings.self_margin)
    seen = _kernels().mark_points(np.ascontiguousarray(xyz), lo, settings.voxel, dims,
                                  TABLE_TOP_Z + settings.table_margin, TABLE_LO, TABLE_HI, grid, cells,
                                  settings.self_margin, *_body_arrays(q))
    focus = _focus_arrays(focus, settings)
    near = None
    if focus is not None:
        keep = _kernels().collect_points(np.ascontiguousarray(xyz), lo, settings.voxel, dims,
                                         TABLE_TOP_Z + settings.table_margin, TABLE_LO, TABLE_HI,
                                         _focus_reach(settings), *focus)
        near = xyz[keep]
        near = near[_away(near, q, settings.self_margin)]
    return _finish(grid, lo, settings, q, observations, int(seen), label, t0, focus=focus, focus_points=near)


def perceive_depth(observations, settings: PerceptionSettings | None = None, *, q=None, stride: int = 1,
                   label: str = "camera", focus=()) -> Perceived:
    """:func:`perceive_points` straight from depth images (:class:`Observation` s): every
    ``stride``-th pixel back-projected and voxelised in one compiled pass per camera. ``q`` is
    the arm now (the unseen space stops short of it); a frame with its own ``q`` filters the arm
    where it was then; ``focus`` as in :func:`perceive_points`."""
    t0 = time.perf_counter()
    settings = settings or PerceptionSettings()
    if q is not None:
        q = validate_q(q, "q")
    integer("stride", stride, low=1, error=InputError)
    lo, dims = _grid(settings, settings.voxel)
    grid = np.zeros(tuple(dims), bool)
    seen = 0
    masks = []
    focus_qs = focus
    focus = _focus_arrays(focus, settings)
    near = []
    if focus is not None:
        focus_cells = _arm_cells(lo, dims, settings.voxel, focus_qs, _focus_reach(settings))
    for ob in observations:
        q_ob = q if ob.q is None else validate_q(ob.q, "observation.q", check_limits=True)
        cells = _body_cells(lo, dims, settings.voxel, q_ob, settings.self_margin)
        body = _body_arrays(q_ob)
        cam = ob.camera
        depth = np.asarray(ob.depth, dtype=np.float64)
        focus_args = _no_focus() if focus is None else \
            (True, focus_cells, _focus_reach(settings), *focus, np.empty((depth.size, 3)), np.zeros(1, np.int64))
        if depth.shape != (cam.height, cam.width):
            raise InputError(f"depth: expected an image of {cam.height} x {cam.width} (camera {cam.name!r}), "
                             f"got shape {depth.shape}")
        fx, fy, cx, cy = cam.intrinsics
        X = np.asarray(ob.X_WC, float)
        robot = np.zeros(depth.shape, bool)  # NICOL's own pixels (its shadow: self_shadow)
        seen += _kernels().mark_depth(np.ascontiguousarray(depth), int(stride), fx, fy, cx, cy, cam.near, cam.far,
                                      np.ascontiguousarray(X[:3, :3]), np.ascontiguousarray(X[:3, 3]), lo,
                                      settings.voxel, dims, TABLE_TOP_Z + settings.table_margin, TABLE_LO, TABLE_HI,
                                      grid, cells, settings.self_margin, *body, robot, *focus_args)
        masks.append(robot)
        if focus is not None:
            near.append(focus_args[-2][:focus_args[-1][0]].copy())
    return _finish(grid, lo, settings, q, observations, int(seen), label, t0, masks, focus,
                   np.vstack(near) if near else None)


def warm_up() -> None:
    """Call every compiled kernel once on tiny inputs (numba compiles them on a new machine,
    about 20 s, and caches them beside this file)."""
    cam = DepthCamera(width=8, height=8)
    depth = np.full((8, 8), 1.0)
    depth[0, 0] = np.inf
    ob = Observation(depth, cam, np.eye(4))
    perceive_depth([ob], PerceptionSettings(), q=np.zeros(8), focus=[np.zeros(8)])
    perceive_points(np.array([[0.5, 0.0, 1.0]]), PerceptionSettings(), q=np.zeros(8), observations=[ob],
                    focus=[np.zeros(8)])


__all__ = ["warm_up", "PerceptionSettings", "Observation", "Perceived", "perceive_points", "perceive_depth", "unknown_voxels",
           "UNKNOWN_POLICIES"]
