"""Scene families and their side-grasp queries: tabletop, clutter, shelf, bin.

Every family is made of :class:`~nicol_drake.scene.Cuboid` s, so the collision checker, point
clouds and datasets take its scenes as they are; :class:`~nicol_drake.scene.SceneSamplingConfig`
picks the family (``family``) and holds its sizes.

* ``tabletop``: the paper's 3-4 cuboids (the same scenes as before families existed);
* ``clutter``: 6-8 smaller cuboids on the table;
* ``shelf``: a shelf of 2 cm boards standing on the table, at least two compartments, open
  towards the robot (-x);
* ``bin``: one or two open boxes of thin walls on the table.

A family scene also says where its grasps are: :class:`GraspRegion` s, boxes of hand targets
(the ``r_laser`` point of :mod:`nicol_drake.robot.ik`) inside each compartment and on top of the shelf,
inside each bin and beside it; tabletop and clutter have none and draw targets uniformly in the
side-grasp box (:class:`nicol_drake.robot.ik.SideGraspConfig`), as :class:`~nicol_drake.robot.ik.SideGraspSampler`
always did. Regions are shrunk by the hand's extent (:data:`HAND_LOWER`, :data:`HAND_UPPER`) so
the palm fits where the target is; the IK still rejects solutions in collision.

Queries (:class:`nicol_drake.queries.QuerySampler`): a start and a goal, both collision-free; with probability
``blocked_fraction`` (the family's :data:`FAMILY_BLOCKED_FRACTION` unless given) the goal is
redrawn until the straight line between them is blocked (not certified free by
:meth:`~nicol_drake.collision.CollisionChecker.check_path`), so at least that share of a
family's queries is blocked.

Every family is its own module with a ``draw(rng, config) -> FamilyScene | None``; nothing here
knows the collision checker or the IK: the validity test of a scene is the caller's argument.
"""

from __future__ import annotations

import numpy as np

from ...errors import ConfigError, InputError, SamplingError
from ...validate import number
from ..format import SCENE_FAMILIES, Scene
from ..sampling import SceneSamplingConfig
from . import bins, clutter, shelf, tabletop
from .common import FamilyScene, GraspRegion, GraspTargets

#: The least share of a family's queries whose straight line is blocked. Tabletop leaves it to
#: the caller (the dataset's ``mix``), as before families existed.
FAMILY_BLOCKED_FRACTION = {"tabletop": 0.0, "clutter": 0.5, "shelf": 0.5, "bin": 0.5}
#: The dataset default: every scene a tabletop scene.
DEFAULT_FAMILY_WEIGHTS = {"tabletop": 1.0}

_DRAW = {"tabletop": tabletop.draw, "clutter": clutter.draw, "shelf": shelf.draw, "bin": bins.draw}


def sample_family_scene(rng, config: SceneSamplingConfig | None = None, *, is_valid) -> FamilyScene:
    """Draw a scene of ``config.family`` with its grasp regions; redraw until it is complete and
    ``is_valid(scene) -> bool`` accepts it (e.g. :func:`nicol_drake.collision.home_is_free`), at most
    ``config.max_attempts`` times (then :class:`~nicol_drake.errors.SamplingError`)."""
    config = config or SceneSamplingConfig()
    if not isinstance(config, SceneSamplingConfig):
        raise InputError(f"config: expected a SceneSamplingConfig, got {type(config).__name__}")
    rng = np.random.default_rng(rng)
    if not callable(is_valid):
        raise InputError(f"is_valid: expected a function scene -> bool, got {type(is_valid).__name__}")
    draw = _DRAW[config.family]
    for _ in range(config.max_attempts):
        drawn = draw(rng, config)
        if drawn is not None and is_valid(drawn.scene):
            return drawn
    raise SamplingError(f"sample_scene: no valid {config.family} scene in {config.max_attempts} attempts (the "
                        f"scene settings may ask for the impossible: {config})")


# --- families in datasets --------------------------------------------------------------------
def validate_family_weights(weights, field_name: str = "families") -> dict[str, float]:
    """``weights`` (family name -> weight >= 0, some > 0) as a dict of floats; else ConfigError."""
    if not isinstance(weights, dict) or not weights:
        raise ConfigError(f"{field_name}: expected a non-empty mapping of family -> weight, got {weights!r}")
    out = {}
    for name, w in weights.items():
        if name not in SCENE_FAMILIES:
            raise ConfigError(f"{field_name}: unknown family {name!r}; expected some of {list(SCENE_FAMILIES)}")
        out[name] = number(f"{field_name}.{name}", w, low=0, numpy=False, what="a finite weight")
    if sum(out.values()) <= 0:
        raise ConfigError(f"{field_name}: the weights must not all be 0, got {weights!r}")
    return out


def scene_family(seed: int, scene_index: int, weights: dict[str, float]) -> str:
    """The family of scene ``scene_index`` of a dataset: drawn by ``weights`` from
    ``SeedSequence([seed, scene_index, 13])`` (not the scene's own random stream), so a
    one-family dataset draws nothing and its scenes are those of before families existed."""
    names = [f for f in SCENE_FAMILIES if weights.get(f, 0.0) > 0]
    if len(names) == 1:
        return names[0]
    w = np.cumsum([weights[f] for f in names])
    u = np.random.default_rng(np.random.SeedSequence([seed, scene_index, 13])).random() * w[-1]
    return names[min(int(np.searchsorted(w, u, side="right")), len(names) - 1)]


def family_code(name: str) -> int:
    """A family's code in shard arrays (``scenes/family``): its index in :data:`SCENE_FAMILIES`."""
    return SCENE_FAMILIES.index(name)


def shard_families(arrays: dict) -> list[str]:
    """Each scene's family in a shard's arrays; shards without ``scenes/family`` are tabletop."""
    n = len(arrays["scenes/index"])
    if "scenes/family" not in arrays:
        return ["tabletop"] * n
    return [SCENE_FAMILIES[int(k)] for k in arrays["scenes/family"]]


def sample_scene(rng, config: SceneSamplingConfig | None = None, *, is_valid) -> Scene:
    """Draw a random scene of ``config.family``; redraw until ``is_valid(scene) -> bool`` accepts it.

    The caller says what a valid scene is, e.g. :func:`nicol_drake.collision.home_is_free`
    (NICOL at :data:`nicol_drake.robot.HOME` is collision-free). The same seed gives the same
    scene. See :func:`sample_family_scene` for the grasp regions of a scene.
    """
    return sample_family_scene(rng, config, is_valid=is_valid).scene


__all__ = ["FAMILY_BLOCKED_FRACTION", "DEFAULT_FAMILY_WEIGHTS", "SCENE_FAMILIES", "GraspRegion", "GraspTargets",
           "FamilyScene", "sample_family_scene", "sample_scene", "scene_family", "validate_family_weights",
           "family_code", "shard_families"]
