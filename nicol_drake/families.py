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
(the ``r_laser`` point of :mod:`nicol_drake.ik`) inside each compartment and on top of the shelf,
inside each bin and beside it; tabletop and clutter have none and draw targets uniformly in the
side-grasp box (:class:`nicol_drake.ik.SideGraspConfig`), as :class:`~nicol_drake.ik.SideGraspSampler`
always did. Regions are shrunk by the hand's extent (:data:`HAND_LOWER`, :data:`HAND_UPPER`) so
the palm fits where the target is; the IK still rejects solutions in collision.

Queries (:class:`QuerySampler`): a start and a goal, both collision-free; with probability
``blocked_fraction`` (the family's :data:`FAMILY_BLOCKED_FRACTION` unless given) the goal is
redrawn until the straight line between them is blocked (not certified free by
:meth:`~nicol_drake.collision.CollisionChecker.check_path`), so at least that share of a
family's queries is blocked.

Nothing here imports pydrake at import time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError, InputError, SamplingError
from .robot import TABLE_TOP_Z, WORKSPACE_LOWER, WORKSPACE_UPPER
from .scene import SCENE_FAMILIES, Cuboid, Scene, SceneSamplingConfig, draw_table_cuboids

#: The least share of a family's queries whose straight line is blocked. Tabletop leaves it to
#: the caller (the dataset's ``mix``), as before families existed.
FAMILY_BLOCKED_FRACTION = {"tabletop": 0.0, "clutter": 0.5, "shelf": 0.5, "bin": 0.5}
#: The dataset default: every scene a tabletop scene.
DEFAULT_FAMILY_WEIGHTS = {"tabletop": 1.0}
#: Box around the hand point (``r_laser``) at the side-grasp orientation, world axes (m): the
#: palm with closed fingers (x -0.047..0.057, y -0.020..0.045, z +-0.050) and the forearm's
#: radius (0.043) behind it.
HAND_LOWER = np.array([-0.047, -0.043, -0.050])
HAND_UPPER = np.array([0.057, 0.045, 0.050])
#: How far the forearm is taken into account behind the hand point when a region is turned (m).
FOREARM_BEHIND = 0.12
#: Extra room between the hand's box and a board (m).
REGION_MARGIN = 0.015
#: How far the palm's bottom reaches below a bin's rim in a grasp inside it (m): the side grasp
#: keeps the forearm about level with the hand, so a deeper hand puts the forearm into the bin's
#: front wall (the IK found no solution for 8 cm in 58 of 60 tries, random initial guesses
#: included).
BIN_GRASP_DEPTH = (0.01, 0.05)


def _rz(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class GraspRegion:
    """Hand targets uniform in a box: ``center`` (world, m), ``half_extents`` (its own axes, m),
    turned by ``yaw`` (rad) about z."""

    name: str
    center: tuple[float, float, float]
    half_extents: tuple[float, float, float]
    yaw: float = 0.0

    def sample(self, rng) -> np.ndarray:
        """One target (3,) in the world frame."""
        u = rng.uniform(-1.0, 1.0, 3) * np.asarray(self.half_extents)
        return np.asarray(self.center) + _rz(self.yaw) @ u

    def corners(self) -> np.ndarray:
        """(8, 3) corners in the world frame."""
        signs = np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)], float)
        return np.asarray(self.center) + (signs * np.asarray(self.half_extents)) @ _rz(self.yaw).T


class GraspTargets:
    """``targets(rng) -> p_WH`` (3,): a region drawn by ``weights``, then a point in it."""

    def __init__(self, regions, weights):
        self.regions = tuple(regions)
        w = np.asarray(weights, float)
        self.p = w / w.sum()

    def __call__(self, rng) -> np.ndarray:
        k = int(rng.choice(len(self.regions), p=self.p))
        return self.regions[k].sample(rng)


