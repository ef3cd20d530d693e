"""Joint-space polylines: densify at a step, length. No Drake."""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..robot.model import validate_configs

#: Default step (rad) of interpolation and of the *sampled* checks.
DEFAULT_STEP = 0.05


def interpolate_path(path, step: float = DEFAULT_STEP) -> np.ndarray:
    """Linear interpolation of ``path`` (K, 8) so that consecutive samples are <= ``step`` apart
    (Euclidean, rad). Keeps every original vertex; returns (M, 8) with M >= K."""
    path = validate_configs(path, "path")
    if not step > 0:
        raise InputError(f"step: expected > 0, got {step}")
    if len(path) == 1:
        return path.copy()
    seg = np.diff(path, axis=0)
    n = np.maximum(1, np.ceil(np.linalg.norm(seg, axis=1) / step - 1e-12).astype(int))
    pieces = [path[i] + np.outer(np.arange(n[i]) / n[i], seg[i]) for i in range(len(seg))]
    pieces.append(path[-1:])
    return np.vstack(pieces)


def interpolate_stacked(paths, step: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`interpolate_path` of each of ``paths`` (validated (K, 8) arrays, K >= 1), stacked
    in one array in the same order, and the offsets of each path's samples ((P + 1,)): the same
    samples as one :func:`interpolate_path` call a path, without a Python loop. Row ``r`` of the
    stacked vertices gives the samples of its segment to row ``r + 1`` (its vertex first), the
    last vertex of a path gives itself."""
    vertices = np.concatenate(paths)
    sizes = np.array([len(p) for p in paths])
    last = np.cumsum(sizes) - 1
    delta = np.zeros_like(vertices)
    delta[:-1] = vertices[1:] - vertices[:-1]
    delta[last] = 0.0
    n = np.maximum(1, np.ceil(np.linalg.norm(delta, axis=1) / step - 1e-12).astype(int))
    n[last] = 1
    owner = np.repeat(np.arange(len(n)), n)
    first = np.concatenate([[0], np.cumsum(n)[:-1]])
    frac = (np.arange(owner.size) - first[owner]) / n[owner]
    samples = vertices[owner] + frac[:, None] * delta[owner]
    per_path = np.add.reduceat(n, np.concatenate([[0], last[:-1] + 1]))
    return samples, np.concatenate([[0], np.cumsum(per_path)]).astype(np.int64)


def path_length(path) -> float:
    """Sum of the Euclidean joint-space lengths of the segments (rad)."""
    path = np.asarray(path, float)
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if len(path) > 1 else 0.0
