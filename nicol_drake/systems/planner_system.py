"""A Drake ``LeafSystem`` that plans, times and serves arm motions: :class:`PlannerSystem`.

The system wraps any planner of the project -- hybrid, diffusion or numeric, built from a
:class:`~nicol_drake.planning.PlannerSpec` or passed in ready-made -- that keeps the contract of
:class:`~nicol_drake.planning.Planner`: ``plan(q_start, q_goal) -> PlanResult``.
The planner is bound to a :class:`~nicol_drake.collision.CollisionChecker`; the system passes
the ``scene`` input to that checker (``checker.set_scene``) before it plans, and times the path
with :func:`nicol_drake.timing.time_parameterize`, whose spline is certified by
``timing_checker`` (by default the same checker; a planner checker with some padding and an
unpadded timing checker leave the padding as a margin, see :mod:`nicol_drake.timing`). A plan's
``certified`` says the timed motion keeps the checker's clearance floor everywhere.

Planning happens in events, never in output calculations: an initialization event plans from
the ``state`` input to the ``goal`` input, and a periodic event re-plans when the goal (or the
scene) input changed since the last attempt. The current :class:`ExecutionPlan` and the history
of attempts are the system's abstract state; the outputs only evaluate them. Planning is
instantaneous in simulated time: a plan made at time ``t`` starts at ``t`` (its wall-clock cost
is recorded in the plan).

A re-plan while the arm moves brakes first: the reference keeps to the current trajectory's
path and slows to rest as fast as the limits allow (:func:`nicol_drake.timing.brake`), and the
new plan starts where the brake stops. So the reference's position and velocity are continuous
at the splice, its acceleration stays within the limits, and everything it visits is certified:
the brake is a piece of the path already executed towards, certified again against the scene of
the re-plan (``ExecutionPlan.lead_in``). At rest (the first plan, after arriving or after a
failed attempt) a plan starts from the measured position, as before.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem

from ..errors import InputError
from ..perception import DepthCamera, Observation, PerceptionSettings, perceive_points
from ..perception.camera import depth_from_points
from ..planning.registry import PlannerSpec, make_planner
from ..planning.result import PlanResult
from ..robot import ARM_LOWER, ARM_UPPER, NUM_JOINTS, validate_q
from ..scene import Scene
from ..timing import TimedPlan, TimingSettings, brake, import_toppra, time_parameterize
from ..validate import number

logger = logging.getLogger(__name__)

#: Values of the ``status`` output besides the failure statuses of planners and timing.
SYSTEM_STATUSES = ("idle", "moving", "arrived")
#: Why a plan was made.
TRIGGERS = ("initial", "goal", "scene")


def _frozen(a) -> np.ndarray:
    arr = np.array(a, dtype=float)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class ExecutionPlan:
    """One planning attempt and what the arm does because of it (immutable).

    Attributes:
        index: 0 for the initial plan, 1, 2, ... for the re-plans; -1 for the idle placeholder.
        trigger: one of :data:`TRIGGERS` (``""`` when idle).
        status: ``"success"`` when planning and timing succeeded, else the planner's status
            (e.g. ``"no_plan_found"``) or the timing status (``"toppra_failed"``, ``"collision"``);
            ``"idle"`` for the placeholder.
        start_time: simulated time (s) of the attempt; the brake's time 0 (the trajectory's
            when there is no brake).
        q_start: (8,) the arm position the plan starts from: the measured position (clipped into
            the joint limits) at rest, or where the brake stops.
        goal: (8,) the goal input at the attempt.
        path: (M, 8) the planner's dense path (empty on a planner failure).
        keypoints: (K, 8) the planner's keypoints, the polyline that was timed.
        timed: the :class:`~nicol_drake.timing.TimedPlan` (``None`` when the planner failed).
        lead_in: the brake (a :class:`~nicol_drake.timing.TimedPlan` from
            :func:`~nicol_drake.timing.brake`) executed before ``timed`` when the attempt was made
            while the arm moved; ``None`` at rest. A failed attempt brakes too, then holds.
        result: the planner's whole :class:`~nicol_drake.planning.PlanResult` (which planner
            answered, its time split, statistics, certificate).
        planning_time: wall-clock seconds in ``planner.plan``.
        timing_time: wall-clock seconds in ``time_parameterize``.
        planner_status: the planner's own status.
        scene: the scene planned in (the ``scene`` input with the perceived point obstacles).
        scene_input: the ``scene`` input at the attempt (what a scene change is compared with).
        obstacles: what was planned against, in words (``Scene.describe`` and, from a camera,
            ``"head camera, N points"``).

    When the attempt failed, the arm holds ``q_start`` (after the brake).
    """

    index: int
    trigger: str
    status: str
    start_time: float
    q_start: np.ndarray
    goal: np.ndarray
    path: np.ndarray = field(default_factory=lambda: _frozen(np.zeros((0, NUM_JOINTS))))
    keypoints: np.ndarray = field(default_factory=lambda: _frozen(np.zeros((0, NUM_JOINTS))))
    timed: TimedPlan | None = None
    result: PlanResult | None = None
    planning_time: float = 0.0
    timing_time: float = 0.0
    planner_status: str = ""
    scene: object = None
    scene_input: object = None
    obstacles: str = ""
    lead_in: TimedPlan | None = None

    @property
    def certified(self) -> bool:
        """The timed motion is certified, the brake before it included: clearance >= the timing
        checker's floor for all ``t``."""
        return (self.timed is not None and self.timed.certified
                and (self.lead_in is None or self.lead_in.certified))

    @property
    def lead_in_duration(self) -> float:
        """Seconds of the brake before the new trajectory (0 at rest)."""
        return 0.0 if self.lead_in is None else float(self.lead_in.duration)

    def __deepcopy__(self, memo):  # immutable: Drake's abstract-value copies may share it
        return self

    @property
    def success(self) -> bool:
        return self.status == "success"

    @property
    def trajectory(self):
        """The new timed Drake trajectory (its time 0 = ``trajectory_start``), or ``None`` when
        holding."""
        return self.timed.trajectory if self.success else None

    @property
    def trajectory_start(self) -> float:
        """Simulated time at which the new trajectory starts: ``start_time`` plus the brake."""
        return self.start_time + self.lead_in_duration

    @property
    def duration(self) -> float:
        """Seconds of the new trajectory (the brake not included; 0 when holding)."""
        return float(self.timed.duration) if self.success else 0.0

    @property
    def end_time(self) -> float:
        """Simulated time at which the motion ends (after the brake when holding)."""
        return self.trajectory_start + self.duration

    def desired(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, v, a), each (8,), at simulated time ``t``: the brake, then the trajectory clamped
        to its ends, or ``q_start`` at rest when the attempt failed."""
        tau = t - self.start_time
        lead = self.lead_in
        if lead is not None and tau < lead.duration:
            return lead.position(tau), lead.velocity(tau), lead.acceleration(tau)
        if not self.success:
            zero = np.zeros(NUM_JOINTS)
            return np.array(self.q_start), zero, zero
        tau -= self.lead_in_duration
        timed = self.timed
        return timed.position(tau), timed.velocity(tau), timed.acceleration(tau)

    def active_trajectory(self, t: float):
        """``(timed, tau)``: the :class:`~nicol_drake.timing.TimedPlan` the reference follows at
        simulated time ``t`` (the brake or the new trajectory) and the time on it, or ``None``
        when the reference is at rest (what a re-plan at ``t`` brakes along)."""
        tau = t - self.start_time
        if self.lead_in is not None and tau < self.lead_in.duration:
            return self.lead_in, tau
        tau -= self.lead_in_duration
        if self.success and self.duration > 0 and tau < self.duration:
            return self.timed, tau
        return None


@dataclass(frozen=True, eq=False)
class PlannerState:
    """The system's abstract state: the plan being executed and every attempt so far."""

    plan: ExecutionPlan | None = None
    history: tuple[ExecutionPlan, ...] = ()

    def __deepcopy__(self, memo):
        return self

    @property
    def num_replans(self) -> int:
        """Attempts after the initial one."""
        return max(0, len(self.history) - 1)


