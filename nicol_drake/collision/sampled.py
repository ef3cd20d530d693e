"""Sampled checks: every configuration at a step along a path is valid. They prove nothing between
samples: use the certified checks (:mod:`.certify`) for any claim of a collision-free motion."""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..robot.model import validate_q, within_limits
from .paths import interpolate_path


class SampledMixin:
    """The sampled checks of :class:`~nicol_drake.collision.CollisionChecker`."""

    def check_path_sampled(self, path, step: float | None = None) -> bool:
        """True when every sample of ``path`` (K, 8) interpolated at ``step`` rad (default
        :attr:`edge_step`) is valid. Proves nothing between samples."""
        return bool(self.check_paths_sampled([path], step)[0])

    def check_paths_sampled(self, paths, step: float | None = None, strides=(16, 4, 1)) -> np.ndarray:
        """bool (P,) for a list of paths: every sample of each path interpolated at ``step``.

        Exact at the samples, and coarse to fine: pass ``k`` checks every ``strides[k]``-th
        sample not yet checked, of all paths still free, in one batched call, so a colliding path
        usually drops out after a sixteenth of its samples. ``strides=(1,)`` checks all at once.
        A sampled check says nothing about the motion between samples: use :meth:`check_paths`.
        """
        step = self.edge_step if step is None else step
        dense = [interpolate_path(p, step) for p in paths]
        if not dense:
            return np.zeros(0, bool)
        if not strides or strides[-1] != 1:
            raise InputError(f"strides: expected a sequence ending in 1, got {strides!r}")
        free = np.ones(len(dense), bool)
        checked = [np.zeros(len(d), bool) for d in dense]
        for stride in strides:
            rows, owner = [], []
            for i in np.flatnonzero(free):
                take = np.zeros(len(dense[i]), bool)
                take[::stride] = True
                take[-1] = True
                take &= ~checked[i]
                checked[i] |= take
                if take.any():
                    rows.append(dense[i][take])
                    owner.append(np.full(int(take.sum()), i))
            if not rows:
                break
            ok = self.check_configs(np.vstack(rows))
            owner = np.concatenate(owner)
            free[np.unique(owner[~ok])] = False
        return free

    def first_invalid(self, path, step: float | None = None) -> int:
        """Index into ``interpolate_path(path, step)`` of the first invalid sample, or -1."""
        dense = interpolate_path(path, self.edge_step if step is None else step)
        bad = np.flatnonzero(~self.check_configs(dense))
        return int(bad[0]) if bad.size else -1

    def check_edge_sampled(self, q1, q2) -> bool:
        """Drake's own edge check (samples every ``edge_step``), with joint limits at the ends
        (a scene with point balls: every sample by :meth:`check_configs`)."""
        q1, q2 = validate_q(q1, "q1"), validate_q(q2, "q2")
        if not (within_limits(q1)[0] and within_limits(q2)[0]):
            return False
        if self.has_points:
            return bool(self.check_configs(interpolate_path(np.vstack([q1, q2]), self.edge_step)).all())
        self.num_checks += 1 + int(np.ceil(np.linalg.norm(q2 - q1) / self.edge_step))
        return bool(self._checker.CheckEdgeCollisionFree(q1, q2))
