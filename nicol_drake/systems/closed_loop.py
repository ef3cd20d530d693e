"""NICOL in closed loop: plant, inverse-dynamics controller, planner system, goal sources.

:func:`build_closed_loop` wires this diagram::

    GoalSequenceSource ──goal──▶ ┌──────────────────────┐ ──desired_state────────▶ ┌──────────────┐
    ConstantValueSource ─scene─▶ │DiffusionPlannerSystem│ ──desired_acceleration─▶ │ Inverse-     │
                        ┌state─▶ └──────────────────────┘                          │ Dynamics-    │
                        │                                                           │ Controller   │
    MultibodyPlant ─────┴─state──────────────────────────────────────────────────▶ └──────┬───────┘
     (discrete, NICOL + scene)  ◀──applied_generalized_force──────────────────────────────┘

The NICOL URDF has no transmissions, so the simulated plant has no actuators: the controller's
generalized forces enter through the plant's ``applied_generalized_force`` port (its 8
generalized velocities are exactly the arm joints). ``InverseDynamicsController`` needs a fully
actuated model, so it gets its own continuous control plant of NICOL (no scene) with one
actuator per arm joint (:func:`make_control_plant`); it computes
``tau = M(q) (a_d + kp (q_d - q) + kd (v_d - v) + ki ∫(q_d - q)) + C(q, v) v - tau_g(q)``.

:func:`simulate_closed_loop` runs a built loop with Drake's ``Simulator`` and samples it every
``sample_period``: the executed and desired joint positions, the planner status, and the
scene graph's point-pair penetrations between the moving arm links and anything else (collision
filtered pairs, i.e. NICOL's own filtered self pairs, never show up). :func:`run_closed_loop`
does all of it for a :class:`~nicol_drake.systems.scenario.Scenario`, and optionally records a
Meshcat animation into a static HTML file; :func:`plot_joint_trajectories` draws planned vs
executed joint trajectories into a PNG.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from ..errors import InputError
from ..robot import ARM_BODIES, ARM_JOINT_NAMES, NUM_JOINTS, build_robot_diagram, validate_q
from ..timing import TimingSettings
from .planner_system import DiffusionPlannerSystem, PlannerState
from .scenario import ControllerConfig, Scenario, load_scenario, make_checker, make_planner

logger = logging.getLogger(__name__)

#: Kinds of contact the report distinguishes: the arm against a scene cuboid, against NICOL's
#: fixed parts (table plate and frame, torso, head, the welded left arm), or arm link against
#: arm link (pairs that are not collision-filtered).
CONTACT_KINDS = ("obstacle", "fixed", "self")


class GoalSequenceSource(LeafSystem):
    """A piecewise-constant goal: ``goals[i][1]`` from time ``goals[i][0]`` until the next.

    .. pydrake_system::

        name: GoalSequenceSource
        output_ports:
        - goal

    Output ports:
        goal: (8,) the goal joint positions in force at the context time (the first goal
            before its time).

    Args:
        goals: ``[(time, q (8,)), ...]`` with increasing times.
    """

    def __init__(self, goals):
        super().__init__()
        goals = list(goals)
        if not goals:
            raise InputError("goals: expected at least one (time, q) pair")
        self._times = np.array([float(t) for t, _ in goals])
        if np.any(np.diff(self._times) <= 0) or not np.all(np.isfinite(self._times)):
            raise InputError(f"goals: times must be finite and increasing, got {self._times.tolist()}")
        self._goals = np.array([validate_q(q, f"goals[{i}]") for i, (_, q) in enumerate(goals)])
        self.goal_output_port = self.DeclareVectorOutputPort(
            "goal", NUM_JOINTS, self._calc_goal, prerequisites_of_calc={self.time_ticket()})

    def goal_at(self, t: float) -> np.ndarray:
        i = max(0, int(np.searchsorted(self._times, t, side="right")) - 1)
        return self._goals[i].copy()

    def _calc_goal(self, context, output):
        output.SetFromVector(self.goal_at(context.get_time()))


def make_control_plant():
    """A continuous ``MultibodyPlant`` of NICOL alone with one actuator per arm joint (for the
    inverse-dynamics controller; the URDF itself declares no transmissions)."""
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant

    from ..resources import NICOL_URDF_URL, configure_parser

    plant = MultibodyPlant(time_step=0.0)
    parser = Parser(plant)
    configure_parser(parser)
    parser.AddModelsFromUrl(NICOL_URDF_URL)
    for name in ARM_JOINT_NAMES:
        plant.AddJointActuator(f"{name}_actuator", plant.GetJointByName(name))
    plant.Finalize()
    return plant


@dataclass(eq=False)
class ClosedLoop:
    """A built closed-loop diagram and handles to its parts."""

    diagram: object
    plant: object
    scene_graph: object
    planner_system: DiffusionPlannerSystem
    controller: object
    control_plant: object
    goal_source: GoalSequenceSource
    checker: object
    scene: object
    visualizer: object = None
    meshcat: object = None

    def planner_state(self, root_context) -> PlannerState:
        return self.planner_system.get_planner_state(self.planner_system.GetMyContextFromRoot(root_context))


def build_closed_loop(*, scene, planner, checker, goals, timing_checker=None,
                      controller: ControllerConfig | None = None,
                      timing: TimingSettings | None = None, time_step: float = 1e-3,
                      planner_period: float = 0.01, meshcat=None) -> ClosedLoop:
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
    planner_system = builder.AddNamedSystem("planner", DiffusionPlannerSystem(
        planner=planner, checker=checker, timing_checker=timing_checker, timing=timing,
        update_period=planner_period))
    goal_source = builder.AddNamedSystem("goal", GoalSequenceSource(goals))
    scene_source = builder.AddNamedSystem("scene", ConstantValueSource(AbstractValue.Make(scene)))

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
    diagram = robot_builder.Build()
    return ClosedLoop(diagram=diagram, plant=plant, scene_graph=model.scene_graph, planner_system=planner_system,
                      controller=idc, control_plant=control_plant, goal_source=goal_source, checker=checker,
                      scene=scene, visualizer=visualizer, meshcat=meshcat)


# --- report ------------------------------------------------------------------------------------
@dataclass
class ContactRecord:
    """Contact of a moving arm link (``body_a``) with ``body_b`` over the sampled steps."""

    kind: str
    body_a: str
    body_b: str
    first_time: float
    last_time: float
    max_depth: float
    num_samples: int


@dataclass(eq=False)
class ClosedLoopReport:
    """What happened in one closed-loop run (simulated times in s, angles in rad).

    Attributes:
        goal_reached: ``final_error <= goal_tolerance``.
        final_error: Euclidean norm of ``q(end) - final goal``.
        max_tracking_error: largest Euclidean norm of ``q - q_desired`` over the samples.
        arm_contact: any contact of the arm with a scene obstacle or NICOL's fixed parts
            (table included) at a sampled step.
        self_contact: any contact between two moving arm links (not collision-filtered).
        contacts: one :class:`ContactRecord` per body pair in contact.
        execution_time: simulated time at which the last successful plan's trajectory ends
            (``nan`` without one).
        settle_time: first sample time from which ``||q - final goal|| <= goal_tolerance``
            holds to the end (``nan`` when it never does).
        duration: simulated seconds.
        wall_time: wall-clock seconds of the simulation, planning included.
        num_plans / num_replans: planning attempts / attempts after the initial one.
        planning_times / timing_times: wall-clock seconds of each attempt in the planner and
            in TOPPRA timing.
        plan_statuses / plan_times / plan_durations / plan_deviations: per attempt.
        final_status: the planner system's status at the end.
        times, q, q_desired: the samples (N,), (N, 8), (N, 8).
        final_goal: (8,).
    """

    goal_reached: bool
    final_error: float
    goal_tolerance: float
    max_tracking_error: float
    arm_contact: bool
    self_contact: bool
    contacts: list[ContactRecord]
    execution_time: float
    settle_time: float
    duration: float
    wall_time: float
    num_plans: int
    num_replans: int
    planning_times: list[float]
    timing_times: list[float]
    plan_statuses: list[str]
    plan_times: list[float]
    plan_durations: list[float]
    plan_deviations: list[float]
    final_status: str
    final_goal: np.ndarray
    times: np.ndarray = field(repr=False, default_factory=lambda: np.zeros(0))
    q: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, NUM_JOINTS)))
    q_desired: np.ndarray = field(repr=False, default_factory=lambda: np.zeros((0, NUM_JOINTS)))

    def to_dict(self) -> dict:
        """The scalar results (no sample arrays), JSON-able."""
        return {
            "goal_reached": bool(self.goal_reached), "final_error": float(self.final_error),
            "goal_tolerance": float(self.goal_tolerance), "max_tracking_error": float(self.max_tracking_error),
            "arm_contact": bool(self.arm_contact), "self_contact": bool(self.self_contact),
            "contacts": [vars(c) for c in self.contacts], "execution_time": float(self.execution_time),
            "settle_time": float(self.settle_time), "duration": float(self.duration),
            "wall_time": float(self.wall_time), "num_plans": int(self.num_plans),
            "num_replans": int(self.num_replans), "planning_times": [float(t) for t in self.planning_times],
            "timing_times": [float(t) for t in self.timing_times], "plan_statuses": list(self.plan_statuses),
            "plan_times": [float(t) for t in self.plan_times],
            "plan_durations": [float(t) for t in self.plan_durations],
            "plan_deviations": [float(t) for t in self.plan_deviations], "final_status": self.final_status,
        }

    def summary(self) -> str:
        """A few human-readable lines."""
        lines = [
            f"goal reached: {'yes' if self.goal_reached else 'NO'} (final joint error {self.final_error:.3g} rad, "
            f"tolerance {self.goal_tolerance:g})",
            f"max tracking error: {self.max_tracking_error:.3g} rad",
            f"arm contact with obstacles/table: {'YES' if self.arm_contact else 'none'}; "
            f"self contact: {'YES' if self.self_contact else 'none'}",
        ]
        for c in self.contacts:
            lines.append(f"  {c.kind}: {c.body_a} - {c.body_b} at t = {c.first_time:.2f}..{c.last_time:.2f} s, "
                         f"depth up to {1e3 * c.max_depth:.1f} mm")
        lines += [
            f"execution time: {self.execution_time:.2f} s (settled at {self.settle_time:.2f} s) of "
            f"{self.duration:.2f} s simulated in {self.wall_time:.2f} s wall",
            f"plans: {self.num_plans} ({self.num_replans} re-plans); final status {self.final_status!r}",
        ]
        for i, (t, st, pt, tt, d, dev) in enumerate(zip(self.plan_times, self.plan_statuses, self.planning_times,
                                                         self.timing_times, self.plan_durations,
                                                         self.plan_deviations)):
            lines.append(f"  plan {i} at t = {t:.2f} s: {st}, planning {1e3 * pt:.1f} ms, timing {1e3 * tt:.1f} ms, "
                         f"duration {d:.2f} s, deviation {dev:.4f} rad")
        return "\n".join(lines)


class _ContactMonitor:
    """Classifies the scene graph's point-pair penetrations by the bodies involved."""

    def __init__(self, loop: ClosedLoop):
        plant = loop.plant
        self._plant = plant
        self._arm = {plant.GetBodyByName(name).index() for name in ARM_BODIES}
        self._world = plant.world_body().index()
        self.records: dict[tuple[str, str], ContactRecord] = {}

    def sample(self, t: float, query_object) -> None:
        inspector = query_object.inspector()
        for pair in query_object.ComputePointPairPenetration():
            body_a = self._plant.GetBodyFromFrameId(inspector.GetFrameId(pair.id_A))
            body_b = self._plant.GetBodyFromFrameId(inspector.GetFrameId(pair.id_B))
            if body_a.index() not in self._arm:
                body_a, body_b, id_b = body_b, body_a, pair.id_A
            else:
                id_b = pair.id_B
            if body_a.index() not in self._arm:
                continue  # two fixed bodies (filtered in practice)
            if body_b.index() in self._arm:
                kind, name_b = "self", body_b.name()
            elif body_b.index() == self._world:
                kind, name_b = "obstacle", inspector.GetName(id_b)
            else:
                kind, name_b = "fixed", body_b.name()
            key = (body_a.name(), name_b)
            record = self.records.get(key)
            if record is None:
                self.records[key] = ContactRecord(kind, body_a.name(), name_b, t, t, float(pair.depth), 1)
            else:
                record.last_time = t
                record.max_depth = max(record.max_depth, float(pair.depth))
                record.num_samples += 1


