"""Compiled (numba) kernels of the sphere tier; see :mod:`nicol_drake.collision.spheres`.

Imported only when a sphere tier is first used (numba is heavy to import). Every kernel is
cached on disk by numba (``cache=True``), so a process loads them instead of compiling.
"""

import math

import numba as nb
import numpy as np
from numba import prange

njit = nb.njit(cache=True, fastmath=False, nogil=True)

#: The sphere tier's clearance bounds look at point balls one by one only in clusters that may
#: be nearer than this (m); farther clusters count with their bound (a looser lower bound, far
#: from the floor, where advancement takes long steps anyway). The exact tier looks at all.
POINT_EXACT_WITHIN = 0.01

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
def place(R, p, k, g, start, c, W, done):
    """World centres of the spheres start[g]:start[g + 1] (of body k) into W, once per configuration."""
    if not done[g]:
        for s in range(start[g], start[g + 1]):
            put(R, p, k, c[s], W, s)
        done[g] = True


@njit
def unpack(F, I):
    G, S, Si, E, C, P, Np, Cf, Ck = I[0], I[1], I[2], I[3], I[4], I[5], I[6], I[7], I[8]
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
    gR = F[o:o + 9 * G].reshape(G, 3, 3); o += 9 * G  # noqa: E702
    gp = F[o:o + 3 * G].reshape(G, 3); o += 3 * G  # noqa: E702
    gh = F[o:o + 3 * G].reshape(G, 3); o += 3 * G  # noqa: E702
    eh = F[o:o + 3 * E].reshape(E, 3); o += 3 * E  # noqa: E702
    xp = F[o:o + 3 * Np].reshape(Np, 3); o += 3 * Np  # noqa: E702
    xr = F[o:o + Np]; o += Np  # noqa: E702
    fc = F[o:o + 3 * Cf].reshape(Cf, 3); o += 3 * Cf  # noqa: E702
    fr = F[o:o + Cf]; o += Cf  # noqa: E702
    kc = F[o:o + 3 * Ck].reshape(Ck, 3); o += 3 * Ck  # noqa: E702
    kr = F[o:o + Ck]; o += Ck  # noqa: E702
    gprm = F[o:o + 3 * G].reshape(G, 3); o += 3 * G  # noqa: E702
    o = 9
    bprim = I[o:o + 9]; o += 9  # noqa: E702
    pout = I[o:o + G + 1]; o += G + 1  # noqa: E702
    pin = I[o:o + G + 1]; o += G + 1  # noqa: E702
    etype = I[o:o + E]; o += E  # noqa: E702
    emask = I[o:o + 8 * E].reshape(E, 8); o += 8 * E  # noqa: E702
    pairs = I[o:o + 2 * P].reshape(P, 2); o += 2 * P  # noqa: E702
    cstart = I[o:o + C + 1]; o += C + 1  # noqa: E702
    cmask = I[o:o + 8 * C].reshape(C, 8); o += 8 * C  # noqa: E702
    gobb = I[o:o + G]; o += G  # noqa: E702
    eobb = I[o:o + E]; o += E  # noqa: E702
    fstart = I[o:o + Cf + 1]; o += Cf + 1  # noqa: E702
    kstart = I[o:o + Ck + 1]; o += Ck + 1  # noqa: E702
    gkind = I[o:o + G]; o += G  # noqa: E702
    smask = I[o:o + 8]; o += 8  # noqa: E702
    # flat: a parallel loop cannot take a tuple nested in its arguments
    return (X_WBase, X_PF, axes, bc, br, bprim, pc, pr, pout, pin, oc, orad, ic, irad,
            etype, eR, ep, eprm, emask, epad, pairs, cc, cr, cstart, cmask, cpad,
            gR, gp, gh, eh, gobb, eobb, xp, xr, fc, fr, fstart, kc, kr, kstart, gkind, gprm, smask)

