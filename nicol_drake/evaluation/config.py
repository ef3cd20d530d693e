"""What the evaluation runs: :class:`EvalConfig`, and the variants and shoot-out planners it
compares by default (:data:`VARIANTS`, :func:`shootout_specs`)."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Optional

from ..collision import CheckerSettings
from ..configs import dataclass_from_dict
from ..errors import ConfigError
from ..perception import HEAD_CAMERA, cameras_from_list
from ..planning.diffusion import DiffusionSettings
from ..planning.numeric import PlannerSettings
from ..planning.registry import DEFAULT_CHECKPOINT, PlannerSpec
from ..validate import integer, number, seed

#: The paper's Table 2 variants, named as their checkpoints (shipped or trained by
#: ``experiments/train_all.sh``): variant name -> checkpoint.
VARIANTS = {name: name for name in ("fixed_step", "keypoints_pc", "keypoints", "keypoints_pc_refined",
                                    "keypoints_refined")}
#: The paper's name of each variant (its Table 2), shown beside ours in the report.
PAPER_NAMES = {"fixed_step": "fixed-step", "keypoints_pc": "keypoints", "keypoints": "ablation",
               "keypoints_pc_refined": "keypoints-refined", "keypoints_refined": "ablation-refined"}
#: The shoot-out's rows, run by default: every label of :func:`shootout_specs`: the paper's loop
#: (``diffusion-*``), the default planners (``diffusion``, ``hybrid``) and the numeric ones.
SHOOTOUT = ("diffusion-ddpm", "diffusion-ddim", "diffusion-ddim-repair", "diffusion", "hybrid", "hybrid-no-direct",
            "rrtconnect", "prmstar", "aorrtc")
#: Gradient steps of the ``*-repair`` rows (see :mod:`nicol_drake.planning.repair`).
REPAIR_STEPS = 20


#: What the planners may be given instead of the true cuboids (``EvalConfig.perceive``).
PERCEIVE = (None, "head", "cameras")


@dataclass(frozen=True)
class EvalConfig:
    """What the evaluation runs.

    Attributes:
        max_queries: random test queries (every hard test plan is added for the hard column).
        shootout_queries: the first this many of them are planned by every shoot-out planner.
        diffusion: the diffusion settings of every variant and learned shoot-out row (the DDPM
            row takes the schedule's steps, the repair row adds ``REPAIR_STEPS``); by default
            without a student (``student=None``), so a variant is its checkpoint alone, and with
            ``selection="shortest"``: every candidate certified, for the in-batch success rate; at
            the paper's batch of 32 at once, without the retreat, without repair and in one
            attempt (the paper's loop).
        numeric: the numeric planners' settings (the shoot-out's; the ``planner`` field is set
            per row). The hybrid rows' backup takes ``PlannerSpec.backup_time_budget`` (5 s), the
            hybrid's default.
            OMPL is seeded (``seed=0``), so the numeric rows repeat run to run (unseeded,
            RRTConnect's median on the family split's blocked queries moved between 0.054 and
            0.085 s); ``--shootout-spec`` rows take their own ``numeric`` settings.
        collision: the planners' checker (its padding, clearance floor and tier); the re-check
            is Drake's alone on the true geometry whatever this says.
        recheck_step: the step (rad) of Drake's independent re-check of every success (in the
            query's true scene).
        seed: the seed of the query sample.
        perceive: ``None`` (plan on the true cuboids), ``"head"``: every planner plans from what
            the head camera sees of the scene with the arm at the query's start
            (:func:`~nicol_drake.systems.camera.perceive_scene`), or ``"cameras"``: from what the
            ``cameras`` see, fused; the re-check has the truth.
        unknown: with ``perceive``, ``"occupied"`` or ``"free"`` (the unseen space).
        cameras: with ``perceive="cameras"``: the cameras, as in a scenario's
            ``perception.cameras`` (``{name: head}`` for the head camera, external ones with a
            ``translation`` and ``rpy`` of their optical frame, optionally ``noise``).
        look: with ``perceive``: fuse a frame the cameras took earlier with the arm at
            :data:`~nicol_drake.robot.LOOK` (out of the head camera's view) with the frame at the
            query's start, so what the arm hides at its start is known.
    """

    max_queries: int = 300
    shootout_queries: int = 100
    # the variants are the checkpoints as they are: no student unless one is asked for
    diffusion: DiffusionSettings = field(default_factory=lambda: DiffusionSettings(
        batch_size=32, student=None, selection="shortest", retreat=0.0, repair_steps=0, attempts=1))
    numeric: PlannerSettings = field(default_factory=lambda: PlannerSettings(seed=0))
    collision: CheckerSettings = field(default_factory=CheckerSettings)
    recheck_step: float = 0.0005
    seed: int = 0
    perceive: Optional[str] = None
    unknown: str = "occupied"
    cameras: list = field(default_factory=lambda: [{"name": "head"}])
    look: bool = False

    def __post_init__(self):
        for name in ("max_queries", "shootout_queries"):
            integer(name, getattr(self, name), low=0, numpy=False)
        seed("seed", self.seed)
        number("recheck_step", self.recheck_step, low=0, high=1, low_open=True, high_open=True, numpy=False,
               unit="rad")
        if self.perceive not in PERCEIVE:
            raise ConfigError(f"perceive: expected one of {list(PERCEIVE)}, got {self.perceive!r}")
        if self.unknown not in ("occupied", "free"):
            raise ConfigError(f"unknown: expected 'occupied' or 'free', got {self.unknown!r}")
        if not isinstance(self.look, bool):
            raise ConfigError(f"look: expected true or false, got {self.look!r}")
        if self.look and self.perceive is None:
            raise ConfigError("look: needs perceive ('head' or 'cameras')")
        self.depth_cameras()  # validated now: a bad camera is named before any work
        if self.diffusion.sampler != "ddim":
            raise ConfigError("diffusion.sampler: the variants run DDIM (the shoot-out adds its own DDPM row)")

    def depth_cameras(self) -> tuple:
        """The :class:`~nicol_drake.perception.DepthCamera` s planned from: the head camera with
        ``perceive="head"``, ``cameras`` with ``"cameras"``, none without ``perceive``."""
        if self.perceive is None:
            return ()
        if self.perceive == "head":
            return (HEAD_CAMERA,)
        return cameras_from_list(self.cameras, "cameras")

    @classmethod
    def from_dict(cls, d: dict) -> "EvalConfig":
        return dataclass_from_dict(cls, d, "evaluation config")


def shootout_specs(config: EvalConfig, checkpoint: str | None = None) -> dict:
    """The shoot-out's planners, by row label: :class:`~nicol_drake.planning.PlannerSpec` each.

    The ``diffusion-*`` rows are the paper's loop with ``config.diffusion``; ``diffusion`` and the
    ``hybrid`` rows are the planners as ``make_planner`` builds them by default (their own
    settings, the checkpoint's shipped student), with ``config.numeric`` for the hybrid's backup.
    ``checkpoint``: of every learned row (default :data:`~nicol_drake.planning.DEFAULT_CHECKPOINT`)."""
    checkpoint = checkpoint or DEFAULT_CHECKPOINT

    ddim = config.diffusion
    numeric = config.numeric
    specs = {
        "diffusion-ddpm": PlannerSpec("diffusion", checkpoint,
                                      diffusion=replace(ddim, sampler="ddpm", steps=DiffusionSettings.steps)),
        "diffusion-ddim": PlannerSpec("diffusion", checkpoint, diffusion=ddim),
        "diffusion-ddim-repair": PlannerSpec("diffusion", checkpoint, diffusion=replace(ddim, repair_steps=REPAIR_STEPS)),
        "diffusion": PlannerSpec("diffusion", checkpoint),
        "hybrid": PlannerSpec("hybrid", checkpoint, numeric=numeric),
        "hybrid-no-direct": PlannerSpec("hybrid", checkpoint, numeric=numeric, direct_first=False),
        "rrtconnect": PlannerSpec("rrtconnect", numeric=numeric),
        "prmstar": PlannerSpec("prmstar", numeric=numeric),
        "aorrtc": PlannerSpec("aorrtc", numeric=numeric),
    }
    return specs
