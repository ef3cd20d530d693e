"""Static Meshcat HTML of NICOL and a scene (no server needs to stay up to view it)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .io import atomic_write_text
from .render import CAMERA_EYE, CAMERA_TARGET
from .robot import HOME, build_robot_diagram, validate_q

_meshcat = None


def get_meshcat():
    """One Meshcat instance per process (it serves on localhost while the process runs), its
    camera aimed at the right arm's workspace (:func:`aim_camera`)."""
    global _meshcat
    if _meshcat is None:
        from pydrake.geometry import Meshcat

        _meshcat = Meshcat()
    aim_camera(_meshcat)
    return _meshcat


#: Meshcat's camera sees 75 degrees vertically, the PNG's 45: from this share of the PNG camera's
#: distance to its target the workspace fills the browser window about as it fills the PNG.
_MESHCAT_DISTANCE = 0.75


def aim_camera(meshcat, eye=None, target=None) -> None:
    """Put Meshcat's camera at ``eye`` looking at ``target`` (world frame, m). By default it looks
    at the right arm's workspace along the view of :mod:`nicol_drake.render`'s PNG. A static HTML
    file written afterwards opens on that view; ``Delete()`` keeps it."""

    p_WT = np.asarray(CAMERA_TARGET if target is None else target, float)
    p_WE = (p_WT + _MESHCAT_DISTANCE * (np.asarray(CAMERA_EYE, float) - p_WT) if eye is None
            else np.asarray(eye, float))
    meshcat.SetCameraPose(p_WE, p_WT)


def write_scene_html(scene, q=None, out="scene.html", *, trajectory=None) -> Path:
    """Draw NICOL at ``q`` (default home) in ``scene`` and write a self-contained HTML file.

    With ``trajectory`` (a list of (t, q) pairs) the HTML holds an animation of the arm instead.
    """
    from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams, Role
    from pydrake.planning import RobotDiagramBuilder

    q = HOME if q is None else validate_q(q, "q", check_limits=True)
    meshcat = get_meshcat()
    meshcat.Delete()
    builder = RobotDiagramBuilder(time_step=0.0)
    model = build_robot_diagram(scene, builder=builder)
    params = MeshcatVisualizerParams(role=Role.kIllustration)
    viz = MeshcatVisualizer.AddToBuilder(builder.builder(), builder.scene_graph(), meshcat, params)
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = model.plant.GetMyMutableContextFromRoot(context)
    viz_context = viz.GetMyContextFromRoot(context)
    if trajectory:
        viz.StartRecording()
        for t, qt in trajectory:
            context.SetTime(float(t))
            model.plant.SetPositions(plant_context, np.asarray(qt, float))
            viz.ForcedPublish(viz_context)
        viz.StopRecording()
        viz.PublishRecording()
    else:
        model.plant.SetPositions(plant_context, q)
        viz.ForcedPublish(viz_context)

    draw_points(meshcat, scene)
    out = Path(out)
    atomic_write_text(out, meshcat.StaticHtml())
    return out


def draw_points(meshcat, scene, path: str = "scene/points") -> None:
    """Draw a scene's point sets into ``meshcat`` (each point at its ball's size)."""
    if scene is None or not scene.points:
        return
    from pydrake.geometry import Rgba
    from pydrake.perception import PointCloud

    for k, ps in enumerate(scene.points):
        cloud = PointCloud(len(ps))
        cloud.mutable_xyzs()[:] = ps.xyz.T
        meshcat.SetObject(f"{path}/{k}", cloud, point_size=float(2 * ps.radius), rgba=Rgba(0.9, 0.45, 0.1, 1.0))
