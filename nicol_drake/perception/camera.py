"""Depth cameras: their intrinsics and poses, back-projection, and a depth-noise model.

**The head camera** is a D435-like depth camera on NICOL's ``realsense_link`` (about
(0.86, 0.02, 1.95) m up at the front of the frame, looking down at the table): 848 x 480 pixels,
58 deg vertical field of view, depths 0.2-3 m. Its optical frame ``C`` follows Drake's camera
convention (+z forward along the optical axis, +x right, +y down in the image): ``z_C`` is the
link's +x axis (world direction about (-0.25, 0, -0.97)), ``y_C`` the world's -z with its
component along ``z_C`` removed, ``x_C = y_C x z_C``. A pixel (u, v) with depth z (along
``z_C``) is the point ``((u - cx) z / fx, (v - cy) z / fy, z)`` in ``C`` (Drake's
``CameraInfo(width, height, fov_y)``: ``fx = fy = height / 2 / tan(fov_y / 2)``,
``cx = width / 2 - 0.5``, ``cy = height / 2 - 0.5``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..configs import dataclass_from_dict
from ..errors import ConfigError, InputError
from ..robot.model import build_robot_diagram
from ..scene.format import MAX_ANGLE, _vector3, rpy_to_matrix
from ..validate import integer, number

#: The head camera's link in NICOL's model.
HEAD_LINK = "realsense_link"


@dataclass(frozen=True)
class DepthNoise:
    """Depth noise of a stereo depth camera: Gaussian with a standard deviation growing with the
    square of the depth (``sigma = coefficient * z^2``, m) and a share of pixels with no depth
    (``dropout``)."""

    coefficient: float = 0.002
    dropout: float = 0.02

    def __post_init__(self):
        number("noise.coefficient", self.coefficient, low=0, high=1, numpy=False, error=ConfigError)
        number("noise.dropout", self.dropout, low=0, high=1, high_open=True, numpy=False, error=ConfigError)

    def apply(self, depth: np.ndarray, rng) -> np.ndarray:
        """A noisy copy of ``depth`` (H, W) (m; inf where nothing was seen)."""
        rng = np.random.default_rng(rng)
        out = np.array(depth, dtype=float)
        seen = np.isfinite(out)
        out[seen] += rng.normal(0.0, 1.0, int(seen.sum())) * self.coefficient * out[seen] ** 2
        out[rng.random(out.shape) < self.dropout] = np.inf
        return out


@dataclass(frozen=True)
class DepthCamera:
    """A depth camera.

    Attributes:
        name: its name (``head`` is the head camera).
        width, height: image size (pixels).
        fov_y: vertical field of view (rad).
        near, far: the depths it measures (m); nearer or farther pixels have no depth.
        translation, rpy: the world pose of its optical frame (Drake's convention: +z forward, +y
            down); ``None`` for the head camera (on ``realsense_link``).
        noise: depth noise (:class:`DepthNoise`), ``None`` (the default) for none.
    """

    name: str = "head"
    width: int = 848
    height: int = 480
    fov_y: float = math.radians(58.0)
    near: float = 0.2
    far: float = 3.0
    translation: tuple | None = None
    rpy: tuple | None = None
    noise: DepthNoise | None = field(default=None)

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError(f"camera.name: expected a non-empty string, got {self.name!r}")
        integer("camera.width", self.width, low=8, high=8192, error=ConfigError)
        integer("camera.height", self.height, low=8, high=8192, error=ConfigError)
        number("camera.fov_y", self.fov_y, low=0.05, high=3.0, numpy=False, error=ConfigError, unit="rad")
        number("camera.near", self.near, low=0.01, high=10, numpy=False, error=ConfigError, unit="m")
        number("camera.far", self.far, low=self.near, high=50, low_open=True, numpy=False, error=ConfigError,
               unit="m")
        if (self.translation is None) != (self.rpy is None):
            raise ConfigError(f"camera {self.name!r}: give both translation and rpy (an external camera) or neither "
                              f"(the head camera)")
        if self.translation is not None:
            object.__setattr__(self, "translation", _vector3(self.translation, f"camera {self.name!r}.translation"))
            object.__setattr__(self, "rpy", _vector3(self.rpy, f"camera {self.name!r}.rpy", MAX_ANGLE, "rad"))
        if isinstance(self.noise, dict):
            object.__setattr__(self, "noise", dataclass_from_dict(DepthNoise, self.noise, f"camera {self.name!r}.noise"))
        elif self.noise is not None and not isinstance(self.noise, DepthNoise):
            raise ConfigError(f"camera {self.name!r}.noise: expected an object or null, got {self.noise!r}")

    @classmethod
    def from_dict(cls, d, what: str = "camera") -> "DepthCamera":
        return dataclass_from_dict(cls, d, what)

    @classmethod
    def looking_at(cls, name: str, eye, target, **kw) -> "DepthCamera":
        """An external camera at ``eye`` (m, world) whose optical axis passes through ``target``,
        image "down" as near the world's -z as the axis allows."""
        eye, target = np.asarray(eye, float), np.asarray(target, float)
        z = target - eye
        if not np.all(np.isfinite(z)) or np.linalg.norm(z) < 1e-6:
            raise ConfigError(f"camera {name!r}: eye and target must be distinct finite points")
        z /= np.linalg.norm(z)
        y = np.array([0.0, 0.0, -1.0]) - z * -z[2]
        if np.linalg.norm(y) < 1e-6:  # looking straight down or up: image down along world -x
            y = np.array([-1.0, 0.0, 0.0]) - z * -z[0]
        y /= np.linalg.norm(y)
        R = np.column_stack([np.cross(y, z), y, z])
        from pydrake.math import RollPitchYaw, RotationMatrix

        rpy = RollPitchYaw(RotationMatrix(R)).vector()
        return cls(name=name, translation=tuple(eye), rpy=tuple(float(v) for v in rpy), **kw)

    @property
    def intrinsics(self) -> tuple[float, float, float, float]:
        """(fx, fy, cx, cy) as Drake's ``CameraInfo(width, height, fov_y)`` has them."""
        f = self.height / 2 / math.tan(self.fov_y / 2)
        return f, f, self.width / 2 - 0.5, self.height / 2 - 0.5

    def pose(self) -> np.ndarray:
        """(4, 4) ``X_WC``: the given pose, or the head camera's at NICOL's fixed head."""
        if self.translation is None:
            return head_camera_pose()
        X = np.eye(4)
        X[:3, :3] = rpy_to_matrix(self.rpy)
        X[:3, 3] = self.translation
        return X


