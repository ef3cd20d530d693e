"""Closed-loop scenarios (``systems/*.yaml``): a typed schema loaded with pydrake's
``yaml_load_typed``.

A scenario says which scene NICOL is in, where the arm starts, which goal(s) it is sent to and
when, which planner plans, how the plan is timed and tracked, and how long to simulate::

    scene: {cuboids: [{name: box, size: [0.1, 0.1, 0.3], translation: [0.55, -0.3, 0.95]}]}
    start: [1.57, 0, 0, 0, 0, 0, 0, 0]
    goals: [{time: 0.0, q: [...]}, {time: 2.5, q: [...]}]
    planner: {name: rrtconnect, time_budget: 1.0, seed: 0}
    controller: {kp: 400, kd: 40}
    timing: {knot_step: 0.05}
    duration: 5.0

Every key is optional except ``goal``/``goals`` (exactly one of them). Unknown keys, wrong
types and invalid values raise :class:`~nicol_drake.errors.ConfigError` naming the key (e.g.
``planner.tme_budget``). The dataclasses here deliberately avoid ``from __future__ import
annotations``: ``yaml_load_typed`` reads their annotations as types.
"""

import dataclasses
import math
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from ..errors import ConfigError, InputError
from ..robot import ACCELERATION_LIMITS, HOME, VELOCITY_LIMITS, validate_q

#: Planner names that the numeric (OMPL) planners serve.
NUMERIC_PLANNER_NAMES = ("rrtconnect", "prmstar", "bitstar", "aorrtc", "informedrrtstar")
#: Learned planners (``nicol_drake.planning``), not part of this build yet.
LEARNED_PLANNER_NAMES = ("diffusion", "hybrid")


@dataclass
class CuboidConfig:
    """One box: full edge lengths ``size`` (m), centre ``translation`` and ``rpy`` in world."""

    name: str = ""
    size: list[float] = field(default_factory=list)
    translation: list[float] = field(default_factory=list)
    rpy: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])


@dataclass
class SceneConfig:
    """The obstacles: at most one of a scene JSON ``file`` (relative paths are relative to the
    scenario file), a ``seed`` for :func:`nicol_drake.scene.sample_scene`, or inline
    ``cuboids``. None of them: the robot alone (table included)."""

    file: Optional[str] = None
    seed: Optional[int] = None
    cuboids: list[CuboidConfig] = field(default_factory=list)


@dataclass
class GoalStep:
    """Goal ``q`` (8 joint positions, rad) sent from simulated time ``time`` (s) on."""

    time: float = 0.0
    q: list[float] = field(default_factory=list)


@dataclass
class PlannerConfig:
    """Which planner: a numeric one (:data:`NUMERIC_PLANNER_NAMES`) with its OMPL settings, or
    later a learned one (:data:`LEARNED_PLANNER_NAMES`) with its ``checkpoint`` name.

    The planner's collision checker certifies every edge with ``padding`` (m) kept from the
    scene's cuboids (``edge_step`` is only the step of its sampled checks); the timed trajectory
    is then certified without the padding, so the padding is a margin on top of the proof.
    """

    name: str = "rrtconnect"
    checkpoint: Optional[str] = None
    time_budget: float = 1.0
    seed: Optional[int] = 0
    simplify: bool = True
    edge_step: float = 0.02
    padding: float = 0.01


@dataclass
class ControllerConfig:
    """Gains of the inverse-dynamics controller, the same for every joint (it works in
    acceleration space: ``kp`` 1/s^2, ``kd`` 1/s, ``ki`` 1/s^3)."""

    kp: float = 400.0
    kd: float = 40.0
    ki: float = 0.0
    feedforward_acceleration: bool = True


@dataclass
class TimingConfig:
    """:class:`nicol_drake.timing.TimingSettings` fields; limits default to the robot's."""

    velocity_limits: list[float] = field(default_factory=lambda: VELOCITY_LIMITS.tolist())
    acceleration_limits: list[float] = field(default_factory=lambda: ACCELERATION_LIMITS.tolist())
    knot_step: float = 0.05
    max_deviation: Optional[float] = 0.02
    check_step: float = 0.01
    max_tries: int = 4


