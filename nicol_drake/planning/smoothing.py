"""Shortcut smoothing of a keypoint path, every new segment certified by the checker."""

from __future__ import annotations

import numpy as np

from ..collision import interpolate_path
from ..errors import ConfigError
from ..robot import validate_configs
from ..validate import integer, number


def shortcut(checker, keypoints) -> np.ndarray:
    """Greedy vertex reduction: from each kept vertex jump to the farthest later vertex whose
    straight segment is certified (the candidates of a vertex screened in one batched call and
    certified far to near, :meth:`~nicol_drake.collision.CollisionChecker.first_certified`).
    Returns (K', 8) with K' <= K, same ends; every new segment of it is certified (a vertex with
    none keeps its own next segment)."""
    kp = np.asarray(keypoints, float)
    if len(kp) <= 2:
        return kp.copy()
    out, i = [kp[0]], 0
    while i < len(kp) - 1:
        candidates = list(range(len(kp) - 1, i + 1, -1))  # far to near
        hit = checker.first_certified([np.vstack([kp[i], kp[j]]) for j in candidates])
        j = candidates[hit] if hit >= 0 else i + 1
        out.append(kp[j])
        i = j
    return np.array(out)


def partial_shortcuts(checker, keypoints, *, rounds: int = 4, candidates: int = 32, seed: int = 0) -> np.ndarray:
    """Shortcuts between points *inside* segments (not only vertices), batched: each round draws
    ``candidates`` pairs of points along the polyline (uniform in arc length, on different
    segments), screens all their straight segments in one call and certifies them in order of the
    length they save, and applies the first certified one (the one that saves the most among
    those certified cheaply, :meth:`~nicol_drake.collision.CollisionChecker.first_certified`).
    Every segment of the result is a certified shortcut or a piece
    of one of the input's (certified) segments, so a certified input stays certified; the ends
    stay exactly where they were."""
    kp = np.asarray(keypoints, float)
    rng = np.random.default_rng(seed)
    for _ in range(rounds):
        if len(kp) < 3:
            break
        seg = np.linalg.norm(np.diff(kp, axis=0), axis=1)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        total = cum[-1]
        if total <= 0:
            break
        s = np.sort(rng.uniform(0, total, (candidates, 2)), axis=1)
        ia = np.clip(np.searchsorted(cum, s[:, 0], side="right") - 1, 0, len(seg) - 1)
        ib = np.clip(np.searchsorted(cum, s[:, 1], side="right") - 1, 0, len(seg) - 1)
        keep = ib > ia
        if not keep.any():
            continue
        s, ia, ib = s[keep], ia[keep], ib[keep]

        def point(t, i):
            f = (t - cum[i]) / max(seg[i], 1e-12)
            return kp[i] + f * (kp[i + 1] - kp[i])

        a = np.array([point(t, i) for t, i in zip(s[:, 0], ia)])
        b = np.array([point(t, i) for t, i in zip(s[:, 1], ib)])
        saved = (s[:, 1] - s[:, 0]) - np.linalg.norm(b - a, axis=1)
        order = np.argsort(-saved)
        order = order[saved[order] > 1e-6]
        if not len(order):
            continue
        hit = checker.first_certified([np.vstack([a[k], b[k]]) for k in order])
        if hit < 0:
            continue
        k = order[hit]
        kp = np.vstack([kp[: ia[k] + 1], a[k][None], b[k][None], kp[ib[k] + 1:]])
        kp = kp[np.concatenate([[True], np.linalg.norm(np.diff(kp, axis=0), axis=1) > 1e-9])]
    return kp


def dense(keypoints, step: float = 0.05) -> np.ndarray:
    return interpolate_path(keypoints, step)


def corner_cuts(checker, keypoints, *, fractions=(0.5, 0.25, 0.1), rounds: int = 1,
                drake_steps: int | None = None, min_gain: float = 0.0, freeze: bool = False) -> np.ndarray:
    """Cut the corners of a polyline, every cut certified: at each interior vertex ``v`` the
    straight segment from ``v - f (v - prev)`` to ``v + f (next - v)`` for each ``f`` of
    ``fractions`` (all of them, for every vertex, certified in one batched
    :meth:`~nicol_drake.collision.CollisionChecker.certify_paths` call), and the vertex replaced
    by the ends of its widest certified cut. With every ``f <= 0.5`` the cuts of neighbouring
    vertices do not overlap, so all of them apply at once; each segment of the result is a
    certified cut or a piece of one of the input's segments, so a certified input stays
    certified, and the ends stay where they were. Each round cuts the corners the previous one
    made (``rounds`` rounds, fewer when no cut is certified). ``drake_steps`` caps Drake's exact
    steps per cut (a cut that grazes an obstacle for longer is not made: cheaper, the same proof
    for the cuts that are). A cut that would save less than ``min_gain`` times the path's length
    is not tried. With ``freeze``, a vertex none of whose cuts was certified is not tried again
    in later rounds (only the corners that cuts made are)."""
    fr = np.sort(np.asarray(fractions, float))[::-1]
    if fr.ndim != 1 or fr.size == 0 or not np.all(np.isfinite(fr)) or fr[0] > 0.5 or fr[-1] <= 0:
        raise ConfigError(f"fractions: expected values in (0, 0.5], got {list(fractions)!r}")
    integer("rounds", rounds, low=0, numpy=False)
    number("min_gain", min_gain, low=0, numpy=False)
    kp = validate_configs(keypoints, "keypoints")
    live = np.ones(len(kp), bool)  # interior vertices still tried
    for _ in range(rounds):
        if len(kp) < 3:
            break
        prev, v, nxt = kp[:-2], kp[1:-1], kp[2:]
        a = v[:, None] - fr[None, :, None] * (v - prev)[:, None]  # (V, F, 8)
        b = v[:, None] + fr[None, :, None] * (nxt - v)[:, None]
        saved = (np.linalg.norm(v - prev, axis=1)[:, None] + np.linalg.norm(nxt - v, axis=1)[:, None]) * fr[None] \
            - np.linalg.norm(b - a, axis=2)  # (V, F)
        gain = max(1e-6, min_gain * float(np.linalg.norm(np.diff(kp, axis=0), axis=1).sum()))
        todo = [(i, k) for i in range(len(v)) for k in range(len(fr)) if saved[i, k] > gain and live[i + 1]]
        if not todo:
            break
        certs = checker.certify_paths([np.vstack([a[i, k], b[i, k]]) for i, k in todo], drake_steps=drake_steps)
        best = {}
        for (i, k), c in zip(todo, certs):
            if c.certified and i not in best:  # the widest first
                best[i] = k
        if not best:
            break
        out, alive = [kp[0]], [True]
        for i in range(len(v)):
            if i in best:
                out += [a[i, best[i]], b[i, best[i]]]
                alive += [True, True]
            else:
                out.append(v[i])
                alive.append(not freeze)
        out.append(kp[-1])
        alive.append(True)
        keep = np.concatenate([[True], np.linalg.norm(np.diff(np.array(out), axis=0), axis=1) > 1e-9])
        kp, live = np.array(out)[keep], np.array(alive)[keep]
    return kp
