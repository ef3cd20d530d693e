"""Closed-loop scenarios (``systems/*.yaml``): which scene NICOL is in, where the arm starts,
which goal(s) it is sent to and when, which planner plans, how the plan is timed and tracked, and
how long to simulate::

    scene: {cuboids: [{name: box, size: [0.1, 0.1, 0.3], translation: [0.55, -0.3, 0.95]}]}
    start: [1.57, 0, 0, 0, 0, 0, 0, 0]
    goals: [{time: 0.0, q: [...]}, {time: 2.5, q: [...]}]
    planner: {name: rrtconnect, numeric: {time_budget: 1.0, seed: 0}}
    collision: {padding: 0.01}
    controller: {kp: 400, kd: 40}
    timing: {knot_step: 0.05}
    duration: 5.0

The sections are the library's own settings: ``planner`` a
:class:`~nicol_drake.planning.PlannerSpec` (with its ``numeric`` and ``diffusion`` settings),
``collision`` the planner checker's :class:`~nicol_drake.collision.CheckerSettings`, ``timing``
:class:`~nicol_drake.timing.TimingSettings`, the cuboids :class:`~nicol_drake.scene.Cuboid`.
The YAML is parsed once and built with :func:`nicol_drake.configs.dataclass_from_dict` (the
project's one typed loader); every dataclass validates itself. Every key is optional except
``goal``/``goals`` (exactly one of them). Unknown keys, wrong types and invalid values raise
:class:`~nicol_drake.errors.ConfigError` naming the dotted key (e.g.
``scenario x.yaml.planner.numeric.tme_budget``).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from ..collision import CheckerSettings, home_is_free
from ..configs import dataclass_from_dict
from ..errors import ConfigError, InputError
from ..io import read_text
from ..perception import PerceptionSettings, cameras_from_list
from ..planning.numeric import PlannerSettings
from ..planning.registry import PlannerSpec, make_planner
from ..resources import systems_dir
from ..robot import HOME, validate_q
from ..scene import Cuboid, Scene, sample_scene
from ..timing import TimingSettings
from ..validate import number
from ..validate import seed as validate_seed

#: Bounds of a run (generous for real use; beyond them a run would take hours without a word):
#: ``duration`` at most an hour of simulated time, ``time_step`` at least 10 us.
MAX_DURATION = 3600.0
MIN_TIME_STEP = 1e-5


def _positive(name: str, value) -> None:
    number(name, value, low=0, low_open=True, numpy=False)


def _default_planner() -> PlannerSpec:
    return PlannerSpec(name="rrtconnect", numeric=PlannerSettings(seed=0))


#: The planner checker's default settings in a scenario: it keeps 1 cm from the cuboids; the timed
#: motion is then certified without that padding (a margin on top of the proof).
DEFAULT_COLLISION = CheckerSettings(padding=0.01)


def _default_collision() -> CheckerSettings:
    return DEFAULT_COLLISION


@dataclass
class SceneConfig:
    """The obstacles: at most one of a scene JSON ``file`` (relative paths are relative to the
    scenario file), a ``seed`` for :func:`nicol_drake.scene.sample_scene`, or inline
    ``cuboids``. None of them: the robot alone (table included)."""

    file: Optional[str] = None
    seed: Optional[int] = None
    cuboids: list[Cuboid] = field(default_factory=list)

    def __post_init__(self):
        given = [n for n, v in (("file", bool(self.file)), ("seed", self.seed is not None),
                                ("cuboids", bool(self.cuboids))) if v]
        if len(given) > 1:
            raise ConfigError(f"scene: give at most one of file, seed, cuboids; got {given}")
        self.seed = validate_seed("seed", self.seed, none_ok=True)
        self.cuboids = list(self.cuboids)


@dataclass
class GoalStep:
    """Goal ``q`` (8 joint positions, rad) sent from simulated time ``time`` (s) on."""

    time: float = 0.0
    q: list[float] = field(default_factory=list)

    def __post_init__(self):
        number("time", self.time, low=0, numpy=False, what="a finite time")
        try:
            validate_q(self.q, "q", check_limits=True)
        except InputError as exc:
            raise ConfigError(str(exc)) from exc


@dataclass
class ControllerConfig:
    """Gains of the inverse-dynamics controller, the same for every joint (it works in
    acceleration space: ``kp`` 1/s^2, ``kd`` 1/s, ``ki`` 1/s^3)."""

    kp: float = 400.0
    kd: float = 40.0
    ki: float = 0.0
    feedforward_acceleration: bool = True

    def __post_init__(self):
        _positive("kp", self.kp)
        _positive("kd", self.kd)
        number("ki", self.ki, low=0, numpy=False)


@dataclass
class PerceptionConfig:
    """The cameras a scenario's planner sees the scene through (``perception:`` in YAML): the
    planner then plans from their clouds, not from the cuboids (the simulated scene keeps
    them). ``cameras``: the head camera by default (``{name: head}``), external ones with a
    ``translation`` and ``rpy`` (their optical frame in the world: +z forward, +y down), each
    optionally with ``noise: {coefficient, dropout}``; ``settings``:
    :class:`~nicol_drake.perception.PerceptionSettings` (``unknown: occupied | free``, ...)."""

    cameras: list = field(default_factory=lambda: [{"name": "head"}])
    settings: dict = field(default_factory=dict)

    def __post_init__(self):
        self.cameras = list(cameras_from_list(self.cameras, "perception.cameras"))
        if not isinstance(self.settings, PerceptionSettings):
            self.settings = PerceptionSettings.from_dict(self.settings, "perception.settings")


@dataclass
class Scenario:
    """A closed-loop run. Times in seconds (simulated), angles in rad.

    ``goal`` (one goal from t = 0) or ``goals`` (a sequence; the first at time 0, times
    increasing): exactly one. ``planner`` plans on a checker with the ``collision`` settings;
    the timed trajectory is certified by a checker without the padding, so the padding is a
    margin on top of the proof. ``time_step`` is the discrete plant's, ``planner_period`` the
    period of the planner system's check for a new goal, ``sample_period`` that of the recorded
    samples and contact checks, ``goal_tolerance`` the final joint error (Euclidean norm) that
    counts as reaching the goal. Validated when built (:class:`ConfigError` naming the field).
    """

    scene: SceneConfig = field(default_factory=SceneConfig)
    start: list[float] = field(default_factory=lambda: HOME.tolist())
    goal: list[float] = field(default_factory=list)
    goals: list[GoalStep] = field(default_factory=list)
    planner: PlannerSpec = field(default_factory=_default_planner)
    collision: CheckerSettings = field(default_factory=_default_collision)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    timing: TimingSettings = field(default_factory=TimingSettings)
    duration: float = 5.0
    time_step: float = 1e-3
    planner_period: float = 0.01
    sample_period: float = 0.01
    goal_tolerance: float = 0.01
    perception: Optional[PerceptionConfig] = None
    #: Where the scenario was loaded from (not a YAML key; set by :func:`scenario_from_yaml`).
    source: Optional[str] = field(default=None, compare=False, init=False)

    def __post_init__(self):
        self.validate()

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

    def make_scene(self):
        """The :class:`~nicol_drake.scene.Scene` this scenario describes."""

        sc = self.scene
        if sc.file:
            path = Path(sc.file)
            if not path.is_absolute() and self.source:
                path = Path(self.source).parent / path
            return Scene.load(path)
        if sc.seed is not None:
            return sample_scene(np.random.default_rng(sc.seed), is_valid=home_is_free)
        return Scene(tuple(sc.cuboids))

    def make_checker(self, scene=None):
        """The planner's :class:`~nicol_drake.collision.CollisionChecker` (the ``collision`` settings)."""
        return self.collision.make_checker(scene)

    def make_planner(self, checker):
        """The ``planner`` spec built on ``checker`` (:func:`nicol_drake.planning.make_planner`)."""

        return make_planner(self.planner, checker)

    # --- validation ------------------------------------------------------------------------
    def validate(self) -> "Scenario":
        """Raise :class:`ConfigError` naming the first invalid field; return ``self``."""
        where = "scenario"

        def fail(msg):
            raise ConfigError(f"{where}: {msg}")

        def joints(name, q):
            try:
                validate_q(q, name, check_limits=True)
            except InputError as exc:
                fail(str(exc))

        for name, value, cls in (("scene", self.scene, SceneConfig), ("planner", self.planner, PlannerSpec),
                                 ("collision", self.collision, CheckerSettings),
                                 ("controller", self.controller, ControllerConfig),
                                 ("timing", self.timing, TimingSettings)):
            if not isinstance(value, cls):
                fail(f"{name}: expected {cls.__name__}, got {type(value).__name__}")
        if any(not isinstance(g, GoalStep) for g in self.goals):
            fail("goals: expected a list of {time, q}")
        joints("start", self.start)
        if bool(len(self.goal)) == bool(self.goals):
            fail("give exactly one of goal (8 joint positions) and goals (a list of {time, q})")
        if len(self.goal):
            joints("goal", self.goal)
        times = [g.time for g in self.goals]
        for name in ("duration", "time_step", "planner_period", "sample_period", "goal_tolerance"):
            try:
                _positive(name, getattr(self, name))
            except ConfigError as exc:
                fail(str(exc))
        if self.duration > MAX_DURATION:
            fail(f"duration: at most {MAX_DURATION:g} s of simulated time, got {self.duration:.6g}")
        if self.time_step < MIN_TIME_STEP:
            fail(f"time_step: at least {MIN_TIME_STEP:g} s, got {self.time_step:.6g}")
        if times:
            if times[0] != 0:
                fail(f"goals[0].time: the first goal must start at time 0, got {times[0]}")
            if any(b <= a for a, b in zip(times[:-1], times[1:])):
                fail(f"goals: times must increase, got {times}")
            if times[-1] >= self.duration:
                fail(f"goals[{len(times) - 1}].time: {times[-1]} is not before the end of the run "
                     f"(duration {self.duration})")
        if self.time_step > self.planner_period or self.time_step > self.sample_period:
            fail(f"time_step: {self.time_step} must not exceed planner_period ({self.planner_period}) "
                 f"and sample_period ({self.sample_period})")
        return self