@dataclass
class Scenario:
    """A closed-loop run. Times in seconds (simulated), angles in rad.

    ``goal`` (one goal from t = 0) or ``goals`` (a sequence; the first at time 0, times
    increasing): exactly one. ``time_step`` is the discrete plant's, ``planner_period`` the
    period of the planner system's check for a new goal, ``sample_period`` that of the recorded
    samples and contact checks, ``goal_tolerance`` the final joint error (Euclidean norm) that
    counts as reaching the goal.
    """

    scene: SceneConfig = field(default_factory=SceneConfig)
    start: list[float] = field(default_factory=lambda: HOME.tolist())
    goal: list[float] = field(default_factory=list)
    goals: list[GoalStep] = field(default_factory=list)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    timing: TimingConfig = field(default_factory=TimingConfig)
    duration: float = 5.0
    time_step: float = 1e-3
    planner_period: float = 0.01
    sample_period: float = 0.01
    goal_tolerance: float = 0.01
    #: Where the scenario was loaded from (not a YAML key; set by :func:`load_scenario`).
    source: Optional[str] = None

    # --- derived values --------------------------------------------------------------------
    def goal_sequence(self) -> list[tuple[float, np.ndarray]]:
        """[(time, q (8,)), ...], the first at time 0."""
        if self.goals:
            return [(float(g.time), np.asarray(g.q, float)) for g in self.goals]
        return [(0.0, np.asarray(self.goal, float))]

    def final_goal(self) -> np.ndarray:
        return self.goal_sequence()[-1][1]

    def start_q(self) -> np.ndarray:
        return np.asarray(self.start, float)

    def timing_settings(self):
        from ..timing import TimingSettings

        t = self.timing
        return TimingSettings(velocity_limits=np.asarray(t.velocity_limits, float),
                              acceleration_limits=np.asarray(t.acceleration_limits, float),
                              knot_step=t.knot_step, max_deviation=t.max_deviation,
                              check_step=t.check_step, max_tries=t.max_tries)

    def make_scene(self):
        """The :class:`~nicol_drake.scene.Scene` this scenario describes."""
        from ..scene import Cuboid, Scene, sample_scene

        sc = self.scene
        if sc.file:
            path = Path(sc.file)
            if not path.is_absolute() and self.source:
                path = Path(self.source).parent / path
            return Scene.load(path)
        if sc.seed is not None:
            return sample_scene(np.random.default_rng(sc.seed))
        return Scene(tuple(Cuboid(c.name, tuple(c.size), tuple(c.translation), tuple(c.rpy))
                           for c in sc.cuboids))

    # --- validation ------------------------------------------------------------------------
    def validate(self) -> "Scenario":
        """Raise :class:`ConfigError` naming the first invalid field; return ``self``."""
        where = f"scenario {self.source}" if self.source else "scenario"

        def fail(msg):
            raise ConfigError(f"{where}: {msg}")

        def positive(name, value):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    math.isfinite(value) and value > 0):
                fail(f"{name}: expected a finite number > 0, got {value!r}")

        def joints(name, q, check_limits=True):
            try:
                validate_q(q, name, check_limits=check_limits)
            except InputError as exc:
                fail(str(exc))

        sc = self.scene
        given = [n for n, v in (("file", bool(sc.file)), ("seed", sc.seed is not None),
                                ("cuboids", bool(sc.cuboids))) if v]
        if len(given) > 1:
            fail(f"scene: give at most one of file, seed, cuboids; got {given}")
        for i, c in enumerate(sc.cuboids):
            if not c.name:
                fail(f"scene.cuboids[{i}].name: expected a non-empty string")
            for key in ("size", "translation", "rpy"):
                value = getattr(c, key)
                if len(value) != 3:
                    fail(f"scene.cuboids[{i}].{key}: expected 3 numbers, got {value}")
            if min(c.size) <= 0:
                fail(f"scene.cuboids[{i}].size: edge lengths must be > 0, got {c.size}")
        joints("start", self.start)
        if bool(self.goal) == bool(self.goals):
            fail("give exactly one of goal (8 joint positions) and goals (a list of {time, q})")
        if self.goal:
            joints("goal", self.goal)
        times = []
        for i, g in enumerate(self.goals):
            joints(f"goals[{i}].q", g.q)
            if not math.isfinite(g.time) or g.time < 0:
                fail(f"goals[{i}].time: expected a finite time >= 0, got {g.time!r}")
            times.append(g.time)
        if times:
            if times[0] != 0:
                fail(f"goals[0].time: the first goal must start at time 0, got {times[0]}")
            if any(b <= a for a, b in zip(times[:-1], times[1:])):
                fail(f"goals: times must increase, got {times}")
            if times[-1] >= self.duration:
                fail(f"goals[{len(times) - 1}].time: {times[-1]} is not before the end of the run "
                     f"(duration {self.duration})")
        p = self.planner
        name = p.name.lower() if isinstance(p.name, str) else p.name
        if name not in NUMERIC_PLANNER_NAMES + LEARNED_PLANNER_NAMES:
            fail(f"planner.name: unknown planner {p.name!r}; expected one of "
                 f"{list(NUMERIC_PLANNER_NAMES + LEARNED_PLANNER_NAMES)}")
        positive("planner.time_budget", p.time_budget)
        positive("planner.edge_step", p.edge_step)
        if isinstance(p.padding, bool) or not (math.isfinite(p.padding) and p.padding >= 0):
            fail(f"planner.padding: expected a finite number >= 0, got {p.padding!r}")
        c = self.controller
        positive("controller.kp", c.kp)
        positive("controller.kd", c.kd)
        if not (math.isfinite(c.ki) and c.ki >= 0):
            fail(f"controller.ki: expected a finite number >= 0, got {c.ki!r}")
        try:
            self.timing_settings()
        except InputError as exc:
            fail(f"timing.{exc}")
        for name in ("duration", "time_step", "planner_period", "sample_period", "goal_tolerance"):
            positive(name, getattr(self, name))
        if self.time_step > self.planner_period or self.time_step > self.sample_period:
            fail(f"time_step: {self.time_step} must not exceed planner_period ({self.planner_period}) "
                 f"and sample_period ({self.sample_period})")
        return self