HEAD_CAMERA = DepthCamera()


def cameras_from_list(items, what: str = "cameras") -> tuple:
    """:class:`DepthCamera` s from a non-empty list of mappings (or cameras), as a scenario's
    ``perception.cameras``, an evaluation's ``cameras`` and ``--cameras`` files give them; names
    unique. :class:`~nicol_drake.errors.ConfigError` naming ``what[i]`` and the field."""
    if not isinstance(items, (list, tuple)) or not items:
        raise ConfigError(f"{what}: expected a non-empty list of cameras, got {items!r}")
    cams = tuple(c if isinstance(c, DepthCamera) else DepthCamera.from_dict(c, f"{what}[{i}]")
                 for i, c in enumerate(items))
    names = [c.name for c in cams]
    if len(set(names)) != len(names):
        raise ConfigError(f"{what}: camera names must be unique, got {names}")
    return cams

_head_pose = None


def head_camera_pose() -> np.ndarray:
    """(4, 4) ``X_WC`` of the head camera's optical frame (see the module docstring); NICOL's
    head does not move in this model, so it is computed once."""
    global _head_pose
    if _head_pose is None:
        model = build_robot_diagram()
        plant = model.plant
        context = plant.CreateDefaultContext()
        X_WL = plant.GetFrameByName(HEAD_LINK).CalcPoseInWorld(context).GetAsMatrix4()
        z = X_WL[:3, 0] / np.linalg.norm(X_WL[:3, 0])
        y = np.array([0.0, 0.0, -1.0]) - z * -z[2]
        y /= np.linalg.norm(y)
        x = np.cross(y, z)
        X = np.eye(4)
        X[:3, :3] = np.column_stack([x, y, z])
        X[:3, 3] = X_WL[:3, 3]
        _head_pose = X
    return _head_pose.copy()


def depth_to_points(depth, camera: DepthCamera, X_WC=None, *, stride: int = 1) -> np.ndarray:
    """World points (N, 3) of the pixels of ``depth`` (H, W) (m along the optical axis) that
    have a depth within the camera's range (NaN, inf, 0 and out-of-range pixels are skipped);
    every ``stride``-th pixel along each axis."""
    depth = np.asarray(depth, dtype=float)
    if depth.shape != (camera.height, camera.width):
        raise InputError(f"depth: expected an image of {camera.height} x {camera.width} (camera {camera.name!r}), "
                         f"got shape {depth.shape}")
    integer("stride", stride, low=1, error=InputError)
    X = camera.pose() if X_WC is None else np.asarray(X_WC, float)
    fx, fy, cx, cy = camera.intrinsics
    d = depth[::stride, ::stride]
    v, u = np.nonzero((d >= camera.near) & (d <= camera.far))
    z = d[v, u]
    u, v = u * stride, v * stride
    p_C = np.column_stack([(u - cx) * z / fx, (v - cy) * z / fy, z])
    return p_C @ X[:3, :3].T + X[:3, 3]


def depth_from_points(xyz, camera: DepthCamera, X_WC=None) -> np.ndarray:
    """The depth image (H, W) (m; inf where no point falls) that world points (N, 3) make in
    ``camera``: each point's depth at its nearest pixel, the nearest point per pixel (the
    inverse of :func:`depth_to_points` for a cloud of one point per pixel)."""
    X = camera.pose() if X_WC is None else np.asarray(X_WC, float)
    fx, fy, cx, cy = camera.intrinsics
    p = (np.asarray(xyz, float).reshape(-1, 3) - X[:3, 3]) @ X[:3, :3]
    z = p[:, 2]
    ok = z > 1e-9
    u = np.rint(p[ok, 0] * fx / z[ok] + cx).astype(np.int64)
    v = np.rint(p[ok, 1] * fy / z[ok] + cy).astype(np.int64)
    z = z[ok]
    inside = (u >= 0) & (u < camera.width) & (v >= 0) & (v < camera.height)
    depth = np.full(camera.height * camera.width, np.inf)
    np.minimum.at(depth, v[inside] * camera.width + u[inside], z[inside])
    return depth.reshape(camera.height, camera.width)


__all__ = ["depth_from_points", "DepthCamera", "DepthNoise", "HEAD_CAMERA", "HEAD_LINK", "head_camera_pose", "depth_to_points"]
