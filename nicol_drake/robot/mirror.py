"""NICOL's mirror symmetry: the left arm as the right arm reflected through the world's x-z plane.

NICOL's model is symmetric under the reflection ``y -> -y`` of the world: the left arm at
``q_left = MIRROR_S * q_right`` puts ``l_palm``, ``l_tool0`` and the frames of ``l_link2``,
``l_link5``, ``l_forearm`` and ``l_palm_axis`` where the reflection puts the right arm's
(``tests/test_mirror.py`` checks it on the project's model at the left arm's rest pose). The
frames of ``l_link3``, ``l_link4`` and ``l_link6`` are not mirrored: their joints' offsets along
the links' y axes have the other sign in the left arm's frames and cancel along the chain, so a
left link's geometry mirrors the right one's only as placed in its own frame. So a query for the left arm is a query for the right arm in the reflected world:
reflect the scene (:meth:`Scene.mirrored <nicol_drake.scene.Scene.mirrored>`), the start and the goal (:func:`mirror_q`), plan for
the right arm, and map the keypoints back with :func:`mirror_q` (``MIRROR_S`` is its own
inverse). Limits map the same way: the left arm's are :data:`LEFT_LOWER` / :data:`LEFT_UPPER`
(``l_joint1`` in [-2.5, 0] against ``r_joint1`` in [0, 2.5], the others equal).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from .model import ARM_LOWER, ARM_UPPER, NUM_JOINTS

#: ``q_left = MIRROR_S * q_right`` (elementwise): the joints whose axes the reflection reverses.
MIRROR_S = np.array([-1.0, 1.0, 1.0, -1.0, 1.0, -1.0, -1.0, 1.0])
#: The left arm's joint limits (rad): the right arm's, mirrored.
LEFT_LOWER = np.minimum(MIRROR_S * ARM_LOWER, MIRROR_S * ARM_UPPER)
LEFT_UPPER = np.maximum(MIRROR_S * ARM_LOWER, MIRROR_S * ARM_UPPER)
#: The left arm's rest pose (``l_joint1`` .. ``l_joint8``), where the model welds it.
LEFT_REST = np.array([-1.57, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
#: The world's reflection ``y -> -y``.
REFLECT = np.diag([1.0, -1.0, 1.0])


def mirror_q(q, name: str = "q") -> np.ndarray:
    """The other arm's configuration(s) for ``q`` ((8,) or (N, 8)): ``MIRROR_S * q``; right to
    left and left to right alike."""
    try:
        arr = np.asarray(q, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name}: expected {NUM_JOINTS} numbers per configuration, got {q!r:.200}") from exc
    if arr.shape[-1:] != (NUM_JOINTS,) or arr.ndim not in (1, 2):
        raise InputError(f"{name}: expected shape ({NUM_JOINTS},) or (N, {NUM_JOINTS}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: contains NaN or inf")
    return arr * MIRROR_S


def mirror_points(xyz) -> np.ndarray:
    """World points (N, 3) reflected ``y -> -y``."""
    arr = np.asarray(xyz, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise InputError(f"points: expected an (N, 3) array, got shape {arr.shape}")
    return arr * np.array([1.0, -1.0, 1.0])


__all__ = ["MIRROR_S", "LEFT_LOWER", "LEFT_UPPER", "LEFT_REST", "REFLECT", "mirror_q", "mirror_points"]