# --- loading -----------------------------------------------------------------------------------
#: YAML 1.2 floats without a dot or with an unsigned exponent (``1e6``, ``1.0e6``), which YAML 1.1
#: (PyYAML, ``pydrake.common.yaml``) reads as strings; Drake's C++ YAML reader reads them as numbers.
_YAML12_FLOAT = r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"


def _yaml_load(text: str):
    """The YAML of a scenario, as ``pydrake.common.yaml.yaml_load`` reads it (safe; root keys
    starting with ``_`` dropped, for anchors), except that ``1e6`` and ``1.0e6`` are numbers."""
    import re

    import yaml

    class Loader(yaml.SafeLoader):
        pass

    Loader.add_implicit_resolver("tag:yaml.org,2002:float", re.compile(_YAML12_FLOAT), list("-+0123456789."))
    raw = yaml.load(text, Loader=Loader)
    if isinstance(raw, dict):
        raw = {k: v for k, v in raw.items() if not (isinstance(k, str) and k.startswith("_"))}
    return raw


def scenario_from_yaml(text: str, source: str | None = None) -> Scenario:
    """Parse and validate a scenario from YAML text; ``source`` names it in errors and anchors
    relative scene paths."""
    where = f"scenario {source}" if source else "scenario"
    try:
        raw = _yaml_load(text)
    except RecursionError as exc:
        raise ConfigError(f"{where}: YAML nested too deeply to read") from exc
    except Exception as exc:  # yaml's parser errors
        raise ConfigError(f"{where}: not valid YAML ({exc})") from exc
    if raw is None:
        raw = {}
    if not isinstance(raw, dict):
        raise ConfigError(f"{where}: expected a mapping at the top level, got {type(raw).__name__}")
    try:
        scenario = dataclass_from_dict(Scenario, raw, "scenario")
    except ConfigError as exc:
        if source is None:
            raise
        raise ConfigError(f"{source}: {exc}") from exc
    scenario.source = source
    return scenario


def load_scenario(path) -> Scenario:
    """Load ``path`` (a YAML file; a bare name such as ``closed_loop`` or ``closed_loop.yaml``
    is looked up in the project's ``systems/`` folder too)."""

    path = Path(path)
    if not os.path.lexists(path):  # anything there (a FIFO, a device) is read_text's to refuse
        candidates = [systems_dir() / path.name, systems_dir() / f"{path.name}.yaml"]
        found = next((c for c in candidates if c.is_file()), None)
        if found is None:
            raise FileNotFoundError(f"scenario: no file {path} (nor in {systems_dir()})")
        path = found

    return scenario_from_yaml(read_text(path, "scenario"), source=str(path))


__all__ = ["Scenario", "PerceptionConfig", "SceneConfig", "GoalStep", "ControllerConfig", "load_scenario", "scenario_from_yaml"]