@dataclass(frozen=True)
class FamilyScene:
    """A sampled scene, its family and where its grasps are (``regions``, drawn by ``weights``;
    empty for tabletop and clutter: the side-grasp box)."""

    scene: Scene
    family: str
    regions: tuple[GraspRegion, ...] = ()
    weights: tuple[float, ...] = ()

    def targets(self) -> GraspTargets | None:
        """The target sampler of the regions, or ``None`` (the side-grasp box)."""
        return GraspTargets(self.regions, self.weights) if self.regions else None


def home_is_free(scene) -> bool:
    """Whether NICOL at :data:`~nicol_drake.robot.HOME` is collision-free in ``scene``: the
    validity test of :func:`sample_family_scene` when its caller passes none."""
    from .collision import home_is_free as check

    return check(scene)


# --- geometry --------------------------------------------------------------------------------
def _hand_box(yaw: float) -> tuple[np.ndarray, np.ndarray]:
    """The hand's extent (lower, upper) in a frame turned by ``yaw``: x from the palm, y and z
    from the palm and the forearm up to :data:`FOREARM_BEHIND` behind the hand point."""
    R = _rz(-yaw)

    def extent(lower_x: float):
        lo, hi = HAND_LOWER.copy(), HAND_UPPER.copy()
        lo[0] = lower_x
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        rotated = corners @ R.T
        return rotated.min(0), rotated.max(0)

    palm_lo, palm_hi = extent(HAND_LOWER[0])
    arm_lo, arm_hi = extent(-FOREARM_BEHIND)
    return np.r_[palm_lo[0], arm_lo[1:]], np.r_[palm_hi[0], arm_hi[1:]]


def _region(name, origin, yaw, lower, upper) -> GraspRegion:
    """A region from local bounds (in the frame at ``origin`` turned by ``yaw``); a bound pair
    that crosses collapses to its midpoint."""
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    mid = (lower + upper) / 2
    half = np.maximum((upper - lower) / 2, 0.0)
    center = np.asarray(origin) + _rz(yaw) @ mid
    return GraspRegion(name, tuple(float(v) for v in center), tuple(float(v) for v in half), float(yaw))


def _place(prefix: str, origin, yaw: float, boards) -> list[Cuboid]:
    """Cuboids from ``(name, size, local centre)`` in the frame at ``origin`` turned by ``yaw``."""
    R = _rz(yaw)
    return [Cuboid(f"{prefix}{name}", tuple(float(v) for v in size),
                   tuple(float(v) for v in np.asarray(origin) + R @ np.asarray(centre)), (0.0, 0.0, float(yaw)))
            for name, size, centre in boards]


def _inside_workspace(cuboids) -> bool:
    """Every corner of every cuboid inside the workspace (x, y) and below its top."""
    lo, hi = WORKSPACE_LOWER, WORKSPACE_UPPER
    for c in cuboids:
        k = c.corners()
        if (k[:, :2] < lo[:2] - 1e-9).any() or (k[:, :2] > hi[:2] + 1e-9).any() or (k[:, 2] > hi[2] + 1e-9).any():
            return False
    return True


def _draw_tabletop(rng, config: SceneSamplingConfig) -> FamilyScene | None:
    cuboids = draw_table_cuboids(rng, (config.min_cuboids, config.max_cuboids), config.size_lower, config.size_upper,
                                 config.min_center_distance, config.x_range, config.y_range,
                                 config.float_probability, config.max_lift)
    return None if cuboids is None else FamilyScene(Scene(cuboids), "tabletop")


def _draw_clutter(rng, config: SceneSamplingConfig) -> FamilyScene | None:
    cuboids = draw_table_cuboids(rng, config.clutter_cuboids, config.clutter_size_lower, config.clutter_size_upper,
                                 config.clutter_min_center_distance, config.clutter_x_range,
                                 config.clutter_y_range)
    return None if cuboids is None else FamilyScene(Scene(cuboids), "clutter")


