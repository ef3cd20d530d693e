"""The planner registry: a typed :class:`PlannerSpec` says which planner, with which checkpoint
and settings; :func:`make_planner` builds it on a checker. The CLI, scenarios, the evaluation's
shoot-out, the demo and :class:`~nicol_drake.systems.planner_system.PlannerSystem` all build
their planners here.

Adding a planner is one module with a class that keeps the contract of
:class:`~nicol_drake.planning.result.Planner` and one line here (or a call of
:func:`register_planner` from your own code)::

    def _build_straight(spec, checker):
        from .straight import StraightLinePlanner
        return StraightLinePlanner(checker)

    register_planner("straight", _build_straight)
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields, replace
from typing import Callable

from ..configs import dataclass_from_dict
from ..errors import ConfigError
from ..learning.students import shipped_student
from ..validate import boolean, integer, number
from .diffusion import ALONE, HYBRID, DiffusionPlanner, DiffusionSettings
from .hybrid import HybridPlanner
from .near_contact import NearContactPlanner
from .numeric import PLANNERS as NUMERIC_PLANNERS
from .numeric import MAX_TIME_BUDGET, NumericPlanner, PlannerSettings

#: The checkpoint a learned planner uses when its spec names none (shipped with the package): the
#: model conditioned on the query's straight line (docs/decisions.md, the network).
DEFAULT_CHECKPOINT = "keypoints_line"



@dataclass(frozen=True)
class PlannerSpec:
    """Which planner to build, and how.

    Attributes:
        name: a registered planner (:func:`planner_names`): ``hybrid`` (the straight line when
            free, else diffusion, else the numeric backup), ``diffusion`` (the network alone), or
            a numeric planner (``rrtconnect``, ``prmstar``, ``bitstar``, ``aorrtc``,
            ``informedrrtstar``), or ``native_rrtconnect`` (compiled, :mod:`~nicol_drake.planning.native`;
            it takes ``numeric.time_budget`` and ``numeric.seed``).
        checkpoint: the learned planners' checkpoint: a shipped name or a directory
            (default :data:`DEFAULT_CHECKPOINT`).
        numeric: the numeric planner's settings: of the planner itself for a numeric name (its
            ``planner`` field is then set to ``name``), of the backup for ``hybrid``.
        diffusion: the diffusion planner's settings (``diffusion`` and ``hybrid``): by default the
            planner's own (:data:`~nicol_drake.planning.diffusion.HYBRID` for ``hybrid``,
            :data:`~nicol_drake.planning.diffusion.ALONE` otherwise); a mapping overrides the
            fields it names of those; a :class:`DiffusionSettings` is taken as it is.
        smooth: ``hybrid``: shortcut the returned plan (every shortcut certified).
        smooth_rounds: ``hybrid``: rounds of batched shortcuts between points inside segments
            after the vertex reduction (:func:`~nicol_drake.planning.smoothing.partial_shortcuts`;
            0 by default: the corner cuts below make shorter plans in less time).
        corner_rounds: ``hybrid``: rounds of certified corner cuts after them
            (:func:`~nicol_drake.planning.smoothing.corner_cuts`; 4 by default: shorter plans than
            shortcuts inside segments in about their time, docs/decisions.md).
        direct_first: ``hybrid``: return the straight line at once when it is certified free.
        backup_time_budget: ``hybrid``: the numeric backup's time budget (s), for the queries the
            network did not solve (``None``: ``numeric.time_budget``). RRTConnect stops at its
            first plan, so a longer budget costs time only on the hardest queries (docs/decisions.md).
        near_contact: plan ends closer than the checker's clearance floor (but collision-free)
            with a local floor on a short departure / approach segment
            (:mod:`~nicol_drake.planning.near_contact`); ``False``: such ends get the planner's own
            answer (no certified motion leaves them: ``no_plan_found``).
    """

    name: str = "hybrid"
    checkpoint: str | None = None
    numeric: PlannerSettings = field(default_factory=PlannerSettings)
    diffusion: DiffusionSettings | dict | None = None
    smooth: bool = True
    smooth_rounds: int = 0
    corner_rounds: int = 4
    direct_first: bool = True
    backup_time_budget: float | None = 5.0
    near_contact: bool = True

    def __post_init__(self):
        if not isinstance(self.name, str) or self.name.lower() not in _BUILDERS:
            raise ConfigError(f"name: unknown planner {self.name!r}; expected one of {planner_names()}")
        object.__setattr__(self, "name", self.name.lower())
        if self.checkpoint is not None and (not isinstance(self.checkpoint, str) or not self.checkpoint):
            raise ConfigError(f"checkpoint: expected a checkpoint name or directory, got {self.checkpoint!r}")
        if self.checkpoint is not None and not _BUILDERS[self.name][1]:
            learned = [n for n, (_, is_learned) in _BUILDERS.items() if is_learned]
            raise ConfigError(f"checkpoint: {self.checkpoint!r} given with the planner {self.name!r}, which plans "
                              f"without one (only {', '.join(learned)} take a checkpoint)")
        own = HYBRID if self.name == "hybrid" else ALONE
        if self.diffusion is None:
            object.__setattr__(self, "diffusion", own)
        elif isinstance(self.diffusion, dict):
            merged = {**asdict(own), **self.diffusion}
            object.__setattr__(self, "diffusion", dataclass_from_dict(DiffusionSettings, merged, "diffusion"))
        for name, cls in (("numeric", PlannerSettings), ("diffusion", DiffusionSettings)):
            if not isinstance(getattr(self, name), cls):
                raise ConfigError(f"{name}: expected {cls.__name__}, got {type(getattr(self, name)).__name__}")
        for name in ("smooth", "direct_first", "near_contact"):
            boolean(name, getattr(self, name), numpy=False)
        for name in ("smooth_rounds", "corner_rounds"):
            integer(name, getattr(self, name), low=0, numpy=False)
        number("backup_time_budget", self.backup_time_budget, low=0, low_open=True, high=MAX_TIME_BUDGET, none_ok=True,
               numpy=False, unit="(s)")
        if self.name in NUMERIC_PLANNERS and self.numeric.planner != self.name:
            object.__setattr__(self, "numeric", replace(self.numeric, planner=self.name))

    @property
    def learned(self) -> bool:
        """Whether the planner needs a checkpoint."""
        return _BUILDERS[self.name][1]

    @classmethod
    def from_dict(cls, d, what: str = "planner") -> "PlannerSpec":
        """A spec from a mapping (JSON, YAML, CLI): ``{"name": "hybrid", "diffusion": {"steps": 4}}``;
        unknown keys and wrong types raise :class:`ConfigError` naming the dotted key."""

        return dataclass_from_dict(cls, d, what)

    def to_dict(self) -> dict:
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        out["numeric"] = self.numeric.to_dict()
        out["diffusion"] = self.diffusion.to_dict()
        return out


Builder = Callable[[PlannerSpec, object], object]
#: name -> (builder(spec, checker) -> planner, needs a checkpoint)
_BUILDERS: dict[str, tuple[Builder, bool]] = {}


def register_planner(name: str, builder: Builder, *, learned: bool = False) -> None:
    """Make ``name`` buildable by :func:`make_planner`: ``builder(spec, checker)`` returns a
    planner bound to ``checker``; ``learned`` planners get a checkpoint (the spec's or the
    default)."""
    if not isinstance(name, str) or not name or name != name.lower():
        raise ConfigError(f"name: expected a lower-case planner name, got {name!r}")
    _BUILDERS[name] = (builder, bool(learned))


def planner_names() -> list[str]:
    """The registered planner names."""
    return list(_BUILDERS)


def make_planner(spec: PlannerSpec | str, checker):
    """The planner ``spec`` names, bound to ``checker`` (a
    :class:`~nicol_drake.collision.CollisionChecker`); a bare name means its default spec."""
    if isinstance(spec, str):
        spec = PlannerSpec(name=spec)
    if not isinstance(spec, PlannerSpec):
        raise ConfigError(f"spec: expected a PlannerSpec or a planner name, got {type(spec).__name__}")
    if checker is None or not callable(getattr(checker, "check_path", None)):
        raise ConfigError("checker: expected a CollisionChecker")
    builder, _ = _BUILDERS[spec.name]
    planner = builder(spec, checker)
    return NearContactPlanner(planner) if spec.near_contact else planner


# --- the project's planners ------------------------------------------------------------------
def _numeric(spec: PlannerSpec, checker):
    return NumericPlanner(checker, spec.numeric)


def resolve_student(checkpoint: str, settings):
    """``settings`` with ``student="auto"`` resolved: the shipped student that names ``checkpoint``'s
    weights as its teacher (:func:`~nicol_drake.learning.students.shipped_student`), else no
    student."""
    if settings.student != "auto":
        return settings
    from ..learning.checkpoint import resolve_checkpoint

    student = shipped_student(resolve_checkpoint(checkpoint))
    return replace(settings, student=None if student is None else student.name)


def _diffusion(spec: PlannerSpec, checker):
    from ..learning.checkpoint import load_checkpoint

    checkpoint = spec.checkpoint or DEFAULT_CHECKPOINT
    settings = resolve_student(checkpoint, spec.diffusion)
    return DiffusionPlanner(load_checkpoint(checkpoint), checker, settings)


def _hybrid(spec: PlannerSpec, checker):
    backup = spec.numeric if spec.backup_time_budget is None else replace(spec.numeric,
                                                                         time_budget=spec.backup_time_budget)
    return HybridPlanner(_diffusion(spec, checker), NumericPlanner(checker, backup),
                         smooth=spec.smooth, direct_first=spec.direct_first, smooth_rounds=spec.smooth_rounds,
                         corner_rounds=spec.corner_rounds)


def _native(spec: PlannerSpec, checker):
    from .native import NativeRRTConnect, NativeSettings  # numba: compiled on first use, cached

    return NativeRRTConnect(checker, NativeSettings(time_budget=spec.numeric.time_budget,
                                                    seed=0 if spec.numeric.seed is None else spec.numeric.seed))


register_planner("hybrid", _hybrid, learned=True)
register_planner("diffusion", _diffusion, learned=True)
for _name in NUMERIC_PLANNERS:
    register_planner(_name, _numeric)
register_planner("native_rrtconnect", _native)

__all__ = ["PlannerSpec", "make_planner", "register_planner", "planner_names", "resolve_student", "DEFAULT_CHECKPOINT"]