# --- loading -----------------------------------------------------------------------------------
def _dataclass_of(tp):
    """The dataclass a field annotation holds (directly, in Optional[...] or list[...]), or None."""
    if dataclasses.is_dataclass(tp):
        return tp, False
    origin = typing.get_origin(tp)
    args = [a for a in typing.get_args(tp) if a is not type(None)]
    if origin in (list, typing.List) and args and dataclasses.is_dataclass(args[0]):
        return args[0], True
    if origin is typing.Union and len(args) == 1:
        return _dataclass_of(args[0])
    return None, False


def _type_name(tp) -> str:
    return getattr(tp, "__name__", None) or str(tp).replace("typing.", "")


def _wrong_type(value, tp) -> bool:
    """Whether the YAML scalar/list ``value`` cannot be loaded as the annotation ``tp``."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin is typing.Union:
        if value is None and type(None) in args:
            return False
        return all(_wrong_type(value, a) for a in args if a is not type(None))
    if origin in (list, typing.List):
        return not isinstance(value, list) or any(_wrong_type(v, args[0]) for v in value)
    if dataclasses.is_dataclass(tp):
        return not isinstance(value, dict)
    if tp is float:
        return isinstance(value, bool) or not isinstance(value, (int, float))
    if tp is int:
        return isinstance(value, bool) or not isinstance(value, int)
    if tp is bool:
        return not isinstance(value, bool)
    if tp is str:
        return not isinstance(value, str)
    return False


def _schema_problems(data, schema, prefix: str = "") -> list[str]:
    """Messages for the keys of ``data`` that ``schema`` (a dataclass) does not know, or whose
    values have the wrong type, with dotted names (``planner.time_budget``)."""
    if not isinstance(data, dict):
        return []
    hints = typing.get_type_hints(schema)
    known = {f.name for f in dataclasses.fields(schema) if f.name != "source"}
    out = []
    for key, value in data.items():
        name = f"{prefix}{key}"
        if key not in known:
            out.append(f"unknown key {name!r}; allowed there: {_allowed(schema)}")
            continue
        sub, is_list = _dataclass_of(hints[key])
        if sub is not None and is_list and isinstance(value, list):
            for i, item in enumerate(value):
                out += _schema_problems(item, sub, f"{name}[{i}].")
        elif sub is not None and isinstance(value, dict):
            out += _schema_problems(value, sub, f"{name}.")
        elif _wrong_type(value, hints[key]):
            out.append(f"{name}: expected {_type_name(hints[key])}, got {value!r}")
    return out


def _allowed(schema) -> list[str]:
    return sorted(f.name for f in dataclasses.fields(schema) if f.name != "source")


def scenario_from_yaml(text: str, source: str | None = None) -> Scenario:
    """Parse and validate a scenario from YAML text; ``source`` names it in errors and anchors
    relative scene paths."""
    from pydrake.common.yaml import yaml_load, yaml_load_typed

    where = f"scenario {source}" if source else "scenario"
    try:
        raw = yaml_load(data=text)
    except Exception as exc:  # yaml's parser errors
        raise ConfigError(f"{where}: not valid YAML ({exc})") from exc
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ConfigError(f"{where}: expected a mapping at the top level, got {type(raw).__name__}")
    problems = _schema_problems(raw, Scenario)
    if problems:
        raise ConfigError(f"{where}: {problems[0]}")
    try:
        scenario = yaml_load_typed(schema=Scenario, data=text) if raw else Scenario()
    except (RuntimeError, ValueError, TypeError, AssertionError) as exc:
        raise ConfigError(f"{where}: {exc}") from exc
    scenario.source = source
    return scenario.validate()


def load_scenario(path) -> Scenario:
    """Load ``path`` (a YAML file; a bare name such as ``closed_loop`` or ``closed_loop.yaml``
    is looked up in the project's ``systems/`` folder too)."""
    from ..resources import systems_dir

    path = Path(path)
    if not path.is_file():
        candidates = [systems_dir() / path.name, systems_dir() / f"{path.name}.yaml"]
        found = next((c for c in candidates if c.is_file()), None)
        if found is None:
            raise FileNotFoundError(f"scenario: no file {path} (nor in {systems_dir()})")
        path = found
    from ..io import read_text

    return scenario_from_yaml(read_text(path, "scenario"), source=str(path))


def make_checker(config: PlannerConfig):
    """The planner's :class:`~nicol_drake.collision.CollisionChecker` (``edge_step``, ``padding``)."""
    from ..collision import CollisionChecker

    return CollisionChecker(edge_step=config.edge_step, padding=config.padding)


def make_planner(config: PlannerConfig, checker):
    """A planner bound to ``checker`` for ``config``: a numeric planner, or ``diffusion`` /
    ``hybrid`` with ``config.checkpoint`` (default: the shipped ``keypoints``)."""
    name = config.name.lower()
    if name in NUMERIC_PLANNER_NAMES:
        from ..numeric_planners import NumericPlanner, PlannerSettings

        return NumericPlanner(checker, PlannerSettings(planner=name, time_budget=config.time_budget,
                                                       seed=config.seed, simplify=config.simplify))
    if name in LEARNED_PLANNER_NAMES:
        from ..numeric_planners import PlannerSettings
        from ..planning.hybrid import make_planner as make_learned

        backup = PlannerSettings(planner="rrtconnect", time_budget=config.time_budget, seed=config.seed,
                                 simplify=config.simplify)
        return make_learned(name, checker, checkpoint=config.checkpoint or "keypoints", numeric_settings=backup)
    raise ConfigError(f"planner.name: unknown planner {config.name!r}")


__all__ = ["Scenario", "SceneConfig", "CuboidConfig", "GoalStep", "PlannerConfig", "ControllerConfig",
           "TimingConfig", "load_scenario", "scenario_from_yaml", "make_planner", "make_checker"]