@njit
def sat_gap(Ra, pa, ha, Rb, pb, hb):
    """A lower bound of the distance between two boxes (world rotations whose columns are the
    axes, centres, half-extents): the largest gap along the 15 separating-axis candidates
    (negative when no axis separates them: then they overlap)."""
    d0, d1, d2 = pb[0] - pa[0], pb[1] - pa[1], pb[2] - pa[2]
    best = -1e300
    for m in range(15):
        if m < 3:
            l0, l1, l2 = Ra[0, m], Ra[1, m], Ra[2, m]
        elif m < 6:
            l0, l1, l2 = Rb[0, m - 3], Rb[1, m - 3], Rb[2, m - 3]
        else:
            i, j = (m - 6) // 3, (m - 6) % 3
            a0, a1, a2 = Ra[0, i], Ra[1, i], Ra[2, i]
            b0, b1, b2 = Rb[0, j], Rb[1, j], Rb[2, j]
            l0, l1, l2 = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
            n = math.sqrt(l0 * l0 + l1 * l1 + l2 * l2)
            if n < 1e-6:
                continue
            l0, l1, l2 = l0 / n, l1 / n, l2 / n
        ra = (ha[0] * abs(l0 * Ra[0, 0] + l1 * Ra[1, 0] + l2 * Ra[2, 0])
              + ha[1] * abs(l0 * Ra[0, 1] + l1 * Ra[1, 1] + l2 * Ra[2, 1])
              + ha[2] * abs(l0 * Ra[0, 2] + l1 * Ra[1, 2] + l2 * Ra[2, 2]))
        rb = (hb[0] * abs(l0 * Rb[0, 0] + l1 * Rb[1, 0] + l2 * Rb[2, 0])
              + hb[1] * abs(l0 * Rb[0, 1] + l1 * Rb[1, 1] + l2 * Rb[2, 1])
              + hb[2] * abs(l0 * Rb[0, 2] + l1 * Rb[1, 2] + l2 * Rb[2, 2]))
        gap = abs(l0 * d0 + l1 * d1 + l2 * d2) - ra - rb
        if gap > best:
            best = gap
    # the rounding of the normalised cross axes: keep the bound on the safe side
    return best - 1e-9


@njit
def obb_world(R, p, k, g, gR, gp, OR, Op, odone):
    """World box of primitive g (of body k), computed once per configuration."""
    if odone[g]:
        return
    for i in range(3):
        Op[g, i] = R[k, i, 0] * gp[g, 0] + R[k, i, 1] * gp[g, 1] + R[k, i, 2] * gp[g, 2] + p[k, i]
        for j in range(3):
            OR[g, i, j] = R[k, i, 0] * gR[g, 0, j] + R[k, i, 1] * gR[g, 1, j] + R[k, i, 2] * gR[g, 2, j]
    odone[g] = True


@njit
def points_min(k, R, p, B, br, bprim, pc, pr, P, pdone, gR, gp, OR, Op, odone, pts, best, stop_below, exact_within):
    """min(best, a lower bound of the clearance of moving body k's primitives to the point balls)
    through the two levels of point clusters; returns early once below stop_below.

    A fine cluster whose bound (the primitive's signed distance at the cluster's centre less the
    cluster's radius: signed distances are 1-Lipschitz) is at least exact_within counts with that
    bound; the others point by point (the signed distance of the primitive at each point less
    the ball's radius and the padding, exact). exact_within = inf: the exact clearance."""
    xp, xr, fc, fr, fstart, kc, kr, kstart, gkind, gprm, smask = pts
    if not smask[k]:
        return best
    for c in range(kc.shape[0]):
        if math.sqrt((B[k, 0] - kc[c, 0]) ** 2 + (B[k, 1] - kc[c, 1]) ** 2 + (B[k, 2] - kc[c, 2]) ** 2) \
                - kr[c] - br[k] >= best:
            continue
        for f in range(kstart[c], kstart[c + 1]):
            if math.sqrt((B[k, 0] - fc[f, 0]) ** 2 + (B[k, 1] - fc[f, 1]) ** 2 + (B[k, 2] - fc[f, 2]) ** 2) \
                    - fr[f] - br[k] >= best:
                continue
            for g in range(bprim[k], bprim[k + 1]):
                if not pdone[g]:
                    put(R, p, k, pc[g], P, g)
                    pdone[g] = True
                if math.sqrt((P[g, 0] - fc[f, 0]) ** 2 + (P[g, 1] - fc[f, 1]) ** 2 + (P[g, 2] - fc[f, 2]) ** 2) \
                        - fr[f] - pr[g] >= best:
                    continue
                obb_world(R, p, k, g, gR, gp, OR, Op, odone)
                # the cluster's sphere against the primitive itself (exact for the sphere)
                lb = sdf(gkind[g], OR[g], Op[g], gprm[g], fc[f, 0], fc[f, 1], fc[f, 2]) - fr[f]
                if lb >= best:
                    continue
                if lb >= exact_within:
                    best = lb
                    if best < stop_below:
                        return best
                    continue
                for i in range(fstart[f], fstart[f + 1]):
                    d = sdf(gkind[g], OR[g], Op[g], gprm[g], xp[i, 0], xp[i, 1], xp[i, 2]) - xr[i]
                    if d < best:
                        best = d
                        if best < stop_below:
                            return best
    return best


