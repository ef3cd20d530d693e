"""The sphere tier: NICOL's conservative sphere model, checked with compiled (numba) kernels.

``models/nicol/spheres.json`` (written by ``tools/make_sphere_model.py`` from the Drake model)
holds, for each of the right arm's 8 moving bodies, **outer spheres** that together contain every
collision primitive of the body and **inner spheres** that lie inside the primitives; the fixed
NICOL geometry (torso, frame bars, table plate, head, left arm at rest, ``r_link1``) stays exact
(boxes, cylinders, spheres in the world frame); the pairs Drake checks are Drake's own filtered
collision matrix. A scene's cuboids are added as exact boxes.

What the tier proves, for the project's collision model (the primitives of ``nicol.urdf`` and
the scene's cuboids), at a configuration ``q``:

* the **clearance bound** -- the smallest signed distance between an outer sphere and an
  obstacle (or an outer sphere of another checked body), less the padding -- is a lower bound on
  Drake's clearance: the spheres contain the primitives, and the obstacles' distances are exact;
* **free**: the bound is above ``MARGIN``; Drake then says free;
* **colliding**: an inner sphere overlaps an obstacle (or another body's inner sphere) by more
  than ``MARGIN``; the primitives then overlap and Drake says colliding;
* otherwise **unknown**: :class:`nicol_drake.collision.CollisionChecker` asks Drake.

For a straight joint-space segment ``q(t) = q1 + t (q2 - q1)``, ``t`` in [0, 1], no point of
moving body ``k`` moves faster than ``b_k = sum_i |q2_i - q1_i| rho[i, k]`` per unit ``t``, where
``rho[i, k]`` (:attr:`SphereModel.reach_matrix`) bounds the distance of body ``k``'s outer spheres
from joint ``i``'s axis over all configurations; relative to an earlier body only the joints
between them count, so the distance from body ``k`` to anything it is checked against shrinks no
faster than ``b_k``. The kernel behind :meth:`SphereTier.advance` steps
``t += min_k (d_k - floor) / b_k`` from per-body clearance bounds ``d_k``: on every interval so
crossed the clearance stays at least ``floor`` (conservative advancement). It stops where a bound
falls to ``floor`` and hands that ``t`` back, for Drake's exact distances.

Besides the spheres, each box primitive (a cylinder's bounding box) is compared with box
obstacles by the separating-axis test: the largest gap along the 15 candidate axes is a lower
bound of their distance (used with the spheres' bound, whichever is larger), and two true boxes
with no separating axis (by more than ``MARGIN``) overlap, a proven collision.
"""

from __future__ import annotations

import json
import logging
import math
import threading
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from ..errors import FormatError
from ..resources import models_dir

#: Decisions of the sphere tier are made only with this much to spare (m).
MARGIN = 5e-5
FREE, COLLIDING, UNKNOWN = 1, 0, -1
#: Clearance bounds are computed up to this distance (m); farther pairs are not looked at.
CLEARANCE_CAP = 0.05
CERTIFIED, STUCK = 1, 0

_TYPES = {"box": 0, "cylinder": 1, "sphere": 2}


