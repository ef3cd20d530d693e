"""Scenes of cuboids: the JSON format, random sampling (the scene families of
:mod:`nicol_drake.families`: tabletop, clutter, shelf, bin) and point clouds.

JSON format (version 1)::

    {"version": 1,
     "cuboids": [{"name": "box0", "size": [sx, sy, sz], "translation": [x, y, z], "rpy": [r, p, y]}]}

``size`` holds full edge lengths (m, > 0), ``translation`` the centre in the world frame (m),
``rpy`` roll-pitch-yaw (rad, extrinsic x-y-z as in URDF/Drake). Unknown keys are errors.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError, FormatError, InputError
from .robot import TABLE_TOP_Z, WORKSPACE_LOWER, WORKSPACE_UPPER

SCENE_FORMAT_VERSION = 1
#: The kinds of random scene :func:`sample_scene` draws (``SceneSamplingConfig.family``).
SCENE_FAMILIES = ("tabletop", "clutter", "shelf", "bin")
_CUBOID_KEYS = {"name", "size", "translation", "rpy"}
_SCENE_KEYS = {"version", "cuboids"}


def _vector3(value, field_name: str) -> tuple[float, float, float]:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{field_name}: expected 3 numbers, got {value!r}") from exc
    if arr.shape != (3,):
        raise InputError(f"{field_name}: expected 3 numbers, got {value!r}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{field_name}: NaN or inf in {value!r}")
    return tuple(float(v) for v in arr)


def rpy_to_matrix(rpy) -> np.ndarray:
    r, p, y = rpy
    Rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    Ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    Rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


@dataclass(frozen=True)
class Cuboid:
    """A box obstacle: full edge lengths ``size`` (m), centre ``translation`` and ``rpy`` in world."""

    name: str
    size: tuple[float, float, float]
    translation: tuple[float, float, float]
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise InputError(f"cuboid.name: expected a non-empty string, got {self.name!r}")
        object.__setattr__(self, "size", _vector3(self.size, f"cuboid {self.name!r}.size"))
        object.__setattr__(self, "translation", _vector3(self.translation, f"cuboid {self.name!r}.translation"))
        object.__setattr__(self, "rpy", _vector3(self.rpy, f"cuboid {self.name!r}.rpy"))
        if min(self.size) <= 0:
            raise InputError(f"cuboid {self.name!r}.size: edge lengths must be > 0, got {list(self.size)}")

    def rotation(self) -> np.ndarray:
        return rpy_to_matrix(self.rpy)

    def pose(self):
        """``X_WB`` as a pydrake ``RigidTransform``."""
        from pydrake.math import RigidTransform, RollPitchYaw

        return RigidTransform(RollPitchYaw(*self.rpy), np.array(self.translation))

    def corners(self) -> np.ndarray:
        """(8, 3) corner points in the world frame."""
        half = np.array(self.size) / 2
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        return (signs * half) @ self.rotation().T + np.array(self.translation)

    def to_dict(self) -> dict:
        return {"name": self.name, "size": list(self.size), "translation": list(self.translation),
                "rpy": list(self.rpy)}

    @classmethod
    def from_dict(cls, d, index: int = 0) -> "Cuboid":
        where = f"cuboids[{index}]"
        if not isinstance(d, dict):
            raise InputError(f"{where}: expected an object, got {type(d).__name__}")
        unknown = set(d) - _CUBOID_KEYS
        if unknown:
            raise ConfigError(f"{where}: unknown key(s) {sorted(unknown)}; allowed {sorted(_CUBOID_KEYS)}")
        missing = {"name", "size", "translation"} - set(d)
        if missing:
            raise InputError(f"{where}: missing key(s) {sorted(missing)}")
        return cls(name=d["name"], size=d["size"], translation=d["translation"], rpy=d.get("rpy", (0, 0, 0)))


@dataclass(frozen=True)
class Scene:
    """A set of cuboids in NICOL's world frame."""

    cuboids: tuple[Cuboid, ...] = ()

    def __post_init__(self):
        object.__setattr__(self, "cuboids", tuple(self.cuboids))
        names = [c.name for c in self.cuboids]
        if len(set(names)) != len(names):
            raise InputError(f"cuboids: names must be unique, got {names}")

    # --- serialisation -------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {"version": SCENE_FORMAT_VERSION, "cuboids": [c.to_dict() for c in self.cuboids]}

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=1)

    @classmethod
    def from_dict(cls, d) -> "Scene":
        if not isinstance(d, dict):
            raise InputError(f"scene: expected an object, got {type(d).__name__}")
        unknown = set(d) - _SCENE_KEYS
        if unknown:
            raise ConfigError(f"scene: unknown key(s) {sorted(unknown)}; allowed {sorted(_SCENE_KEYS)}")
        if d.get("version") != SCENE_FORMAT_VERSION:
            raise FormatError(f"scene.version: expected {SCENE_FORMAT_VERSION}, got {d.get('version')!r}")
        cuboids = d.get("cuboids")
        if not isinstance(cuboids, list):
            raise InputError(f"scene.cuboids: expected a list, got {cuboids!r}")
        return cls(tuple(Cuboid.from_dict(c, i) for i, c in enumerate(cuboids)))

    @classmethod
    def from_json(cls, text: str) -> "Scene":
        try:
            d = json.loads(text)
        except json.JSONDecodeError as exc:
            raise FormatError(f"scene: not valid JSON ({exc})") from exc
        return cls.from_dict(d)

    @classmethod
    def load(cls, path) -> "Scene":
        from .io import read_text

        return cls.from_json(read_text(path, "scene"))

    def save(self, path) -> None:
        """Write atomically (temp file, fsync, rename)."""
        from .io import atomic_write_text

        atomic_write_text(path, self.to_json())

    # --- geometry ------------------------------------------------------------------------
    def point_cloud(self, n: int = 4096, rng=None) -> np.ndarray:
        """``n`` points (float32, (n, 3), world frame) uniform by area on the cuboids' faces."""
        import trimesh

        if not isinstance(n, (int, np.integer)) or n <= 0:
            raise InputError(f"n: expected a positive integer, got {n!r}")
        if not self.cuboids:
            raise InputError("scene: a point cloud needs at least one cuboid")
        rng = np.random.default_rng(rng)
        meshes = []
        for c in self.cuboids:
            T = np.eye(4)
            T[:3, :3] = c.rotation()
            T[:3, 3] = c.translation
            meshes.append(trimesh.creation.box(extents=c.size, transform=T))
        mesh = trimesh.util.concatenate(meshes)
        # Area-weighted face choice, then a uniform point in the triangle: exactly n points.
        areas = mesh.area_faces
        face = rng.choice(len(areas), size=n, p=areas / areas.sum())
        tri = mesh.triangles[face]
        u, v = rng.random(n), rng.random(n)
        flip = u + v > 1
        u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
        pts = tri[:, 0] + u[:, None] * (tri[:, 1] - tri[:, 0]) + v[:, None] * (tri[:, 2] - tri[:, 0])
        return pts.astype(np.float32)


