"""What the arm meets on a query's straight line: the scene condition of a model with
``ModelConfig.line_points > 0``.

For ``K = line_points`` configurations evenly spaced from start to goal (both included), each of
the arm's eight moving bodies gets its proximity to what it may collide with (the obstacles, the
robot's fixed bodies and the earlier moving bodies it is checked against) and how that proximity
changes with each of the eight joints:

* proximity ``p = (cap - min(d, cap)) / cap``, with ``d`` the sphere model's lower bound of the
  body's clearance (m, :meth:`~nicol_drake.collision.spheres.SphereTier.body_clearance`): 0 where the body
  is at least ``cap`` from everything, 1 at contact, above 1 where the spheres penetrate;
* its joint-space gradient, ``-dd/dq_j`` (m/rad) by forward differences of ``FD_STEP`` rad, 0
  where ``d >= cap``: the direction in which each joint moves the body away.

So a model learns where on the straight line which body is blocked and which way is out, for
every query, instead of a global descriptor of the scene (the PointNet embedding, which the
models learned to treat as a constant: docs/decisions.md). Plain numpy on the sphere tier (no
torch).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..validate import integer

#: Forward-difference step (rad) of the gradient.
FD_STEP = 0.02
#: Moving bodies x (proximity + 8 joint derivatives) per configuration.
PER_POINT = 8 * 9


def feature_dim(points: int) -> int:
    """Width of the features of one query with ``points`` configurations."""
    return int(points) * PER_POINT


def line_features(tier, starts, goals, points: int, cap: float) -> np.ndarray:
    """(N, ``feature_dim(points)``) float32 features of the queries ``starts``, ``goals`` (N, 8)
    (rad) in the scene of ``tier`` (a :class:`~nicol_drake.collision.spheres.SphereTier`, its scene set):
    per configuration ``k`` and body ``b`` the nine numbers ``[p, -dd/dq_0 .. -dd/dq_7]`` at
    offset ``(k * 8 + b) * 9``."""
    starts = np.atleast_2d(np.asarray(starts, float))
    goals = np.atleast_2d(np.asarray(goals, float))
    if starts.ndim != 2 or starts.shape[1] != 8 or goals.shape != starts.shape:
        raise InputError(f"starts, goals: expected two (N, 8) arrays, got {starts.shape} and {goals.shape}")
    if not (np.isfinite(starts).all() and np.isfinite(goals).all()):
        raise InputError("starts, goals: contain NaN or inf")
    integer("points", points, low=2, error=InputError)
    if not (isinstance(cap, (int, float)) and np.isfinite(cap) and cap > 0):
        raise InputError(f"cap: expected a finite number > 0 (m), got {cap!r}")
    n = len(starts)
    s = np.linspace(0.0, 1.0, int(points))
    Q = (starts[:, None, :] + s[None, :, None] * (goals - starts)[:, None, :]).reshape(-1, 8)
    m = len(Q)
    steps = np.eye(8) * FD_STEP
    allq = np.concatenate([Q] + [Q + steps[j] for j in range(8)])
    d = tier.body_clearance(allq, np.full((len(allq), 8), float(cap)))
    d0 = d[:m]
    grad = (d[m:].reshape(8, m, 8) - d0[None]) / FD_STEP  # (joint, config, body)
    near = d0 < cap
    out = np.empty((m, 8, 9))
    out[..., 0] = (cap - np.minimum(d0, cap)) / cap
    out[..., 1:] = np.where(near[..., None], -grad.transpose(1, 2, 0), 0.0)
    return out.reshape(n, feature_dim(points)).astype(np.float32)
