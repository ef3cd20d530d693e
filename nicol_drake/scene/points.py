"""Point obstacles: a point cloud whose every point is a ball of one radius (pure numpy; trimesh
is imported only to sample a mesh).

A :class:`PointSet` is read from a ``.npy`` (N, 3) array, a ``.ply`` (ASCII or binary), a
``.pcd`` (``ascii`` or ``binary``) or a mesh (``.stl``, ``.obj``, ``.off``, ``.glb``: points on
its surface, the sampling gap added to the radius so the balls cover the surface), or made from
an array. Every row is finite and within :data:`MAX_LENGTH` of the origin; more than
:data:`MAX_POINTS` points are merged, conservatively, into voxels (:func:`cover_downsample`).
"""

from __future__ import annotations

import hashlib
import logging
import math
from pathlib import Path

import numpy as np

from ..errors import ConfigError, FormatError, InputError
from ..io import read_bytes

logger = logging.getLogger(__name__)

#: A point's coordinates are within this many metres of the origin (as the cuboids' are).
MAX_LENGTH = 1000.0
#: A point set keeps at most this many points: a larger one is merged into voxels, each voxel's
#: points replaced by its centre with the radius grown to cover them (:func:`cover_downsample`),
#: and a message says so.
MAX_POINTS = 200_000
#: The largest file a point set is read from.
MAX_FILE_BYTES = 512 * 2**20
#: The largest ball radius (m): a bigger "point" is an obstacle of its own, better a cuboid.
MAX_RADIUS = 0.5
CLOUD_SUFFIXES = (".npy", ".ply", ".pcd")
MESH_SUFFIXES = (".stl", ".obj", ".off", ".glb", ".gltf")
#: Surface spacing (m) of a mesh's points unless given.
MESH_SPACING = 0.01


def _radius(radius, field: str) -> float:
    if isinstance(radius, (bool, np.bool_)) or not isinstance(radius, (int, float, np.integer, np.floating)):
        raise InputError(f"{field}: expected a number (m), got {radius!r}")
    r = float(radius)
    if not math.isfinite(r) or r <= 0 or r > MAX_RADIUS:
        raise InputError(f"{field}: expected a radius in (0, {MAX_RADIUS:g}] m, got {radius!r}")
    return r


