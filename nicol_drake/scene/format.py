"""The scene format: cuboids and point obstacles in the world frame, as JSON (pure data; no
Drake at import).

JSON format (version 2; version 1 is the same without ``points`` and is still read)::

    {"version": 2,
     "cuboids": [{"name": "box0", "size": [sx, sy, sz], "translation": [x, y, z], "rpy": [r, p, y]}],
     "points": {"path": "cloud.ply", "radius": 0.005}}

``size`` holds full edge lengths (m, > 0), ``translation`` the centre in the world frame (m),
``rpy`` roll-pitch-yaw (rad, extrinsic x-y-z as in URDF/Drake). ``points`` (optional) is one
point set or a list of them: ``{"path": FILE, "radius": R}`` (a ``.npy`` (N, 3) array, a
``.ply``, a ``.pcd`` or a mesh, the path absolute or relative to the scene file) or
``{"xyz": [[x, y, z], ...], "radius": R}``; every point is a ball of radius ``R`` (m)
(:mod:`.points`). Unknown keys are errors. A scene without points is written as version 1.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError, FormatError, InputError
from ..io import atomic_write_text, loads_json, read_text
from .points import PointSet, sample_triangles

SCENE_FORMAT_VERSION = 2
#: The versions :meth:`Scene.from_dict` reads.
READ_VERSIONS = (1, 2)
#: The kinds of random scene :func:`sample_scene` draws (``SceneSamplingConfig.family``).
SCENE_FAMILIES = ("tabletop", "clutter", "shelf", "bin")
_CUBOID_KEYS = {"name", "size", "translation", "rpy"}
_SCENE_KEYS = {"version", "cuboids", "points"}


#: The largest magnitude of a cuboid's size or translation component (m) and of its rpy (rad):
#: far beyond any real scene, small enough that the geometry stays exact in float64.
MAX_LENGTH = 1000.0
MAX_ANGLE = 100.0


def _vector3(value, field_name: str, bound: float = MAX_LENGTH, unit: str = "m") -> tuple[float, float, float]:
    items = list(value) if isinstance(value, (list, tuple, np.ndarray)) else None
    if items is None or len(items) != 3 or any(isinstance(v, (bool, np.bool_, str, bytes)) for v in items):
        raise InputError(f"{field_name}: expected 3 numbers, got {value!r}")
    try:
        arr = np.asarray(items, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InputError(f"{field_name}: expected 3 numbers, got {value!r}") from exc
    if arr.shape != (3,):
        raise InputError(f"{field_name}: expected 3 numbers, got {value!r}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{field_name}: NaN or inf in {value!r}")
    if np.any(np.abs(arr) > bound):
        raise InputError(f"{field_name}: each value must be within +-{bound:g} {unit}, got "
                         f"[{', '.join(f'{v:.6g}' for v in arr)}]")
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
        object.__setattr__(self, "rpy", _vector3(self.rpy, f"cuboid {self.name!r}.rpy", MAX_ANGLE, "rad"))
        if min(self.size) <= 0:
            raise InputError(f"cuboid {self.name!r}.size: edge lengths must be > 0, got {list(self.size)}")

    def rotation(self) -> np.ndarray:
        return rpy_to_matrix(self.rpy)

    def pose(self):
        """``X_WB`` as a pydrake ``RigidTransform``."""
        from pydrake.math import RigidTransform, RollPitchYaw

        return RigidTransform(RollPitchYaw(*self.rpy), np.array(self.translation))

    def mirrored(self) -> "Cuboid":
        """This cuboid reflected through the world's x-z plane (``y -> -y``): centre (x, -y, z),
        rotation ``M R M`` (M the reflection; a box is its own mirror image about its centre),
        which is rpy (-roll, pitch, -yaw)."""
        x, y, z = self.translation
        roll, pitch, yaw = self.rpy
        return Cuboid(self.name, self.size, (x, -y, z), (-roll, pitch, -yaw))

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
    """Obstacles in NICOL's world frame: cuboids and point sets (:class:`~.points.PointSet`,
    each point a ball)."""

    cuboids: tuple[Cuboid, ...] = ()
    points: tuple[PointSet, ...] = ()

    def __post_init__(self):
        try:
            cuboids = tuple(self.cuboids)
        except TypeError:
            raise InputError(f"cuboids: expected a sequence of Cuboid, got {type(self.cuboids).__name__}") from None
        for i, c in enumerate(cuboids):
            if not isinstance(c, Cuboid):
                raise InputError(f"cuboids[{i}]: expected a Cuboid (Cuboid.from_dict reads a mapping), "
                                 f"got {type(c).__name__}: {c!r:.80}")
        object.__setattr__(self, "cuboids", cuboids)
        names = [c.name for c in self.cuboids]
        if len(set(names)) != len(names):
            raise InputError(f"cuboids: names must be unique, got {names}")
        points = (self.points,) if isinstance(self.points, PointSet) else self.points
        try:
            points = tuple(points)
        except TypeError:
            raise InputError(f"points: expected a sequence of PointSet, got {type(self.points).__name__}") from None
        for i, p in enumerate(points):
            if not isinstance(p, PointSet):
                raise InputError(f"points[{i}]: expected a PointSet, got {type(p).__name__}: {p!r:.80}")
        object.__setattr__(self, "points", points)

    @property
    def num_points(self) -> int:
        return sum(len(p) for p in self.points)

    def with_points(self, *points: PointSet) -> "Scene":
        """This scene with ``points`` added."""
        return Scene(self.cuboids, self.points + tuple(points))

    def mirrored(self) -> "Scene":
        """This scene reflected through the world's x-z plane (``y -> -y``): each cuboid
        (:meth:`Cuboid.mirrored`) and each point set (same radius), for planning NICOL's left
        arm as its right (:mod:`nicol_drake.robot.mirror`)."""
        points = tuple(PointSet(p.xyz * np.array([1.0, -1.0, 1.0]), p.radius, label=f"{p.label} (mirrored)")
                       for p in self.points)
        return Scene(tuple(c.mirrored() for c in self.cuboids), points)

    def describe(self) -> str:
        """What the obstacles are, in words ("3 cuboids", "2 cuboids and 20,000 points (cloud.ply)")."""
        parts = [f"{len(self.cuboids)} cuboid{'s' * (len(self.cuboids) != 1)}"]
        if self.points:
            labels = ", ".join(p.label for p in self.points)
            parts.append(f"{self.num_points:,} points ({labels})")
        return " and ".join(parts)

    # --- serialisation -------------------------------------------------------------------
    def to_dict(self) -> dict:
        d = {"version": 2 if self.points else 1, "cuboids": [c.to_dict() for c in self.cuboids]}
        if self.points:
            sets = [p.to_dict() for p in self.points]
            d["points"] = sets[0] if len(sets) == 1 else sets
        return d

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=1)

    @classmethod
    def from_dict(cls, d, *, base_dir=None) -> "Scene":
        """Read a scene's JSON object; ``base_dir``: where relative point-file paths start (the
        scene file's folder; default the working directory)."""
        if not isinstance(d, dict):
            raise InputError(f"scene: expected an object, got {type(d).__name__}")
        unknown = set(d) - _SCENE_KEYS
        if unknown:
            raise ConfigError(f"scene: unknown key(s) {sorted(unknown)}; allowed {sorted(_SCENE_KEYS)}")
        version = d.get("version")
        if isinstance(version, bool) or version not in READ_VERSIONS:
            raise FormatError(f"scene.version: expected one of {list(READ_VERSIONS)}, got {version!r}")
        if "points" in d and version < 2:
            raise FormatError("scene.points: point obstacles need scene version 2, the scene says version 1")
        cuboids = d.get("cuboids")
        if not isinstance(cuboids, list):
            raise InputError(f"scene.cuboids: expected a list, got {cuboids!r}")
        raw = d.get("points", [])
        raw = [raw] if isinstance(raw, dict) else raw
        if not isinstance(raw, list):
            raise InputError(f"scene.points: expected an object or a list of them, got {type(raw).__name__}")
        points = tuple(PointSet.from_dict(p, base_dir=base_dir, field="scene.points" if len(raw) == 1 else
                                          f"scene.points[{i}]") for i, p in enumerate(raw))
        return cls(tuple(Cuboid.from_dict(c, i) for i, c in enumerate(cuboids)), points)

    @classmethod
    def from_json(cls, text: str, *, base_dir=None) -> "Scene":
        return cls.from_dict(loads_json(text, "scene"), base_dir=base_dir)

    @classmethod
    def load(cls, path) -> "Scene":
        from pathlib import Path

        return cls.from_dict(loads_json(read_text(path, "scene"), f"scene: {path}"), base_dir=Path(path).parent)

    def save(self, path) -> None:
        """Write atomically (temp file, fsync, rename)."""

        atomic_write_text(path, self.to_json())

    # --- geometry ------------------------------------------------------------------------
    def surface_points(self, spacing: float, radius: float, label: str = "cuboid surfaces") -> PointSet:
        """The cuboids' faces as a :class:`~.points.PointSet`: points at most ``spacing`` m apart
        on every face (each face two triangles, split into similar ones), each a ball of
        ``radius``; the balls cover the faces when ``radius`` is at least the sampling gap
        (:func:`~.points.sample_triangles`; about ``0.71 * spacing``)."""
        if not self.cuboids:
            raise InputError("scene: surface points need at least one cuboid")
        tris = []
        for c in self.cuboids:
            k = c.corners()  # index = 4 sx + 2 sy + sz, each sign 0 (-) or 1 (+)
            for axis in range(3):
                for side in (0, 1):
                    idx = [i for i in range(8) if (i >> (2 - axis)) & 1 == side]
                    a, b, cc, d = k[idx[0]], k[idx[1]], k[idx[3]], k[idx[2]]  # around the face
                    tris += [[a, b, cc], [a, cc, d]]
        xyz, _ = sample_triangles(np.array(tris), spacing)
        return PointSet(xyz, radius, label=label)

    def point_cloud(self, n: int = 4096, rng=None) -> np.ndarray:
        """``n`` points (float32, (n, 3), world frame) uniform by area on the cuboids' faces."""
        import trimesh

        if not isinstance(n, (int, np.integer)) or n <= 0:
            raise InputError(f"n: expected a positive integer, got {n!r}")
        if not self.cuboids and not self.points:
            raise InputError("scene: a point cloud needs at least one cuboid or point")
        rng = np.random.default_rng(rng)
        if self.points:  # the scene's own points (and, with cuboids, half from their faces)
            xyz = np.vstack([p.xyz for p in self.points])
            k = n if not self.cuboids else n - n // 2
            own = xyz[rng.choice(len(xyz), size=k, replace=len(xyz) < k)].astype(np.float32)
            if not self.cuboids:
                return own
            return np.vstack([Scene(self.cuboids).point_cloud(n // 2, rng), own]) if n // 2 else own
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
