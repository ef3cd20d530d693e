"""Plan representations and training samples (the paper's Dataset section).

* **Keypoints**: the plan is traversed at constant joint-space speed on a dense grid
  (:data:`KEYPOINT_GRID_STEP`); where the direction of motion changes, the acceleration of that
  traversal is non-zero. A grid point is a keypoint when the change of the unit direction between
  its two neighbouring grid steps exceeds :data:`KEYPOINT_THRESHOLD` (0.05, about 2.9 degrees of
  turn, i.e. an acceleration above 0.05 v²/h for speed v and grid step h); each run of such points
  (a rounded corner) keeps its point of largest turn. Start and goal are always keypoints. On a
  piecewise-linear path the keypoints are exactly its corners.
* **Fixed step**: configurations spread equally along the path (arc length, Euclidean joint
  norm), consecutive ones :data:`FIXED_STEP` rad apart or less, start and goal included.
* **Training samples**: for each step i of a representation with K points except the last,
  start = point i, goal = point K-1, target = points i+1 .. i+16, padded with the goal.
* **Hard** plans have more than :data:`HARD_MIN_KEYPOINTS` - 1 = four keypoints; the refined
  training subset holds only those.
"""

from __future__ import annotations

import numpy as np

from ..collision import interpolate_path
from ..errors import InputError
from ..robot import validate_configs

KEYPOINT_GRID_STEP = 0.01
KEYPOINT_THRESHOLD = 0.05
FIXED_STEP = 0.25
HORIZON = 16
HARD_MIN_KEYPOINTS = 5


def _dedupe(path: np.ndarray, tol: float = 1e-9) -> np.ndarray:
    keep = np.concatenate([[True], np.linalg.norm(np.diff(path, axis=0), axis=1) > tol])
    return path[keep]


def resample_by_arc_length(path, n: int) -> np.ndarray:
    """``n`` configurations equally spaced in arc length along ``path`` (K, 8)."""
    path = _dedupe(validate_configs(path, "path"))
    if n < 2:
        raise InputError(f"n: expected >= 2, got {n}")
    if len(path) == 1:
        return np.repeat(path, n, axis=0)
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    targets = np.linspace(0.0, s[-1], n)
    idx = np.clip(np.searchsorted(s, targets, side="right") - 1, 0, len(seg) - 1)
    frac = (targets - s[idx]) / seg[idx]
    out = path[idx] + frac[:, None] * (path[idx + 1] - path[idx])
    out[0], out[-1] = path[0], path[-1]
    return out


def fixed_step(path, step: float = FIXED_STEP) -> np.ndarray:
    """Equally spaced configurations along ``path``, at most ``step`` rad apart."""
    path = _dedupe(validate_configs(path, "path"))
    if not step > 0:
        raise InputError(f"step: expected > 0, got {step}")
    length = float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if len(path) > 1 else 0.0
    if length == 0.0:
        return path[[0, -1]]
    return resample_by_arc_length(path, int(np.ceil(length / step - 1e-9)) + 1)


def keypoints(path, threshold: float = KEYPOINT_THRESHOLD, grid_step: float = KEYPOINT_GRID_STEP) -> np.ndarray:
    """The configurations of ``path`` where its direction of motion changes (see module doc)."""
    path = _dedupe(validate_configs(path, "path"))
    if len(path) <= 2:
        return path[[0, -1]]
    # Constant-speed traversal: corners of the polyline land exactly on grid points.
    dense = interpolate_path(path, grid_step)
    dense = _dedupe(dense)
    d = np.diff(dense, axis=0)
    u = d / np.linalg.norm(d, axis=1, keepdims=True)
    turn = np.linalg.norm(np.diff(u, axis=0), axis=1)  # at interior grid points 1..M-2
    hot = np.flatnonzero(turn > threshold) + 1
    keep = [0]
    if hot.size:
        runs = np.split(hot, np.flatnonzero(np.diff(hot) > 1) + 1)
        for run in runs:
            keep.append(int(run[np.argmax(turn[run - 1])]))
    keep.append(len(dense) - 1)
    return dense[sorted(set(keep))]


def is_hard(num_keypoints: int) -> bool:
    return num_keypoints >= HARD_MIN_KEYPOINTS


def training_samples(points, horizon: int = HORIZON) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(start (K-1, 8), goal (K-1, 8), target (K-1, horizon, 8)) from a representation (K, 8)."""
    points = validate_configs(points, "points")
    K = len(points)
    if K < 2:
        raise InputError(f"points: a plan needs >= 2 points, got {K}")
    padded = np.vstack([points, np.repeat(points[-1:], horizon, axis=0)])
    idx = np.arange(K - 1)
    target = np.stack([padded[i + 1:i + 1 + horizon] for i in idx])
    return points[idx], np.repeat(points[-1:], K - 1, axis=0), target


def angular_distance(path) -> float:
    """Aggregated angular distance (rad): the summed absolute joint motion along the plan
    (the paper's Table 1 measure)."""
    path = np.asarray(path, float)
    return float(np.abs(np.diff(path, axis=0)).sum()) if len(path) > 1 else 0.0
