"""The collision checker: the scene and its configurations, in two tiers.

A :class:`CollisionChecker` holds one NICOL diagram and Drake's ``SceneGraphCollisionChecker``
over it; a scene's cuboids are added as checker shapes on the world body, so switching scenes
(:meth:`CollisionChecker.set_scene`) reuses the diagram. A configuration is *valid* when it is
inside the joint limits and collision-free.

**Configurations** are decided in two tiers (``tier="two-tier"``, the default): the sphere tier
(:mod:`.spheres`) answers where it can prove the answer -- free with a margin, or an inner
sphere overlapping an obstacle -- and Drake answers the rest, so :meth:`check_configs` equals
Drake's own answer on every configuration. ``tier="drake"`` asks Drake for everything.

**Motions** are certified (:mod:`.certify`: :meth:`check_path`, :meth:`certify_paths`,
:meth:`certify_trajectory`): at least ``clearance_floor`` (default 1 mm) from every obstacle and
between every checked pair of the robot's bodies at every point, for the project's collision
model (the primitives of ``nicol.urdf`` and the scene's cuboids, plus ``padding``). The sampled
checks (:mod:`.sampled`: :meth:`check_path_sampled`, :meth:`check_paths_sampled`,
:meth:`check_edge_sampled`) prove nothing between samples.
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass

import numpy as np

from ..configs import dataclass_from_dict
from ..errors import ConfigError, InputError
from ..robot.model import HOME, build_robot_diagram, validate_configs, validate_q, within_limits
from ..scene.format import Scene
from ..validate import integer, number
from .certify import CertifyMixin
from .diagnostics import DiagnosticsMixin
from .paths import DEFAULT_STEP
from .sampled import SampledMixin
from .spheres import CLEARANCE_CAP, UNKNOWN, SphereTier

SCENE_GROUP = "scene"
#: Clearance (m) a certified path keeps everywhere.
DEFAULT_FLOOR = 1e-3
TIERS = ("two-tier", "drake")


class _QuietContextAllocation(logging.Filter):
    """Drops Drake's INFO line about the contexts a checker allocates (one per checker built, not
    something a user acts on); every other Drake message passes."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not (record.levelno < logging.WARNING and "Allocating contexts" in record.getMessage())


_QUIET = _QuietContextAllocation()


def default_threads() -> int:
    return max(1, min(2, os.cpu_count() or 1))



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
        for name, low_open in (("padding", False), ("clearance_floor", True), ("edge_step", True)):
            object.__setattr__(self, name, number(name, getattr(self, name), low=0, low_open=low_open, numpy=False))
        if self.tier not in TIERS:
            raise ConfigError(f"tier: expected one of {list(TIERS)}, got {self.tier!r}")

    @classmethod
    def from_dict(cls, d) -> "CheckerSettings":
        return dataclass_from_dict(cls, d, "collision settings")

    def make_checker(self, scene=None, *, threads: int | None = None) -> "CollisionChecker":
        """A :class:`CollisionChecker` with these settings."""
        return CollisionChecker(scene, threads=threads, padding=self.padding, clearance_floor=self.clearance_floor,
                                edge_step=self.edge_step, tier=self.tier)


def _check_scene(scene) -> None:
    if scene is not None and not isinstance(scene, Scene):
        raise InputError(f"scene: expected a Scene or None (Scene.from_dict reads a mapping), "
                         f"got {type(scene).__name__}: {scene!r:.80}")