def simulate_closed_loop(loop: ClosedLoop, *, q_start, duration: float, sample_period: float = 0.01,
                         goal_tolerance: float = 0.01, final_goal=None, record: bool = False) -> ClosedLoopReport:
    """Simulate ``loop`` from ``q_start`` at rest for ``duration`` seconds; sample, check contacts.

    ``final_goal`` defaults to the goal source's last goal. With ``record`` and a visualizer, the
    Meshcat animation is recorded (publish it with ``loop.visualizer.PublishRecording()``).
    """
    from pydrake.systems.analysis import Simulator

    q_start = validate_q(q_start, "q_start", check_limits=True)
    if not duration > 0 or not sample_period > 0:
        raise InputError(f"duration/sample_period: expected > 0, got {duration!r}, {sample_period!r}")
    final_goal = loop.goal_source.goal_at(np.inf) if final_goal is None else validate_q(final_goal, "final_goal")
    simulator = Simulator(loop.diagram)
    root = simulator.get_mutable_context()
    plant_context = loop.plant.GetMyMutableContextFromRoot(root)
    loop.plant.SetPositions(plant_context, q_start)
    loop.plant.SetVelocities(plant_context, np.zeros(NUM_JOINTS))
    planner_context = loop.planner_system.GetMyContextFromRoot(root)
    sg_context = loop.scene_graph.GetMyContextFromRoot(root)
    query_port = loop.scene_graph.get_query_output_port()
    desired_port = loop.planner_system.desired_state_output_port
    monitor = _ContactMonitor(loop)
    if record and loop.visualizer is not None:
        loop.visualizer.StartRecording()

    times, qs, qds = [], [], []

    def sample():
        t = root.get_time()
        times.append(t)
        qs.append(loop.plant.GetPositions(plant_context).copy())
        qds.append(np.asarray(desired_port.Eval(planner_context))[:NUM_JOINTS].copy())
        monitor.sample(t, query_port.Eval(sg_context))

    wall_begin = time.perf_counter()
    simulator.Initialize()
    sample()
    n = int(np.ceil(duration / sample_period - 1e-9))
    for k in range(1, n + 1):
        simulator.AdvanceTo(min(k * sample_period, duration))
        sample()
    wall_time = time.perf_counter() - wall_begin
    if record and loop.visualizer is not None:
        loop.visualizer.StopRecording()

    state = loop.planner_system.get_planner_state(planner_context)
    status = loop.planner_system.status_output_port.Eval(planner_context)
    times, qs, qds = np.array(times), np.array(qs), np.array(qds)
    errors_to_goal = np.linalg.norm(qs - final_goal, axis=1)
    final_error = float(errors_to_goal[-1])
    outside = np.flatnonzero(errors_to_goal > goal_tolerance)
    if final_error > goal_tolerance:
        settle_time = float("nan")
    else:
        settle_time = float(times[outside[-1] + 1]) if outside.size else float(times[0])
    successes = [p for p in state.history if p.success]
    contacts = sorted(monitor.records.values(), key=lambda c: c.first_time)
    history = state.history
    return ClosedLoopReport(
        goal_reached=final_error <= goal_tolerance, final_error=final_error, goal_tolerance=float(goal_tolerance),
        max_tracking_error=float(np.linalg.norm(qs - qds, axis=1).max()),
        arm_contact=any(c.kind != "self" for c in contacts), self_contact=any(c.kind == "self" for c in contacts),
        contacts=contacts, execution_time=successes[-1].end_time if successes else float("nan"),
        settle_time=settle_time, duration=float(times[-1]), wall_time=wall_time, num_plans=len(history),
        num_replans=state.num_replans, planning_times=[p.planning_time for p in history],
        timing_times=[p.timing_time for p in history], plan_statuses=[p.status for p in history],
        plan_times=[p.start_time for p in history], plan_durations=[p.duration for p in history],
        plan_deviations=[p.timed.max_deviation if p.timed is not None else float("nan") for p in history],
        final_status=str(status), final_goal=final_goal, times=times, q=qs, q_desired=qds)


