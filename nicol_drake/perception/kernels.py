"""Compiled (numba) kernels of the perception pipeline (:mod:`.cloud`); imported on first use
and cached on disk by numba."""

import math

import numba as nb
import numpy as np

from ..collision.kernels import sdf

njit = nb.njit(cache=True, fastmath=False, nogil=True)


@njit
def _near_body(x0, x1, x2, margin, ftype, fR, fp, fprm, fr, sc, sr, gc, gr, gstart):
    """Whether the point is within ``margin`` of a fixed primitive (bounding radius ``fr``) or a
    sphere; the spheres come in groups (``gstart``) with bounding spheres (``gc``, ``gr``)."""
    for g in range(gc.shape[0]):
        if math.sqrt((x0 - gc[g, 0]) ** 2 + (x1 - gc[g, 1]) ** 2 + (x2 - gc[g, 2]) ** 2) - gr[g] > margin:
            continue
        for s in range(gstart[g], gstart[g + 1]):
            if math.sqrt((x0 - sc[s, 0]) ** 2 + (x1 - sc[s, 1]) ** 2 + (x2 - sc[s, 2]) ** 2) - sr[s] <= margin:
                return True
    for f in range(ftype.shape[0]):
        if math.sqrt((x0 - fp[f, 0]) ** 2 + (x1 - fp[f, 1]) ** 2 + (x2 - fp[f, 2]) ** 2) - fr[f] > margin:
            continue
        if sdf(ftype[f], fR[f], fp[f], fprm[f], x0, x1, x2) <= margin:
            return True
    return False


@njit
def _cell(x, y, w, lo, voxel, dims, table_z, table_lo, table_hi):
    """(i, j, k, where): the voxel of a world point; where is 0 outside the grid, 1 on the table
    top (z <= table_z over its footprint), 2 inside."""
    i = int(math.floor((x - lo[0]) / voxel))
    j = int(math.floor((y - lo[1]) / voxel))
    k = int(math.floor((w - lo[2]) / voxel))
    if i < 0 or j < 0 or k < 0 or i >= dims[0] or j >= dims[1] or k >= dims[2]:
        return i, j, k, 0
    if w <= table_z and x >= table_lo[0] and x <= table_hi[0] and y >= table_lo[1] and y <= table_hi[1]:
        return i, j, k, 1
    return i, j, k, 2


@njit
def mark_depth(depth, stride, fx, fy, cx, cy, near, far, R, t, lo, voxel, dims, table_z, table_lo, table_hi, grid,
               body_cells, margin, ftype, fR, fp, fprm, fr, sc, sr, gc, gr, gstart, robot, focus, focus_cells,
               focus_margin, qtype, qR, qp, qprm, qr, qsc, qsr, qgc, qgr, qgstart, focus_out, focus_n):
    """Back-project every ``stride``-th pixel of ``depth`` into the world (R, t: X_WC) and mark
    its voxel (edge ``voxel``, origin ``lo``, ``dims`` cells) in ``grid``; pixels outside the
    grid, on the table top (z <= table_z over the table's footprint) or within ``margin`` of
    NICOL's body (tested point by point in the voxels ``body_cells`` marks as near it) are
    skipped (and marked in ``robot`` (H, W)). With ``focus``, the kept points within
    ``focus_margin`` of the second geometry (``q...``; tested in the voxels ``focus_cells``
    marks) are written to ``focus_out`` (N, 3) too, their count to ``focus_n[0]``. Returns the
    number of pixels inside the grid."""
    H, W = depth.shape
    seen = 0
    for v in range(0, H, stride):
        for u in range(0, W, stride):
            z = depth[v, u]
            if not (z >= near and z <= far):
                continue
            xc = (u - cx) * z / fx
            yc = (v - cy) * z / fy
            x = R[0, 0] * xc + R[0, 1] * yc + R[0, 2] * z + t[0]
            y = R[1, 0] * xc + R[1, 1] * yc + R[1, 2] * z + t[1]
            w = R[2, 0] * xc + R[2, 1] * yc + R[2, 2] * z + t[2]
            i, j, k, where = _cell(x, y, w, lo, voxel, dims, table_z, table_lo, table_hi)
            seen += where > 0
            if where < 2:
                continue
            if body_cells[i, j, k] and _near_body(x, y, w, margin, ftype, fR, fp, fprm, fr, sc, sr, gc, gr, gstart):
                robot[v, u] = True
                continue
            grid[i, j, k] = True
            if focus and focus_cells[i, j, k] and _near_body(x, y, w, focus_margin, qtype, qR, qp, qprm, qr, qsc, qsr,
                                                             qgc, qgr, qgstart):
                n = focus_n[0]
                focus_out[n, 0] = x
                focus_out[n, 1] = y
                focus_out[n, 2] = w
                focus_n[0] = n + 1
    return seen


