"""Pictures of NICOL in a scene, rendered by Drake's VTK renderer (no display needed).

:func:`render_plan` draws the project's Drake model (table, frame, NICOL) and a scene's cuboids
from a camera aimed at the right arm's workspace: the arm solid at the start, tinted copies of it
("ghosts") at poses along the plan and at the goal, and the path of the hand (the origin of
:data:`~nicol_drake.robot.ik.HAND_FRAME`) as a line, all in one PNG. Every ghost is a render of the same
model at its pose; its arm pixels (found in the label image) are blended over the start image
where the depth image says they are in front of what the start image shows.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import InputError
from .io import atomic_path
from .robot import ARM_JOINT_NAMES, build_robot_diagram, validate_configs, validate_q
from .robot.ik import HAND_FRAME
from .validate import integer

#: The view of the right arm's workspace (world frame, m) shared by the PNG and the Meshcat replay.
CAMERA_EYE = (2.2, -0.7, 1.95)
CAMERA_TARGET = (0.45, -0.3, 1.0)

#: Arm colours (RGB, 0-1): the start, poses along the plan, the goal.
_START_TINT = (0.95, 0.55, 0.1)
_ALONG_TINT = (0.3, 0.55, 0.95)
_GOAL_TINT = (0.15, 0.8, 0.3)
_PATH_COLOR = (250, 220, 40)


def camera_pose(eye=CAMERA_EYE, target=CAMERA_TARGET):
    """``X_WC`` (a ``RigidTransform``) of a camera at ``eye`` looking at ``target``, image up as
    close to world +z as the view allows. Drake's camera frame looks along +z with +y down."""
    from pydrake.math import RigidTransform, RotationMatrix

    p_WE = np.asarray(eye, float).reshape(-1)
    p_WT = np.asarray(target, float).reshape(-1)
    for name, p in (("eye", p_WE), ("target", p_WT)):
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise InputError(f"{name}: expected 3 finite numbers, got {p.tolist()}")
    forward = p_WT - p_WE
    if np.linalg.norm(forward) < 1e-6:
        raise InputError(f"eye: the camera at {p_WE.tolist()} sits on its target")
    forward /= np.linalg.norm(forward)
    up = np.array([0.0, 0.0, 1.0]) if abs(forward[2]) < 0.99 else np.array([1.0, 0.0, 0.0])
    right = np.cross(forward, up)
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    return RigidTransform(RotationMatrix(np.column_stack([right, down, forward])), p_WE)


class _Renderer:
    """NICOL and a scene in a diagram with a VTK renderer; renders colour, label and depth
    images of the model at a given arm configuration."""

    def __init__(self, scene, *, width: int, height: int, fov_y: float, X_WC):
        from pydrake.geometry import (
            ClippingRange,
            ColorRenderCamera,
            DepthRange,
            DepthRenderCamera,
            MakeRenderEngineVtk,
            RenderCameraCore,
            RenderEngineVtkParams,
        )
        from pydrake.math import RigidTransform
        from pydrake.planning import RobotDiagramBuilder
        from pydrake.systems.sensors import CameraInfo


        builder = RobotDiagramBuilder(time_step=0.0)
        builder.scene_graph().AddRenderer("vtk", MakeRenderEngineVtk(RenderEngineVtkParams()))
        self.model = build_robot_diagram(scene, builder=builder)
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()
        plant = self.model.plant
        self.plant_context = plant.GetMyMutableContextFromRoot(self.context)
        self.scene_graph_context = self.model.scene_graph.GetMyContextFromRoot(self.context)
        self.info = CameraInfo(width, height, fov_y)
        core = RenderCameraCore("vtk", self.info, ClippingRange(0.05, 20.0), RigidTransform())
        self.color_camera = ColorRenderCamera(core, False)
        self.depth_camera = DepthRenderCamera(core, DepthRange(0.05, 20.0))
        self.X_WC = X_WC
        self.world_frame = self.model.scene_graph.world_frame_id()
        joints = [plant.GetJointByName(name, self.model.instance).index() for name in ARM_JOINT_NAMES]
        #: the plant labels every body's geometry with the body's index
        self.arm_labels = np.array(sorted(int(b) for b in plant.GetBodiesKinematicallyAffectedBy(joints)))

    def render(self, q):
        """(rgb (H, W, 3) uint8, label (H, W) int, depth (H, W) float m) at arm configuration q."""
        self.model.plant.SetPositions(self.plant_context, q)
        query = self.model.scene_graph.get_query_output_port().Eval(self.scene_graph_context)
        color = query.RenderColorImage(self.color_camera, self.world_frame, self.X_WC)
        label = query.RenderLabelImage(self.color_camera, self.world_frame, self.X_WC)
        depth = query.RenderDepthImage(self.depth_camera, self.world_frame, self.X_WC)
        return (np.array(color.data[:, :, :3], dtype=np.uint8), np.array(label.data[:, :, 0], dtype=int),
                np.array(depth.data[:, :, 0], dtype=float))

    def hand_points(self, Q) -> np.ndarray:
        """(N, 3): the hand point in the world at each row of Q (N, 8)."""

        plant = self.model.plant
        context = plant.CreateDefaultContext()
        frame = plant.GetFrameByName(HAND_FRAME)
        points = []
        for q in Q:
            plant.SetPositions(context, q)
            points.append(frame.CalcPoseInWorld(context).translation())
        return np.array(points).reshape(-1, 3)

    def project(self, p_W) -> np.ndarray:
        """(N, 3): pixel column, pixel row and depth along the camera's axis of world points (N, 3)."""
        p_C = (self.X_WC.inverse().GetAsMatrix4() @ np.c_[p_W, np.ones(len(p_W))].T)[:3].T
        z = p_C[:, 2]
        u = self.info.focal_x() * p_C[:, 0] / z + self.info.center_x()
        v = self.info.focal_y() * p_C[:, 1] / z + self.info.center_y()
        return np.c_[u, v, z]