def run_closed_loop(scenario, *, planner=None, checker=None, timing_checker=None, meshcat_html=None,
                    duration: float | None = None) -> ClosedLoopReport:
    """Build and simulate a scenario; the reusable entry point of ``simulate`` and ``demo``.

    Args:
        scenario: a :class:`~nicol_drake.systems.scenario.Scenario` or a path/name for
            :func:`~nicol_drake.systems.scenario.load_scenario`.
        planner: a planner object to use instead of the scenario's (it must be bound to
            ``checker``).
        checker: the planner's :class:`~nicol_drake.collision.CollisionChecker` (default: a
            new one with the scenario's ``planner.edge_step`` and ``planner.padding``).
        timing_checker: the checker that certifies the timed plans (default: a new, unpadded
            one; the scene is set on both by the planner system).
        meshcat_html: write a static Meshcat HTML animation of the run to this path.
        duration: simulate this long instead of ``scenario.duration``.
    """
    from ..collision import CollisionChecker

    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    if planner is not None and checker is None:
        checker = getattr(planner, "checker", None)
        if checker is None:
            raise InputError("checker: pass the CollisionChecker the given planner is bound to")
    checker = checker or make_checker(scenario.planner)
    timing_checker = timing_checker or CollisionChecker()
    planner = planner or make_planner(scenario.planner, checker)
    scene = scenario.make_scene()
    meshcat = None
    if meshcat_html:
        from ..visualization import get_meshcat

        meshcat = get_meshcat()
        meshcat.Delete()
        meshcat.DeleteRecording()
    loop = build_closed_loop(scene=scene, planner=planner, checker=checker, timing_checker=timing_checker,
                             goals=scenario.goal_sequence(),
                             controller=scenario.controller, timing=scenario.timing_settings(),
                             time_step=scenario.time_step, planner_period=scenario.planner_period,
                             meshcat=meshcat)
    report = simulate_closed_loop(loop, q_start=scenario.start_q(), duration=duration or scenario.duration,
                                  sample_period=scenario.sample_period, goal_tolerance=scenario.goal_tolerance,
                                  record=meshcat is not None)
    if meshcat is not None:
        loop.visualizer.PublishRecording()
        from ..io import atomic_write_text

        atomic_write_text(Path(meshcat_html), meshcat.StaticHtml())
    return report