@njit
def proven_free(q, M, margin, S):
    """True when every checked pair at q is at least margin apart by the bounds (a threshold
    test: pairs whose bounding spheres are margin apart are never looked into)."""
    caps, best = S[11], S[12]
    for k in range(8):
        caps[k] = margin
    return not outer_min_bodies(q, M, margin, caps, S, best)


@njit
def outer_min_bodies(q, M, stop_below, caps, S, best):
    """Per moving body k, best[k] = min(caps[k], lower bound of its clearance to obstacles and
    to earlier checked bodies); True (early) once some best[k] < stop_below."""
    (X_WBase, X_PF, axes, bc, br, bprim, pc, pr, pout, pin, oc, orad, ic, irad,
     etype, eR, ep, eprm, emask, epad, pairs, cc, cr, cstart, cmask, cpad,
     gR, gp, gh, eh, gobb, eobb, xp, xr, fc, fr, fstart, kc, kr, kstart, gkind, gprm, smask) = M
    pts = (xp, xr, fc, fr, fstart, kc, kr, kstart, gkind, gprm, smask)
    R, p, B, P, pdone, W, wdone, Wi, OR, Op, odone, caps_, best_ = S
    fk(q, X_WBase, X_PF, axes, R, p)
    for k in range(8):
        put(R, p, k, bc[k], B, k)
    pdone[:] = False
    wdone[:] = False
    odone[:] = False
    for k in range(8):
        best[k] = caps[k]
    for k in range(7, -1, -1):
        for cl in range(cc.shape[0]):
            if not cmask[cl, k]:
                continue
            if math.sqrt((B[k, 0] - cc[cl, 0]) ** 2 + (B[k, 1] - cc[cl, 1]) ** 2 + (B[k, 2] - cc[cl, 2]) ** 2) \
                    - cr[cl] - br[k] - cpad[cl] >= best[k]:
                continue
            for e in range(cstart[cl], cstart[cl + 1]):
                if not emask[e, k]:
                    continue
                if sdf(etype[e], eR[e], ep[e], eprm[e], B[k, 0], B[k, 1], B[k, 2]) - br[k] - epad[e] >= best[k]:
                    continue
                for g in range(bprim[k], bprim[k + 1]):
                    if not pdone[g]:
                        put(R, p, k, pc[g], P, g)
                        pdone[g] = True
                    if sdf(etype[e], eR[e], ep[e], eprm[e], P[g, 0], P[g, 1], P[g, 2]) - pr[g] - epad[e] >= best[k]:
                        continue
                    gap = -1e300
                    if gobb[g] and eobb[e]:  # two boxes: the separating-axis gap bounds them too
                        obb_world(R, p, k, g, gR, gp, OR, Op, odone)
                        gap = sat_gap(OR[g], Op[g], gh[g], eR[e], ep[e], eh[e]) - epad[e]
                        if gap >= best[k]:
                            continue
                    place(R, p, k, g, pout, oc, W, wdone)
                    local = 1e300
                    for s in range(pout[g], pout[g + 1]):
                        d = sdf(etype[e], eR[e], ep[e], eprm[e], W[s, 0], W[s, 1], W[s, 2]) - orad[s] - epad[e]
                        if d < local:
                            local = d
                            if local <= gap:
                                break
                    d = max(local, gap)
                    if d < best[k]:
                        best[k] = d
                        if d < stop_below:
                            return True
        best[k] = points_min(k, R, p, B, br, bprim, pc, pr, P, pdone, gR, gp, OR, Op, odone, pts, best[k], stop_below,
                             POINT_EXACT_WITHIN)
        if best[k] < stop_below:
            return True
    for j in range(pairs.shape[0]):
        a, b = pairs[j, 0], pairs[j, 1]
        if math.sqrt((B[a, 0] - B[b, 0]) ** 2 + (B[a, 1] - B[b, 1]) ** 2 + (B[a, 2] - B[b, 2]) ** 2) - br[a] - br[b] >= best[b]:
            continue
        for g in range(bprim[a], bprim[a + 1]):
            if not pdone[g]:
                put(R, p, a, pc[g], P, g)
                pdone[g] = True
            for h in range(bprim[b], bprim[b + 1]):
                if not pdone[h]:
                    put(R, p, b, pc[h], P, h)
                    pdone[h] = True
                if math.sqrt((P[g, 0] - P[h, 0]) ** 2 + (P[g, 1] - P[h, 1]) ** 2 + (P[g, 2] - P[h, 2]) ** 2) - pr[g] - pr[h] >= best[b]:
                    continue
                gap = -1e300
                if gobb[g] and gobb[h]:
                    obb_world(R, p, a, g, gR, gp, OR, Op, odone)
                    obb_world(R, p, b, h, gR, gp, OR, Op, odone)
                    gap = sat_gap(OR[g], Op[g], gh[g], OR[h], Op[h], gh[h])
                    if gap >= best[b]:
                        continue
                place(R, p, a, g, pout, oc, W, wdone)
                place(R, p, b, h, pout, oc, W, wdone)
                local = 1e300
                for s in range(pout[g], pout[g + 1]):
                    for t in range(pout[h], pout[h + 1]):
                        d = math.sqrt((W[s, 0] - W[t, 0]) ** 2 + (W[s, 1] - W[t, 1]) ** 2 + (W[s, 2] - W[t, 2]) ** 2) - orad[s] - orad[t]
                        if d < local:
                            local = d
                d = max(local, gap)
                if d < best[b]:
                    best[b] = d
                    if d < stop_below:
                        return True
    return False

