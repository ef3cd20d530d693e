"""The closed-loop diagram: :func:`build_closed_loop` and the :class:`ClosedLoop` handles it returns.

:func:`build_closed_loop` wires this diagram::

    GoalSequenceSource ──goal──▶ ┌──────────────────────┐ ──desired_state────────▶ ┌──────────────┐
    ConstantValueSource ─scene─▶ │    PlannerSystem     │ ──desired_acceleration─▶ │ Inverse-     │
                        ┌state─▶ └──────────────────────┘                          │ Dynamics-    │
                        │                                                           │ Controller   │
    MultibodyPlant ─────┴─state──────────────────────────────────────────────────▶ └──────┬───────┘
     (discrete, NICOL + scene)  ◀──applied_generalized_force──────────────────────────────┘

With ``cameras`` (:func:`build_closed_loop`), each camera is an ``RgbdSensor`` rendering the
simulated scene, its depth image (with the camera's depth noise, when it has one) turned into a
world-frame ``PointCloud`` by ``DepthImageToPointCloud`` and fed to the planner system's
``point_cloud`` input; the planner's ``scene`` input is then an empty scene: it plans against
what the cameras see (and the table), and Meshcat draws the clouds.

The NICOL URDF has no transmissions, so the simulated plant has no actuators: the controller's
generalized forces enter through the plant's ``applied_generalized_force`` port (its 8
generalized velocities are exactly the arm joints). ``InverseDynamicsController`` needs a fully
actuated model, so it gets its own continuous control plant of NICOL (no scene) with one
actuator per arm joint (:func:`~nicol_drake.systems.control_plant.make_control_plant`); it
computes ``tau = M(q) (a_d + kp (q_d - q) + kd (v_d - v) + ki ∫(q_d - q)) + C(q, v) v - tau_g(q)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.common.value import AbstractValue

from ..errors import InputError
from ..robot import NUM_JOINTS, build_robot_diagram
from ..scene import Scene
from ..timing import TimingSettings
from .control_plant import make_control_plant
from .goals import GoalSequenceSource
from .planner_system import PlannerSystem
from .scenario import ControllerConfig


@dataclass(eq=False)
class ClosedLoop:
    """A built closed-loop diagram and handles to its parts."""

    diagram: object
    plant: object
    scene_graph: object
    planner_system: PlannerSystem
    controller: object
    control_plant: object
    goal_source: GoalSequenceSource
    checker: object
    scene: object
    visualizer: object = None
    meshcat: object = None
    cameras: tuple = ()


def build_closed_loop(*, scene, planner, checker, goals, timing_checker=None,
                      controller: ControllerConfig | None = None,
                      timing: TimingSettings | None = None, time_step: float = 1e-3,
                      planner_period: float = 0.01, meshcat=None, cameras=(), perception=None) -> ClosedLoop:
    """Build the closed loop (see the module docstring).

    Args:
        scene: the :class:`~nicol_drake.scene.Scene` simulated (and fed to the planner system).
        planner: any planner bound to ``checker`` (``plan(q_start, q_goal)``).
        checker: the :class:`~nicol_drake.collision.CollisionChecker` of ``planner``.
        timing_checker: the checker that certifies the timed plans (default ``checker``).
        goals: ``[(time, q), ...]`` for :class:`GoalSequenceSource` (one pair: a constant goal).
        controller: gains (:class:`~nicol_drake.systems.scenario.ControllerConfig`).
        timing: the planner system's :class:`~nicol_drake.timing.TimingSettings`.
        time_step: the discrete plant's step (s).
        planner_period: the planner system's check period (s).
        meshcat: a ``Meshcat`` to draw into (illustration geometry), or ``None``.
        cameras: :class:`~nicol_drake.perception.DepthCamera` s whose clouds the planner plans
            against instead of the scene's cuboids (see the module docstring).
        perception: the :class:`~nicol_drake.perception.PerceptionSettings` of those clouds.
    """
    from pydrake.planning import RobotDiagramBuilder
    from pydrake.systems.controllers import InverseDynamicsController
    from pydrake.systems.primitives import ConstantValueSource

    if not time_step > 0:
        raise InputError(f"time_step: expected > 0 for a discrete plant, got {time_step!r}")
    controller = controller or ControllerConfig()
    robot_builder = RobotDiagramBuilder(time_step=time_step)
    model = build_robot_diagram(scene, builder=robot_builder)
    plant = model.plant
    builder = robot_builder.builder()

    control_plant = make_control_plant()
    ones = np.ones(NUM_JOINTS)
    idc = builder.AddNamedSystem("controller", InverseDynamicsController(
        control_plant, controller.kp * ones, controller.ki * ones, controller.kd * ones,
        bool(controller.feedforward_acceleration)))
    cameras = tuple(cameras)
    planner_system = builder.AddNamedSystem("planner", PlannerSystem(
        planner=planner, checker=checker, timing_checker=timing_checker, timing=timing,
        update_period=planner_period, perception=perception, cameras=cameras))
    goal_source = builder.AddNamedSystem("goal", GoalSequenceSource(goals))
    if cameras:
        from .camera import add_depth_camera

        known = Scene()  # the planner knows the table; the rest it sees
        clouds = []
        for camera, port in zip(cameras, planner_system.point_cloud_input_ports):
            _, to_cloud = add_depth_camera(builder, plant, robot_builder.scene_graph(), camera)
            builder.Connect(to_cloud.point_cloud_output_port(), port)
            clouds.append(to_cloud)
    else:
        known = scene
    scene_source = builder.AddNamedSystem("scene", ConstantValueSource(AbstractValue.Make(known)))

    builder.Connect(plant.get_state_output_port(), planner_system.state_input_port)
    builder.Connect(goal_source.goal_output_port, planner_system.goal_input_port)
    builder.Connect(scene_source.get_output_port(), planner_system.scene_input_port)
    builder.Connect(plant.get_state_output_port(), idc.get_input_port_estimated_state())
    builder.Connect(planner_system.desired_state_output_port, idc.get_input_port_desired_state())
    if controller.feedforward_acceleration:
        builder.Connect(planner_system.desired_acceleration_output_port, idc.get_input_port_desired_acceleration())
    builder.Connect(idc.get_output_port_control(), plant.get_applied_generalized_force_input_port())

    visualizer = None
    if meshcat is not None:
        from pydrake.geometry import MeshcatVisualizer, MeshcatVisualizerParams, Role

        visualizer = MeshcatVisualizer.AddToBuilder(builder, robot_builder.scene_graph(), meshcat,
                                                    MeshcatVisualizerParams(role=Role.kIllustration))
        if cameras:
            from pydrake.geometry import MeshcatPointCloudVisualizer

            for camera, to_cloud in zip(cameras, clouds):
                viz = builder.AddNamedSystem(f"cloud_visualizer_{camera.name}", MeshcatPointCloudVisualizer(
                    meshcat, f"cameras/{camera.name}", 0.1))
                viz.set_point_size(0.004)
                builder.Connect(to_cloud.point_cloud_output_port(), viz.cloud_input_port())
    diagram = robot_builder.Build()
    return ClosedLoop(diagram=diagram, plant=plant, scene_graph=model.scene_graph, planner_system=planner_system,
                      controller=idc, control_plant=control_plant, goal_source=goal_source, checker=checker,
                      scene=scene, visualizer=visualizer, meshcat=meshcat, cameras=cameras)