def plot_joint_trajectories(report: ClosedLoopReport, out) -> Path:
    """Write a PNG of the planned (desired) and executed joint positions, one panel per joint,
    with the planning times marked."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 9), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(4, 2, sharex=True).reshape(-1)
    for j, ax in enumerate(axes):
        ax.plot(report.times, report.q_desired[:, j], "--", color="tab:blue", label="planned")
        ax.plot(report.times, report.q[:, j], "-", color="tab:orange", alpha=0.8, label="executed")
        ax.axhline(report.final_goal[j], color="tab:green", lw=0.8, ls=":", label="goal")
        for t in report.plan_times:
            ax.axvline(t, color="grey", lw=0.6, ls=":")
        ax.set_ylabel(f"{ARM_JOINT_NAMES[j]} (rad)")
    for ax in axes[-2:]:
        ax.set_xlabel("time (s)")
    axes[0].legend(loc="best", fontsize="small")
    fig.suptitle(f"final error {report.final_error:.4f} rad, max tracking error {report.max_tracking_error:.4f} rad, "
                 f"{report.num_replans} re-plans")
    from ..io import atomic_path

    out = Path(out)
    with atomic_path(out, ".png") as tmp:
        fig.savefig(tmp, dpi=100)
    return out


__all__ = ["GoalSequenceSource", "ClosedLoop", "ClosedLoopReport", "ContactRecord", "build_closed_loop",
           "simulate_closed_loop", "run_closed_loop", "plot_joint_trajectories", "make_control_plant",
           "CONTACT_KINDS"]