@njit
def inner_hit(q, M, margin, S):
    """True when an inner sphere overlaps an obstacle, or another checked body's inner
    sphere, by more than margin (then the primitives overlap: a proven collision). Called right
    after proven_free(q, ...) with the same q and S: its kinematics and placed centres are reused."""
    (X_WBase, X_PF, axes, bc, br, bprim, pc, pr, pout, pin, oc, orad, ic, irad,
     etype, eR, ep, eprm, emask, epad, pairs, cc, cr, cstart, cmask, cpad,
     gR, gp, gh, eh, gobb, eobb, xp, xr, fc, fr, fstart, kc, kr, kstart, gkind, gprm, smask) = M
    pts = (xp, xr, fc, fr, fstart, kc, kr, kstart, gkind, gprm, smask)
    R, p, B, P, pdone, W0, wdone, W, OR, Op, odone, caps_, best_ = S
    for k in range(8):
        for g in range(bprim[k], bprim[k + 1]):
            if not pdone[g]:
                put(R, p, k, pc[g], P, g)
                pdone[g] = True
    wdone[:] = False  # the flags now mark placed inner spheres (into W, the inner buffer)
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
                    if gobb[g] == 1 and eobb[e] == 1:  # two true boxes: no separating axis, they overlap
                        obb_world(R, p, k, g, gR, gp, OR, Op, odone)
                        if sat_gap(OR[g], Op[g], gh[g], eR[e], ep[e], eh[e]) - epad[e] < -margin:
                            return True
                    place(R, p, k, g, pin, ic, W, wdone)
                    for s in range(pin[g], pin[g + 1]):
                        if sdf(etype[e], eR[e], ep[e], eprm[e], W[s, 0], W[s, 1], W[s, 2]) - irad[s] - epad[e] < -margin:
                            return True
        if points_min(k, R, p, B, br, bprim, pc, pr, P, pdone, gR, gp, OR, Op, odone, pts, -margin, -margin,
                      1e300) < -margin:
            return True
    for j in range(pairs.shape[0]):
        a, b = pairs[j, 0], pairs[j, 1]
        for g in range(bprim[a], bprim[a + 1]):
            for h in range(bprim[b], bprim[b + 1]):
                if math.sqrt((P[g, 0] - P[h, 0]) ** 2 + (P[g, 1] - P[h, 1]) ** 2 + (P[g, 2] - P[h, 2]) ** 2) - pr[g] - pr[h] > -margin:
                    continue
                place(R, p, a, g, pin, ic, W, wdone)
                place(R, p, b, h, pin, ic, W, wdone)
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
            np.empty((M[10].shape[0], 3)), np.zeros(G, np.bool_), np.empty((M[12].shape[0], 3)),
            np.empty((G, 3, 3)), np.empty((G, 3)), np.zeros(G, np.bool_), np.empty(8), np.empty(8))