@dataclass(frozen=True)
class SphereModel:
    """The arrays of ``spheres.json``; load with :meth:`load`."""

    X_WBase: np.ndarray  # (4, 4) world pose of the fixed parent of r_joint1
    X_PF: np.ndarray  # (8, 4, 4) joint frames in their parent bodies
    axes: np.ndarray  # (8, 3) joint axes in the joint frames
    bodies: tuple  # the 8 moving bodies; body k is the child of joint k
    outer_body: np.ndarray  # (S,) int
    outer_center: np.ndarray  # (S, 3) body frame
    outer_radius: np.ndarray  # (S,)
    outer_primitive: np.ndarray  # (S,) int: index of the primitive the sphere covers
    inner_body: np.ndarray
    inner_center: np.ndarray
    inner_radius: np.ndarray
    inner_primitive: np.ndarray
    fixed_type: np.ndarray  # (F,) 0 box, 1 cylinder, 2 sphere
    fixed_R: np.ndarray  # (F, 3, 3) world
    fixed_p: np.ndarray  # (F, 3) world
    fixed_param: np.ndarray  # (F, 3): box half-extents; cylinder radius, half length; sphere radius
    fixed_mask: np.ndarray  # (F, 8) bool: checked against moving body k
    fixed_names: tuple
    self_pairs: np.ndarray  # (P, 2) int: moving body pairs Drake checks
    primitive_type: np.ndarray  # (G,) 0 box, 1 cylinder, 2 sphere: the moving primitives
    primitive_X: np.ndarray  # (G, 4, 4) their poses in their bodies
    primitive_half: np.ndarray  # (G, 3) half-extents of their boxes (a cylinder's bounding box)
    scene_mask: np.ndarray  # (8,) bool: moving bodies checked against the scene
    excess: float

    @staticmethod
    @lru_cache(maxsize=4)
    def load(path: str | None = None) -> "SphereModel":
        path = path or str(models_dir() / "nicol" / "spheres.json")
        try:
            with open(path, encoding="utf-8") as f:
                d = json.load(f)
            bodies = tuple(d["moving_bodies"])
            index = {b: k for k, b in enumerate(bodies)}

            def spheres(key):
                rows = d[key]
                return (np.array([index[s["body"]] for s in rows], np.int64),
                        np.array([s["center"] for s in rows], float).reshape(-1, 3),
                        np.array([s["radius"] for s in rows], float),
                        np.array([s["primitive"] for s in rows], np.int64))

            ob, oc, orad, op = spheres("outer_spheres")
            ib, ic, irad, ip = spheres("inner_spheres")
            fixed = [f for f in d["fixed_primitives"] if f["checked_against"]]
            param = []
            for f in fixed:
                if f["type"] == "box":
                    param.append(f["half"])
                elif f["type"] == "cylinder":
                    param.append([f["radius"], f["half_length"], 0.0])
                else:
                    param.append([f["radius"], 0.0, 0.0])
            X = np.array([f["X_WG"] for f in fixed], float).reshape(-1, 4, 4)
            mask = np.array([[b in f["checked_against"] for b in bodies] for f in fixed], bool).reshape(-1, len(bodies))
            prims = d["moving_primitives"]
            ptype = np.array([_TYPES[g["type"]] for g in prims], np.int64)
            phalf = np.array([g["half"] if g["type"] == "box" else
                              [g["radius"], g["radius"], g.get("half_length", g["radius"])] for g in prims], float)
            model = SphereModel(
                X_WBase=np.array(d["X_WBase"], float), X_PF=np.array([j["X_PF"] for j in d["joints"]], float),
                axes=np.array([j["axis"] for j in d["joints"]], float), bodies=bodies,
                outer_body=ob, outer_center=oc, outer_radius=orad, outer_primitive=op, inner_body=ib,
                inner_center=ic, inner_radius=irad, inner_primitive=ip, fixed_type=np.array([_TYPES[f["type"]] for f in fixed], np.int64),
                fixed_R=np.ascontiguousarray(X[:, :3, :3]), fixed_p=np.ascontiguousarray(X[:, :3, 3]),
                fixed_param=np.array(param, float).reshape(-1, 3), fixed_mask=mask,
                fixed_names=tuple(f["body"] for f in fixed),
                self_pairs=np.array([[index[a], index[b]] for a, b in d["self_pairs"]], np.int64).reshape(-1, 2),
                scene_mask=np.array([b in d["scene_checked_against"] for b in bodies], bool),
                primitive_type=ptype, primitive_X=np.array([g["X_BG"] for g in prims], float).reshape(-1, 4, 4),
                primitive_half=phalf.reshape(-1, 3),
                excess=float(d["excess"]))
        except (OSError, ValueError, KeyError, TypeError, IndexError) as exc:
            raise FormatError(f"{path}: not a valid sphere model ({type(exc).__name__}: {exc})") from exc
        if model.X_PF.shape != (8, 4, 4) or len(bodies) != 8 or not np.all(np.isfinite(model.outer_radius)):
            raise FormatError(f"{path}: not a valid sphere model (expected 8 joints and bodies)")
        return model

    # --- kinematics, in numpy (for tests and tools) ------------------------------------------
    def body_poses(self, q) -> np.ndarray:
        """(8, 4, 4) world poses of the moving bodies at ``q`` (8,)."""
        out = np.empty((8, 4, 4))
        T = self.X_WBase
        for k in range(8):
            R = np.eye(4)
            R[:3, :3] = _axis_angle(self.axes[k], float(q[k]))
            T = T @ self.X_PF[k] @ R
            out[k] = T
        return out

    def world_spheres(self, q, which: str = "outer") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(body (S,), centres (S, 3), radii (S,)) of the outer or inner spheres at ``q``."""
        body, c, r = ((self.outer_body, self.outer_center, self.outer_radius) if which == "outer"
                      else (self.inner_body, self.inner_center, self.inner_radius))
        T = self.body_poses(q)
        return body, np.einsum("sij,sj->si", T[body, :3, :3], c) + T[body, :3, 3], r

    @property
    def reach_matrix(self) -> np.ndarray:
        """(8, 8) ``rho[i, k]``: an upper bound, over all configurations, of the distance from
        joint ``i``'s origin (a point of its axis) to any point of moving body ``k``'s outer
        spheres (0 for ``k < i``: joint ``i`` does not move body ``k``).

        ``rho[k, k] = max |c| + r`` over body ``k``'s spheres (its frame's origin is joint ``k``'s);
        ``rho[i, k] = |o_{i+1}| + rho[i + 1, k]``: joint ``i + 1``'s origin ``o_{i+1}`` is fixed in
        body ``i``, and body ``k`` is within ``rho[i + 1, k]`` of it.

        On a segment, body ``k``'s points move at most ``b_k = sum_i |dq_i| rho[i, k]`` per unit
        ``t``; relative to an earlier body ``j`` only joints ``j + 1 .. k`` count, so ``b_k`` bounds
        how fast its distance to anything it is checked against shrinks."""
        return _reach_matrix(self)

    @property
    def reach(self) -> np.ndarray:
        """(8,) ``R_i = max_k rho[i, k]``: the reach of everything beyond joint ``i``."""
        return self.reach_matrix.max(axis=1)


def _bounding_sphere(centres, radii) -> tuple[np.ndarray, float]:
    """A sphere containing the spheres (centres (n, 3), radii (n,)): centred on their box."""
    lo = (centres - radii[:, None]).min(0)
    hi = (centres + radii[:, None]).max(0)
    centre = (lo + hi) / 2
    return centre, float(np.max(np.linalg.norm(centres - centre, axis=1) + radii)) * (1 + 1e-12) + 1e-12


def _clusters(centres, radii, max_radius: float = 0.3):
    """Group obstacles (bounding spheres) greedily into clusters of radius <= ``max_radius``
    (an obstacle larger than that is a cluster of its own). Returns the item order, the
    clusters' centres (C, 3) and radii (C,), and their item ranges (C + 1,) in that order.

    Largest first, each obstacle joins the first cluster whose bounding sphere
    (:func:`_bounding_sphere` of its members and the obstacle) stays within ``max_radius``; the
    candidate spheres of all clusters are computed at once (the same arithmetic as
    :func:`_bounding_sphere`, so the same clusters, bit for bit: tested); ``SphereTier.set_scene``
    takes 0.21x the time it took one cluster at a time (``experiments/bench_set_scene.py``)."""
    centres = np.asarray(centres, float)
    radii = np.asarray(radii, float)
    n = len(radii)
    lo_i, hi_i = centres - radii[:, None], centres + radii[:, None]
    members = np.full((n, n), -1, np.int64)  # cluster x its items (-1: none)
    size = np.zeros(n, np.int64)
    lo, hi = np.empty((n, 3)), np.empty((n, 3))
    cc, cr = np.empty((n, 3)), np.empty(n)
    count = 0
    for i in np.argsort(-radii, kind="stable"):
        g = -1
        if count:
            nlo, nhi = np.minimum(lo[:count], lo_i[i]), np.maximum(hi[:count], hi_i[i])
            centre = (nlo + nhi) / 2
            m = members[:count, : size[:count].max() + 1].copy()
            m[np.arange(count), size[:count]] = i
            d = np.linalg.norm(centres[m] - centre[:, None, :], axis=2) + radii[m]
            r = np.where(m >= 0, d, -np.inf).max(axis=1) * (1 + 1e-12) + 1e-12
            fits = np.flatnonzero(r <= max_radius)
            if len(fits):
                g = int(fits[0])
                lo[g], hi[g], cc[g], cr[g] = nlo[g], nhi[g], centre[g], r[g]
        if g < 0:
            g = count
            count += 1
            lo[g], hi[g] = lo_i[i], hi_i[i]
            cc[g], cr[g] = centres[i], float(radii[i]) * (1 + 1e-12) + 1e-12
        members[g, size[g]] = i
        size[g] += 1
    order = np.concatenate([members[g, : size[g]] for g in range(count)]) if count else np.zeros(0, np.int64)
    start = np.concatenate([[0], np.cumsum(size[:count])]).astype(np.int64)
    return order, cc[:count].reshape(-1, 3), cr[:count].copy(), start


def _clusters_one_at_a_time(centres, radii, max_radius=0.3):
    """:func:`_clusters` as defined, one cluster at a time (its reference: the tests compare the
    two, ``experiments/bench_set_scene.py`` times them)."""
    groups, spheres = [], []
    for i in np.argsort(-radii, kind="stable"):
        for g in range(len(groups)):
            c, r = _bounding_sphere(centres[groups[g] + [i]], radii[groups[g] + [i]])
            if r <= max_radius:
                groups[g], spheres[g] = groups[g] + [int(i)], (c, r)
                break
        else:
            groups.append([int(i)])
            spheres.append((centres[i].copy(), float(radii[i]) * (1 + 1e-12) + 1e-12))
    order = np.array([i for g in groups for i in g], np.int64)
    start = np.concatenate([[0], np.cumsum([len(g) for g in groups])]).astype(np.int64)
    return order, np.array([c for c, _ in spheres]).reshape(-1, 3), np.array([r for _, r in spheres]), start


@dataclass(frozen=True)
class PointClusters:
    """Point balls in two levels of clusters for the kernels: the points sorted by fine voxel
    (:data:`FINE_VOXEL`) within coarse voxel (:data:`COARSE_VOXEL`); each fine cluster's points
    are ``xyz[fine_start[f]:fine_start[f + 1]]``, each coarse cluster's fine clusters
    ``fine_start[coarse_start[c]:...]``; every cluster has a bounding sphere of its balls."""

    xyz: np.ndarray
    radius: np.ndarray
    fine_centre: np.ndarray
    fine_radius: np.ndarray
    fine_start: np.ndarray
    coarse_centre: np.ndarray
    coarse_radius: np.ndarray
    coarse_start: np.ndarray
    fine_lo: np.ndarray  # (Cf, 3) the fine clusters' boxes (of the balls): a coarse cost's obstacles
    fine_hi: np.ndarray


#: Edge (m) of the voxels that group point balls into fine clusters, and how many fine voxels
#: along each axis make a coarse one (``experiments/bench_points.py`` compares choices).
FINE_VOXEL = 0.02
COARSE_FACTOR = 8


def _group_spheres(keys, centres, radii):
    """Bounding spheres of groups of spheres (rows sorted so that equal ``keys`` rows are
    adjacent): (group starts (G + 1,), centres (G, 3), radii (G,), boxes lo, hi (G, 3))."""
    n = len(keys)
    new = np.ones(n, bool)
    new[1:] = np.any(keys[1:] != keys[:-1], axis=1)
    start = np.flatnonzero(new)
    lo = np.minimum.reduceat(centres - radii[:, None], start, axis=0)
    hi = np.maximum.reduceat(centres + radii[:, None], start, axis=0)
    centre = (lo + hi) / 2
    member = np.cumsum(new) - 1
    reach = np.linalg.norm(centres - centre[member], axis=1) + radii
    radius = np.maximum.reduceat(reach, start) * (1 + 1e-12) + 1e-12
    return np.append(start, n).astype(np.int64), centre, radius, lo, hi


def point_clusters(xyz, radius, fine: float = FINE_VOXEL, factor: int = COARSE_FACTOR) -> PointClusters:
    """The two-level clusters of point balls (centres ``xyz`` (N, 3), radii (N,))."""
    xyz = np.asarray(xyz, float).reshape(-1, 3)
    radius = np.asarray(radius, float).reshape(-1)
    if not len(xyz):
        z3, z1 = np.zeros((0, 3)), np.zeros(0)
        return PointClusters(z3, z1, z3, z1, np.zeros(1, np.int64), z3, z1, np.zeros(1, np.int64), z3, z3)
    fkey = np.floor(xyz / fine).astype(np.int64)
    ckey = np.floor_divide(fkey, factor)
    order = np.lexsort((fkey[:, 2], fkey[:, 1], fkey[:, 0], ckey[:, 2], ckey[:, 1], ckey[:, 0]))
    xyz, radius, fkey, ckey = xyz[order], radius[order], fkey[order], ckey[order]
    fstart, fc, fr, flo, fhi = _group_spheres(np.hstack([ckey, fkey]), xyz, radius)
    cstart, cc, cr, _, _ = _group_spheres(ckey[fstart[:-1]], fc, fr)
    c = np.ascontiguousarray
    return PointClusters(c(xyz), c(radius), c(fc), c(fr), fstart, c(cc), c(cr), cstart, flo, fhi)


def _axis_angle(axis, angle) -> np.ndarray:
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    C = 1 - c
    return np.array([[c + x * x * C, x * y * C - z * s, x * z * C + y * s],
                     [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
                     [z * x * C - y * s, z * y * C + x * s, c + z * z * C]])


def _reach_matrix(model: SphereModel) -> np.ndarray:
    rho = np.zeros((8, 8))
    for k in range(8):
        own = model.outer_body == k
        rho[k, k] = float(np.max(np.linalg.norm(model.outer_center[own], axis=1) + model.outer_radius[own])) \
            if own.any() else 0.0
        for i in range(k - 1, -1, -1):
            rho[i, k] = float(np.linalg.norm(model.X_PF[i + 1][:3, 3])) + rho[i + 1, k]
    return rho * (1 + 1e-9) + np.triu(np.full((8, 8), 1e-9))


# --- compiled kernels ----------------------------------------------------------------------
@lru_cache(maxsize=1)
def _kernels():
    """The compiled kernels (numba is imported here, on first use)."""
    from .kernels import KERNELS

    return KERNELS


logger = logging.getLogger(__name__)
_warm = False


def _warm_up(tier: "SphereTier") -> None:
    """Call every kernel once on tiny inputs, so that numba compiles (on a new machine: about a
    minute, once; its cache is kept beside this file) or loads them here, when the first
    checker is built, and never inside a planner's time budget."""
    global _warm
    if _warm:
        return
    # loading the cached kernels takes a second or two; when it takes longer numba is compiling
    # them (a new machine, or a changed kernels.py): say so while it happens, once
    notice = threading.Timer(10.0, logger.warning, ("compiling the sphere tier's kernels (numba: about a minute, "
                                                   "once; cached in %s)", Path(__file__).parent / "__pycache__"))
    notice.daemon = True
    notice.start()
    try:
        _call_every_kernel(tier)
    finally:
        notice.cancel()
    _warm = True


