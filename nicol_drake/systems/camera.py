"""NICOL's cameras as Drake systems, and an offline depth renderer of scenes.

:func:`add_depth_camera` adds, to a diagram with NICOL's plant and a scene graph, an
``RgbdSensor`` (a depth camera rendered by VTK) on the camera's frame -- the head camera on
``realsense_link`` or an external camera at its world pose -- and Drake's
``DepthImageToPointCloud``, whose world-frame ``PointCloud`` output feeds
:class:`~nicol_drake.systems.planner_system.PlannerSystem`'s ``point_cloud`` input.
:class:`DepthRenderer` renders the same depth images outside a diagram (the CLI's
``--perceive``, the evaluation), with the arm at a given configuration.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..perception.camera import HEAD_CAMERA, HEAD_LINK, DepthCamera
from ..perception.cloud import Observation, perceive_depth
from ..robot.model import build_robot_diagram, validate_q
from ..scene import Scene

RENDERER = "nicol_vtk"


def _render_cameras(camera: DepthCamera):
    from pydrake.geometry import ClippingRange, DepthRange, DepthRenderCamera, RenderCameraCore
    from pydrake.math import RigidTransform
    from pydrake.systems.sensors import CameraInfo

    info = CameraInfo(camera.width, camera.height, camera.fov_y)
    near = min(0.05, camera.near / 2)
    core = RenderCameraCore(RENDERER, info, ClippingRange(near, camera.far * 1.5), RigidTransform())
    return info, DepthRenderCamera(core, DepthRange(camera.near, camera.far))


def _ensure_renderer(scene_graph) -> None:
    from pydrake.geometry import MakeRenderEngineVtk, RenderEngineVtkParams

    if not scene_graph.HasRenderer(RENDERER):
        scene_graph.AddRenderer(RENDERER, MakeRenderEngineVtk(RenderEngineVtkParams()))


def add_depth_camera(builder, plant, scene_graph, camera: DepthCamera = HEAD_CAMERA):
    """Add ``camera`` (an ``RgbdSensor`` and a ``DepthImageToPointCloud``) to ``builder``, whose
    ``plant`` and ``scene_graph`` hold NICOL (a renderer is added to the scene graph if it has
    none). Returns ``(sensor, to_cloud)``: ``to_cloud.point_cloud_output_port()`` is the
    world-frame cloud (one point per pixel; NaN or inf where there is no depth)."""
    from pydrake.math import RigidTransform
    from pydrake.perception import BaseField, DepthImageToPointCloud
    from pydrake.systems.sensors import PixelType, RgbdSensor

    _ensure_renderer(scene_graph)
    info, depth_camera = _render_cameras(camera)
    if camera.translation is None:  # on the head camera's link
        body = plant.GetBodyByName(HEAD_LINK)
        parent = plant.GetBodyFrameIdOrThrow(body.index())
        X_WL = plant.GetFrameByName(HEAD_LINK).CalcPoseInWorld(plant.CreateDefaultContext())
        X_PB = X_WL.inverse() @ RigidTransform(camera.pose())
    else:
        parent = scene_graph.world_frame_id()
        X_PB = RigidTransform(camera.pose())
    sensor = builder.AddNamedSystem(f"camera_{camera.name}", RgbdSensor(parent, X_PB, depth_camera, False))
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    to_cloud = builder.AddNamedSystem(f"cloud_{camera.name}", DepthImageToPointCloud(
        info, PixelType.kDepth32F, 1.0, BaseField.kXYZs))
    depth = sensor.depth_image_32F_output_port()
    if camera.noise is not None:
        noise = builder.AddNamedSystem(f"depth_noise_{camera.name}", DepthNoiseSystem(camera))
        builder.Connect(depth, noise.get_input_port())
        depth = noise.get_output_port()
    builder.Connect(depth, to_cloud.depth_image_input_port())
    builder.Connect(sensor.body_pose_in_world_output_port(), to_cloud.camera_pose_input_port())
    return sensor, to_cloud


def DepthNoiseSystem(camera: DepthCamera, seed: int = 0):
    """A ``LeafSystem``: a 32-bit depth image in, the same with ``camera.noise`` applied out
    (a new draw at every evaluation, seeded per system)."""
    from pydrake.common.value import AbstractValue
    from pydrake.systems.framework import LeafSystem
    from pydrake.systems.sensors import ImageDepth32F

    class _DepthNoise(LeafSystem):
        def __init__(self):
            super().__init__()
            self._rng = np.random.default_rng(seed)
            blank = AbstractValue.Make(ImageDepth32F(camera.width, camera.height))
            self.DeclareAbstractInputPort("depth_image", blank)
            self.DeclareAbstractOutputPort("depth_image", lambda: AbstractValue.Make(
                ImageDepth32F(camera.width, camera.height)), self._calc)

        def _calc(self, context, output):
            image = self.get_input_port().Eval(context)
            noisy = camera.noise.apply(np.array(image.data[:, :, 0], dtype=float), self._rng)
            out = output.get_mutable_value()
            out.mutable_data[:, :, 0] = noisy.astype(np.float32)

    return _DepthNoise()


class DepthRenderer:
    """Depth images of NICOL and a scene's cuboids from cameras, outside a diagram.

    ``DepthRenderer(scene, cameras)``; :meth:`observe` renders every camera with the arm at
    ``q`` (the arm is in the picture and hides what is behind it). A new scene needs a new
    renderer (the cuboids are in its plant); the first render pays VTK's set-up (~1.5 s).
    """

    def __init__(self, scene, cameras=(HEAD_CAMERA,)):
        from pydrake.planning import RobotDiagramBuilder

        self.cameras = tuple(cameras)
        if not self.cameras or not all(isinstance(c, DepthCamera) for c in self.cameras):
            raise InputError(f"cameras: expected one or more DepthCamera, got {cameras!r}")
        builder = RobotDiagramBuilder(time_step=0.0)
        _ensure_renderer(builder.scene_graph())
        self.model = build_robot_diagram(scene, builder=builder)
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()
        self.plant_context = self.model.plant.GetMyMutableContextFromRoot(self.context)
        self.sg_context = self.model.scene_graph.GetMyContextFromRoot(self.context)
        self._cams = [(c, _render_cameras(c)[1], c.pose()) for c in self.cameras]
        self.scene = scene

    def render(self, q, camera_index: int = 0) -> np.ndarray:
        """(H, W) depth (m; inf where nothing is within range) of one camera with the arm at ``q``."""
        from pydrake.math import RigidTransform

        self.model.plant.SetPositions(self.plant_context, self.model.instance, np.asarray(q, float))
        query = self.model.scene_graph.get_query_output_port().Eval(self.sg_context)
        cam, depth_camera, X_WC = self._cams[camera_index]
        image = query.RenderDepthImage(depth_camera, self.model.scene_graph.world_frame_id(), RigidTransform(X_WC))
        d = np.array(image.data[:, :, 0], dtype=float)
        d[(d <= 0) | (d < cam.near) | (d > cam.far)] = np.inf
        return d

    def observe(self, q, rng=None) -> list[Observation]:
        """Every camera's :class:`~nicol_drake.perception.Observation` with the arm at ``q``
        (each camera's depth noise applied when it has one)."""
        rng = np.random.default_rng(rng)
        out = []
        for k, (cam, _, X_WC) in enumerate(self._cams):
            d = self.render(q, k)
            if cam.noise is not None:
                d = cam.noise.apply(d, rng)
            out.append(Observation(d, cam, X_WC, np.array(q, float)))
        return out


_renderers: dict = {}


def perceive_scene(scene, q, settings=None, cameras=(HEAD_CAMERA,), rng=None, earlier=(), focus=None):
    """What ``cameras`` see of ``scene``'s cuboids with the arm at ``q``: a
    :class:`~nicol_drake.perception.Perceived` (renderers are kept for the last few scenes).

    ``earlier``: arm configurations at which the same cameras took earlier frames of the same
    scene (it has not changed since), fused with the frame at ``q``: e.g. ``(LOOK,)``, a frame
    with the arm out of the head camera's view, so what the arm hides at ``q`` is known.
    ``focus``: the configurations around whose arm the voxels are fine (default: ``q``; pass
    the query's start and goal)."""
    key = (Scene(scene.cuboids).to_json(), tuple(cameras))
    if key not in _renderers:
        if len(_renderers) >= 4:
            _renderers.pop(next(iter(_renderers)))
        _renderers[key] = DepthRenderer(Scene(scene.cuboids), cameras)
    q = validate_q(q, "q")
    obs = []
    for k, q_then in enumerate(earlier):
        obs += _renderers[key].observe(validate_q(q_then, f"earlier[{k}]", check_limits=True), rng)
    obs += _renderers[key].observe(q, rng)
    label = " + ".join(f"{c.name} camera" for c in cameras) + (f" ({len(earlier) + 1} frames)" if earlier else "")
    return perceive_depth(obs, settings, q=q, label=label, focus=(q,) if focus is None else focus)


__all__ = ["perceive_scene", "add_depth_camera", "DepthRenderer", "DepthNoiseSystem", "RENDERER"]
