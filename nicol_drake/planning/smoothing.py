"""Shortcut smoothing of a keypoint path, every new segment certified by the checker."""

from __future__ import annotations

import numpy as np

from ..collision import interpolate_path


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