class CollisionChecker(CertifyMixin, SampledMixin, DiagnosticsMixin):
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

        _check_scene(scene)
        self.settings = CheckerSettings(padding=padding, clearance_floor=clearance_floor, edge_step=edge_step,
                                        tier=tier)
        threads = integer("threads", threads, low=1, none_ok=True, error=InputError)
        self.threads = default_threads() if threads is None else threads
        self.edge_step = float(edge_step)
        self.padding = float(padding)
        self.tier = tier
        self.clearance_floor = float(clearance_floor)
        self._parallel = Parallelism(self.threads)
        self._build_drake(None)
        self.spheres = None
        if tier == "two-tier":
            self.spheres = SphereTier(padding=self.padding, threads=self.threads)
        self._points_only = None  # with tier="drake", a sphere tier for the point balls alone
        #: configurations decided, and of those the ones Drake decided
        self.num_checks = 0
        self.num_drake_checks = 0
        self.scene = None
        self.set_scene(scene)

    @property
    def drake_checker(self):
        """The underlying ``SceneGraphCollisionChecker``."""
        return self._checker

    #: Scenes with more cuboids than this are built into a new Drake model rather than added to
    #: the checker (Drake's checker updates every context on each added shape: 200 cuboids take
    #: 1.6 s that way, 1,000 take minutes; a rebuild takes ~2 s).
    REBUILD_ABOVE = 64
    #: Where a slot the scene does not use waits (m, world z; a 1 mm box far below everything).
    PARKED_Z = -50.0

    def _build_drake(self, scene) -> None:
        """A new diagram (with ``scene``'s cuboids in its plant, or none) and Drake checker."""
        from pydrake.planning import SceneGraphCollisionChecker

        logging.getLogger("drake").addFilter(_QUIET)  # a filter is added once, however often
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
        _check_scene(scene)
        if self.spheres is not None:
            self.spheres.set_scene(scene)
        elif scene is not None and scene.points or self._points_only is not None:
            if self._points_only is None:
                self._points_only = SphereTier(padding=self.padding, threads=self.threads)
            self._points_only.set_scene(Scene(points=scene.points) if scene is not None else None)
        self.scene = scene
        if self.spheres is None:
            self._checker  # noqa: B018 (Drake alone: bring it up to date now)

    @property
    def has_points(self) -> bool:
        """Whether the scene holds point balls the arm can reach."""
        tier = self.spheres if self.spheres is not None else self._points_only
        return tier is not None and tier.num_points > 0

    def point_clearance(self, Q, cap: float = CLEARANCE_CAP) -> np.ndarray:
        """(N, 8) the exact clearance (m) of each moving body to the scene's point balls, at
        most ``cap`` (compiled kernels: the signed distance of each collision primitive at each
        point, less the ball's radius and the padding; Drake holds no geometry for points)."""
        tier = self.spheres if self.spheres is not None else self._points_only
        Q = validate_configs(Q)
        if tier is None:
            return np.full((len(Q), 8), float(cap))
        return tier.point_clearance(Q, cap)

    def _points_free(self, Q) -> np.ndarray:
        """bool (N,): no point ball within the padding of the arm (exact)."""
        if not self.has_points:
            return np.ones(len(Q), bool)
        return self.point_clearance(Q, 1e-3).min(axis=1) > 0

    # --- configurations ------------------------------------------------------------------
    def check_config(self, q) -> bool:
        """True when ``q`` (8,) is inside the limits and collision-free."""
        q = validate_q(q)
        return bool(self.check_configs(q[None])[0])

    def check_configs(self, Q) -> np.ndarray:
        """bool (N,): each row of ``Q`` (N, 8) inside the limits and collision-free.

        Equal to Drake's answer on every row (and, for a scene's point balls, to the exact
        point kernel's): the sphere tier decides the rows it can prove, the exact point check and
        Drake the others (one parallel call)."""
        Q = validate_configs(Q)
        ok = within_limits(Q)
        idx = np.flatnonzero(ok)
        if not idx.size:
            return ok
        self.num_checks += int(idx.size)
        if self.spheres is not None:
            verdict = self.spheres.classify(Q[idx])
            ok[idx] = verdict == 1
            idx = idx[verdict == UNKNOWN]
        if idx.size and self.has_points:
            free = self._points_free(Q[idx])
            ok[idx[~free]] = False
            idx = idx[free]
        if idx.size:
            res = self._checker.CheckConfigsCollisionFree(list(Q[idx]), self._parallel)
            ok[idx] = np.asarray(res, dtype=bool)
            self.num_drake_checks += int(idx.size)
        return ok


_home_checker: CollisionChecker | None = None


def home_is_free(scene) -> bool:
    """Whether NICOL at :data:`HOME` is collision-free in ``scene`` (a shared checker)."""
    global _home_checker
    if _home_checker is None:
        _home_checker = CollisionChecker(threads=1)
    _home_checker.set_scene(scene)
    return _home_checker.check_config(HOME)
