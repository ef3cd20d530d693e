"""Collision checking of right-arm configurations and paths: two tiers, certified paths.

A :class:`CollisionChecker` holds one NICOL diagram and Drake's ``SceneGraphCollisionChecker``
over it; a scene's cuboids are added as checker shapes on the world body, so switching scenes
(:meth:`CollisionChecker.set_scene`) reuses the diagram. A configuration is *valid* when it is
inside the joint limits and collision-free.

**Configurations** are decided in two tiers (``tier="two-tier"``, the default): the sphere tier
(:mod:`nicol_drake.spheres`) answers where it can prove the answer -- free with a margin, or an
inner sphere overlapping an obstacle -- and Drake answers the rest, so :meth:`check_configs`
equals Drake's own answer on every configuration. ``tier="drake"`` asks Drake for everything.

**Paths** (keypoints joined by straight joint-space segments) are *certified*, not sampled:
:meth:`certify_paths` advances along each segment by ``(clearance - floor) / b``, where ``b``
bounds how fast each body's points move (:attr:`nicol_drake.spheres.SphereModel.reach_matrix`), from
the sphere tier's clearance lower bound, and where that bound is too loose, from Drake's exact
distances (``CalcRobotClearance``). A certified path keeps at least ``clearance_floor`` (default
1 mm) from every obstacle and between every checked pair of the robot's bodies, at every point
of every segment -- for the project's collision model (the primitives of ``nicol.urdf`` and the
scene's cuboids, plus ``padding`` for the scene). :meth:`check_path` / :meth:`check_paths` return
that certificate as a bool. The old sampled check (every ``step`` rad) stays as
``check_paths(paths, step=...)`` for comparisons; it proves nothing between samples.
"""

from __future__ import annotations

import math
import os
from contextlib import contextmanager
from dataclasses import dataclass, replace

import numpy as np

from .errors import ConfigError, InputError
from .robot import HOME, NUM_JOINTS, build_robot_diagram, validate_configs, validate_q, within_limits

DEFAULT_STEP = 0.05
SCENE_GROUP = "scene"
#: Clearance (m) a certified path keeps everywhere.
DEFAULT_FLOOR = 1e-3
TIERS = ("two-tier", "drake")
#: Outcomes of a path's certification.
CERT_STATUSES = ("certified", "collision", "near_contact", "joint_limits", "undecided")
#: Coarse screening step (rad) of candidate paths before certification: a sample that the sphere
#: tier proves colliding ends a path's certification at once.
SCREEN_STEP = 0.05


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


def _interpolate_stacked(paths, step: float) -> tuple[np.ndarray, np.ndarray]:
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


@dataclass
class PathCertificate:
    """What :meth:`CollisionChecker.certify_path` proved about one path.

    Attributes:
        status: one of :data:`CERT_STATUSES`: ``certified`` (clearance >= ``floor`` everywhere on
            every segment), ``collision`` (a configuration on the path collides, by Drake or by
            an inner sphere), ``near_contact`` (Drake's exact clearance fell below ``floor`` at
            ``q_fail`` without a collision), ``joint_limits`` (a vertex outside the limits),
            ``undecided`` (the step budget ran out; not certified).
        floor: the clearance floor (m) of the proof.
        q_fail: where the proof stopped (``None`` when certified).
        sphere_steps / drake_steps: clearance evaluations of each tier.
    """

    status: str
    floor: float
    q_fail: np.ndarray | None = None
    sphere_steps: int = 0
    drake_steps: int = 0

    @property
    def certified(self) -> bool:
        return self.status == "certified"


@dataclass(frozen=True)
class CheckerSettings:
    """A checker's collision policy, one name per meaning (the fields of :class:`CollisionChecker`).

    Attributes:
        padding: extra distance (m) kept between the arm and the scene's cuboids by every check.
        clearance_floor: the clearance (m) a certified motion keeps everywhere (with the padding
            on top): the proof behind every ``certified`` the project reports.
        edge_step: step (rad) of the *sampled* checks only (:meth:`CollisionChecker.check_edge_sampled`,
            :meth:`CollisionChecker.check_paths_sampled` without a step, OMPL's own
            interpolation); certified checks have no step.
        tier: ``"two-tier"`` (sphere tier, then Drake) or ``"drake"`` (Drake only, for
            benchmarks and tests); both give the same answers.
    """

    padding: float = 0.0
    clearance_floor: float = DEFAULT_FLOOR
    edge_step: float = DEFAULT_STEP
    tier: str = "two-tier"

    def __post_init__(self):
        def number(name, value, low_ok):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or not (value >= 0 if low_ok else value > 0):
                raise ConfigError(f"{name}: expected a finite number {'>=' if low_ok else '>'} 0, got {value!r}")
            object.__setattr__(self, name, float(value))

        number("padding", self.padding, True)
        number("clearance_floor", self.clearance_floor, False)
        number("edge_step", self.edge_step, False)
        if self.tier not in TIERS:
            raise ConfigError(f"tier: expected one of {list(TIERS)}, got {self.tier!r}")

    @classmethod
    def from_dict(cls, d) -> "CheckerSettings":
        from .configs import dataclass_from_dict

        return dataclass_from_dict(cls, d, "collision settings")

    def make_checker(self, scene=None, *, threads: int | None = None) -> "CollisionChecker":
        """A :class:`CollisionChecker` with these settings."""
        return CollisionChecker(scene, threads=threads, padding=self.padding, clearance_floor=self.clearance_floor,
                                edge_step=self.edge_step, tier=self.tier)