def _resample(path: np.ndarray, n: int) -> np.ndarray:
    """(n, 8): configurations at equal joint-space arc length along the polyline ``path``."""
    if len(path) == 1:
        return np.repeat(path, n, axis=0)
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))]
    if s[-1] <= 0:
        return np.repeat(path[:1], n, axis=0)
    targets = np.linspace(0.0, s[-1], n)
    return np.column_stack([np.interp(targets, s, path[:, j]) for j in range(path.shape[1])])


def _blend_ghost(image, base_depth, renderer, rgb, label, depth, tint, alpha):
    """Blend the arm pixels of one render (tinted) into ``image`` where they lie in front of
    ``base_depth`` (``None``: everywhere the arm is)."""
    mask = np.isin(label, renderer.arm_labels)
    if base_depth is not None:
        mask &= depth < base_depth - 1e-4
    tinted = 0.45 * rgb.astype(float) + 0.55 * 255.0 * np.asarray(tint)
    image[mask] = (1 - alpha) * image[mask] + alpha * tinted[mask]


def _draw_overlay(image: np.ndarray, base_depth, hand_uvz, title, legend):
    """The image with the hand's path (thin where something hides it), a title and a legend."""
    from PIL import Image, ImageDraw, ImageFont

    picture = Image.fromarray(np.clip(image, 0, 255).astype(np.uint8))
    draw = ImageDraw.Draw(picture)
    height, width = base_depth.shape
    if len(hand_uvz):
        cols = np.clip(np.round(hand_uvz[:, 0]).astype(int), 0, width - 1)
        rows = np.clip(np.round(hand_uvz[:, 1]).astype(int), 0, height - 1)
        visible = hand_uvz[:, 2] <= base_depth[rows, cols] + 0.02
        segments = [([tuple(hand_uvz[i, :2]), tuple(hand_uvz[i + 1, :2])], visible[i] and visible[i + 1])
                    for i in range(len(hand_uvz) - 1)]
        for segment, seen in segments:  # a dark outline first, where the path is in view
            if seen:
                draw.line(segment, fill=(40, 30, 0), width=7)
        for segment, seen in segments:
            draw.line(segment, fill=_PATH_COLOR, width=4 if seen else 2)
        for (u, v, _), color in ((hand_uvz[0], (255, 255, 255)), (hand_uvz[-1], _tint_rgb(_GOAL_TINT))):
            draw.ellipse([u - 6, v - 6, u + 6, v + 6], fill=color, outline=(0, 0, 0), width=2)
    try:
        font = ImageFont.load_default(size=16)
    except (TypeError, OSError):  # an older Pillow, or one built without FreeType
        font = ImageFont.load_default()
    lines = ([(title, None)] if title else []) + legend
    box_width = max(draw.textlength(text, font=font) + (22 if color is not None else 0) for text, color in lines)
    backdrop = Image.new("RGBA", picture.size, (0, 0, 0, 0))
    ImageDraw.Draw(backdrop).rectangle([4, 4, 20 + box_width, 12 + 22 * len(lines)], fill=(255, 255, 255, 190))
    picture = Image.alpha_composite(picture.convert("RGBA"), backdrop).convert("RGB")
    draw = ImageDraw.Draw(picture)
    y = 10
    for text, color in lines:
        x = 12
        if color is not None:
            draw.rectangle([x, y + 3, x + 14, y + 15], fill=color, outline=(0, 0, 0))
            x += 22
        draw.text((x, y), text, fill=(20, 20, 20), font=font)
        y += 22
    return picture


