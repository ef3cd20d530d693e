"""What decides a dataset's content: :class:`DatasetConfig` (recorded in its manifest), the
query mixes, the splits and each scene's split."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from ..collision import DEFAULT_FLOOR
from ..configs import dataclass_from_dict
from ..errors import ConfigError, InputError
from ..planning.numeric import PlannerSettings
from ..planning.registry import PlannerSpec, resolve_student
from ..robot.ik import SideGraspConfig
from ..scene import SceneSamplingConfig
from ..scene.families import validate_family_weights
from ..validate import integer, number
from ..validate import seed as validate_seed
from . import representations as rep

DATASET_FORMAT_VERSION = 1
MIXES = {"paper": 0.0, "mixed": 0.5, "blocked": 1.0}
SPLITS = ("train", "val", "test")
#: Scene arrays are padded to at least this many cuboids (more where a shard's scenes have more).
MAX_CUBOIDS = 4
#: ``DatasetConfig.label_clearance``: a query's raised floor is at most this share of the
#: clearance of its nearer end (so a grasp close to a wall is still planned at a raised floor).
LABEL_END_SHARE = 0.8
#: The most scenes of a dataset (``DatasetConfig.scenes``; far more than a real run generates).
MAX_SCENES = 10_000_000
#: The default family weights: tabletop scenes only, stored as before families existed.
DEFAULT_FAMILIES = {"tabletop": 1.0}


#: Flat keys of older manifests and the PlannerSettings field each one is.
_LEGACY_NUMERIC = {"planner": "planner", "time_budget": "time_budget", "simplify": "simplify",
                   "simplify_time": "simplify_time"}


def _default_numeric() -> PlannerSettings:
    # generous limits, so that a loaded machine does not change what is planned; simplification
    # normally stops when it converges (5 s is a safety net)
    return PlannerSettings(time_budget=5.0, simplify_time=5.0)


@dataclass(frozen=True)
class DatasetConfig:
    """Everything that decides a dataset's content (recorded in its manifest)."""

    scenes: int = 100
    plans_per_scene: int = 10
    seed: int = 0
    scenes_per_shard: int = 10
    mix: str = "mixed"
    blocked_fraction: float | None = None  # overrides the mix's value when given
    max_goal_redraws: int = 50
    max_query_attempts: int = 5  # per plan: new queries after planner failures
    test_fraction: float = 0.1
    val_fraction: float = 0.05
    # the numeric planner of the plans (its seed is drawn per plan, the straight line tried first)
    numeric: PlannerSettings = field(default_factory=_default_numeric)
    restarts: int = 3  # best (shortest) of this many seeded plans for a non-direct query
    dense_step: float = 0.05  # step of the stored dense path
    clearance_floor: float = DEFAULT_FLOOR  # every stored plan (and the straight line) is certified at this clearance (m)
    keypoint_threshold: float = rep.KEYPOINT_THRESHOLD
    fixed_step: float = rep.FIXED_STEP
    scene: SceneSamplingConfig = field(default_factory=SceneSamplingConfig)
    ik: SideGraspConfig = field(default_factory=SideGraspConfig)
    # scene families (nicol_drake.scene.families): weights; each scene's family is drawn from the seed
    # and the scene index. The default is left out of to_dict, so one-family datasets (and their
    # manifests) are those of before families existed.
    families: dict = field(default_factory=lambda: dict(DEFAULT_FAMILIES))
    # a learned planner that labels the blocked queries instead of the numeric planner's
    # restarts: a PlannerSpec mapping ({"name": "hybrid"}), its checkpoint named (LABEL_CHECKPOINT
    # is written in where it names none), its numeric backup seeded with the plan's first seed.
    # None (the default, left out of to_dict): the numeric planner.
    label_planner: dict | None = None
    # the SHA-256 of the label planner's weights (its checkpoint and student by name), read from
    # their checkpoints when the config is made; a worker whose checkpoints differ refuses to plan
    label_weights: dict | None = None
    # with a label_planner: the clearance (m) its labels keep where they can. A blocked query is
    # first planned at min(label_clearance, LABEL_END_SHARE x the nearer end's clearance) when
    # that is above clearance_floor, then (nothing found) at clearance_floor. None (the default,
    # left out of to_dict): clearance_floor only.
    label_clearance: float | None = None

    def __post_init__(self):
        object.__setattr__(self, "families", validate_family_weights(self.families, "families"))
        if self.label_planner is not None:
            object.__setattr__(self, "label_planner", _label_spec(self.label_planner))
            if self.label_weights is None:
                object.__setattr__(self, "label_weights", label_weights(self.label_planner))
            w = self.label_weights
            if not (isinstance(w, dict) and w and all(isinstance(k, str) and isinstance(v, str) and len(v) == 64
                                                      and all(c in "0123456789abcdef" for c in v) for k, v in w.items())):
                raise ConfigError(f"label_weights: expected {{checkpoint name: SHA-256 (64 hex digits)}}, got {w!r}")
        elif self.label_weights is not None:
            raise ConfigError(f"label_weights: given without a label_planner ({self.label_weights!r})")
        for name, cls in (("numeric", PlannerSettings), ("scene", SceneSamplingConfig), ("ik", SideGraspConfig)):
            if not isinstance(getattr(self, name), cls):
                raise ConfigError(f"{name}: expected {cls.__name__}, got {type(getattr(self, name)).__name__}")
        if self.scene.family != "tabletop":
            raise ConfigError(f"scene.family: the dataset draws each scene's family from its 'families' "
                              f"weights; give families={{{self.scene.family!r}: 1.0}} instead")
        for name in ("plans_per_scene", "scenes_per_shard", "restarts", "max_goal_redraws",
                     "max_query_attempts"):
            integer(name, getattr(self, name), low=1, numpy=False)
        integer("scenes", self.scenes, low=1, high=MAX_SCENES, numpy=False)
        validate_seed("seed", self.seed)
        if self.mix not in MIXES:
            raise ConfigError(f"mix: expected one of {sorted(MIXES)}, got {self.mix!r}")
        bf = self.blocked_fraction
        if bf is not None and not 0.0 <= bf <= 1.0:
            raise ConfigError(f"blocked_fraction: expected 0..1, got {bf!r}")
        if not (0 <= self.test_fraction < 1 and 0 <= self.val_fraction < 1
                and self.test_fraction + self.val_fraction < 1):
            raise ConfigError(f"test_fraction/val_fraction: need 0 <= test, val and test + val < 1, got "
                              f"{self.test_fraction}, {self.val_fraction}")
        cf = self.clearance_floor
        number("clearance_floor", cf, low=0, low_open=True, numpy=False, unit="(m)")
        for name in ("dense_step", "keypoint_threshold", "fixed_step"):
            number(name, getattr(self, name), low=0, low_open=True, numpy=False, unit="(rad)")
        lc = self.label_clearance
        if lc is not None:
            expected = f"a finite number > clearance_floor ({cf})"
            if not number("label_clearance", lc, numpy=False, what=expected, unit="(m)") > cf:
                raise ConfigError(f"label_clearance: expected {expected} (m), got {lc!r}")
            if self.label_planner is None:
                raise ConfigError(f"label_clearance: given without a label_planner ({lc!r})")

    @property
    def effective_blocked_fraction(self) -> float:
        return MIXES[self.mix] if self.blocked_fraction is None else float(self.blocked_fraction)

    @property
    def num_shards(self) -> int:
        return math.ceil(self.scenes / self.scenes_per_shard)

    def to_dict(self) -> dict:
        d = asdict(self)
        if d["families"] == DEFAULT_FAMILIES:
            del d["families"]  # the default: manifests stay as before families existed
        if d["label_planner"] is None:
            del d["label_planner"], d["label_weights"]  # the numeric planner: manifests stay as before
        if d["label_clearance"] is None:
            del d["label_clearance"]
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "DatasetConfig":
        """A config from a mapping (a manifest's ``config``, ``--config``); the flat keys of
        manifests written before the settings were nested (``planner``, ``time_budget``,
        ``simplify``, ``simplify_time``, ``scene_config``, ``ik_config``) are read too."""

        if isinstance(d, dict) and set(d) & (set(_LEGACY_NUMERIC) | {"scene_config", "ik_config"}):
            d = dict(d)
            numeric = {_LEGACY_NUMERIC[k]: d.pop(k) for k in list(d) if k in _LEGACY_NUMERIC}
            if numeric:
                d["numeric"] = {**_default_numeric().to_dict(), **dict(d.get("numeric") or {}), **numeric}
            for old, new in (("scene_config", "scene"), ("ik_config", "ik")):
                if old in d:
                    d[new] = d.pop(old)
        return dataclass_from_dict(cls, d, "dataset config")