def _draw_shelf(rng, config: SceneSamplingConfig) -> FamilyScene | None:
    """Boards of a ``rows`` x ``columns`` shelf; its frame: origin at the footprint's centre on
    the table, x away from the robot (the back board at +x, open at -x)."""
    pairs = [(r, c) for r in range(config.shelf_rows[0], config.shelf_rows[1] + 1)
             for c in range(config.shelf_columns[0], config.shelf_columns[1] + 1) if r * c >= 2]
    rows, cols = pairs[int(rng.integers(len(pairs)))]
    t = config.board_thickness
    w = rng.uniform(*config.shelf_cell_width)
    h = rng.uniform(*config.shelf_cell_height)
    depth = rng.uniform(*config.shelf_depth)
    X, Y, Z = depth + t, cols * w + (cols + 1) * t, rows * h + (rows + 1) * t
    x_front = rng.uniform(*config.shelf_front_x)
    y_lo, y_hi = config.shelf_y_range
    y_c = rng.uniform(y_lo + Y / 2, y_hi - Y / 2) if y_hi - y_lo >= Y else None
    yaw = rng.uniform(-config.shelf_max_yaw, config.shelf_max_yaw)
    if y_c is None:
        return None
    origin = np.array([x_front + X / 2, y_c, TABLE_TOP_Z])
    boards = [(f"board{k}", (depth, Y - 2 * t, t), (-t / 2, 0.0, k * (h + t) + t / 2)) for k in range(rows + 1)]
    boards += [("side_left", (depth, t, Z), (-t / 2, -(Y - t) / 2, Z / 2)),
               ("side_right", (depth, t, Z), (-t / 2, (Y - t) / 2, Z / 2)),
               ("back", (t, Y, Z), ((X - t) / 2, 0.0, Z / 2))]
    boards += [(f"divider{r}_{j}", (depth, t, h), (-t / 2, -Y / 2 + j * (w + t) + t / 2, t + r * (h + t) + h / 2))
               for r in range(rows) for j in range(1, cols)]
    cuboids = _place("shelf_", origin, yaw, boards)
    if not _inside_workspace(cuboids):
        return None
    hand_lo, hand_hi = _hand_box(yaw)
    m = REGION_MARGIN
    regions = []
    for r in range(rows):
        for j in range(cols):
            lo = np.array([-X / 2, -Y / 2 + t + j * (w + t), t + r * (h + t)])
            hi = np.array([X / 2 - t, lo[1] + w, lo[2] + h])
            regions.append(_region(f"cell{r}_{j}", origin, yaw, lo - hand_lo + m, hi - hand_hi - m))
    top_lo = np.array([-X / 2 - hand_lo[0], -Y / 2 - hand_lo[1], Z - hand_lo[2] + m])
    top_hi = np.array([X / 2 - hand_hi[0], Y / 2 - hand_hi[1], Z - hand_lo[2] + 0.08])
    top_hi[2] = min(top_hi[2], WORKSPACE_UPPER[2] - TABLE_TOP_Z)
    if top_hi[2] > top_lo[2]:
        regions.append(_region("top", origin, yaw, top_lo, top_hi))
    return FamilyScene(Scene(tuple(cuboids)), "shelf", tuple(regions), tuple(1.0 for _ in regions))


def _aabb_xy(size, centre_xy, yaw) -> tuple[np.ndarray, np.ndarray]:
    c, s = abs(math.cos(yaw)), abs(math.sin(yaw))
    half = np.array([size[0] * c + size[1] * s, size[0] * s + size[1] * c]) / 2
    return np.asarray(centre_xy) - half, np.asarray(centre_xy) + half


