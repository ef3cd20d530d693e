"""Collision checking of right-arm configurations and paths, over Drake's
``SceneGraphCollisionChecker``.

A :class:`CollisionChecker` holds one NICOL diagram; a scene's cuboids are added to it as checker
shapes on the world body, so switching scenes (:meth:`CollisionChecker.set_scene`) reuses the
diagram (see ``tools/bench_collision.py`` for the cost of each). A configuration is *valid* when it is inside the joint
limits and collision-free; paths are checked at a joint step (Euclidean norm in joint space,
default 0.05 rad) by interpolating linearly and checking every sample in one batched call.
"""

from __future__ import annotations

import os

import numpy as np

from .errors import InputError
from .robot import HOME, NUM_JOINTS, build_robot_diagram, validate_configs, validate_q, within_limits

DEFAULT_STEP = 0.05
SCENE_GROUP = "scene"


def default_threads() -> int:
    return max(1, min(2, os.cpu_count() or 1))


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


def path_length(path) -> float:
    """Sum of the Euclidean joint-space lengths of the segments (rad)."""
    path = np.asarray(path, float)
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum()) if len(path) > 1 else 0.0


class CollisionChecker:
    """Batched, parallel collision checking for NICOL's right arm in a scene.

    Args:
        scene: the obstacles (a :class:`nicol_drake.scene.Scene`), or ``None`` for the robot alone.
        edge_step: step (rad) of Drake's own edge checks (:meth:`check_edge`) and the default of
            the path checks.
        threads: OpenMP threads for the batched calls (default: up to 2).
        padding: extra distance (m) required between the arm and the environment.
    """

    def __init__(self, scene=None, *, edge_step: float = DEFAULT_STEP, threads: int | None = None,
                 padding: float = 0.0):
        from pydrake.common import Parallelism
        from pydrake.planning import SceneGraphCollisionChecker

        if not edge_step > 0:
            raise InputError(f"edge_step: expected > 0, got {edge_step}")
        self.threads = threads or default_threads()
        self.edge_step = float(edge_step)
        self.model = build_robot_diagram(None)
        self._parallel = Parallelism(self.threads)
        self._checker = SceneGraphCollisionChecker(
            model=self.model.diagram, robot_model_instances=[self.model.instance],
            edge_step_size=self.edge_step, env_collision_padding=float(padding),
            self_collision_padding=0.0, implicit_context_parallelism=self._parallel)
        self.num_checks = 0
        self.scene = None
        self.set_scene(scene)

    @property
    def drake_checker(self):
        """The underlying ``SceneGraphCollisionChecker``."""
        return self._checker

    def set_scene(self, scene) -> None:
        """Replace the obstacles with the cuboids of ``scene`` (or none)."""
        from pydrake.geometry import Box

        self._checker.RemoveAllAddedCollisionShapes(SCENE_GROUP)
        world = self.model.plant.world_body()
        if scene is not None:
            for cuboid in scene.cuboids:
                self._checker.AddCollisionShapeToBody(SCENE_GROUP, world, Box(*cuboid.size), cuboid.pose())
        self.scene = scene

    # --- configurations ------------------------------------------------------------------
    def check_config(self, q) -> bool:
        """True when ``q`` (8,) is inside the limits and collision-free."""
        q = validate_q(q)
        self.num_checks += 1
        return bool(within_limits(q)[0]) and bool(self._checker.CheckConfigCollisionFree(q))

    def check_configs(self, Q) -> np.ndarray:
        """bool (N,): each row of ``Q`` (N, 8) inside the limits and collision-free (one parallel call)."""
        Q = validate_configs(Q)
        ok = within_limits(Q)
        idx = np.flatnonzero(ok)
        if idx.size:
            res = self._checker.CheckConfigsCollisionFree(list(Q[idx]), self._parallel)
            ok[idx] = np.asarray(res, dtype=bool)
            self.num_checks += int(idx.size)
        return ok

    # --- paths ---------------------------------------------------------------------------
    def check_path(self, path, step: float | None = None) -> bool:
        """True when every sample of ``path`` (K, 8) interpolated at ``step`` rad is valid."""
        return bool(self.check_paths([path], step)[0])

    def check_paths(self, paths, step: float | None = None, strides=(16, 4, 1)) -> np.ndarray:
        """bool (P,) for a list of paths: every sample of each path interpolated at ``step``.

        Exact, and coarse to fine: pass ``k`` checks every ``strides[k]``-th sample not yet
        checked, of all paths still free, in one batched call, so a colliding path usually
        drops out after a sixteenth of its samples. ``strides=(1,)`` checks all at once.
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

    def check_edge(self, q1, q2) -> bool:
        """Drake's own edge check (steps of ``edge_step``), with joint limits at the ends."""
        q1, q2 = validate_q(q1, "q1"), validate_q(q2, "q2")
        if not (within_limits(q1)[0] and within_limits(q2)[0]):
            return False
        self.num_checks += 1 + int(np.ceil(np.linalg.norm(q2 - q1) / self.edge_step))
        return bool(self._checker.CheckEdgeCollisionFree(q1, q2))

    def check_edges(self, Q1, Q2) -> np.ndarray:
        """bool (N,) for edges ``Q1[i] -> Q2[i]`` (parallel)."""
        Q1, Q2 = validate_configs(Q1, "Q1"), validate_configs(Q2, "Q2")
        if Q1.shape != Q2.shape:
            raise InputError(f"Q2: shape {Q2.shape} differs from Q1's {Q1.shape}")
        ok = within_limits(Q1) & within_limits(Q2)
        idx = np.flatnonzero(ok)
        if idx.size:
            res = self._checker.CheckEdgesCollisionFree([(Q1[i], Q2[i]) for i in idx], self._parallel)
            ok[idx] = np.asarray(res, dtype=bool)
        return ok

    # --- diagnostics ---------------------------------------------------------------------
    def clearance(self, q, influence_distance: float = 1.0) -> float:
        """Smallest signed distance (m) between the arm and anything it may collide with
        (negative: penetration), capped at ``influence_distance``."""
        q = validate_q(q)
        clearance = self._checker.CalcRobotClearance(q, influence_distance)
        d = clearance.distances()
        return float(d.min()) if len(d) else float(influence_distance)

    def colliding_pairs(self, q) -> list[tuple[str, str]]:
        """Names of the body pairs in contact at ``q`` (for diagnostics)."""
        q = validate_q(q)
        from pydrake.planning import RobotCollisionType

        clearance = self._checker.CalcRobotClearance(q, 0.0)
        plant = self.model.plant
        out = []
        for r, o, d, t in zip(clearance.robot_indices(), clearance.other_indices(),
                              clearance.distances(), clearance.collision_types()):
            if d <= 0:
                other = plant.get_body(o).name() if t == RobotCollisionType.kSelfCollision or \
                    plant.get_body(o).name() != "world" else "world/scene"
                out.append((plant.get_body(r).name(), other))
        return out


_home_checker: CollisionChecker | None = None


def home_is_free(scene) -> bool:
    """Whether NICOL at :data:`HOME` is collision-free in ``scene`` (a shared checker)."""
    global _home_checker
    if _home_checker is None:
        _home_checker = CollisionChecker(threads=1)
    _home_checker.set_scene(scene)
    return _home_checker.check_config(HOME)


__all__ = ["CollisionChecker", "interpolate_path", "path_length", "home_is_free", "DEFAULT_STEP", "NUM_JOINTS"]