class CollisionChecker:
    """Batched, parallel collision checking for NICOL's right arm in a scene.

    Args:
        scene: the obstacles (a :class:`nicol_drake.scene.Scene`), or ``None`` for the robot alone.
        edge_step: step (rad) of Drake's own edge checks (:meth:`check_edge_sampled`) and of the
            sampled path checks when no step is given to them.
        threads: threads for the batched calls (default: up to 2).
        padding: extra distance (m) required between the arm and the scene's cuboids.
        tier: ``"two-tier"`` (sphere tier, then Drake) or ``"drake"`` (Drake only, for
            benchmarks and tests); both give the same answers.
        clearance_floor: the clearance (m) a certified path keeps everywhere.

    The four policy values are also :attr:`settings` (a :class:`CheckerSettings`), which is how
    configurations (scenarios, the CLI) give them.
    """

    def __init__(self, scene=None, *, edge_step: float = DEFAULT_STEP, threads: int | None = None,
                 padding: float = 0.0, tier: str = "two-tier", clearance_floor: float = DEFAULT_FLOOR):
        from pydrake.common import Parallelism

        self.settings = CheckerSettings(padding=padding, clearance_floor=clearance_floor, edge_step=edge_step,
                                        tier=tier)
        self.threads = threads or default_threads()
        self.edge_step = float(edge_step)
        self.padding = float(padding)
        self.tier = tier
        self.clearance_floor = float(clearance_floor)
        self._parallel = Parallelism(self.threads)
        self._build_drake(None)
        self.spheres = None
        if tier == "two-tier":
            from .spheres import SphereTier

            self.spheres = SphereTier(padding=self.padding, threads=self.threads)
        #: configurations decided, and of those the ones Drake decided
        self.num_checks = 0
        self.num_drake_checks = 0
        self.scene = None
        self.set_scene(scene)

    @property
    def drake_checker(self):
        """The underlying ``SceneGraphCollisionChecker``."""
        return self._checker

    @property
    def reach_matrix(self) -> np.ndarray:
        """(8, 8) the bound ``rho[i, k]`` (m) of the certified checks
        (:attr:`nicol_drake.spheres.SphereModel.reach_matrix`)."""
        from .spheres import SphereModel

        return self.spheres.reach_matrix if self.spheres is not None else SphereModel.load().reach_matrix

    def _moving_index(self) -> np.ndarray:
        """(num_bodies,) the moving-body index (0..7) of each plant body, -1 for the others."""
        if not hasattr(self, "_moving_cache"):
            from pydrake.multibody.tree import BodyIndex

            from .spheres import SphereModel

            names = {b: k for k, b in enumerate(SphereModel.load().bodies)}
            plant = self.model.plant
            self._moving_cache = np.array([names.get(plant.get_body(BodyIndex(i)).name(), -1)
                                           for i in range(plant.num_bodies())], int)
        return self._moving_cache

    def drake_body_clearance(self, q) -> tuple[np.ndarray, bool]:
        """Drake's exact clearance per moving body (8,) at ``q`` (capped at the sphere tier's cap;
        a pair of moving bodies counts for the later one, the one whose bound covers their
        relative motion), and whether ``q`` is collision-free by Drake."""
        from .spheres import CLEARANCE_CAP

        self.num_drake_checks += 1
        clearance = self._checker.CalcRobotClearance(q, CLEARANCE_CAP)
        index = self._moving_index()
        out = np.full(8, CLEARANCE_CAP)
        d = np.asarray(clearance.distances())
        if d.size:
            r = np.asarray(clearance.robot_indices(), int)
            o = np.asarray(clearance.other_indices(), int)
            k = np.maximum(index[r], index[o])
            keep = k >= 0
            np.minimum.at(out, k[keep], d[keep])
        free = out.min() > 0 or bool(self._checker.CheckConfigCollisionFree(q))
        return out, free

    def _exact_step(self, q, bound) -> tuple[str, float]:
        """One step of the advancement on Drake's exact distances at ``q`` with the per-body bound
        ``bound`` (8,): ``("", dt)`` with ``dt = min_k (d_k - floor) / b_k``, or
        ``("near_contact" | "collision", 0)`` when the clearance is at most the floor."""
        dk, free = self.drake_body_clearance(q)
        if dk.min() <= self.clearance_floor:
            return ("near_contact" if free else "collision"), 0.0
        moving = bound > 0
        return "", float(np.min((dk[moving] - self.clearance_floor) / bound[moving]))

    #: Scenes with more cuboids than this are built into a new Drake model rather than added to
    #: the checker (Drake's checker updates every context on each added shape: 200 cuboids take
    #: 1.6 s that way, 1,000 take minutes; a rebuild takes ~2 s).
    REBUILD_ABOVE = 64
    #: Where a slot the scene does not use waits (m, world z; a 1 mm box far below everything).
    PARKED_Z = -50.0

    def _build_drake(self, scene) -> None:
        """A new diagram (with ``scene``'s cuboids in its plant, or none) and Drake checker."""
        from pydrake.planning import SceneGraphCollisionChecker

        self.model = build_robot_diagram(scene)
        self._drake = SceneGraphCollisionChecker(
            model=self.model.diagram, robot_model_instances=[self.model.instance],
            edge_step_size=self.edge_step, env_collision_padding=self.padding,
            self_collision_padding=0.0, implicit_context_parallelism=self._parallel)
        self._plant_scene = scene
        self._drake_scene = scene
        self._slots: list = []  # GeometryIds of the scene's box slots (see _sync_drake_scene)
        self._slot_shapes: list = []  # what each slot holds now: (size, pose matrix), None when parked
        self._env_geometries = None

    @property
    def _checker(self):
        """Drake's checker, brought up to the current scene first (lazily: the sphere tier
        decides most queries without Drake, so a new scene costs Drake only when it is asked)."""
        if self._drake_scene is not self.scene:
            self._sync_drake_scene()
        return self._drake

    def _sync_drake_scene(self) -> None:
        """Bring Drake's checker to :attr:`scene`.

        Adding a shape to Drake's checker costs ~7 ms per shape and context here (it updates
        every context), which a new scene of a few cuboids paid whenever Drake was asked at all.
        Instead the checker keeps a pool of box *slots* added once (grown when a scene has more
        cuboids than slots), and a new scene changes the slots' shapes and poses in every context
        (``SceneGraph.ChangeShape``, ~0.2-1 ms a slot), parking the slots it does not use (a 1 mm
        box at :data:`PARKED_Z`); the collision filters Drake declared for world geometry (none
        against the bodies welded to the world, none between slots) are declared again for the
        changed slots. Drake's answers equal those of a checker with the cuboids added afresh
        (tested). Scenes of more than :data:`REBUILD_ABOVE` cuboids rebuild the model instead."""
        from pydrake.geometry import Box

        scene = self.scene
        cuboids = list(scene.cuboids) if scene is not None else []
        if len(cuboids) > self.REBUILD_ABOVE:
            self._build_drake(scene)
            return
        if self._plant_scene is not None:
            self._build_drake(None)
        if len(cuboids) > len(self._slots):
            self._add_slots(max(len(cuboids), 2 * len(self._slots), 8))
        wanted = [(tuple(float(v) for v in c.size), c.pose().GetAsMatrix4()) for c in cuboids]
        wanted += [None] * (len(self._slots) - len(wanted))
        changes = []
        for k, (want, have) in enumerate(zip(wanted, self._slot_shapes)):
            same = (want is None and have is None) or (want is not None and have is not None and want[0] == have[0]
                                                        and np.array_equal(want[1], have[1]))
            if not same:
                changes.append(k)
        if changes:
            from pydrake.geometry import CollisionFilterDeclaration, GeometrySet
            from pydrake.math import RigidTransform

            sg, source = self.model.scene_graph, self.model.plant.get_source_id()
            parked = (Box(0.001, 0.001, 0.001), RigidTransform([0.0, 0.0, self.PARKED_Z]))
            shapes = {k: parked if wanted[k] is None else (Box(*wanted[k][0]), RigidTransform(wanted[k][1]))
                      for k in changes}
            declaration = CollisionFilterDeclaration().ExcludeBetween(
                GeometrySet([self._slots[k] for k in changes]), GeometrySet(self._environment_geometries()))
            declaration.ExcludeWithin(GeometrySet(list(self._slots)))

            def change(_, checker_context):
                context = checker_context.scene_graph_context()
                for k, (box, pose) in shapes.items():
                    sg.ChangeShape(context, source, self._slots[k], box, pose)
                sg.collision_filter_manager(context).Apply(declaration)

            self._drake.PerformOperationAgainstAllModelContexts(change)
            for k in changes:
                self._slot_shapes[k] = wanted[k]
        self._drake_scene = scene

    def _world_proximity_geometries(self) -> set:
        from pydrake.geometry import Role

        context = self._drake.model_context().scene_graph_context()
        inspector = self.model.scene_graph.get_query_output_port().Eval(context).inspector()
        return set(inspector.GetGeometries(inspector.world_frame_id(), Role.kProximity))

    def _add_slots(self, total: int) -> None:
        """Grow the pool of parked box slots to ``total`` (Drake's own AddCollisionShapeToBody)."""
        from pydrake.geometry import Box
        from pydrake.math import RigidTransform

        world = self.model.plant.world_body()
        before = self._world_proximity_geometries()
        for _ in range(total - len(self._slots)):
            self._drake.AddCollisionShapeToBody(SCENE_GROUP, world, Box(0.001, 0.001, 0.001),
                                                RigidTransform([0.0, 0.0, self.PARKED_Z]))
        new = sorted(self._world_proximity_geometries() - before, key=lambda g: g.get_value())
        if len(new) != total - len(self._slots):
            raise RuntimeError(f"Drake's checker: expected {total - len(self._slots)} new scene geometries, "
                               f"found {len(new)}")  # pragma: no cover
        self._slots += new
        self._slot_shapes += [None] * len(new)

    def _environment_geometries(self) -> list:
        """The model's collision geometries on bodies whose collisions with the world Drake
        filters (the bodies welded to it): a scene cuboid is never checked against them."""
        if self._env_geometries is None:
            from pydrake.multibody.tree import BodyIndex

            plant = self.model.plant
            world = plant.world_body()
            slots = set(self._slots)
            out = []
            for i in range(plant.num_bodies()):
                body = plant.get_body(BodyIndex(i))
                if self._drake.IsCollisionFilteredBetween(world, body):
                    out += [g for g in plant.GetCollisionGeometriesForBody(body) if g not in slots]
            self._env_geometries = out
        return self._env_geometries

    def set_scene(self, scene) -> None:
        """Replace the obstacles with the cuboids of ``scene`` (or none). The sphere tier takes
        them at once (linear in the cuboids); Drake when it is next asked (see :attr:`REBUILD_ABOVE`)."""
        if self.spheres is not None:
            self.spheres.set_scene(scene)
        self.scene = scene
        if self.spheres is None:
            self._checker  # noqa: B018 (Drake alone: bring it up to date now)

    # --- configurations ------------------------------------------------------------------
    def check_config(self, q) -> bool:
        """True when ``q`` (8,) is inside the limits and collision-free."""
        q = validate_q(q)
        return bool(self.check_configs(q[None])[0])

    def check_configs(self, Q) -> np.ndarray:
        """bool (N,): each row of ``Q`` (N, 8) inside the limits and collision-free.

        Equal to Drake's answer on every row: the sphere tier decides the rows it can prove,
        Drake the others (one parallel call)."""
        Q = validate_configs(Q)
        ok = within_limits(Q)
        idx = np.flatnonzero(ok)
        if not idx.size:
            return ok
        self.num_checks += int(idx.size)
        if self.spheres is not None:
            from .spheres import UNKNOWN

            verdict = self.spheres.classify(Q[idx])
            ok[idx] = verdict == 1
            idx = idx[verdict == UNKNOWN]
        if idx.size:
            res = self._checker.CheckConfigsCollisionFree(list(Q[idx]), self._parallel)
            ok[idx] = np.asarray(res, dtype=bool)
            self.num_drake_checks += int(idx.size)
        return ok

    # --- certified paths -----------------------------------------------------------------
    #: Work allowed per segment (or spline piece) before its certification gives up as
    #: ``undecided`` (not certified): conservative advancement crawls where a motion slides along
    #: an obstacle just above the floor, and such a motion is rejected rather than proven slowly.
    SPHERE_STEPS = 2000
    DRAKE_STEPS = 64  # Drake's steps where the sphere tier is stuck (with tier="drake": SPHERE_STEPS)
    #: :meth:`check_edge` screens an edge (:meth:`_screen`) before advancing along it; the answer
    #: is the same either way (``tools/bench_data.py --screen`` compares rates and plans).
    SCREEN_EDGES = True

    def _screen(self, paths) -> np.ndarray:
        """Per path (K, 8), sampled every :data:`SCREEN_STEP`: 0 where the sphere tier proves a
        sample colliding, 1 all proven free, -1 else (one batched call)."""
        samples, offsets = _interpolate_stacked(paths, SCREEN_STEP)
        return self.spheres.classify_paths(samples, offsets)

    def certify_paths(self, paths, *, screen: bool = True, drake_steps: int | None = None) -> list[PathCertificate]:
        """Certify each path (K, 8) of ``paths``: see the module docstring.

        With ``screen`` (default), each path is first sampled every :data:`SCREEN_STEP` rad and
        a sample the sphere tier proves colliding ends it at once (a fast exit for batches of
        mostly colliding candidates; a sample it cannot decide is left to the certification).
        Then all segments advance together in the sphere tier; where a segment's bound reaches
        the floor, Drake's exact clearance takes over for that step, and the segment goes back
        to the sphere tier after it. :attr:`SPHERE_STEPS` and :attr:`DRAKE_STEPS` cap the work per
        segment; a segment that needs more is ``undecided`` (not certified). ``drake_steps`` lowers
        Drake's cap for this call (a cheaper call for optional work such as smoothing: a segment
        that grazes an obstacle for longer comes back ``undecided``); a certificate is the same
        proof whatever the cap.
        """
        if drake_steps is not None and (isinstance(drake_steps, bool) or not isinstance(drake_steps, int)
                                        or drake_steps < 1):
            raise ConfigError(f"drake_steps: expected an integer >= 1 or None, got {drake_steps!r}")
        return self._certify(paths, screen=screen, drake_budget=drake_steps)

    def _certify(self, paths, *, screen: bool = True, stop_first: bool = False,
                 drake_budget: int | None = None) -> list[PathCertificate]:
        """:meth:`certify_paths`, with two ways to stop sooner for :meth:`first_certified`:
        ``stop_first`` stops as soon as the first certified path in the given order is known
        (every path before it failed; the paths after it are left ``undecided``), and
        ``drake_budget`` caps Drake's steps per segment below :attr:`DRAKE_STEPS`."""
        floor = self.clearance_floor
        paths = [validate_configs(p, f"paths[{i}]") for i, p in enumerate(paths)]
        certs = [PathCertificate("certified", floor) for _ in paths]
        # vertices: limits and (exact) collisions
        for i, p in enumerate(paths):
            if len(p) == 0:
                raise InputError(f"paths[{i}]: expected at least one configuration, got 0")
            bad = np.flatnonzero(~within_limits(p))
            if bad.size:
                certs[i] = PathCertificate("joint_limits", floor, p[bad[0]].copy())
        live = [i for i, c in enumerate(certs) if c.certified]
        if live:
            verts = np.vstack([paths[i] for i in live])
            owner = np.concatenate([np.full(len(paths[i]), i) for i in live])
            ok = self.check_configs(verts)
            for r in np.flatnonzero(~ok):
                i = int(owner[r])
                if certs[i].certified:
                    certs[i] = PathCertificate("collision", floor, verts[r].copy())
        live = [i for i, c in enumerate(certs) if c.certified]
        if screen and self.spheres is not None and live:
            for i, v in zip(live, self._screen([paths[i] for i in live])):
                if v == 0:
                    certs[i] = PathCertificate("collision", floor, None)
        live = [i for i, c in enumerate(certs) if c.certified]
        # segments of the live paths
        seg_owner, A, B = [], [], []
        for i in live:
            p = paths[i]
            for k in range(len(p) - 1):
                if np.any(p[k + 1] != p[k]):
                    seg_owner.append(i)
                    A.append(p[k])
                    B.append(p[k + 1])
        if not A:
            return certs
        seg_owner = np.array(seg_owner)
        A, B = np.array(A), np.array(B)
        bounds = np.abs(B - A) @ self.reach_matrix  # (n, 8) per moving body
        t = np.zeros(len(A))
        active = np.ones(len(A), bool)
        drake_steps = np.zeros(len(A), int)
        sphere_steps = np.zeros(len(A), int)
        if drake_budget is None:
            drake_budget = self.DRAKE_STEPS if self.spheres is not None else self.SPHERE_STEPS
        with_drake = np.full(len(A), self.spheres is None)
        while active.any():
            if stop_first and self._first_known(certs, seg_owner, active):
                break
            idx = np.flatnonzero(active & ~with_drake)
            if self.spheres is not None and idx.size:
                t_new, status, steps = self.spheres.advance(A[idx], B[idx], t[idx], floor,
                                                            max_steps=self.SPHERE_STEPS, bounds=bounds[idx])
                t[idx] = t_new
                sphere_steps[idx] += steps
                for i, n in zip(seg_owner[idx], steps):
                    certs[i].sphere_steps += int(n)
                done = status == 1
                active[idx[done]] = False
                for j in idx[~done & (sphere_steps[idx] >= self.SPHERE_STEPS)]:
                    i = int(seg_owner[j])
                    if certs[i].certified:
                        certs[i] = PathCertificate("undecided", floor, A[j] + t[j] * (B[j] - A[j]),
                                                   certs[i].sphere_steps, certs[i].drake_steps)
                with_drake[idx[~done]] = True
            for j in np.flatnonzero(active & with_drake):  # stuck in the sphere tier (or no sphere tier): Drake's exact step
                i = int(seg_owner[j])
                if not certs[i].certified:
                    active[j] = False
                    continue
                q = A[j] + t[j] * (B[j] - A[j])
                if drake_steps[j] >= drake_budget:  # it needs one more than it may take
                    failure, dt = "undecided", 0.0
                else:
                    failure, dt = self._exact_step(q, bounds[j])
                    certs[i].drake_steps += 1
                    drake_steps[j] += 1
                if failure:
                    certs[i] = PathCertificate(failure, floor, q, certs[i].sphere_steps, certs[i].drake_steps)
                    active[seg_owner == i] = False
                    continue
                t[j] += dt
                with_drake[j] = self.spheres is None  # back to the sphere tier after each step
                if t[j] >= 1.0:
                    active[j] = False
            # a path that failed stops all of its segments
            failed = np.array([not certs[i].certified for i in seg_owner])
            active &= ~failed
        if stop_first and active.any():  # the paths cut short are not certified
            for i in set(seg_owner[active].tolist()):
                if certs[i].certified:
                    certs[i] = PathCertificate("undecided", floor, None, certs[i].sphere_steps, certs[i].drake_steps)
        return certs

    @staticmethod
    def _first_known(certs, seg_owner, active) -> bool:
        """Whether the first path (in order) that is not failed has no segment left to advance,
        i.e. it is certified and every path before it failed."""
        for i, c in enumerate(certs):
            if c.certified:
                return not active[seg_owner == i].any()
        return False

    #: Drake's steps per segment in :meth:`first_certified`'s first pass (grazing candidates wait).
    FIRST_PASS_DRAKE_STEPS = 8

    def first_certified(self, paths, *, chunk: int = 4) -> int:
        """Index of a path of ``paths`` that :meth:`certify_paths` certifies, the first in the given
        order that is certified cheaply, or -1 when none is certified. Callers order the paths by
        preference (shortest first, farthest shortcut first).

        The paths are screened (the sphere tier's proven collisions every :data:`SCREEN_STEP` rad,
        in batched calls: the first ``chunk`` paths, then the rest) and the rest certified
        ``chunk`` at a time in order, each chunk stopping as soon as its first certified path is
        known. In this first pass a segment gets
        :attr:`FIRST_PASS_DRAKE_STEPS` of Drake's exact steps (where the sphere tier's bound is
        too loose, i.e. the path grazes an obstacle); paths that ran out of them are certified
        again, in order, with the full :attr:`DRAKE_STEPS`, when no path passed the first pass.
        A returned index is certified exactly as :meth:`certify_paths` certifies."""
        if isinstance(chunk, bool) or not isinstance(chunk, int) or chunk < 1:
            raise ConfigError(f"chunk: expected an integer >= 1, got {chunk!r}")
        paths = [validate_configs(p, f"paths[{i}]") for i, p in enumerate(paths)]
        if not paths:
            return -1
        order = np.arange(len(paths))
        if self.spheres is None:  # Drake alone: no screen, one pass with the full budget
            return self._first_in_order(paths, order, None, chunk)[0]
        hit, deferred = self._first_in_order(paths, order, min(self.FIRST_PASS_DRAKE_STEPS, self.DRAKE_STEPS), chunk,
                                             screen=True)
        if hit < 0 and deferred:
            hit = self._first_in_order(paths, np.array(deferred, int), None, chunk)[0]
        return hit

    def _first_in_order(self, paths, todo, budget, chunk: int, screen: bool = False) -> tuple[int, list[int]]:
        """One pass of :meth:`first_certified` over ``todo`` (indices into ``paths``) with
        ``budget`` Drake steps a segment (None: :attr:`DRAKE_STEPS`): the first certified index or
        -1, and the indices that ran out of the budget.
        With ``screen``, the first chunk is screened (:meth:`_screen`) alone before it is
        certified, and the rest in one call only when the first chunk has no certified path: where
        an early path wins, the paths after it cost nothing, and where most paths collide (vertex
        reduction, far to near), two screening calls serve them all."""
        deferred = []
        for block in ([todo[:chunk], todo[chunk:]] if screen else [todo]):
            if screen and len(block):
                block = block[self._screen([paths[i] for i in block]) != 0]
            for k in range(0, len(block), chunk):
                part = block[k:k + chunk]
                for i, c in zip(part, self._certify([paths[i] for i in part], screen=False, stop_first=True,
                                                    drake_budget=budget)):
                    if c.certified:
                        return int(i), deferred
                    if budget is not None and c.status == "undecided" and c.drake_steps >= budget:
                        deferred.append(int(i))
        return -1, deferred

    def certify_trajectory(self, trajectory) -> PathCertificate:
        """Certify a piecewise-cubic Drake trajectory ``q(s)`` (e.g. the spline that
        :func:`nicol_drake.timing.time_parameterize` times): inside the joint limits (each cubic's
        extremes) and clearance >= ``clearance_floor`` for every ``s``.

        On each piece ``[s_a, s_b]``, ``|dq_i/ds|`` is a quadratic whose largest value ``M_i`` is
        found exactly, so no point of body ``k`` moves faster than ``b_k = sum_i M_i rho[i, k]``
        per unit ``s``; advancement then steps ``s += min_k (d_k - floor) / b_k`` as for segments. A timed trajectory
        ``q(s(t))`` visits exactly these configurations, so this certifies it too."""
        from .spheres import CLEARANCE_CAP

        floor = self.clearance_floor
        breaks = np.asarray(trajectory.get_segment_times(), float)
        for k in range(len(breaks) - 1):
            if trajectory.getSegmentPolynomialDegree(k) > 3:
                raise InputError("trajectory: expected pieces of degree <= 3")
        a, b = breaks[:-1], breaks[1:]
        h = b - a
        d1 = trajectory.MakeDerivative(1)
        f0 = d1.vector_values(a).T
        fm = d1.vector_values((a + b) / 2).T
        f1 = d1.vector_values(b).T
        gamma = 2 * (f1 - 2 * fm + f0)
        beta = f1 - f0 - gamma
        # largest |dq/du| (u in [0, 1]) per piece and joint: the ends or the parabola's vertex
        speed = np.maximum(np.abs(f0), np.abs(f1))
        with np.errstate(divide="ignore", invalid="ignore"):
            u_star = np.where(np.abs(gamma) > 1e-15, -beta / (2 * gamma), -1.0)
        inside = (u_star > 0) & (u_star < 1)
        speed = np.where(inside, np.maximum(speed, np.abs(f0 + beta * u_star + gamma * u_star ** 2)), speed)
        speed = speed * (1 + 1e-9) + 1e-12
        # joint limits: the cubic's values at the ends and where dq/ds = 0
        cands = [a[:, None] + 0 * f0, b[:, None] + 0 * f0]
        with np.errstate(divide="ignore", invalid="ignore"):
            disc = beta ** 2 - 4 * gamma * f0
            for sign in (1.0, -1.0):
                u = np.where(np.abs(gamma) > 1e-15, (-beta + sign * np.sqrt(np.maximum(disc, 0))) / (2 * gamma),
                             np.where(np.abs(beta) > 1e-15, -f0 / beta, -1.0))
                u = np.where((disc >= 0) & (u > 0) & (u < 1), u, 0.0)
                cands.append(a[:, None] + u * h[:, None])
        for s_vals in cands:  # (pieces, 8): the parameter to look at, per joint
            q = trajectory.vector_values(np.unique(s_vals.ravel())).T
            bad = np.flatnonzero(~within_limits(q))
            if bad.size:
                return PathCertificate("joint_limits", floor, q[bad[0]].copy())
        # per unit u of each piece and moving body (ds = h du, |dq/du| = h |dq/ds|)
        bounds = (speed @ self.reach_matrix) * h[:, None]
        t = np.zeros(len(a))
        active = bounds.max(axis=1) > 0
        cert = PathCertificate("certified", floor)
        start = trajectory.vector_values(a[:1]).T
        if not self.check_configs(start)[0]:
            return PathCertificate("collision", floor, start[0])
        with_drake = np.full(len(a), self.spheres is None)
        drake_budget = self.DRAKE_STEPS if self.spheres is not None else self.SPHERE_STEPS
        piece_steps = np.zeros(len(a), int)
        piece_sphere = np.zeros(len(a), int)
        for _ in range(100000):
            idx = np.flatnonzero(active & ~with_drake)
            if idx.size:
                Q = trajectory.vector_values(a[idx] + t[idx] * h[idx]).T
                caps = floor + bounds[idx] * (1.0 - t[idx])[:, None] * (1 + 1e-9) + 1e-9
                dk = self.spheres.body_clearance(Q, np.minimum(caps, CLEARANCE_CAP))
                cert.sphere_steps += int(idx.size)
                ok = dk.min(axis=1) > floor + 1e-9
                with np.errstate(divide="ignore", invalid="ignore"):
                    steps = np.where(bounds[idx] > 0, (dk - floor) / bounds[idx], np.inf).min(axis=1)
                t[idx[ok]] += steps[ok]
                with_drake[idx[~ok]] = True
                piece_sphere[idx] += 1
                slow = idx[piece_sphere[idx] >= self.SPHERE_STEPS]
                if slow.size:
                    q = trajectory.value(a[slow[0]] + t[slow[0]] * h[slow[0]]).ravel()
                    return PathCertificate("undecided", floor, q, cert.sphere_steps, cert.drake_steps)
            for j in np.flatnonzero(active & with_drake):
                q = trajectory.value(a[j] + t[j] * h[j]).ravel()
                failure, dt = self._exact_step(q, bounds[j])
                cert.drake_steps += 1
                piece_steps[j] += 1
                if not failure and piece_steps[j] >= drake_budget:
                    failure = "undecided"
                if failure:
                    return PathCertificate(failure, floor, q, cert.sphere_steps, cert.drake_steps)
                t[j] += dt
                with_drake[j] = self.spheres is None
            active &= t < 1.0
            if not active.any():
                return cert
        return PathCertificate("undecided", floor, None, cert.sphere_steps, cert.drake_steps)  # pragma: no cover

    def certify_path(self, path, **kw) -> PathCertificate:
        """The :class:`PathCertificate` of one path (K, 8)."""
        return self.certify_paths([path], **kw)[0]

    def check_path(self, path, step: float | None = None) -> bool:
        """True when ``path`` (K, 8) is certified (``step`` None) or, with ``step``, when every
        sample of it interpolated at ``step`` rad is valid (sampled: proves nothing between
        samples)."""
        return bool(self.check_paths([path], step)[0])

    def check_paths(self, paths, step: float | None = None, strides=(16, 4, 1)) -> np.ndarray:
        """bool (P,): each path certified (``step`` None, the default) or, with ``step``, every
        sample of it at ``step`` rad valid (see :meth:`check_paths_sampled`)."""
        if step is not None:
            return self.check_paths_sampled(paths, step, strides)
        return np.array([c.certified for c in self.certify_paths(paths)], bool)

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

    def check_edge(self, q1, q2) -> bool:
        """True when the straight segment ``q1 -> q2`` is certified (see :meth:`certify_paths`)."""
        q1, q2 = validate_q(q1, "q1"), validate_q(q2, "q2")
        if self.spheres is not None and within_limits(np.vstack([q1, q2])).all():
            # fast path: advancement from t = 0 to 1 in the sphere tier alone proves the whole
            # segment, its ends included (clearance >= floor at t = 0, then on every step)
            if np.array_equal(q1, q2):
                return self.check_config(q1)
            # screen first: most edges a sampling planner tries collide, and a sample every
            # SCREEN_STEP that the sphere tier proves colliding rejects the edge at a fraction of
            # advancement's cost (the certification below would reject it on the same sample)
            self.num_checks += 1
            if self.SCREEN_EDGES and self._screen([np.vstack([q1, q2])])[0] == 0:
                return False
            _, status, _ = self.spheres.advance(q1[None], q2[None], np.zeros(1), self.clearance_floor)
            if status[0] == 1:
                return True
            return self.certify_paths([np.vstack([q1, q2])], screen=not self.SCREEN_EDGES)[0].certified
        return self.certify_paths([np.vstack([q1, q2])])[0].certified

    def check_edges(self, Q1, Q2) -> np.ndarray:
        """bool (N,): edges ``Q1[i] -> Q2[i]`` certified."""
        Q1, Q2 = validate_configs(Q1, "Q1"), validate_configs(Q2, "Q2")
        if Q1.shape != Q2.shape:
            raise InputError(f"Q2: shape {Q2.shape} differs from Q1's {Q1.shape}")
        return self.check_paths([np.vstack([a, b]) for a, b in zip(Q1, Q2)])

    def check_edge_sampled(self, q1, q2) -> bool:
        """Drake's own edge check (samples every ``edge_step``), with joint limits at the ends."""
        q1, q2 = validate_q(q1, "q1"), validate_q(q2, "q2")
        if not (within_limits(q1)[0] and within_limits(q2)[0]):
            return False
        self.num_checks += 1 + int(np.ceil(np.linalg.norm(q2 - q1) / self.edge_step))
        return bool(self._checker.CheckEdgeCollisionFree(q1, q2))

    @contextmanager
    def raised_floor(self, floor: float):
        """Within the block every certificate of this checker (and of the planners on it) keeps
        a clearance >= ``floor`` (m) instead of :attr:`clearance_floor`; restored on leaving,
        also after an exception. ``floor`` must be finite and at least the checker's own floor,
        so what is certified inside is certified outside too."""
        if isinstance(floor, bool) or not isinstance(floor, (int, float)) or not math.isfinite(floor) \
                or floor < self.clearance_floor:
            raise ConfigError(f"floor: expected a finite number >= the checker's clearance_floor "
                              f"({self.clearance_floor}), got {floor!r}")
        own, settings = self.clearance_floor, self.settings
        self.clearance_floor, self.settings = float(floor), replace(settings, clearance_floor=float(floor))
        try:
            yield self
        finally:
            self.clearance_floor, self.settings = own, settings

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


__all__ = ["CollisionChecker", "CheckerSettings", "PathCertificate", "interpolate_path", "path_length", "home_is_free", "DEFAULT_STEP",
           "DEFAULT_FLOOR", "CERT_STATUSES", "TIERS", "NUM_JOINTS"]
