"""Shortcut smoothing of a keypoint path, every new segment checked by Drake."""

from __future__ import annotations

import numpy as np

from ..collision import interpolate_path


def shortcut(checker, keypoints, step: float = 0.05) -> np.ndarray:
    """Greedy vertex reduction: from each kept vertex jump to the farthest later vertex whose
    straight segment is valid (all candidate segments of a vertex in one batched check).
    Returns (K', 8) with K' <= K, same ends; every segment of it was checked at ``step``."""
    kp = np.asarray(keypoints, float)
    if len(kp) <= 2:
        return kp.copy()
    out, i = [kp[0]], 0
    while i < len(kp) - 1:
        candidates = list(range(len(kp) - 1, i + 1, -1))  # far to near
        segs = [np.vstack([kp[i], kp[j]]) for j in candidates]
        ok = checker.check_paths(segs, step) if segs else np.zeros(0, bool)
        j = next((c for c, good in zip(candidates, ok) if good), i + 1)
        out.append(kp[j])
        i = j
    return np.array(out)


def dense(keypoints, step: float) -> np.ndarray:
    return interpolate_path(keypoints, step)