@njit
def chunks(n, parts):
    parts = max(1, min(parts, n))
    return np.linspace(0, n, parts + 1).astype(np.int64)

# --- batch kernels: a chunk worker each, run serially or over threads ---------------------------
@njit
def _classify_rows(Q, M, margin, lo, hi, out):
    S = scratch(M)
    for i in range(lo, hi):
        if proven_free(Q[i], M, margin, S):
            out[i] = 1
        elif inner_hit(Q[i], M, margin, S):
            out[i] = 0
        else:
            out[i] = -1


@njit
def _clearance_bodies_rows(Q, caps, M, lo, hi, out):
    S = scratch(M)
    best = np.empty(8)
    for i in range(lo, hi):
        outer_min_bodies(Q[i], M, -1e9, caps[i], S, best)
        for k in range(8):
            out[i, k] = best[k]


@njit
def _points_rows(Q, caps, M, lo, hi, out):
    """Exact clearance of each moving body to the point balls alone, capped (the exact tier for
    points: no bound is involved)."""
    (X_WBase, X_PF, axes, bc, br, bprim, pc, pr, pout, pin, oc, orad, ic, irad,
     etype, eR, ep, eprm, emask, epad, pairs, cc, cr, cstart, cmask, cpad,
     gR, gp, gh, eh, gobb, eobb, xp, xr, fc, fr, fstart, kc, kr, kstart, gkind, gprm, smask) = M
    pts = (xp, xr, fc, fr, fstart, kc, kr, kstart, gkind, gprm, smask)
    S = scratch(M)
    R, p, B, P, pdone, W, wdone, Wi, OR, Op, odone, caps_, best_ = S
    for i in range(lo, hi):
        fk(Q[i], X_WBase, X_PF, axes, R, p)
        for k in range(8):
            put(R, p, k, bc[k], B, k)
        pdone[:] = False
        odone[:] = False
        for k in range(8):
            out[i, k] = points_min(k, R, p, B, br, bprim, pc, pr, P, pdone, gR, gp, OR, Op, odone, pts, caps[i, k],
                                   -1e300, 1e300)