def _call_every_kernel(tier: "SphereTier") -> None:
    q = np.zeros((1, 8))
    q[0, 0] = 1.57
    many = np.repeat(q, tier.PARALLEL_MIN, axis=0)
    for Q in (q, many):
        tier.classify(Q)
        tier.body_clearance(Q, np.full((len(Q), 8), 0.1))
        tier.advance(Q, Q + 1e-3, np.zeros(len(Q)), 1e-3)
        tier.classify_paths(Q, np.array([0, len(Q)]))
        tier.point_clearance(Q)


class SphereTier:
    """The sphere model in one scene: classification, clearance bounds and advancement.

    Args:
        model: the :class:`SphereModel` (default: the shipped one).
        padding: the checker's environment padding (m), kept from the scene's cuboids.
        threads: numba threads for the batched calls.
    """

    def __init__(self, model: SphereModel | None = None, *, padding: float = 0.0, threads: int = 2):
        self.model = model or SphereModel.load()
        self.padding = float(padding)
        self.threads = int(threads)
        m = self.model
        # primitives in body order; spheres grouped by primitive
        prims = np.unique(np.concatenate([m.outer_primitive, m.inner_primitive]))
        body_of = {int(g): int(m.outer_body[m.outer_primitive == g][0]) for g in prims}
        prims = sorted(prims.tolist(), key=lambda g: (body_of[g], g))
        oc, orad, ic, irad, pout, pin, pc, pr = [], [], [], [], [0], [0], [], []
        for g in prims:
            o = m.outer_primitive == g
            i = m.inner_primitive == g
            oc.append(m.outer_center[o])
            orad.append(m.outer_radius[o])
            ic.append(m.inner_center[i])
            irad.append(m.inner_radius[i])
            pout.append(pout[-1] + int(o.sum()))
            pin.append(pin[-1] + int(i.sum()))
            centre, radius = _bounding_sphere(m.outer_center[o], m.outer_radius[o])
            pc.append(centre)
            pr.append(radius)
        pbody = np.array([body_of[g] for g in prims], np.int64)
        # each primitive's box (a cylinder's bounding box) for the separating-axis bound; 1 for
        # a true box, 2 for a cylinder's box (a bound, never a proof of contact), 0 for a sphere
        self._gR = np.array([m.primitive_X[g][:3, :3] for g in prims])
        self._gp = np.array([m.primitive_X[g][:3, 3] for g in prims])
        self._gh = np.array([m.primitive_half[g] for g in prims])
        self._gobb = np.array([{0: 1, 1: 2}.get(int(m.primitive_type[g]), 0) for g in prims], np.int64)
        bprim = np.searchsorted(pbody, np.arange(9)).astype(np.int64)
        bc, br = np.zeros((8, 3)), np.zeros(8)
        for k in range(8):
            sel = m.outer_body == k
            if sel.any():
                bc[k], br[k] = _bounding_sphere(m.outer_center[sel], m.outer_radius[sel])
        c = np.ascontiguousarray
        self._robot = (c(m.X_WBase), c(m.X_PF), c(m.axes), c(bc), c(br), bprim, c(np.array(pc)), c(np.array(pr)),
                       np.array(pout, np.int64), np.array(pin, np.int64), c(np.vstack(oc)), c(np.concatenate(orad)),
                       c(np.vstack(ic)), c(np.concatenate(irad)))
        # each primitive's exact shape for the point balls: sdf kind (0 box, 1 cylinder, 2
        # sphere) and its parameters (half-extents; radius, half length; radius)
        self._gkind = np.array([int(m.primitive_type[g]) for g in prims], np.int64)
        self._gprm = np.array([m.primitive_half[g] if m.primitive_type[g] == 0 else
                               [m.primitive_half[g][0], m.primitive_half[g][2], 0.0] if m.primitive_type[g] == 1 else
                               [m.primitive_half[g][0], 0.0, 0.0] for g in prims], float)
        self.reach_matrix = m.reach_matrix
        base = m.X_WBase @ m.X_PF[0]
        #: joint 1's origin and the farthest any point of the arm gets from it (m)
        self._origin, self._reach = base[:3, 3].copy(), float(self.reach_matrix[0].max())
        self.set_scene(None)
        _warm_up(self)

    def set_scene(self, scene) -> None:
        """Add the cuboids of ``scene`` (or none) to the fixed geometry and its point balls to
        the point clusters."""
        self.scene = scene
        m = self.model
        types, Rs, ps, prms, masks, pads = [m.fixed_type], [m.fixed_R], [m.fixed_p], [m.fixed_param], [m.fixed_mask], \
            [np.zeros(len(m.fixed_type))]
        if scene is not None and scene.cuboids:
            n = len(scene.cuboids)
            R = np.empty((n, 3, 3))
            p = np.empty((n, 3))
            for i, cub in enumerate(scene.cuboids):
                X = cub.pose().GetAsMatrix4()
                R[i], p[i] = X[:3, :3], X[:3, 3]
            types.append(np.zeros(n, np.int64))
            Rs.append(R)
            ps.append(p)
            prms.append(np.array([np.asarray(cub.size, float) / 2 for cub in scene.cuboids]))
            masks.append(np.repeat(m.scene_mask[None], n, axis=0))
            pads.append(np.full(n, self.padding))
        etype, eR, ep = np.concatenate(types).astype(np.int64), np.concatenate(Rs), np.concatenate(ps)
        eprm, emask, epad = np.concatenate(prms), np.concatenate(masks), np.concatenate(pads)
        radius = np.where(etype == 0, np.linalg.norm(eprm, axis=1),
                          np.where(etype == 1, np.hypot(eprm[:, 0], eprm[:, 1]), eprm[:, 0]))
        order, cc, cr, cstart = _clusters(ep, radius)
        cmask = np.array([emask[order[a:b]].any(0) for a, b in zip(cstart[:-1], cstart[1:])], bool)
        cpad = np.array([epad[order[a:b]].max() for a, b in zip(cstart[:-1], cstart[1:])])
        (X_WBase, X_PF, axes, bc, br, bprim, pc, pr, pout, pin, oc, orad, ic, irad) = self._robot
        eh = np.where((etype == 1)[:, None], np.column_stack([eprm[:, 0], eprm[:, 0], eprm[:, 1]]), eprm)
        eobb = np.where(etype == 0, 1, np.where(etype == 1, 2, 0))
        pts = point_clusters(*self._scene_points(scene))
        self.points = pts
        floats = [X_WBase, X_PF, axes, bc, br, pc, pr, oc, orad, ic, irad, eR[order], ep[order], eprm[order],
                  epad[order], cc, cr, cpad, self._gR, self._gp, self._gh, eh[order],
                  pts.xyz, pts.radius, pts.fine_centre, pts.fine_radius, pts.coarse_centre, pts.coarse_radius,
                  self._gprm]
        sizes = [len(pc), len(oc), len(ic), len(etype), len(cc), len(m.self_pairs), len(pts.xyz),
                 len(pts.fine_radius), len(pts.coarse_radius)]
        ints = [np.array(sizes), bprim, pout, pin, etype[order], emask[order], m.self_pairs, cstart, cmask,
                self._gobb, eobb[order], pts.fine_start, pts.coarse_start, self._gkind, m.scene_mask]
        # two flat buffers: numba unboxes two arrays per call instead of a tuple of 26
        self._F = np.concatenate([np.asarray(a, float).ravel() for a in floats])
        self._I = np.concatenate([np.asarray(a).astype(np.int64).ravel() for a in ints])

    @property
    def buffers(self) -> tuple[np.ndarray, np.ndarray]:
        """``(F, I)``: the model and scene as the kernels take them (``kernels.unpack``), for
        compiled code that calls the kernels itself (:mod:`nicol_drake.planning.native`)."""
        return self._F, self._I

    def reachable(self, points) -> np.ndarray:
        """bool (N,): which balls of a :class:`~nicol_drake.scene.PointSet` the arm can come
        within the clearance cap of (the others are left out of the checks)."""
        return np.linalg.norm(points.xyz - self._origin, axis=1) - points.radius - self.padding \
            <= self._reach + CLEARANCE_CAP

    def _scene_points(self, scene) -> tuple[np.ndarray, np.ndarray]:
        """The scene's point balls the arm can reach: centres (N, 3) and radii plus the padding
        (N,). A ball farther from joint 1's origin than the arm's reach plus the clearance cap
        can never be near the arm and is left out (no answer changes)."""
        if scene is None or not scene.points:
            return np.zeros((0, 3)), np.zeros(0)
        near = [self.reachable(p) for p in scene.points]
        return (np.vstack([p.xyz[k] for p, k in zip(scene.points, near)]),
                np.concatenate([np.full(int(k.sum()), p.radius + self.padding) for p, k in zip(scene.points, near)]))

    @property
    def num_points(self) -> int:
        """Point balls in the kernels' structure (those the arm can reach)."""
        return len(self.points.xyz)

    def point_clearance(self, Q, cap: float = CLEARANCE_CAP) -> np.ndarray:
        """(N, 8) the exact clearance (m) of each moving body's primitives to the scene's point
        balls (signed distance at each point, less its radius and the padding), at most ``cap``:
        no bound is involved, this is the exact tier for points."""
        Q = np.ascontiguousarray(Q, dtype=float)
        return self._call("point_bodies", len(Q), Q, np.full((len(Q), 8), float(cap)), self._F, self._I)

    #: batches smaller than this run on the calling thread (a parallel launch costs ~50 us)
    PARALLEL_MIN = 64

    def _call(self, name, n, *args):
        k = _kernels()
        threads = max(1, min(self.threads, k["nb"].config.NUMBA_NUM_THREADS))
        if threads == 1 or n < self.PARALLEL_MIN:
            return k[name + "_serial"](*args, 1)
        k["nb"].set_num_threads(threads)
        return k[name](*args, threads)

    def classify(self, Q) -> np.ndarray:
        """int8 (N,): :data:`FREE`, :data:`COLLIDING` or :data:`UNKNOWN` for each row of ``Q``."""
        return self._call("classify", len(Q), np.ascontiguousarray(Q, dtype=float), self._F, self._I, MARGIN)

    def clearance(self, Q, cap: float = CLEARANCE_CAP) -> np.ndarray:
        """(N,) lower bounds (m) on Drake's clearance, at most ``cap`` (negative: may penetrate):
        the smallest of :meth:`body_clearance`."""
        return self.body_clearance(Q, np.full((len(Q), 8), float(cap))).min(axis=1)

    def body_clearance(self, Q, caps) -> np.ndarray:
        """(N, 8) per moving body: min(``caps`` (N, 8), a lower bound of its clearance to the
        obstacles and to the earlier bodies it is checked against)."""
        return self._call("clearance_bodies", len(Q), np.ascontiguousarray(Q, dtype=float),
                          np.ascontiguousarray(caps, dtype=float), self._F, self._I)

    def motion_bounds(self, Q1, Q2) -> np.ndarray:
        """(N, 8) ``b_k = sum_i |dq_i| rho[i, k]``: the fastest moving body ``k``'s points move per
        unit ``t`` on each segment (:attr:`SphereModel.reach_matrix`)."""
        return np.abs(np.asarray(Q2, float) - np.asarray(Q1, float)) @ self.reach_matrix

    def advance(self, Q1, Q2, T0, floor: float, max_steps: int = 400, bounds=None):
        """Conservative advancement on segments ``Q1[i] -> Q2[i]`` from ``T0[i]``: returns
        ``(t, status, steps)``; status :data:`CERTIFIED` (clearance >= ``floor`` on [T0, 1]) or
        :data:`STUCK` at ``t`` (the bound fell to ``floor`` there; [T0, t] is certified).
        ``bounds``: the segments' :meth:`motion_bounds` when the caller has them."""
        Q1 = np.ascontiguousarray(Q1, dtype=float)
        Q2 = np.ascontiguousarray(Q2, dtype=float)
        bounds = np.ascontiguousarray(self.motion_bounds(Q1, Q2) if bounds is None else bounds, dtype=float)
        return self._call("advance", 8 * len(Q1), Q1, Q2, np.ascontiguousarray(T0, dtype=float), float(floor), bounds,
                          int(max_steps), self._F, self._I, CLEARANCE_CAP)

    def classify_paths(self, samples, offsets, first_only: bool = True) -> np.ndarray:
        """Per path of stacked samples: 0 a sample is proven colliding, 1 all proven free, -1 else."""
        return self._call("classify_samples", len(samples), np.ascontiguousarray(samples, dtype=float),
                          np.ascontiguousarray(offsets, dtype=np.int64), self._F, self._I, MARGIN, bool(first_only))


__all__ = ["SphereModel", "SphereTier", "PointClusters", "point_clusters", "MARGIN", "FREE", "COLLIDING", "UNKNOWN", "CERTIFIED", "STUCK"]