class PlannerSystem(LeafSystem):
    """Plans from the arm's state to a goal with any project planner, times the plan with
    TOPPRA, and outputs the desired arm state along it.

    .. pydrake_system::

        name: PlannerSystem
        input_ports:
        - state
        - goal
        - scene
        - point_cloud
        output_ports:
        - plan
        - desired_state
        - desired_acceleration
        - status

    Input ports:
        state: (16,) plant positions and velocities ``[q, v]`` (the arm's 8 joints); the
            position is where a plan starts when the reference is at rest (a re-plan while it
            moves starts where the brake along the current path stops).
        goal: (8,) goal joint positions. A change larger than ``goal_tolerance`` (rad, max
            norm) since the last attempt triggers a re-plan at the next periodic event.
        scene: abstract :class:`~nicol_drake.scene.Scene` (or ``None``: the robot alone).
            When it differs from the checker's scene it is set on the checker
            (``checker.set_scene``) and, after the first plan, triggers a re-plan. Left
            unconnected, the checker's scene is used as it is.
        point_cloud: abstract Drake ``PointCloud`` (world frame, e.g. ``DepthImageToPointCloud``'s
            output; one port ``point_cloud_<name>`` per camera when ``cameras`` has several).
            When connected, each attempt plans against the scene input plus the obstacles
            perceived in the latest cloud (:func:`~nicol_drake.perception.perceive_points` with
            ``perception``, the arm at the state input), the unseen space found from the
            ``cameras``; a new cloud alone does not trigger a re-plan. Left unconnected: unused.

    Output ports:
        plan: abstract :class:`ExecutionPlan`: keypoints, path, timed trajectory, start
            time, status, timings of the current plan (``None`` before the first attempt).
        desired_state: (16,) ``[q_d, v_d]`` of the current plan at the context time; the
            plan's start at rest when the attempt failed; before the first attempt the
            ``state`` input's position at rest (only then does it depend on ``state``).
        desired_acceleration: (8,) the plan's joint accelerations at the context time (zero
            when holding); a feed-forward for an inverse-dynamics controller.
        status: abstract ``str``: ``"idle"`` (no attempt yet), ``"moving"`` (executing a
            plan), ``"arrived"`` (its trajectory has ended), or the failure status of the
            last attempt: a planner status (``"start_invalid"``, ``"goal_invalid"``,
            ``"no_plan_found"``, ``"path_invalid"``, ...) or a timing status
            (``"toppra_failed"``, ``"collision"``), while the arm holds still. A failed
            attempt is not retried until the goal or scene changes.

    Args (keyword-only):
        planner: a :class:`~nicol_drake.planning.Planner` bound to ``checker``, or a
            :class:`~nicol_drake.planning.PlannerSpec` (or a planner name) built on ``checker``
            with :func:`~nicol_drake.planning.make_planner`.
        checker: the :class:`~nicol_drake.collision.CollisionChecker` the planner uses.
        timing_checker: the checker that certifies the timed trajectory (default
            ``checker``); it gets the same scene.
        timing: :class:`~nicol_drake.timing.TimingSettings` (limits, knot step, checks).
        update_period: seconds between the checks for a changed goal or scene.
        goal_tolerance: goal change (rad, max norm) that counts as a new goal.
        replan_on_scene_change: re-plan when the scene input changes.
        perception: :class:`~nicol_drake.perception.PerceptionSettings` of the point-cloud input.
        cameras: the :class:`~nicol_drake.perception.DepthCamera` s the clouds come from (their
            intrinsics and poses: the unseen space behind what they saw); with ``unknown:
            occupied`` a cloud needs its camera.
    """

    def __init__(self, *, planner, checker, timing_checker=None, timing: TimingSettings | None = None,
                 update_period: float = 0.01, goal_tolerance: float = 1e-6,
                 replan_on_scene_change: bool = True, perception=None, cameras=()):
        super().__init__()
        self._perception = perception if perception is not None else PerceptionSettings()
        if not isinstance(self._perception, PerceptionSettings):
            raise InputError(f"perception: expected PerceptionSettings, got {type(perception).__name__}")
        self._cameras = tuple(cameras)
        if not all(isinstance(c, DepthCamera) for c in self._cameras):
            raise InputError(f"cameras: expected DepthCamera s, got {cameras!r}")
        if checker is None or not callable(getattr(checker, "set_scene", None)):
            raise InputError("checker: expected a CollisionChecker (with set_scene)")

        if isinstance(planner, (PlannerSpec, str)):
            planner = make_planner(planner, checker)
        if not callable(getattr(planner, "plan", None)):
            raise InputError(f"planner: expected a Planner (plan(q_start, q_goal) -> PlanResult) or a "
                             f"PlannerSpec, got {type(planner).__name__}")
        update_period = number("update_period", update_period, low=0, low_open=True, unit="(s)", error=InputError)
        if not goal_tolerance >= 0:
            raise InputError(f"goal_tolerance: expected >= 0, got {goal_tolerance!r}")
        if timing_checker is not None and not callable(getattr(timing_checker, "set_scene", None)):
            raise InputError("timing_checker: expected a CollisionChecker (with set_scene)")
        self._planner = planner
        self._checker = checker
        self._timing_checker = checker if timing_checker is None else timing_checker
        self._timing = timing or TimingSettings()
        if not isinstance(self._timing, TimingSettings):
            raise InputError(f"timing: expected TimingSettings, got {type(self._timing).__name__}")
        self._goal_tolerance = float(goal_tolerance)
        self._replan_on_scene_change = bool(replan_on_scene_change)
        self.update_period = float(update_period)
        import_toppra()  # now, so that the first plan's timing_time is not the import's

        self._state_index = self.DeclareAbstractState(AbstractValue.Make(PlannerState()))
        self.state_input_port = self.DeclareVectorInputPort("state", 2 * NUM_JOINTS)
        self.goal_input_port = self.DeclareVectorInputPort("goal", NUM_JOINTS)
        self.scene_input_port = self.DeclareAbstractInputPort("scene", AbstractValue.Make(None))
        from pydrake.perception import PointCloud

        names = ["point_cloud"] if len(self._cameras) <= 1 else [f"point_cloud_{c.name}" for c in self._cameras]
        self.point_cloud_input_ports = [self.DeclareAbstractInputPort(n, AbstractValue.Make(PointCloud()))
                                        for n in names]
        self.point_cloud_input_port = self.point_cloud_input_ports[0]

        state_ticket = self.abstract_state_ticket(self._state_index)
        time_ticket = self.time_ticket()
        self.plan_output_port = self.DeclareAbstractOutputPort(
            "plan", lambda: AbstractValue.Make(None), self._calc_plan,
            prerequisites_of_calc={state_ticket})
        self.desired_state_output_port = self.DeclareVectorOutputPort(
            "desired_state", 2 * NUM_JOINTS, self._calc_desired_state,
            prerequisites_of_calc={state_ticket, time_ticket,
                                   self.input_port_ticket(self.state_input_port.get_index())})
        self.desired_acceleration_output_port = self.DeclareVectorOutputPort(
            "desired_acceleration", NUM_JOINTS, self._calc_desired_acceleration,
            prerequisites_of_calc={state_ticket, time_ticket})
        self.status_output_port = self.DeclareAbstractOutputPort(
            "status", lambda: AbstractValue.Make(""), self._calc_status,
            prerequisites_of_calc={state_ticket, time_ticket})

        self.DeclareInitializationUnrestrictedUpdateEvent(self._initialize)
        self.DeclarePeriodicUnrestrictedUpdateEvent(self.update_period, 0.0, self._periodic_update)

    # --- accessors -------------------------------------------------------------------
    @property
    def planner(self):
        return self._planner

    @property
    def checker(self):
        return self._checker

    @property
    def timing_checker(self):
        return self._timing_checker

    @property
    def timing(self) -> TimingSettings:
        """The :class:`~nicol_drake.timing.TimingSettings` plans and brakes are timed with."""
        return self._timing

    def get_planner_state(self, context) -> PlannerState:
        """The :class:`PlannerState` (current plan and history) in this system's ``context``."""
        return context.get_abstract_state(self._state_index).get_value()

    # --- events ----------------------------------------------------------------------
    def _initialize(self, context, state):
        current = self.get_planner_state(context)
        self._store(state, self._attempt(context, index=len(current.history), trigger="initial"), current)
        return EventStatus.Succeeded()

    def _periodic_update(self, context, state):
        current = self.get_planner_state(context)
        if current.plan is None:
            self._store(state, self._attempt(context, index=0, trigger="initial"), current)
            return EventStatus.Succeeded()
        goal = validate_q(self.goal_input_port.Eval(context), "goal")
        trigger = None
        if np.max(np.abs(goal - current.plan.goal)) > self._goal_tolerance:
            trigger = "goal"
        elif self._replan_on_scene_change and self._scene_changed(context, current.plan.scene_input):
            trigger = "scene"
        if trigger is None:
            return EventStatus.DidNothing()
        self._store(state, self._attempt(context, index=len(current.history), trigger=trigger), current)
        return EventStatus.Succeeded()

    def _store(self, state, plan: ExecutionPlan, current: PlannerState) -> None:
        new = PlannerState(plan=plan, history=current.history + (plan,))
        state.get_mutable_abstract_state(self._state_index).set_value(new)

    # --- planning --------------------------------------------------------------------
    def _scene_input(self, context):
        if not self.scene_input_port.HasValue(context):
            return self._checker.scene
        return self.scene_input_port.Eval(context)

    def _scene_changed(self, context, planned_scene) -> bool:
        scene = self._scene_input(context)
        return not (scene is planned_scene or scene == planned_scene)

    def _perceived_scene(self, context, scene, q, goal=None):
        """The scene planned in: ``scene`` plus the obstacles of the connected point clouds (fine
        voxels around the arm at ``q`` and at ``goal``)."""
        clouds = [(k, port.Eval(context)) for k, port in enumerate(self.point_cloud_input_ports)
                  if port.HasValue(context)]
        base = scene if scene is not None else Scene()
        if not clouds:
            return scene, base.describe()
        xyz, observations = [], []
        for k, cloud in clouds:
            pts = np.asarray(cloud.xyzs(), dtype=float).T
            pts = pts[np.isfinite(pts).all(axis=1)]
            xyz.append(pts)
            if k < len(self._cameras):
                cam = self._cameras[k]
                X_WC = cam.pose()
                observations.append(Observation(depth_from_points(pts, cam, X_WC), cam, X_WC))
        if self._perception.unknown == "occupied" and not observations:
            raise InputError("point_cloud: unknown='occupied' needs the camera the cloud comes from "
                             "(PlannerSystem(cameras=...)); or use PerceptionSettings(unknown='free')")
        label = " + ".join(f"{c.name} camera" for c in self._cameras[: len(clouds)]) or "point cloud"
        q = np.clip(q, ARM_LOWER, ARM_UPPER)
        perceived = perceive_points(np.vstack(xyz), self._perception, q=q, observations=observations, label=label,
                                    focus=(q,) if goal is None else (q, goal))
        return base.with_points(*perceived.sets), perceived.describe()

    def _attempt(self, context, *, index: int, trigger: str) -> ExecutionPlan:
        x = np.asarray(self.state_input_port.Eval(context), dtype=float)
        if x.shape != (2 * NUM_JOINTS,) or not np.all(np.isfinite(x)):
            raise InputError(f"state: expected {2 * NUM_JOINTS} finite values, got {x.tolist()}")
        q_start = np.clip(x[:NUM_JOINTS], ARM_LOWER, ARM_UPPER)
        goal = validate_q(self.goal_input_port.Eval(context), "goal")
        scene_input = self._scene_input(context)
        scene, obstacles = self._perceived_scene(context, scene_input, x[:NUM_JOINTS], goal)
        for checker in {id(c): c for c in (self._checker, self._timing_checker)}.values():
            if not (scene is checker.scene or scene == checker.scene):
                checker.set_scene(scene)
        t = float(context.get_time())
        lead_in = None
        current = self.get_planner_state(context).plan
        active = current.active_trajectory(t) if current is not None else None
        if active is not None:  # moving: stop on the current path, plan from where it stops
            timed, tau = active
            lead_in = brake(timed.trajectory, tau, self._timing, checker=self._timing_checker,
                            piece_floors=timed.piece_floors)
            if lead_in is not None:
                q_start = np.clip(lead_in.keypoints[-1], ARM_LOWER, ARM_UPPER)
                if not lead_in.certified:
                    logger.warning("plan %d at t=%.3f s: the brake along the current path is not certified "
                                   "in the new scene", index, t)

        t0 = time.perf_counter()
        result = self._planner.plan(q_start, goal)
        planning_time = time.perf_counter() - t0
        if not isinstance(result, PlanResult):
            raise InputError(f"planner: plan() returned {type(result).__name__}, expected a PlanResult")
        common = dict(index=index, trigger=trigger, start_time=t, q_start=_frozen(q_start),
                      goal=_frozen(goal), planning_time=planning_time, result=result,
                      planner_status=str(result.status), scene=scene, scene_input=scene_input, obstacles=obstacles,
                      lead_in=lead_in)
        if not result.success:
            plan = ExecutionPlan(status=str(result.status), **common)
        else:
            path = _frozen(result.path)
            keypoints = _frozen(result.keypoints)
            t1 = time.perf_counter()
            timed = time_parameterize(keypoints, self._timing, checker=self._timing_checker,
                                      floors=self._floors(result))
            plan = ExecutionPlan(status=timed.status, path=path, keypoints=keypoints, timed=timed,
                                 timing_time=time.perf_counter() - t1, **common)
        logger.info("plan %d (%s) at t=%.3f s: %s; brake %.2f s, planning %.1f ms, timing %.1f ms, duration %.2f s",
                    plan.index, trigger, t, plan.status, plan.lead_in_duration, 1e3 * plan.planning_time,
                    1e3 * plan.timing_time, plan.duration)
        return plan

    def _floors(self, result: PlanResult):
        """The plan's per-segment floors for timing (near-contact ends), at most the timing
        checker's own floor; ``None`` without local floors."""
        floors = result.segment_floors()
        if floors is None:
            return None
        return np.minimum(floors, float(getattr(self._timing_checker, "clearance_floor", np.inf)))

    # --- outputs ---------------------------------------------------------------------
    def _calc_plan(self, context, output):
        output.set_value(self.get_planner_state(context).plan)

    def _desired(self, context):
        plan = self.get_planner_state(context).plan
        if plan is None:
            return None
        return plan.desired(context.get_time())

    def _calc_desired_state(self, context, output):
        desired = self._desired(context)
        if desired is None:
            q = np.asarray(self.state_input_port.Eval(context))[:NUM_JOINTS]
            output.SetFromVector(np.concatenate([q, np.zeros(NUM_JOINTS)]))
            return
        q, v, _ = desired
        output.SetFromVector(np.concatenate([q, v]))

    def _calc_desired_acceleration(self, context, output):
        desired = self._desired(context)
        output.SetFromVector(np.zeros(NUM_JOINTS) if desired is None else desired[2])

    def _calc_status(self, context, output):
        plan = self.get_planner_state(context).plan
        if plan is None:
            status = "idle"
        elif not plan.success:
            status = plan.status
        else:
            status = "moving" if context.get_time() < plan.end_time else "arrived"
        output.set_value(status)


__all__ = ["PlannerSystem", "ExecutionPlan", "PlannerState", "SYSTEM_STATUSES", "TRIGGERS"]
