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

For a straight joint-space segment ``q(t) = q1 + t (q2 - q1)``, ``t`` in [0, 1], no point of the
arm moves faster than ``b = sum_i |q2_i - q1_i| R_i`` (per unit ``t``), where ``R_i``
(:attr:`SphereModel.reach`) bounds the distance of any outer sphere's point beyond joint ``i``
from joint ``i``'s axis over all configurations of the later joints; so the distance between two
checked bodies, or a body and an obstacle, shrinks no faster than ``b``. The kernel
:meth:`SphereTier.advance` steps ``t += (d - floor) / b`` from the clearance bound ``d``: on every
interval so crossed the clearance stays at least ``floor`` (conservative advancement). It stops
where the bound falls to ``floor`` and hands that ``t`` back, for Drake's exact distances.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .errors import FormatError
from .resources import models_dir

#: Decisions of the sphere tier are made only with this much to spare (m).
MARGIN = 5e-5
FREE, COLLIDING, UNKNOWN = 1, 0, -1
#: Clearance bounds are computed up to this distance (m); farther pairs are not looked at.
CLEARANCE_CAP = 0.3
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
    def reach(self) -> np.ndarray:
        """(8,) ``R_i``: an upper bound, over all configurations, of the distance from joint
        ``i``'s origin (a point of its axis) to any point of an outer sphere of a body beyond it.

        ``D_7 = max |c - o_7| + r`` over body 7's spheres (joint origins are fixed in their parent
        body); ``D_i = max(own spheres of body i, |o_{i+1} - o_i| + D_{i+1})``: a point beyond
        joint ``i + 1`` is at most ``D_{i+1}`` from ``o_{i+1}``, which is fixed in body ``i``."""
        return _reach(self)


def _bounding_sphere(centres, radii) -> tuple[np.ndarray, float]:
    """A sphere containing the spheres (centres (n, 3), radii (n,)): centred on their box."""
    lo = (centres - radii[:, None]).min(0)
    hi = (centres + radii[:, None]).max(0)
    centre = (lo + hi) / 2
    return centre, float(np.max(np.linalg.norm(centres - centre, axis=1) + radii)) * (1 + 1e-12) + 1e-12


def _clusters(centres, radii, max_radius: float = 0.3):
    """Group obstacles (bounding spheres) greedily into clusters of radius <= ``max_radius``
    (an obstacle larger than that is a cluster of its own). Returns the item order, the
    clusters' centres (C, 3) and radii (C,), and their item ranges (C + 1,) in that order."""
    groups: list[list[int]] = []
    spheres: list[tuple[np.ndarray, float]] = []
    for i in np.argsort(-radii, kind="stable"):
        placed = False
        for g, (c, r) in enumerate(spheres):
            members = groups[g] + [int(i)]
            nc, nr = _bounding_sphere(centres[members], radii[members])
            if nr <= max_radius:
                groups[g], spheres[g] = members, (nc, nr)
                placed = True
                break
        if not placed:
            groups.append([int(i)])
            spheres.append((centres[i].copy(), float(radii[i]) * (1 + 1e-12) + 1e-12))
    order = np.array([i for g in groups for i in g], np.int64)
    start = np.concatenate([[0], np.cumsum([len(g) for g in groups])]).astype(np.int64)
    return order, np.array([c for c, _ in spheres]).reshape(-1, 3), np.array([r for _, r in spheres]), start


def _axis_angle(axis, angle) -> np.ndarray:
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    C = 1 - c
    return np.array([[c + x * x * C, x * y * C - z * s, x * z * C + y * s],
                     [y * x * C + z * s, c + y * y * C, y * z * C - x * s],
                     [z * x * C - y * s, z * y * C + x * s, c + z * z * C]])


def _reach(model: SphereModel) -> np.ndarray:
    D = np.zeros(8)
    for k in range(7, -1, -1):
        own = model.outer_body == k
        # joint k's origin in body k's frame is the origin (the child frame is the joint frame)
        d_own = float(np.max(np.linalg.norm(model.outer_center[own], axis=1) + model.outer_radius[own])) if own.any() else 0.0
        d_next = float(np.linalg.norm(model.X_PF[k + 1][:3, 3]) + D[k + 1]) if k < 7 else 0.0
        D[k] = max(d_own, d_next)
    return D * (1 + 1e-9) + 1e-9