@njit
def mark_points(xyz, lo, voxel, dims, table_z, table_lo, table_hi, grid, body_cells, margin, ftype, fR, fp, fprm,
                fr, sc, sr, gc, gr, gstart):
    """Mark the voxel of every point (N, 3) in ``grid`` (as :func:`mark_depth`); returns the
    number of points inside the grid."""
    seen = 0
    for n in range(xyz.shape[0]):
        x, y, w = xyz[n, 0], xyz[n, 1], xyz[n, 2]
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(w)):
            continue
        i, j, k, where = _cell(x, y, w, lo, voxel, dims, table_z, table_lo, table_hi)
        seen += where > 0
        if where < 2 or grid[i, j, k]:
            continue
        if body_cells[i, j, k] and _near_body(x, y, w, margin, ftype, fR, fp, fprm, fr, sc, sr, gc, gr, gstart):
            continue
        grid[i, j, k] = True
    return seen


@njit
def _depth_at(depth, u, v, near, far, reach):
    """Depth at pixel (u, v); where it has none, the nearest depth within ``reach`` pixels (a
    hole inside an observed region), else inf."""
    z = depth[v, u]
    if z >= near and z <= far:
        return z
    H, W = depth.shape
    best = np.inf
    for dv in range(-reach, reach + 1):
        for du in range(-reach, reach + 1):
            vv, uu = v + dv, u + du
            if 0 <= vv < H and 0 <= uu < W:
                zz = depth[vv, uu]
                if zz >= near and zz <= far and zz < best:
                    best = zz
    return best


@njit
def classify_unseen(centres, depth, fx, fy, cx, cy, near, far, R, t, slack, band, reach, robot, hidden, seen_free):
    """For voxel centres (M, 3) in one camera (R, t: X_WC): ``seen_free`` where the voxel is in
    front of the surface the camera saw, ``hidden`` where it lies behind it by at most ``band``
    (not behind a pixel marked in ``robot``: what NICOL's own body hides)."""
    H, W = depth.shape
    for m in range(centres.shape[0]):
        d0 = centres[m, 0] - t[0]
        d1 = centres[m, 1] - t[1]
        d2 = centres[m, 2] - t[2]
        xc = R[0, 0] * d0 + R[1, 0] * d1 + R[2, 0] * d2
        yc = R[0, 1] * d0 + R[1, 1] * d1 + R[2, 1] * d2
        z = R[0, 2] * d0 + R[1, 2] * d1 + R[2, 2] * d2
        if not (z > near and z < far):
            continue
        u = int(round(xc * fx / z + cx))
        v = int(round(yc * fy / z + cy))
        if u < 0 or v < 0 or u >= W or v >= H:
            continue
        d = _depth_at(depth, u, v, near, far, reach)
        if z + slack < d:
            seen_free[m] = True
        elif z - slack <= d + band and not robot[v, u]:
            hidden[m] = True


@njit
def away_from_body(xyz, margin, ftype, fR, fp, fprm, fr, sc, sr, gc, gr, gstart):
    """bool (N,): each point farther than ``margin`` from NICOL's body (:func:`_near_body`)."""
    out = np.ones(xyz.shape[0], np.bool_)
    for i in range(xyz.shape[0]):
        out[i] = not _near_body(xyz[i, 0], xyz[i, 1], xyz[i, 2], margin, ftype, fR, fp, fprm, fr, sc, sr, gc, gr,
                                gstart)
    return out


@njit
def collect_points(xyz, lo, voxel, dims, table_z, table_lo, table_hi, margin, ftype, fR, fp, fprm, fr, sc, sr, gc,
                   gr, gstart):
    """bool (N,): the points :func:`mark_points` would mark (finite, inside the grid, off the
    table top; NICOL's body not tested) that lie within ``margin`` of the given geometry."""
    out = np.zeros(xyz.shape[0], np.bool_)
    for n in range(xyz.shape[0]):
        x, y, w = xyz[n, 0], xyz[n, 1], xyz[n, 2]
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(w)):
            continue
        where = _cell(x, y, w, lo, voxel, dims, table_z, table_lo, table_hi)[3]
        if where == 2 and _near_body(x, y, w, margin, ftype, fR, fp, fprm, fr, sc, sr, gc, gr, gstart):
            out[n] = True
    return out