@dataclass(frozen=True)
class SceneSamplingConfig:
    """How random scenes are drawn; ``family`` picks the kind of scene (:data:`SCENE_FAMILIES`).

    * ``tabletop`` (the paper: 3 or 4 cuboids, centres >= 30 cm apart): centres uniform in the
      right arm's workspace (``x_range``, ``y_range``); a cuboid rests on the table or, with
      probability ``float_probability``, is lifted by up to ``max_lift`` m. Yaw is uniform.
    * ``clutter``: ``clutter_cuboids`` (6-8) cuboids resting on the table, centres at least
      ``clutter_min_center_distance`` apart in ``clutter_x_range`` x ``clutter_y_range`` (where the
      side grasps reach), yaw uniform.
    * ``shelf``: a shelf of boards ``board_thickness`` thick standing on the table, ``shelf_rows``
      x ``shelf_columns`` compartments (at least two), open towards the robot (-x), its front at
      x in ``shelf_front_x`` and its whole width within ``shelf_y_range``, turned by up to
      ``shelf_max_yaw``. Compartment interiors: ``shelf_cell_width`` (y), ``shelf_cell_height``
      (z), ``shelf_depth`` (x).
    * ``bin``: ``bin_count`` open boxes (a floor and four walls ``bin_wall_thickness`` thick) on
      the table, outer sizes between ``bin_size_lower`` and ``bin_size_upper``, footprints within
      ``bin_x_range`` x ``bin_y_range`` and at least ``bin_min_gap`` apart, turned by up to
      ``bin_max_yaw``.

    The shelf's and bins' defaults keep every board inside the right arm's workspace and their
    compartments where the side-grasp IK reaches (x 0.4-0.75 m, y -0.8..-0.1 m at the table's
    height up to 1.35 m). Sampling redraws until the scene is complete and the validity
    callback accepts it (see :func:`sample_scene`).
    """

    min_cuboids: int = 3
    max_cuboids: int = 4
    size_lower: tuple[float, float, float] = (0.05, 0.05, 0.05)
    size_upper: tuple[float, float, float] = (0.25, 0.25, 0.35)
    x_range: tuple[float, float] = (float(WORKSPACE_LOWER[0]), float(WORKSPACE_UPPER[0]))
    y_range: tuple[float, float] = (float(WORKSPACE_LOWER[1]), float(WORKSPACE_UPPER[1]))
    min_center_distance: float = 0.30
    float_probability: float = 0.25
    max_lift: float = 0.25
    max_attempts: int = 1000
    family: str = "tabletop"
    # clutter
    clutter_cuboids: tuple[int, int] = (6, 8)
    clutter_size_lower: tuple[float, float, float] = (0.05, 0.05, 0.10)
    clutter_size_upper: tuple[float, float, float] = (0.20, 0.20, 0.40)
    clutter_min_center_distance: float = 0.15
    clutter_x_range: tuple[float, float] = (0.30, 0.80)
    clutter_y_range: tuple[float, float] = (-0.80, 0.10)
    # shelf
    board_thickness: float = 0.02
    shelf_rows: tuple[int, int] = (1, 2)
    shelf_columns: tuple[int, int] = (1, 2)
    shelf_cell_width: tuple[float, float] = (0.24, 0.32)
    shelf_cell_height: tuple[float, float] = (0.18, 0.24)
    shelf_depth: tuple[float, float] = (0.24, 0.32)
    shelf_front_x: tuple[float, float] = (0.40, 0.55)
    shelf_y_range: tuple[float, float] = (-0.80, -0.10)
    shelf_max_yaw: float = 0.2
    # bin
    bin_count: tuple[int, int] = (1, 2)
    bin_wall_thickness: float = 0.015
    bin_size_lower: tuple[float, float, float] = (0.22, 0.22, 0.08)
    bin_size_upper: tuple[float, float, float] = (0.34, 0.34, 0.16)
    bin_x_range: tuple[float, float] = (0.35, 0.80)
    bin_y_range: tuple[float, float] = (-0.80, 0.0)
    bin_min_gap: float = 0.05
    bin_max_yaw: float = 0.3

    def __post_init__(self):
        if self.family not in SCENE_FAMILIES:
            raise ConfigError(f"family: expected one of {list(SCENE_FAMILIES)}, got {self.family!r}")
        if not 1 <= self.min_cuboids <= self.max_cuboids:
            raise ConfigError(f"min_cuboids/max_cuboids: need 1 <= min <= max, got "
                              f"{self.min_cuboids}, {self.max_cuboids}")
        for name in ("size_lower", "size_upper"):
            if len(getattr(self, name)) != 3 or min(getattr(self, name)) <= 0:
                raise ConfigError(f"{name}: expected 3 positive numbers, got {getattr(self, name)}")
        if any(lo > hi for lo, hi in zip(self.size_lower, self.size_upper)):
            raise ConfigError(f"size_lower: must not exceed size_upper, got {self.size_lower} > {self.size_upper}")
        if not 0 <= self.float_probability <= 1:
            raise ConfigError(f"float_probability: expected 0..1, got {self.float_probability}")
        for name in ("min_center_distance", "max_lift", "clutter_min_center_distance", "shelf_max_yaw",
                     "bin_min_gap", "bin_max_yaw"):
            if not getattr(self, name) >= 0:
                raise ConfigError(f"{name}: expected a number >= 0, got {getattr(self, name)!r}")
        for name in ("board_thickness", "bin_wall_thickness"):
            if not 0 < getattr(self, name) <= 0.05:
                raise ConfigError(f"{name}: expected a board of 0 < thickness <= 0.05 m, got {getattr(self, name)!r}")
        for name in ("clutter_cuboids", "shelf_rows", "shelf_columns", "bin_count"):
            lo, hi = getattr(self, name)
            if not 1 <= lo <= hi:
                raise ConfigError(f"{name}: expected integers 1 <= min <= max, got {getattr(self, name)}")
        if self.shelf_rows[1] * self.shelf_columns[1] < 2:
            raise ConfigError(f"shelf_rows/shelf_columns: a shelf needs at least two compartments, got at most "
                              f"{self.shelf_rows[1]} x {self.shelf_columns[1]}")
        for name in ("x_range", "y_range", "clutter_x_range", "clutter_y_range", "shelf_cell_width",
                     "shelf_cell_height", "shelf_depth", "shelf_front_x", "shelf_y_range", "bin_x_range", "bin_y_range"):
            lo, hi = getattr(self, name)
            if not lo <= hi:
                raise ConfigError(f"{name}: expected min <= max, got {getattr(self, name)}")
        for name in ("shelf_cell_width", "shelf_cell_height", "shelf_depth"):
            if not getattr(self, name)[0] > 0:
                raise ConfigError(f"{name}: expected sizes > 0, got {getattr(self, name)}")
        for lower, upper in (("clutter_size_lower", "clutter_size_upper"), ("bin_size_lower", "bin_size_upper")):
            lo, hi = getattr(self, lower), getattr(self, upper)
            if len(lo) != 3 or len(hi) != 3 or min(lo) <= 0:
                raise ConfigError(f"{lower}: expected 3 positive numbers, got {lo}")
            if any(a > b for a, b in zip(lo, hi)):
                raise ConfigError(f"{lower}: must not exceed {upper}, got {lo} > {hi}")
        if min(self.bin_size_lower) <= 2 * self.bin_wall_thickness:
            raise ConfigError(f"bin_size_lower: every edge must exceed two walls ({2 * self.bin_wall_thickness} m), "
                              f"got {self.bin_size_lower}")

    @classmethod
    def from_dict(cls, d: dict) -> "SceneSamplingConfig":
        from .configs import dataclass_from_dict

        return dataclass_from_dict(cls, d, "scene config", tuples=True)