# --- compiled kernels ----------------------------------------------------------------------
@lru_cache(maxsize=1)
def _kernels():
    """Compile (or load from numba's cache) the kernels; numba is imported here only."""
    import numba as nb
    from numba import prange

    njit = nb.njit(cache=True, fastmath=False, nogil=True)

    @njit
    def fk(q, X_WBase, X_PF, axes, R_out, p_out):
        R = np.empty((3, 3))
        p = np.empty(3)
        T = np.empty((3, 3))
        Rot = np.empty((3, 3))
        for i in range(3):
            p[i] = X_WBase[i, 3]
            for j in range(3):
                R[i, j] = X_WBase[i, j]
        for k in range(8):
            A = X_PF[k]
            # (R, p) <- (R, p) * A * Rot(axis_k, q_k)
            for i in range(3):
                p[i] = R[i, 0] * A[0, 3] + R[i, 1] * A[1, 3] + R[i, 2] * A[2, 3] + p[i]
            for i in range(3):
                for j in range(3):
                    T[i, j] = R[i, 0] * A[0, j] + R[i, 1] * A[1, j] + R[i, 2] * A[2, j]
            x, y, z = axes[k, 0], axes[k, 1], axes[k, 2]
            c, s = math.cos(q[k]), math.sin(q[k])
            C = 1.0 - c
            Rot[0, 0] = c + x * x * C
            Rot[0, 1] = x * y * C - z * s
            Rot[0, 2] = x * z * C + y * s
            Rot[1, 0] = y * x * C + z * s
            Rot[1, 1] = c + y * y * C
            Rot[1, 2] = y * z * C - x * s
            Rot[2, 0] = z * x * C - y * s
            Rot[2, 1] = z * y * C + x * s
            Rot[2, 2] = c + z * z * C
            for i in range(3):
                for j in range(3):
                    R[i, j] = T[i, 0] * Rot[0, j] + T[i, 1] * Rot[1, j] + T[i, 2] * Rot[2, j]
            for i in range(3):
                p_out[k, i] = p[i]
                for j in range(3):
                    R_out[k, i, j] = R[i, j]

    @njit
    def sdf(kind, R, p, prm, x0, x1, x2):
        # point into the shape frame: l = R^T (x - p)
        d0, d1, d2 = x0 - p[0], x1 - p[1], x2 - p[2]
        l0 = R[0, 0] * d0 + R[1, 0] * d1 + R[2, 0] * d2
        l1 = R[0, 1] * d0 + R[1, 1] * d1 + R[2, 1] * d2
        l2 = R[0, 2] * d0 + R[1, 2] * d1 + R[2, 2] * d2
        if kind == 0:
            a = abs(l0) - prm[0]
            b = abs(l1) - prm[1]
            c = abs(l2) - prm[2]
            out = math.sqrt(max(a, 0.0) ** 2 + max(b, 0.0) ** 2 + max(c, 0.0) ** 2)
            return out + min(max(a, max(b, c)), 0.0)
        if kind == 1:
            a = math.sqrt(l0 * l0 + l1 * l1) - prm[0]
            b = abs(l2) - prm[1]
            return math.sqrt(max(a, 0.0) ** 2 + max(b, 0.0) ** 2) + min(max(a, b), 0.0)
        return math.sqrt(l0 * l0 + l1 * l1 + l2 * l2) - prm[0]

    @njit
    def put(R, p, k, c, out, i):
        for j in range(3):
            out[i, j] = R[k, j, 0] * c[0] + R[k, j, 1] * c[1] + R[k, j, 2] * c[2] + p[k, j]

    # M: (X_WBase, X_PF, axes,                       kinematics
    #     bc, br, bprim,                             per body: bounding sphere, primitive range
    #     pc, pr, pout, pin,                         per primitive: bounding sphere, sphere ranges
    #     oc, orad, ic, irad,                        outer and inner spheres (body frames)
    #     etype, eR, ep, eprm, emask, epad,          obstacles (exact shapes)
    #     pairs,                                     checked pairs of moving bodies
    #     cc, cr, cstart, cmask, cpad)               obstacle clusters: bounding sphere, item range

    @njit
    def unpack(F, I):
        G, S, Si, E, C, P = I[0], I[1], I[2], I[3], I[4], I[5]
        o = 0
        X_WBase = F[o:o + 16].reshape(4, 4); o += 16  # noqa: E702
        X_PF = F[o:o + 128].reshape(8, 4, 4); o += 128  # noqa: E702
        axes = F[o:o + 24].reshape(8, 3); o += 24  # noqa: E702
        bc = F[o:o + 24].reshape(8, 3); o += 24  # noqa: E702
        br = F[o:o + 8]; o += 8  # noqa: E702
        pc = F[o:o + 3 * G].reshape(G, 3); o += 3 * G  # noqa: E702
        pr = F[o:o + G]; o += G  # noqa: E702
        oc = F[o:o + 3 * S].reshape(S, 3); o += 3 * S  # noqa: E702
        orad = F[o:o + S]; o += S  # noqa: E702
        ic = F[o:o + 3 * Si].reshape(Si, 3); o += 3 * Si  # noqa: E702
        irad = F[o:o + Si]; o += Si  # noqa: E702
        eR = F[o:o + 9 * E].reshape(E, 3, 3); o += 9 * E  # noqa: E702
        ep = F[o:o + 3 * E].reshape(E, 3); o += 3 * E  # noqa: E702
        eprm = F[o:o + 3 * E].reshape(E, 3); o += 3 * E  # noqa: E702
        epad = F[o:o + E]; o += E  # noqa: E702
        cc = F[o:o + 3 * C].reshape(C, 3); o += 3 * C  # noqa: E702
        cr = F[o:o + C]; o += C  # noqa: E702
        cpad = F[o:o + C]; o += C  # noqa: E702
        o = 6
        bprim = I[o:o + 9]; o += 9  # noqa: E702
        pout = I[o:o + G + 1]; o += G + 1  # noqa: E702
        pin = I[o:o + G + 1]; o += G + 1  # noqa: E702
        etype = I[o:o + E]; o += E  # noqa: E702
        emask = I[o:o + 8 * E].reshape(E, 8); o += 8 * E  # noqa: E702
        pairs = I[o:o + 2 * P].reshape(P, 2); o += 2 * P  # noqa: E702
        cstart = I[o:o + C + 1]; o += C + 1  # noqa: E702
        cmask = I[o:o + 8 * C].reshape(C, 8); o += 8 * C  # noqa: E702
        return (X_WBase, X_PF, axes, bc, br, bprim, pc, pr, pout, pin, oc, orad, ic, irad,
                etype, eR, ep, eprm, emask, epad, pairs, cc, cr, cstart, cmask, cpad)

    @njit
    def outer_min(q, M, stop_below, cap, S):
        """min(cap, clearance lower bound at q); returns early, with a value < stop_below, once
        the bound falls below stop_below. Pairs whose bounding spheres are >= the current best
        apart are skipped, so with cap = a threshold this is a threshold test."""
        (X_WBase, X_PF, axes, bc, br, bprim, pc, pr, pout, pin, oc, orad, ic, irad,
         etype, eR, ep, eprm, emask, epad, pairs, cc, cr, cstart, cmask, cpad) = M
        R, p, B, P, pdone, W, wdone, Wi = S
        fk(q, X_WBase, X_PF, axes, R, p)
        for k in range(8):
            put(R, p, k, bc[k], B, k)
        pdone[:] = False
        wdone[:] = False
        best = cap
        for k in range(7, -1, -1):
            for cl in range(cc.shape[0]):
                if not cmask[cl, k]:
                    continue
                if math.sqrt((B[k, 0] - cc[cl, 0]) ** 2 + (B[k, 1] - cc[cl, 1]) ** 2 + (B[k, 2] - cc[cl, 2]) ** 2) \
                        - cr[cl] - br[k] - cpad[cl] >= best:
                    continue
                for e in range(cstart[cl], cstart[cl + 1]):
                    if not emask[e, k]:
                        continue
                    if sdf(etype[e], eR[e], ep[e], eprm[e], B[k, 0], B[k, 1], B[k, 2]) - br[k] - epad[e] >= best:
                        continue
                    for g in range(bprim[k], bprim[k + 1]):
                        if not pdone[g]:
                            put(R, p, k, pc[g], P, g)
                            pdone[g] = True
                        if sdf(etype[e], eR[e], ep[e], eprm[e], P[g, 0], P[g, 1], P[g, 2]) - pr[g] - epad[e] >= best:
                            continue
                        if not wdone[g]:
                            for s in range(pout[g], pout[g + 1]):
                                put(R, p, k, oc[s], W, s)
                            wdone[g] = True
                        for s in range(pout[g], pout[g + 1]):
                            d = sdf(etype[e], eR[e], ep[e], eprm[e], W[s, 0], W[s, 1], W[s, 2]) - orad[s] - epad[e]
                            if d < best:
                                best = d
                                if best < stop_below:
                                    return best
        for j in range(pairs.shape[0]):
            a, b = pairs[j, 0], pairs[j, 1]
            if math.sqrt((B[a, 0] - B[b, 0]) ** 2 + (B[a, 1] - B[b, 1]) ** 2 + (B[a, 2] - B[b, 2]) ** 2) - br[a] - br[b] >= best:
                continue
            for g in range(bprim[a], bprim[a + 1]):
                if not pdone[g]:
                    put(R, p, a, pc[g], P, g)
                    pdone[g] = True
                for h in range(bprim[b], bprim[b + 1]):
                    if not pdone[h]:
                        put(R, p, b, pc[h], P, h)
                        pdone[h] = True
                    if math.sqrt((P[g, 0] - P[h, 0]) ** 2 + (P[g, 1] - P[h, 1]) ** 2 + (P[g, 2] - P[h, 2]) ** 2) - pr[g] - pr[h] >= best:
                        continue
                    if not wdone[g]:
                        for s in range(pout[g], pout[g + 1]):
                            put(R, p, a, oc[s], W, s)
                        wdone[g] = True
                    if not wdone[h]:
                        for s in range(pout[h], pout[h + 1]):
                            put(R, p, b, oc[s], W, s)
                        wdone[h] = True
                    for s in range(pout[g], pout[g + 1]):
                        for t in range(pout[h], pout[h + 1]):
                            d = math.sqrt((W[s, 0] - W[t, 0]) ** 2 + (W[s, 1] - W[t, 1]) ** 2 + (W[s, 2] - W[t, 2]) ** 2) - orad[s] - orad[t]
                            if d < best:
                                best = d
                                if best < stop_below:
                                    return best
        return best

    @njit
    def inner_hit(q, M, margin, S):
        """True when an inner sphere overlaps an obstacle, or another checked body's inner
        sphere, by more than margin (then the primitives overlap: a proven collision)."""
        (X_WBase, X_PF, axes, bc, br, bprim, pc, pr, pout, pin, oc, orad, ic, irad,
         etype, eR, ep, eprm, emask, epad, pairs, cc, cr, cstart, cmask, cpad) = M
        R, p, B, P, pdone, W0, wdone, W = S
        fk(q, X_WBase, X_PF, axes, R, p)
        for k in range(8):
            put(R, p, k, bc[k], B, k)
        for k in range(8):
            for g in range(bprim[k], bprim[k + 1]):
                put(R, p, k, pc[g], P, g)
        wdone[:] = False
        for k in range(7, -1, -1):
            for cl in range(cc.shape[0]):
                if not cmask[cl, k]:
                    continue
                if math.sqrt((B[k, 0] - cc[cl, 0]) ** 2 + (B[k, 1] - cc[cl, 1]) ** 2 + (B[k, 2] - cc[cl, 2]) ** 2) \
                        - cr[cl] - br[k] - cpad[cl] > -margin:
                    continue
                for e in range(cstart[cl], cstart[cl + 1]):
                    if not emask[e, k]:
                        continue
                    if sdf(etype[e], eR[e], ep[e], eprm[e], B[k, 0], B[k, 1], B[k, 2]) - br[k] - epad[e] > -margin:
                        continue
                    for g in range(bprim[k], bprim[k + 1]):
                        if sdf(etype[e], eR[e], ep[e], eprm[e], P[g, 0], P[g, 1], P[g, 2]) - pr[g] - epad[e] > -margin:
                            continue
                        if not wdone[g]:
                            for s in range(pin[g], pin[g + 1]):
                                put(R, p, k, ic[s], W, s)
                            wdone[g] = True
                        for s in range(pin[g], pin[g + 1]):
                            if sdf(etype[e], eR[e], ep[e], eprm[e], W[s, 0], W[s, 1], W[s, 2]) - irad[s] - epad[e] < -margin:
                                return True
        for j in range(pairs.shape[0]):
            a, b = pairs[j, 0], pairs[j, 1]
            for g in range(bprim[a], bprim[a + 1]):
                for h in range(bprim[b], bprim[b + 1]):
                    if math.sqrt((P[g, 0] - P[h, 0]) ** 2 + (P[g, 1] - P[h, 1]) ** 2 + (P[g, 2] - P[h, 2]) ** 2) - pr[g] - pr[h] > -margin:
                        continue
                    if not wdone[g]:
                        for s in range(pin[g], pin[g + 1]):
                            put(R, p, a, ic[s], W, s)
                        wdone[g] = True
                    if not wdone[h]:
                        for s in range(pin[h], pin[h + 1]):
                            put(R, p, b, ic[s], W, s)
                        wdone[h] = True
                    for s in range(pin[g], pin[g + 1]):
                        for t in range(pin[h], pin[h + 1]):
                            d = math.sqrt((W[s, 0] - W[t, 0]) ** 2 + (W[s, 1] - W[t, 1]) ** 2 + (W[s, 2] - W[t, 2]) ** 2)
                            if d - irad[s] - irad[t] < -margin:
                                return True
        return False

    @njit
    def scratch(M):
        G = M[6].shape[0]
        return (np.empty((8, 3, 3)), np.empty((8, 3)), np.empty((8, 3)), np.empty((G, 3)), np.zeros(G, np.bool_),
                np.empty((M[10].shape[0], 3)), np.zeros(G, np.bool_), np.empty((M[12].shape[0], 3)))

    @njit
    def chunks(n, parts):
        parts = max(1, min(parts, n))
        return np.linspace(0, n, parts + 1).astype(np.int64)

    def classify(Q, F, I, margin, parts):
        M = unpack(F, I)
        n = Q.shape[0]
        out = np.empty(n, np.int8)
        bounds = chunks(n, parts)
        for c in prange(bounds.shape[0] - 1):
            S = scratch(M)
            for i in range(bounds[c], bounds[c + 1]):
                if outer_min(Q[i], M, margin, margin, S) >= margin:
                    out[i] = 1
                elif inner_hit(Q[i], M, margin, S):
                    out[i] = 0
                else:
                    out[i] = -1
        return out

    def clearance(Q, F, I, cap, parts):
        M = unpack(F, I)
        n = Q.shape[0]
        out = np.empty(n)
        bounds = chunks(n, parts)
        for c in prange(bounds.shape[0] - 1):
            S = scratch(M)
            for i in range(bounds[c], bounds[c + 1]):
                out[i] = outer_min(Q[i], M, -1e9, cap, S)
        return out

    @njit
    def advance_one(q1, q2, t0, floor, b, max_steps, M, cap, S):
        dq = q2 - q1
        t = t0
        q = np.empty(8)
        for it in range(max_steps):
            for j in range(8):
                q[j] = q1[j] + t * dq[j]
            # no need to know the clearance beyond what reaches the end in one step
            need = min(cap, floor + b * (1.0 - t) * (1.0 + 1e-9) + 1e-9)
            d = outer_min(q, M, floor + 1e-9, need, S)
            if d <= floor + 1e-9:
                return t, 0, it + 1
            t += (d - floor) / b
            if t >= 1.0:
                return 1.0, 1, it + 1
        return t, 0, max_steps

    def advance(Q1, Q2, T0, floor, bounds, max_steps, F, I, cap, parts):
        M = unpack(F, I)
        n = Q1.shape[0]
        t_out = np.empty(n)
        status = np.empty(n, np.int8)
        steps = np.empty(n, np.int64)
        ch = chunks(n, parts)
        for c in prange(ch.shape[0] - 1):
            S = scratch(M)
            for i in range(ch[c], ch[c + 1]):
                if bounds[i] <= 0.0:  # a zero-length segment: its point is the caller's to check
                    t_out[i], status[i], steps[i] = 1.0, 1, 0
                    continue
                t, st, k = advance_one(Q1[i], Q2[i], T0[i], floor, bounds[i], max_steps, M, cap, S)
                t_out[i], status[i], steps[i] = t, st, k
        return t_out, status, steps

    def classify_samples(P, offsets, F, I, margin, first_only, parts):
        """Per path (rows offsets[i]:offsets[i+1] of P): 0 when a sample is proven colliding, 1
        when every sample is proven free, -1 otherwise; with first_only, stop at the first
        colliding sample."""
        M = unpack(F, I)
        n = offsets.shape[0] - 1
        out = np.empty(n, np.int8)
        ch = chunks(n, parts)
        for c in prange(ch.shape[0] - 1):
            S = scratch(M)
            for i in range(ch[c], ch[c + 1]):
                res = 1
                for r in range(offsets[i], offsets[i + 1]):
                    if outer_min(P[r], M, margin, margin, S) >= margin:
                        continue
                    if inner_hit(P[r], M, margin, S):
                        res = 0
                        if first_only:
                            break
                    elif res == 1:
                        res = -1
                out[i] = res
        return out

    out = {"nb": nb}
    for fn in (classify, clearance, advance, classify_samples):
        out[fn.__name__] = nb.njit(cache=True, parallel=True, nogil=True)(fn)
        out[fn.__name__ + "_serial"] = nb.njit(cache=True, nogil=True)(fn)
    return out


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
        self.reach = m.reach
        self.set_scene(None)

    def set_scene(self, scene) -> None:
        """Add the cuboids of ``scene`` (or none) to the fixed geometry."""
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
        floats = [X_WBase, X_PF, axes, bc, br, pc, pr, oc, orad, ic, irad, eR[order], ep[order], eprm[order],
                  epad[order], cc, cr, cpad]
        sizes = [len(pc), len(oc), len(ic), len(etype), len(cc), len(m.self_pairs)]
        ints = [np.array(sizes), bprim, pout, pin, etype[order], emask[order], m.self_pairs, cstart, cmask]
        # two flat buffers: numba unboxes two arrays per call instead of a tuple of 26
        self._F = np.concatenate([np.asarray(a, float).ravel() for a in floats])
        self._I = np.concatenate([np.asarray(a).astype(np.int64).ravel() for a in ints])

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
        """(N,) lower bounds (m) on Drake's clearance, at most ``cap`` (negative: may penetrate)."""
        return self._call("clearance", len(Q), np.ascontiguousarray(Q, dtype=float), self._F, self._I, float(cap))

    def motion_bounds(self, Q1, Q2) -> np.ndarray:
        """(N,) ``b = sum_i |dq_i| R_i``: the fastest any point of the arm moves per unit ``t``."""
        return np.abs(np.asarray(Q2, float) - np.asarray(Q1, float)) @ self.reach

    def advance(self, Q1, Q2, T0, floor: float, max_steps: int = 400):
        """Conservative advancement on segments ``Q1[i] -> Q2[i]`` from ``T0[i]``: returns
        ``(t, status, steps)``; status :data:`CERTIFIED` (clearance >= ``floor`` on [T0, 1]) or
        :data:`STUCK` at ``t`` (the bound fell to ``floor`` there; [T0, t] is certified)."""
        Q1 = np.ascontiguousarray(Q1, dtype=float)
        Q2 = np.ascontiguousarray(Q2, dtype=float)
        bounds = self.motion_bounds(Q1, Q2)
        return self._call("advance", 8 * len(Q1), Q1, Q2, np.ascontiguousarray(T0, dtype=float), float(floor), bounds,
                          int(max_steps), self._F, self._I, CLEARANCE_CAP)

    def classify_paths(self, samples, offsets, first_only: bool = True) -> np.ndarray:
        """Per path of stacked samples: 0 a sample is proven colliding, 1 all proven free, -1 else."""
        return self._call("classify_samples", len(samples), np.ascontiguousarray(samples, dtype=float),
                          np.ascontiguousarray(offsets, dtype=np.int64), self._F, self._I, MARGIN, bool(first_only))


__all__ = ["SphereModel", "SphereTier", "MARGIN", "FREE", "COLLIDING", "UNKNOWN", "CERTIFIED", "STUCK"]