def _xyz(xyz, field: str) -> np.ndarray:
    try:
        arr = np.asarray(xyz, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InputError(f"{field}: expected an (N, 3) array of numbers ({exc})") from None
    if arr.size == 0:
        raise InputError(f"{field}: no points (an (N, 3) array with N >= 1 is expected)")
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise InputError(f"{field}: expected an (N, 3) array, got shape {arr.shape}")
    if arr.shape[0] == 0:
        raise InputError(f"{field}: no points (an (N, 3) array with N >= 1 is expected)")
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise InputError(f"{field}: {int(bad.sum())} row(s) with NaN or inf, the first is row {i}: {arr[i].tolist()}")
    far = np.abs(arr).max(axis=1) > MAX_LENGTH
    if far.any():
        i = int(np.flatnonzero(far)[0])
        raise InputError(f"{field}: {int(far.sum())} point(s) beyond +-{MAX_LENGTH:g} m, the first is row {i}: "
                         f"{arr[i].tolist()}")
    return arr


def cover_downsample(xyz: np.ndarray, radius: float, voxel: float) -> tuple[np.ndarray, float]:
    """Merge the balls (centres ``xyz``, one ``radius``) into one ball per occupied voxel of edge
    ``voxel``: its centre is the voxel's centre and its radius ``radius + voxel * sqrt(3) / 2``,
    so the new balls contain every old ball (a point set only grows)."""
    key = np.floor(xyz / voxel).astype(np.int64)
    cells = np.unique(key, axis=0)
    return (cells + 0.5) * voxel, float(radius + voxel * math.sqrt(3) / 2)


class PointSet:
    """Points ``xyz`` (N, 3) (m, world frame), each a ball of ``radius`` (m).

    Args:
        xyz: the points; rows must be finite and within :data:`MAX_LENGTH`.
        radius: the balls' radius, in (0, :data:`MAX_RADIUS`].
        source: the file it was read from (written back into a scene's JSON), or ``None``.
        label: what it is, for messages and results ("cloud.ply", "head camera", ...).
        max_points: above this many points the set is merged into voxels (see module doc).
    """

    __slots__ = ("xyz", "radius", "source", "label", "_digest")

    def __init__(self, xyz, radius, *, source: str | None = None, label: str = "points",
                 max_points: int = MAX_POINTS, field: str = "points"):
        arr = _xyz(xyz, f"{field}.xyz")
        r = _radius(radius, f"{field}.radius")
        if len(arr) > max_points:
            n = len(arr)
            voxel = r / 2  # grown until the voxels are few enough
            while len(arr) > max_points:
                merged, new_r = cover_downsample(arr, r, voxel)
                if len(merged) <= max_points:
                    arr, r = merged, new_r
                    break
                voxel *= 1.25
            logger.warning("%s: %d points are more than the limit of %d: merged into %d voxels of %.4g m, "
                           "the radius grown from %.4g to %.4g m so the balls still cover every point",
                           label, n, max_points, len(arr), voxel, float(radius), r)
            if r > MAX_RADIUS:
                raise InputError(f"{field}: {n} points spread too widely to merge under the limit of "
                                 f"{max_points} points with balls of at most {MAX_RADIUS:g} m")
            source = None  # the file's points are not these (written inline)
        arr = np.ascontiguousarray(arr, dtype=float)
        arr.setflags(write=False)
        self.xyz, self.radius, self.source, self.label, self._digest = arr, r, source, str(label), None

    def __len__(self) -> int:
        return len(self.xyz)

    def __repr__(self) -> str:
        return f"PointSet({len(self)} points, radius={self.radius:g}, label={self.label!r})"

    @property
    def digest(self) -> str:
        """SHA-256 of the points and radius (equality and hashing)."""
        if self._digest is None:
            h = hashlib.sha256(self.xyz.tobytes())
            h.update(np.float64(self.radius).tobytes())
            self._digest = h.hexdigest()
        return self._digest

    def __eq__(self, other) -> bool:
        return isinstance(other, PointSet) and self.digest == other.digest

    def __hash__(self) -> int:
        return hash(self.digest)

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi) (3,) of the balls."""
        return self.xyz.min(axis=0) - self.radius, self.xyz.max(axis=0) + self.radius

    # --- JSON ----------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """``{"path": FILE, "radius": R}`` when read from a cloud file, else the points inline."""
        if self.source is not None and Path(self.source).suffix.lower() in CLOUD_SUFFIXES:
            return {"path": self.source, "radius": self.radius}
        return {"xyz": self.xyz.tolist(), "radius": self.radius}

    @classmethod
    def from_dict(cls, d, *, base_dir=None, field: str = "points") -> "PointSet":
        """Read ``{"path": FILE, "radius": R}`` (a path absolute or relative to ``base_dir``)
        or ``{"xyz": [[x, y, z], ...], "radius": R}``."""
        if not isinstance(d, dict):
            raise InputError(f"{field}: expected an object with 'radius' and 'path' or 'xyz', got {type(d).__name__}")
        unknown = set(d) - {"path", "xyz", "radius"}
        if unknown:
            raise ConfigError(f"{field}: unknown key(s) {sorted(unknown)}; allowed ['path', 'radius', 'xyz']")
        if ("path" in d) == ("xyz" in d):
            raise InputError(f"{field}: expected exactly one of 'path' and 'xyz', got {sorted(d)}")
        if "radius" not in d:
            raise InputError(f"{field}: missing key 'radius' (m)")
        if "xyz" in d:
            if not isinstance(d["xyz"], list):
                raise InputError(f"{field}.xyz: expected a list of [x, y, z], got {type(d['xyz']).__name__}")
            return cls(d["xyz"], d["radius"], label="inline points", field=field)
        if not isinstance(d["path"], str) or not d["path"]:
            raise InputError(f"{field}.path: expected a file name, got {d['path']!r}")
        path = Path(d["path"])
        if not path.is_absolute() and base_dir is not None:
            path = Path(base_dir) / path
        return load_points(path, d["radius"], field=field)


# --- files ---------------------------------------------------------------------------------
def load_points(path, radius, *, spacing: float | None = None, field: str = "points") -> PointSet:
    """A :class:`PointSet` from a cloud file (``.npy``, ``.ply``, ``.pcd``: each point a ball of
    ``radius``) or a mesh (points every ``spacing`` m on its surface, default
    :data:`MESH_SPACING`; the radius grows by the sampling gap). Bad files raise
    :class:`~nicol_drake.errors.FormatError` naming the file."""
    path = Path(path)
    suffix = path.suffix.lower()
    r = _radius(radius, f"{field}.radius")
    if suffix in MESH_SUFFIXES:
        xyz, gap = sample_mesh(path, MESH_SPACING if spacing is None else spacing)
        return PointSet(xyz, r + gap, source=str(path.resolve()), label=path.name, field=field)
    if suffix not in CLOUD_SUFFIXES:
        raise FormatError(f"{field}.path: {path}: unknown kind of file {suffix or '(no suffix)'!r}; expected a cloud "
                          f"({', '.join(CLOUD_SUFFIXES)}) or a mesh ({', '.join(MESH_SUFFIXES)})")
    data = read_bytes(path, f"{field}.path", max_bytes=MAX_FILE_BYTES)
    reader = {".npy": _read_npy, ".ply": _read_ply, ".pcd": _read_pcd}[suffix]
    try:
        xyz = reader(data)
    except FormatError as exc:
        raise FormatError(f"{field}.path: {path}: {exc}") from None
    except (ValueError, TypeError, IndexError, KeyError, OverflowError, EOFError) as exc:
        raise FormatError(f"{field}.path: {path}: not a readable {suffix[1:]} point cloud "
                          f"({type(exc).__name__}: {exc})") from None
    try:
        return PointSet(xyz, r, source=str(path.resolve()), label=path.name, field=field)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


def _read_npy(data: bytes) -> np.ndarray:
    import io

    arr = np.load(io.BytesIO(data), allow_pickle=False)
    if arr.dtype.kind not in "fiu":
        raise FormatError(f"expected a numeric (N, 3) array, got dtype {arr.dtype}")
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise FormatError(f"expected an (N, 3) array, got shape {arr.shape}")
    return arr.astype(float)


_PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
              "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
              "float": "f4", "float32": "f4", "double": "f8", "float64": "f8"}


def _header(data: bytes, end_marker: bytes, limit: int = 1 << 16) -> tuple[list[str], int]:
    """The header's lines (text up to and including ``end_marker``'s line) and the data offset."""
    head = data[:limit]
    i = head.find(end_marker)
    if i < 0:
        raise FormatError(f"no {end_marker.decode().strip()!r} line in the first {limit} bytes (not this format, or truncated)")
    j = head.find(b"\n", i + 1)
    if j < 0:
        j = len(data) - 1
    try:
        text = head[: j + 1].decode("ascii")
    except UnicodeDecodeError:
        raise FormatError("the header is not ASCII text") from None
    return [ln.strip() for ln in text.splitlines()], j + 1


def _read_ply(data: bytes) -> np.ndarray:
    if not data.startswith(b"ply"):
        raise FormatError("not a PLY file (it does not start with 'ply')")
    lines, offset = _header(data, b"end_header")
    fmt, elements = None, []
    for ln in lines[1:]:
        parts = ln.split()
        if not parts or parts[0] in ("comment", "obj_info", "end_header"):
            continue
        if parts[0] == "format":
            fmt = parts[1] if len(parts) > 1 else None
        elif parts[0] == "element":
            elements.append((parts[1], int(parts[2]), []))
        elif parts[0] == "property":
            if not elements:
                raise FormatError("a property before any element")
            if parts[1] == "list":
                elements[-1][2].append((parts[-1], None))
            else:
                if parts[1] not in _PLY_TYPES:
                    raise FormatError(f"unknown property type {parts[1]!r}")
                elements[-1][2].append((parts[2], _PLY_TYPES[parts[1]]))
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise FormatError(f"unknown PLY format {fmt!r}")
    if not elements or elements[0][0] != "vertex":
        raise FormatError("expected the 'vertex' element first")
    _, n, props = elements[0]
    names = [p for p, _ in props]
    if not {"x", "y", "z"} <= set(names):
        raise FormatError(f"the vertices have no x, y, z properties (they have {names})")
    if any(t is None for _, t in props):
        raise FormatError("list properties on vertices are not supported")
    if fmt == "ascii":
        body = data[offset:].decode("ascii", errors="strict").split("\n")
        rows = [ln.split() for ln in body if ln.strip()][:n]
        if len(rows) < n or any(len(r) < len(props) for r in rows):
            raise FormatError(f"truncated: expected {n} vertex rows of {len(props)} values")
        table = np.array([r[: len(props)] for r in rows], dtype=float)
        return table[:, [names.index(a) for a in "xyz"]]
    dtype = np.dtype([(p, ("<" if fmt == "binary_little_endian" else ">") + t) for p, t in props])
    if len(data) - offset < n * dtype.itemsize:
        raise FormatError(f"truncated: {n} vertices of {dtype.itemsize} bytes need {n * dtype.itemsize} bytes, "
                          f"the file has {len(data) - offset} after its header")
    v = np.frombuffer(data, dtype=dtype, count=n, offset=offset)
    return np.column_stack([v["x"], v["y"], v["z"]]).astype(float)


_PCD_TYPES = {("F", 4): "f4", ("F", 8): "f8", ("I", 1): "i1", ("I", 2): "i2", ("I", 4): "i4", ("I", 8): "i8",
              ("U", 1): "u1", ("U", 2): "u2", ("U", 4): "u4", ("U", 8): "u8"}


def _read_pcd(data: bytes) -> np.ndarray:
    lines, offset = _header(data, b"\nDATA")
    head = {}
    for ln in lines:
        if ln and not ln.startswith("#"):
            key, _, value = ln.partition(" ")
            head[key.upper()] = value.split()
    for key in ("FIELDS", "SIZE", "TYPE", "POINTS", "DATA"):
        if key not in head:
            raise FormatError(f"no {key} line in the header")
    fields, sizes, types = head["FIELDS"], [int(s) for s in head["SIZE"]], head["TYPE"]
    counts = [int(c) for c in head.get("COUNT", ["1"] * len(fields))]
    if not (len(fields) == len(sizes) == len(types) == len(counts)):
        raise FormatError("FIELDS, SIZE, TYPE and COUNT differ in length")
    if not {"x", "y", "z"} <= set(fields):
        raise FormatError(f"no x, y, z fields (it has {fields})")
    n = int(head["POINTS"][0])
    kind = head["DATA"][0].lower() if head["DATA"] else ""
    if kind == "ascii":
        rows = [ln.split() for ln in data[offset:].decode("ascii").split("\n") if ln.strip()][:n]
        width = sum(counts)
        if len(rows) < n or any(len(r) < width for r in rows):
            raise FormatError(f"truncated: expected {n} rows of {width} values")
        table = np.array([r[:width] for r in rows], dtype=float)
        col = np.cumsum([0] + counts)
        return table[:, [int(col[fields.index(a)]) for a in "xyz"]]
    if kind == "binary":
        dtype = []
        for f, s, t, c in zip(fields, sizes, types, counts):
            if (t.upper(), s) not in _PCD_TYPES:
                raise FormatError(f"field {f!r}: unknown TYPE {t} with SIZE {s}")
            dtype.append((f if f != "_" else f"_{len(dtype)}", "<" + _PCD_TYPES[(t.upper(), s)], (c,) if c > 1 else ()))
        dtype = np.dtype(dtype)
        if len(data) - offset < n * dtype.itemsize:
            raise FormatError(f"truncated: {n} points of {dtype.itemsize} bytes need {n * dtype.itemsize} bytes, "
                              f"the file has {len(data) - offset} after its header")
        v = np.frombuffer(data, dtype=dtype, count=n, offset=offset)
        xyz = np.column_stack([v["x"], v["y"], v["z"]]).astype(float)
        # organised clouds mark pixels without depth as NaN: those are not points
        return xyz[np.isfinite(xyz).all(axis=1)]
    raise FormatError(f"DATA {kind!r} is not supported (save the cloud as 'ascii' or 'binary')")


# --- meshes --------------------------------------------------------------------------------
def triangle_cover_radius(tri: np.ndarray) -> np.ndarray:
    """(T,) for triangles (T, 3, 3): the farthest any point of a triangle is from its nearest
    vertex (the circumradius of a triangle without an obtuse angle, else half its longest edge)."""
    a = np.linalg.norm(tri[:, 1] - tri[:, 2], axis=1)
    b = np.linalg.norm(tri[:, 2] - tri[:, 0], axis=1)
    c = np.linalg.norm(tri[:, 0] - tri[:, 1], axis=1)
    s = np.sort(np.stack([a, b, c], axis=1), axis=1)
    obtuse = s[:, 0] ** 2 + s[:, 1] ** 2 < s[:, 2] ** 2
    area2 = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        circum = a * b * c / (2 * np.maximum(area2, 1e-300))
    return np.where(obtuse | (area2 <= 1e-300), s[:, 2] / 2, circum) * (1 + 1e-9)


def sample_triangles(tri: np.ndarray, spacing: float) -> tuple[np.ndarray, float]:
    """Points on triangles (T, 3, 3): each split into ``n^2`` similar triangles (``n`` =
    ``ceil(longest edge / spacing)``) whose vertices are the points. Returns the points and the
    gap: every point of every triangle is within it of a returned point."""
    if not (isinstance(spacing, (int, float)) and math.isfinite(spacing) and spacing > 0):
        raise InputError(f"spacing: expected a number > 0 (m), got {spacing!r}")
    edges = np.stack([np.linalg.norm(tri[:, i] - tri[:, (i + 1) % 3], axis=1) for i in range(3)], axis=1)
    n = np.maximum(1, np.ceil(edges.max(axis=1) / spacing)).astype(np.int64)
    cover = triangle_cover_radius(tri)
    out = []
    for k in np.unique(n):
        sel = tri[n == k]
        i, j = np.meshgrid(np.arange(k + 1), np.arange(k + 1), indexing="ij")
        keep = i + j <= k
        u, v = (i[keep] / k)[None, :, None], (j[keep] / k)[None, :, None]
        pts = sel[:, None, 0] + u * (sel[:, None, 1] - sel[:, None, 0]) + v * (sel[:, None, 2] - sel[:, None, 0])
        out.append(pts.reshape(-1, 3))
    xyz = np.unique(np.round(np.vstack(out), 9), axis=0)
    return xyz, float(np.max(cover / n))


def sample_mesh(path, spacing: float = MESH_SPACING) -> tuple[np.ndarray, float]:
    """Points every ``spacing`` m or closer on the surface of the mesh file ``path`` (trimesh)
    and the gap (m) within which they cover it (:func:`sample_triangles`)."""
    import trimesh

    path = Path(path)
    data = read_bytes(path, "mesh", max_bytes=MAX_FILE_BYTES)
    try:
        import io

        mesh = trimesh.load(io.BytesIO(data), file_type=path.suffix[1:].lower(), force="mesh")
        tri = np.asarray(mesh.triangles, float)
    except Exception as exc:  # noqa: BLE001 (trimesh raises many kinds on a bad file)
        raise FormatError(f"mesh: {path}: not a readable mesh ({type(exc).__name__}: {exc})") from None
    if tri.ndim != 3 or len(tri) == 0:
        raise FormatError(f"mesh: {path}: no triangles")
    if not np.isfinite(tri).all():
        raise FormatError(f"mesh: {path}: vertices with NaN or inf")
    return sample_triangles(tri, spacing)


__all__ = ["PointSet", "load_points", "cover_downsample", "sample_mesh", "sample_triangles",
           "triangle_cover_radius", "MAX_POINTS", "MAX_RADIUS", "MAX_FILE_BYTES", "MESH_SPACING"]
