"""Shortcut smoothing of a keypoint path, every new segment certified by the checker."""

from __future__ import annotations

import numpy as np

from ..collision import interpolate_path


def shortcut(checker, keypoints) -> np.ndarray:
    """Greedy vertex reduction: from each kept vertex jump to the farthest later vertex whose
    straight segment is certified (all candidate segments of a vertex in one batched call).
    Returns (K', 8) with K' <= K, same ends; every new segment of it is certified (a vertex with
    none keeps its own next segment)."""
    kp = np.asarray(keypoints, float)
    if len(kp) <= 2:
        return kp.copy()
    out, i = [kp[0]], 0
    while i < len(kp) - 1:
        candidates = list(range(len(kp) - 1, i + 1, -1))  # far to near
        segs = [np.vstack([kp[i], kp[j]]) for j in candidates]
        ok = checker.check_paths(segs) if segs else np.zeros(0, bool)
        j = next((c for c, good in zip(candidates, ok) if good), i + 1)
        out.append(kp[j])
        i = j
    return np.array(out)


def dense(keypoints, step: float = 0.05) -> np.ndarray:
    return interpolate_path(keypoints, step)