@njit
def advance_one(q1, q2, t0, floor, b, max_steps, M, cap, S):
    """Conservative advancement on q1 -> q2 from t0; b (8,): the fastest a point of moving body
    k moves per unit t (relative to everything it is checked against). Returns (t, status,
    steps): status 1 when t reached 1, 0 when some body's bound fell to floor at t."""
    dq = q2 - q1
    t = t0
    q = np.empty(8)
    caps = np.empty(8)
    best = np.empty(8)
    for it in range(max_steps):
        for j in range(8):
            q[j] = q1[j] + t * dq[j]
            # no need to know a clearance beyond what reaches the end in one step
            caps[j] = min(cap, floor + b[j] * (1.0 - t) * (1.0 + 1e-9) + 1e-9)
        if outer_min_bodies(q, M, floor + 1e-9, caps, S, best):
            return t, 0, it + 1
        step = 2.0
        for k in range(8):
            if b[k] > 0.0:
                step = min(step, (best[k] - floor) / b[k])
        t += step
        if t >= 1.0:
            return 1.0, 1, it + 1
    return t, 0, max_steps


@njit
def _advance_rows(Q1, Q2, T0, floor, bounds, max_steps, M, cap, lo, hi, t_out, status, steps):
    S = scratch(M)
    for i in range(lo, hi):
        if bounds[i].max() <= 0.0:  # a zero-length segment: its point is the caller's to check
            t_out[i], status[i], steps[i] = 1.0, 1, 0
            continue
        t, st, k = advance_one(Q1[i], Q2[i], T0[i], floor, bounds[i], max_steps, M, cap, S)
        t_out[i], status[i], steps[i] = t, st, k


@njit
def _classify_paths_rows(P, offsets, M, margin, first_only, lo, hi, out):
    S = scratch(M)
    for i in range(lo, hi):
        res = 1
        for r in range(offsets[i], offsets[i + 1]):
            if proven_free(P[r], M, margin, S):
                continue
            if inner_hit(P[r], M, margin, S):
                res = 0
                if first_only:
                    break
            elif res == 1:
                res = -1
        out[i] = res


def _entries(parallel: bool):
    """The entry points: ``parallel`` splits the rows into ``parts`` chunks over threads."""
    loop = prange if parallel else range
    jit = nb.njit(cache=True, parallel=parallel, nogil=True)

    def classify(Q, F, I, margin, parts):
        M = unpack(F, I)
        out = np.empty(Q.shape[0], np.int8)
        ch = chunks(Q.shape[0], parts)
        for c in loop(ch.shape[0] - 1):
            _classify_rows(Q, M, margin, ch[c], ch[c + 1], out)
        return out

    def clearance_bodies(Q, caps, F, I, parts):
        M = unpack(F, I)
        out = np.empty((Q.shape[0], 8))
        ch = chunks(Q.shape[0], parts)
        for c in loop(ch.shape[0] - 1):
            _clearance_bodies_rows(Q, caps, M, ch[c], ch[c + 1], out)
        return out

    def advance(Q1, Q2, T0, floor, bounds, max_steps, F, I, cap, parts):
        M = unpack(F, I)
        n = Q1.shape[0]
        t_out = np.empty(n)
        status = np.empty(n, np.int8)
        steps = np.empty(n, np.int64)
        ch = chunks(n, parts)
        for c in loop(ch.shape[0] - 1):
            _advance_rows(Q1, Q2, T0, floor, bounds, max_steps, M, cap, ch[c], ch[c + 1], t_out, status, steps)
        return t_out, status, steps

    def point_bodies(Q, caps, F, I, parts):
        M = unpack(F, I)
        out = np.empty((Q.shape[0], 8))
        ch = chunks(Q.shape[0], parts)
        for c in loop(ch.shape[0] - 1):
            _points_rows(Q, caps, M, ch[c], ch[c + 1], out)
        return out

    def classify_samples(P, offsets, F, I, margin, first_only, parts):
        M = unpack(F, I)
        n = offsets.shape[0] - 1
        out = np.empty(n, np.int8)
        ch = chunks(n, parts)
        for c in loop(ch.shape[0] - 1):
            _classify_paths_rows(P, offsets, M, margin, first_only, ch[c], ch[c + 1], out)
        return out

    suffix = "" if parallel else "_serial"
    return {f.__name__ + suffix: jit(f) for f in (classify, clearance_bodies, advance, classify_samples,
                                                            point_bodies)}


KERNELS = {"nb": nb, **_entries(True), **_entries(False)}