def _tint_rgb(tint) -> tuple:
    return tuple(int(round(255 * c)) for c in tint)


def render_plan(scene, q_start, out="render.png", *, path=None, q_goal=None, ghosts: int = 3,
                width: int = 960, height: int = 600, fov_y_deg: float = 45.0, eye=CAMERA_EYE,
                target=CAMERA_TARGET, title: str | None = None) -> Path:
    """Render NICOL in ``scene`` at ``q_start`` with the planned motion, write a PNG to ``out``.

    Args:
        scene: a :class:`~nicol_drake.scene.Scene` (or ``None`` for the bare table).
        q_start: (8,) the arm's start configuration, drawn solid (tinted orange).
        path: (N, 8) the planned path from start to goal (a dense path or keypoints); ``ghosts``
            poses at equal joint-space distances along it are drawn tinted blue, its last row as
            the goal (green), and the hand's path as a yellow line. ``None``: no plan (only ``q_goal`` is drawn).
        q_goal: (8,) the goal, drawn (green) when ``path`` is ``None``.
        ghosts: how many poses between start and goal to draw (0 or more).
        width, height: image size in pixels; ``fov_y_deg`` the vertical field of view.
        eye, target: the camera's position and the point it looks at (world frame, m).
        title: a line of text drawn in the top-left corner.

    Returns the path of the PNG (written atomically).
    """

    q_start = validate_q(q_start, "q_start", check_limits=True)
    if path is not None:
        path = validate_configs(path, "path")
        if len(path) == 0:
            raise InputError("path: expected at least one configuration, got an empty path")
    if q_goal is not None:
        q_goal = validate_q(q_goal, "q_goal", check_limits=True)
    for name, value, low, high in (("width", width, 16, 4096), ("height", height, 16, 4096), ("ghosts", ghosts, 0, 64)):
        integer(name, value, low=low, high=high, error=InputError)
    if not (isinstance(fov_y_deg, (int, float)) and 1.0 <= fov_y_deg <= 170.0):
        raise InputError(f"fov_y_deg: expected a number of degrees in [1, 170], got {fov_y_deg!r}")

    X_WC = camera_pose(eye, target)
    renderer = _Renderer(scene, width=int(width), height=int(height), fov_y=np.deg2rad(fov_y_deg), X_WC=X_WC)
    start = renderer.render(q_start)
    base_depth = start[2]
    image = start[0].astype(float)
    _blend_ghost(image, None, renderer, *start, _START_TINT, alpha=0.8)
    legend = [("start", _tint_rgb(_START_TINT))]
    hand_uvz = np.zeros((0, 3))
    if path is not None:
        along = _resample(path, ghosts + 2)[1:-1]
        for q in along:
            _blend_ghost(image, base_depth, renderer, *renderer.render(q), _ALONG_TINT, alpha=0.4)
        if len(along):
            legend.append((f"{len(along)} poses along the plan", _tint_rgb(_ALONG_TINT)))
        goal = path[-1]
        hand_points = renderer.hand_points(_resample(path, 200))
        hand_uvz = renderer.project(hand_points)
        hand_uvz = hand_uvz[hand_uvz[:, 2] > 0.05]
        legend.append(("hand path", _PATH_COLOR))
    else:
        goal = q_goal
    if goal is not None:
        _blend_ghost(image, base_depth, renderer, *renderer.render(goal), _GOAL_TINT, alpha=0.85)
        legend.append(("goal", _tint_rgb(_GOAL_TINT)))
    picture = _draw_overlay(image, base_depth, hand_uvz, title, legend)
    out = Path(out)
    with atomic_path(out, suffix=".png") as tmp:
        picture.save(tmp, format="PNG")
    return out


__all__ = ["CAMERA_EYE", "CAMERA_TARGET", "camera_pose", "render_plan"]