def draw_table_cuboids(rng, counts: tuple[int, int], size_lower, size_upper, min_center_distance: float,
                       x_range, y_range, float_probability: float = 0.0, max_lift: float = 0.0) -> tuple | None:
    """One draw of ``counts[0]..counts[1]`` cuboids resting on the table (or lifted, with
    ``float_probability``, by up to ``max_lift`` m), centres uniform in ``x_range`` x ``y_range``
    and at least ``min_center_distance`` apart, yaw uniform; ``None`` when the centres do not fit
    (200 tries each). The tabletop and clutter families (see :class:`SceneSamplingConfig`)."""
    n = int(rng.integers(counts[0], counts[1] + 1))
    centers_xy: list[np.ndarray] = []
    cuboids = []
    for k in range(n):
        for _ in range(200):
            xy = np.array([rng.uniform(*x_range), rng.uniform(*y_range)])
            if all(np.linalg.norm(xy - c) >= min_center_distance for c in centers_xy):
                break
        else:
            return None
        size = rng.uniform(size_lower, size_upper)
        lift = rng.uniform(0, max_lift) if rng.random() < float_probability else 0.0
        z = TABLE_TOP_Z + size[2] / 2 + lift
        yaw = rng.uniform(-math.pi, math.pi)
        centers_xy.append(xy)
        cuboids.append(Cuboid(f"box{k}", tuple(size), (xy[0], xy[1], z), (0.0, 0.0, yaw)))
    return tuple(cuboids)


def sample_scene(rng, config: SceneSamplingConfig | None = None, *, is_valid=None, home_checker=None) -> Scene:
    """Draw a random scene of ``config.family``; redraw until ``is_valid(scene) -> bool`` accepts it.

    The caller says what a valid scene is: the dataset generator passes
    :func:`nicol_drake.collision.home_is_free` (NICOL at :data:`nicol_drake.robot.HOME` is
    collision-free). Without ``is_valid`` the same home test is made through
    :func:`nicol_drake.families.home_is_free`, for callers written before the callback;
    ``home_checker`` is the callback's former name. The same seed gives the same scene; for the
    tabletop family, the same scenes as before families existed. See
    :func:`nicol_drake.families.sample_family_scene` for the grasp regions of a scene.
    """
    from .families import sample_family_scene

    if is_valid is not None and home_checker is not None:
        raise InputError("home_checker: give is_valid or its former name home_checker, not both")
    return sample_family_scene(rng, config, is_valid=is_valid if is_valid is not None else home_checker).scene