def _draw_bins(rng, config: SceneSamplingConfig) -> FamilyScene | None:
    """``bin_count`` open boxes: a floor and four walls each; regions inside and beside each."""
    n = int(rng.integers(config.bin_count[0], config.bin_count[1] + 1))
    t = config.bin_wall_thickness
    placed = []  # (size, origin, yaw, aabb)
    for _ in range(n):
        for _ in range(100):
            size = rng.uniform(config.bin_size_lower, config.bin_size_upper)
            yaw = rng.uniform(-config.bin_max_yaw, config.bin_max_yaw)
            lo, hi = _aabb_xy(size, (0.0, 0.0), yaw)
            x_lo, x_hi = config.bin_x_range[0] - lo[0], config.bin_x_range[1] - hi[0]
            y_lo, y_hi = config.bin_y_range[0] - lo[1], config.bin_y_range[1] - hi[1]
            if x_lo > x_hi or y_lo > y_hi:
                continue
            xy = np.array([rng.uniform(x_lo, x_hi), rng.uniform(y_lo, y_hi)])
            box = (xy + lo, xy + hi)
            if all(np.any(np.maximum(box[0] - other[1], other[0] - box[1]) >= config.bin_min_gap)
                   for *_, other in placed):
                placed.append((size, np.r_[xy, TABLE_TOP_Z], yaw, box))
                break
        else:
            return None
    cuboids, regions, weights = [], [], []
    m = REGION_MARGIN
    for k, (size, origin, yaw, _) in enumerate(placed):
        sx, sy, sz = size
        wall = sz - t
        boards = [("floor", (sx, sy, t), (0.0, 0.0, t / 2)),
                  ("front", (t, sy, wall), (-(sx - t) / 2, 0.0, t + wall / 2)),
                  ("back", (t, sy, wall), ((sx - t) / 2, 0.0, t + wall / 2)),
                  ("left", (sx - 2 * t, t, wall), (0.0, -(sy - t) / 2, t + wall / 2)),
                  ("right", (sx - 2 * t, t, wall), (0.0, (sy - t) / 2, t + wall / 2))]
        cuboids += _place(f"bin{k}_", origin, yaw, boards)
        hand_lo, hand_hi = _hand_box(yaw)
        # inside: the palm between the walls, its bottom BIN_GRASP_DEPTH below the rim
        inner_lo = np.array([-sx / 2 + t, -sy / 2 + t, t])
        inner_hi = np.array([sx / 2 - t, sy / 2 - t, sz])
        lo, hi = inner_lo - hand_lo + m, inner_hi - hand_hi - m
        lo[2] = max(lo[2], sz - hand_lo[2] - BIN_GRASP_DEPTH[1])
        hi[2] = sz - hand_lo[2] - BIN_GRASP_DEPTH[0]
        regions.append(_region(f"bin{k}_inside", origin, yaw, lo, hi))
        weights.append(1.0)
        # beside: a 10 cm strip along each side, the palm a few cm above the table
        gap, strip = 0.03, 0.10
        z = (-hand_lo[2] + m, -hand_lo[2] + 0.15)
        front, back = -sx / 2 - gap - hand_hi[0], sx / 2 + gap - hand_lo[0]  # nearest hand points
        left, right = -sy / 2 - gap - hand_hi[1], sy / 2 + gap - hand_lo[1]
        sides = {"front": ((front - strip, -sy / 2, z[0]), (front, sy / 2, z[1])),
                 "back": ((back, -sy / 2, z[0]), (back + strip, sy / 2, z[1])),
                 "left": ((-sx / 2, left - strip, z[0]), (sx / 2, left, z[1])),
                 "right": ((-sx / 2, right, z[0]), (sx / 2, right + strip, z[1]))}
        beside = []
        for name, (lo, hi) in sides.items():
            region = _region(f"bin{k}_beside_{name}", origin, yaw, lo, hi)
            xy = region.corners()[:, :2]
            if (xy >= WORKSPACE_LOWER[:2]).all() and (xy <= WORKSPACE_UPPER[:2]).all():
                beside.append(region)
        regions += beside
        weights += [1.0 / len(beside) for _ in beside]
    if not _inside_workspace(cuboids):
        return None
    return FamilyScene(Scene(tuple(cuboids)), "bin", tuple(regions), tuple(weights))


_DRAW = {"tabletop": _draw_tabletop, "clutter": _draw_clutter, "shelf": _draw_shelf, "bin": _draw_bins}


