"""Static Meshcat HTML of NICOL and a scene (no server needs to stay up to view it)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .robot import HOME, build_robot_diagram, validate_q

_meshcat = None


def get_meshcat():
    """One Meshcat instance per process (it serves on localhost while the process runs)."""
    global _meshcat
    if _meshcat is None:
        from pydrake.geometry import Meshcat

        _meshcat = Meshcat()
    return _meshcat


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
    from .io import atomic_write_text

    out = Path(out)
    atomic_write_text(out, meshcat.StaticHtml())
    return out