#: The label planner's checkpoint when its spec names none: the one the hybrid-labelled datasets
#: were made with (README, Data), so that their commands make them again; the planners' default
#: (``DEFAULT_CHECKPOINT``) has since moved on to ``keypoints_line``.
LABEL_CHECKPOINT = "keypoints_families"


def _label_spec(spec) -> dict:
    """``DatasetConfig.label_planner`` validated: a learned planner's spec as a mapping, with its
    checkpoint named."""

    if not isinstance(spec, dict):
        raise ConfigError(f"label_planner: expected a planner spec mapping such as {{'name': 'hybrid'}}, got {spec!r}")
    parsed = PlannerSpec.from_dict(spec, "label_planner")
    if not parsed.learned:
        raise ConfigError(f"label_planner: expected a learned planner (hybrid or diffusion), got {parsed.name!r}; "
                          f"numeric plans are the default (leave label_planner out, set 'numeric')")
    return {**spec, "checkpoint": parsed.checkpoint or LABEL_CHECKPOINT}


def label_weights(spec: dict) -> dict:
    """{checkpoint name: SHA-256 of its ``model.safetensors``} for a label planner's checkpoint
    and its student (from their ``config.json``, which loading verifies against the files)."""
    import json

    from ..learning.checkpoint import resolve_checkpoint

    parsed = PlannerSpec.from_dict(spec, "label_planner")
    names = [parsed.checkpoint, resolve_student(parsed.checkpoint, parsed.diffusion).student]
    out = {}
    for name in names:
        if name in (None, "auto"):
            continue
        try:
            files = json.loads((resolve_checkpoint(name) / "config.json").read_text())["files"]
            out[str(name)] = str(files["model.safetensors"])
        except (OSError, KeyError, TypeError, ValueError, InputError) as e:
            raise ConfigError(f"label_planner: checkpoint {name!r} has no readable weights hash ({e})") from None
    return out


def scene_split(seed: int, scene_index: int, config: DatasetConfig) -> str:
    u = np.random.default_rng(np.random.SeedSequence([seed, scene_index, 7])).random()
    if u < config.test_fraction:
        return "test"
    if u < config.test_fraction + config.val_fraction:
        return "val"
    return "train"