def sample_family_scene(rng, config: SceneSamplingConfig | None = None, *, is_valid=None) -> FamilyScene:
    """Draw a scene of ``config.family`` with its grasp regions; redraw until it is complete and
    ``is_valid(scene) -> bool`` accepts it (default :func:`home_is_free`), at most
    ``config.max_attempts`` times (then :class:`~nicol_drake.errors.SamplingError`)."""
    config = config or SceneSamplingConfig()
    if not isinstance(config, SceneSamplingConfig):
        raise InputError(f"config: expected a SceneSamplingConfig, got {type(config).__name__}")
    rng = np.random.default_rng(rng)
    is_valid = home_is_free if is_valid is None else is_valid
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
        if isinstance(w, bool) or not isinstance(w, (int, float)) or not (math.isfinite(w) and w >= 0):
            raise ConfigError(f"{field_name}.{name}: expected a finite weight >= 0, got {w!r}")
        out[name] = float(w)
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


# --- queries ---------------------------------------------------------------------------------
@dataclass
class Query:
    """A start and a goal (8,) and whether the straight line between them is blocked."""

    q_start: np.ndarray
    q_goal: np.ndarray
    blocked: bool
    goal_redraws: int = 0


def straight_line_blocked(checker, q_a, q_b) -> bool:
    """Whether the straight segment is not certified free (the certified test)."""
    return not checker.check_path(np.array([q_a, q_b]))


class QuerySampler:
    """Start and goal side grasps in a family scene (IK: :class:`~nicol_drake.ik.SideGraspSampler`).

    ``set_scene(family_scene)`` puts the scene into ``checker`` and the family's grasp regions
    into the IK; ``sample(rng, n)`` draws queries: see the module docstring.
    """

    def __init__(self, checker, ik_config=None, *, max_goal_redraws: int = 50):
        from .ik import SideGraspSampler

        if isinstance(max_goal_redraws, bool) or not isinstance(max_goal_redraws, int) or max_goal_redraws < 0:
            raise InputError(f"max_goal_redraws: expected an integer >= 0, got {max_goal_redraws!r}")
        self.checker = checker
        self.grasps = SideGraspSampler(checker, ik_config)
        self.max_goal_redraws = max_goal_redraws
        self.family_scene: FamilyScene | None = None
        self._sampler = None

    def set_scene(self, family_scene: FamilyScene) -> None:
        if not isinstance(family_scene, FamilyScene):
            raise InputError(f"family_scene: expected a FamilyScene, got {type(family_scene).__name__}")
        self.checker.set_scene(family_scene.scene)
        self.family_scene = family_scene
        self._sampler = self.grasps.with_targets(family_scene.targets())

    def sample(self, rng, n: int = 1, *, blocked_fraction: float | None = None) -> list[Query]:
        """``n`` queries; at least ``blocked_fraction`` of them blocked (as far as
        ``max_goal_redraws`` goal redraws per query find one)."""
        if self.family_scene is None:
            raise InputError("family_scene: call set_scene before sample")
        share = FAMILY_BLOCKED_FRACTION[self.family_scene.family] if blocked_fraction is None else blocked_fraction
        if isinstance(share, bool) or not isinstance(share, (int, float)) or not 0 <= share <= 1:
            raise InputError(f"blocked_fraction: expected 0..1, got {share!r}")
        rng = np.random.default_rng(rng)
        out = []
        for _ in range(n):
            want_blocked = bool(rng.random() < share)
            start = self._sampler.sample(rng, 1)[0].q
            goal = self._sampler.sample(rng, 1)[0].q
            blocked = straight_line_blocked(self.checker, start, goal)
            redraws = 0
            while want_blocked and not blocked and redraws < self.max_goal_redraws:
                goal = self._sampler.sample(rng, 1)[0].q
                blocked = straight_line_blocked(self.checker, start, goal)
                redraws += 1
            out.append(Query(start, goal, blocked, redraws))
        return out


__all__ = ["FAMILY_BLOCKED_FRACTION", "DEFAULT_FAMILY_WEIGHTS", "SCENE_FAMILIES", "GraspRegion", "GraspTargets",
           "FamilyScene", "Query", "QuerySampler", "sample_family_scene", "home_is_free", "scene_family",
           "validate_family_weights", "family_code", "shard_families", "straight_line_blocked"]
