import textwrap

import numpy as np
import pytest

from nicol_drake.errors import ConfigError, InputError
from nicol_drake.robot import HOME
from nicol_drake.scene import Cuboid, Scene
from nicol_drake.systems import (
    Planner,
    PlannerSystem,
    build_closed_loop,
    load_scenario,
    run_closed_loop,
    scenario_from_yaml,
    simulate_closed_loop,
)
from nicol_drake.timing import TimingSettings

#: A short motion (about 0.45 rad, under a second at the default limits); the straight line is free.
NEAR_GOAL = HOME + np.array([-0.15, 0.25, -0.2, 0.1, 0.0, 0.1, 0.1, 0.0])
#: A box well away from the arm's motion (left of the robot's midline).
SIDE_BOX = Scene((Cuboid("side_box", (0.15, 0.15, 0.2), (0.55, 0.35, 0.9)),))

EASY_YAML = textwrap.dedent("""\
    scene:
      cuboids:
        - {name: side_box, size: [0.15, 0.15, 0.2], translation: [0.55, 0.35, 0.9]}
    start: [1.57, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    goal: [1.42, 0.25, -0.2, 0.1, 0.0, 0.1, 0.1, 0.0]
    planner: {name: rrtconnect, numeric: {time_budget: 0.5, seed: 0}}
    controller: {kp: 400.0, kd: 40.0}
    duration: 1.3
    """)


class StraightLinePlanner:
    """Any object keeping the planner contract will do; this one never looks at the scene."""

    name = "straight"
    checker = None

    def __init__(self):
        self.calls = 0

    def plan(self, q_start, q_goal):
        from nicol_drake.planning import PlanResult

        self.calls += 1
        return PlanResult("success", np.vstack([q_start, q_goal]), planner=self.name, certified=False)


class BlindChecker:
    """Says every configuration is free (to let a colliding plan through to the simulation)."""

    scene = None

    def set_scene(self, scene):
        self.scene = scene

    def check_configs(self, Q):
        return np.ones(len(Q), bool)

    def check_path(self, path):
        return True

    def check_config(self, q):
        return True


@pytest.fixture
def numeric_planner(checker):
    from nicol_drake.planning.numeric import NumericPlanner, PlannerSettings

    checker.set_scene(None)
    yield NumericPlanner(checker, PlannerSettings(seed=0, time_budget=0.5))
    checker.set_scene(None)


def _planner_context(system, q=HOME, goal=NEAR_GOAL, scene=None):
    context = system.CreateDefaultContext()
    system.state_input_port.FixValue(context, np.concatenate([q, np.zeros(8)]))
    system.goal_input_port.FixValue(context, goal)
    system.scene_input_port.FixValue(context, scene)
    return context


def test_planner_system_plans_from_state_to_goal(numeric_planner, checker):
    assert isinstance(numeric_planner, Planner)
    system = PlannerSystem(planner=numeric_planner, checker=checker)
    assert [system.get_input_port(i).get_name() for i in range(system.num_input_ports())] == \
        ["state", "goal", "scene", "point_cloud"]
    assert [system.get_output_port(i).get_name() for i in range(system.num_output_ports())] == \
        ["plan", "desired_state", "desired_acceleration", "status"]
    start = HOME + 0.01
    context = _planner_context(system, q=start, scene=SIDE_BOX)
    # before any event: idle, holding the state input
    assert system.status_output_port.Eval(context) == "idle"
    assert system.plan_output_port.Eval(context) is None
    np.testing.assert_allclose(system.desired_state_output_port.Eval(context), np.r_[start, np.zeros(8)])

    system.ExecuteInitializationEvents(context)
    assert checker.scene == SIDE_BOX
    plan = system.plan_output_port.Eval(context)
    assert plan.success and plan.index == 0 and plan.trigger == "initial" and plan.start_time == 0.0
    assert plan.keypoints.shape[1] == 8 and plan.duration > 0
    np.testing.assert_allclose(plan.trajectory.value(0).ravel(), start, atol=1e-12)
    np.testing.assert_allclose(plan.trajectory.value(plan.duration).ravel(), NEAR_GOAL, atol=1e-9)
    np.testing.assert_allclose(system.desired_state_output_port.Eval(context), np.r_[start, np.zeros(8)], atol=1e-12)
    assert system.status_output_port.Eval(context) == "moving"
    context.SetTime(0.5 * plan.duration)
    x_mid = system.desired_state_output_port.Eval(context)
    assert np.linalg.norm(x_mid[8:]) > 0.1
    context.SetTime(plan.duration + 0.1)
    np.testing.assert_allclose(system.desired_state_output_port.Eval(context), np.r_[NEAR_GOAL, np.zeros(8)],
                               atol=1e-9)
    np.testing.assert_allclose(system.desired_acceleration_output_port.Eval(context), 0.0)
    assert system.status_output_port.Eval(context) == "arrived"


def test_goal_change_triggers_exactly_one_replan(checker):
    from pydrake.systems.analysis import Simulator

    planner = StraightLinePlanner()
    system = PlannerSystem(planner=planner, checker=checker, update_period=0.01)
    checker.set_scene(None)
    context = _planner_context(system)
    simulator = Simulator(system, context)
    simulator.Initialize()
    simulator.AdvanceTo(0.1)
    state = system.get_planner_state(context)
    assert len(state.history) == 1 and state.num_replans == 0 and planner.calls == 1

    second_goal = NEAR_GOAL + np.array([0, 0, 0.1, 0, 0, 0, 0, 0])
    system.goal_input_port.FixValue(context, second_goal)
    simulator.AdvanceTo(0.3)
    state = system.get_planner_state(context)
    assert state.num_replans == 1 and planner.calls == 2
    replan = state.plan
    assert replan.trigger == "goal" and replan.index == 1 and 0.1 <= replan.start_time <= 0.111
    np.testing.assert_array_equal(replan.goal, second_goal)
    # the arm was moving: the re-plan brakes along the first plan's path, then starts where the
    # brake stops (not at the measured state, which the fixed input holds at HOME)
    first = state.history[0]
    lead = replan.lead_in
    assert lead is not None and lead.duration > 0 and replan.trajectory_start == replan.start_time + lead.duration
    np.testing.assert_allclose(replan.trajectory.value(0).ravel(), lead.keypoints[-1], atol=1e-12)
    np.testing.assert_allclose(replan.q_start, lead.keypoints[-1], atol=1e-12)
    t = replan.start_time
    q_b, v_b, _ = first.desired(t)  # continuous position and velocity at the splice
    q_a, v_a, _ = replan.desired(t)
    np.testing.assert_allclose(q_a, q_b, atol=1e-9)
    np.testing.assert_allclose(v_a, v_b, atol=1e-9)
    np.testing.assert_allclose(replan.desired(replan.trajectory_start - 1e-9)[1], 0, atol=1e-6)

    # a scene change re-plans too, and reaches the checker
    system.scene_input_port.FixValue(context, SIDE_BOX)
    simulator.AdvanceTo(0.4)
    state = system.get_planner_state(context)
    assert state.num_replans == 2 and state.plan.trigger == "scene" and checker.scene == SIDE_BOX
    checker.set_scene(None)


def _moving(planner, checker, t: float = 0.2):
    """A planner system simulated to ``t`` on its first plan (HOME to NEAR_GOAL, the robot alone):
    ``(system, context, simulator, first plan)``."""
    from pydrake.systems.analysis import Simulator

    system = PlannerSystem(planner=planner, checker=checker, update_period=0.01)
    checker.set_scene(None)
    context = _planner_context(system)
    simulator = Simulator(system, context)
    simulator.Initialize()
    simulator.AdvanceTo(t)
    return system, context, simulator, system.get_planner_state(context).plan


def test_failed_replan_while_moving_brakes_then_holds(checker):
    from nicol_drake.planning import PlanResult

    class SecondFails(StraightLinePlanner):
        def plan(self, q_start, q_goal):
            if self.calls == 1:
                self.calls += 1
                return PlanResult("no_plan_found", np.zeros((0, 8)), planner=self.name)
            return super().plan(q_start, q_goal)

    system, context, simulator, first = _moving(SecondFails(), checker)
    system.goal_input_port.FixValue(context, NEAR_GOAL + 0.05)
    simulator.AdvanceTo(0.25)
    failed = system.get_planner_state(context).plan
    assert failed.status == "no_plan_found" and failed.lead_in is not None
    t = failed.start_time
    np.testing.assert_allclose(failed.desired(t)[1], first.desired(t)[1], atol=1e-9)  # no velocity step
    assert np.linalg.norm(failed.desired(t)[1]) > 0.1  # it was moving
    context.SetTime(failed.end_time + 0.5)  # after the brake: holds where it stopped, at rest
    np.testing.assert_allclose(system.desired_state_output_port.Eval(context),
                               np.r_[failed.lead_in.keypoints[-1], np.zeros(8)], atol=1e-9)
    assert system.status_output_port.Eval(context) == "no_plan_found"


def test_failed_plan_holds_the_start_and_reports_the_status(numeric_planner, checker):
    from nicol_drake.robot import build_robot_diagram

    p_palm = build_robot_diagram().forward_kinematics(HOME, "r_palm").translation()
    box_at_goal = Scene((Cuboid("on_goal", (0.08, 0.08, 0.08), tuple(p_palm)),))
    system = PlannerSystem(planner=numeric_planner, checker=checker)
    context = _planner_context(system, goal=HOME, q=NEAR_GOAL, scene=box_at_goal)
    system.ExecuteInitializationEvents(context)
    assert system.status_output_port.Eval(context) == "goal_invalid"
    plan = system.plan_output_port.Eval(context)
    assert not plan.success and plan.trajectory is None
    context.SetTime(1.0)
    np.testing.assert_allclose(system.desired_state_output_port.Eval(context), np.r_[NEAR_GOAL, np.zeros(8)])


def test_planner_system_rejects_bad_arguments(checker):
    with pytest.raises(InputError, match="planner"):
        PlannerSystem(planner=object(), checker=checker)
    with pytest.raises(InputError, match="checker"):
        PlannerSystem(planner=StraightLinePlanner(), checker=None)
    with pytest.raises(InputError, match="update_period"):
        PlannerSystem(planner=StraightLinePlanner(), checker=checker, update_period=0)
    system = PlannerSystem(planner=StraightLinePlanner(), checker=checker)
    context = _planner_context(system, goal=np.full(8, np.nan))
    with pytest.raises(InputError, match="goal: contains NaN"):
        system.ExecuteInitializationEvents(context)


def test_closed_loop_easy_scenario_reaches_goal_without_contact():
    scenario = scenario_from_yaml(EASY_YAML, source="easy.yaml")
    report = run_closed_loop(scenario)
    assert report.num_plans == 1 and report.num_replans == 0 and report.plan_statuses == ["success"]
    assert report.execution_time < 1.1
    assert report.goal_reached and report.final_error < 0.01
    assert report.max_tracking_error < 0.01
    assert not report.arm_contact and not report.self_contact and report.contacts == []
    assert report.final_status == "arrived"
    np.testing.assert_allclose(report.q[0], HOME)
    assert len(report.times) == 131 and report.q_desired.shape == (131, 8)


def test_closed_loop_reports_arm_contact_with_the_table(checker):
    # a plan that drives the palm into the table, let through by a checker that sees nothing
    goal = HOME.copy()
    goal[0] = 0.85
    loop = build_closed_loop(scene=None, planner=StraightLinePlanner(), checker=BlindChecker(),
                             goals=[(0.0, goal)], timing=TimingSettings(max_deviation=None))
    report = simulate_closed_loop(loop, q_start=HOME, duration=1.0, sample_period=0.02)
    assert report.arm_contact and not report.goal_reached
    kinds = {(c.kind, c.body_a, c.body_b) for c in report.contacts}
    assert ("fixed", "r_palm", "plate_link") in kinds
    assert all(c.first_time > 0.3 for c in report.contacts)


def test_scenario_unknown_key_is_a_clear_config_error():
    with pytest.raises(ConfigError, match=r"bad\.yaml: scenario\.planner\.numeric: unknown key.*tme_budget.*time_budget"):
        scenario_from_yaml(EASY_YAML.replace("time_budget", "tme_budget"), source="bad.yaml")
    with pytest.raises(ConfigError, match=r"bad\.yaml: scenario\.scene\.cuboids\[0\]: unknown key.*colour"):
        scenario_from_yaml(EASY_YAML.replace("name: side_box", "name: side_box, colour: red"), source="bad.yaml")
    with pytest.raises(ConfigError, match=r"unknown key.*speed"):
        scenario_from_yaml(EASY_YAML + "speed: 2\n")
    with pytest.raises(ConfigError, match="goal: expected shape"):
        scenario_from_yaml(EASY_YAML.replace("goal: [1.42, ", "goal: ["))
    with pytest.raises(ConfigError, match="exactly one of goal"):
        scenario_from_yaml(EASY_YAML + "goals: [{time: 0.0, q: [1.57, 0, 0, 0, 0, 0, 0, 0]}]\n")
    with pytest.raises(ConfigError, match="planner.name"):
        scenario_from_yaml(EASY_YAML.replace("rrtconnect", "rrt_sharp"))
    with pytest.raises(ConfigError, match="duration"):
        scenario_from_yaml(EASY_YAML.replace("duration: 1.3", "duration: -1"))
    with pytest.raises(ConfigError, match=r"controller\.kp: expected a finite number, got .fast."):
        scenario_from_yaml(EASY_YAML.replace("kp: 400.0", "kp: fast"))


@pytest.mark.parametrize("name", ["closed_loop", "replan"])
def test_shipped_scenarios_load(name):
    scenario = load_scenario(f"systems/{name}.yaml")
    assert scenario.planner.name == "rrtconnect"
    scene = scenario.make_scene()
    assert len(scene.cuboids) == 1
    goals = scenario.goal_sequence()
    assert goals[0][0] == 0.0 and (name == "closed_loop") == (len(goals) == 1)


def test_cli_simulate_prints_the_report(tmp_path, capsys):
    from nicol_drake.cli import main

    path = tmp_path / "easy.yaml"
    path.write_text(EASY_YAML)
    png, html = tmp_path / "easy.png", tmp_path / "easy.html"
    code = main(["simulate", "--scenario", str(path), "--plot", str(png), "--meshcat-html", str(html),
                 "--duration", "1.1"])
    out = capsys.readouterr().out
    assert code == 0, out
    assert "goal reached: yes" in out and "0 re-plans" in out
    assert png.stat().st_size > 10_000 and png.read_bytes()[:4] == b"\x89PNG"
    assert "<html" in html.read_text().lower()
    path.write_text(EASY_YAML + "speed: 2\n")
    assert main(["simulate", "--scenario", str(path)]) == 2
    assert "unknown key(s) ['speed']" in capsys.readouterr().err


@pytest.mark.slow
def test_shipped_closed_loop_scenario_goes_around_the_wall():
    report = run_closed_loop("systems/closed_loop.yaml")
    assert report.goal_reached and not report.arm_contact and not report.self_contact
    assert report.num_replans == 0 and report.max_tracking_error < 0.01
    assert report.plan_deviations[0] <= 0.02


@pytest.mark.slow
def test_shipped_replan_scenario_replans_once():
    report = run_closed_loop("systems/replan.yaml")
    assert report.num_plans == 2 and report.num_replans == 1
    assert report.plan_statuses == ["success", "success"]
    assert 1.5 <= report.plan_times[1] <= 1.52
    assert report.goal_reached and not report.arm_contact
    # the re-plan brakes on the first path: the reference stays continuous and within the limits
    replan = report.plans[1]
    assert replan.lead_in is not None and replan.lead_in.certified and replan.certified
    assert report.reference_acceleration_ratio <= 1.0 + 1e-6
    assert report.max_tracking_error <= 0.001



def test_a_scene_change_mid_motion_recertifies_the_brake(checker):
    from nicol_drake.robot import build_robot_diagram

    system, context, simulator, first = _moving(StraightLinePlanner(), checker)
    # a box where the palm will be a little later on the current path: the brake runs into it
    ahead = first.desired(0.3)[0]
    palm = build_robot_diagram().forward_kinematics(ahead, "r_palm").translation()
    system.scene_input_port.FixValue(context, Scene((Cuboid("dropped_in", (0.05, 0.05, 0.05), tuple(palm)),)))
    simulator.AdvanceTo(0.25)
    replan = system.get_planner_state(context).plan
    assert replan.trigger == "scene" and replan.lead_in is not None
    assert not replan.lead_in.certified and not replan.certified
    checker.set_scene(None)


def test_the_planned_point_obstacles_are_drawn_in_meshcat():
    from types import SimpleNamespace

    from nicol_drake.scene import PointSet
    from nicol_drake.systems.runner import draw_planned_obstacles
    from nicol_drake.visualization import get_meshcat

    meshcat = get_meshcat()
    meshcat.Delete("planned")
    seen = Scene(points=(PointSet(np.array([[0.5, -0.3, 0.9], [0.5, -0.31, 0.9]]), 0.01, label="head camera"),))
    plans = [SimpleNamespace(scene=Scene()), SimpleNamespace(scene=seen), SimpleNamespace(scene=None)]
    assert draw_planned_obstacles(meshcat, plans) == 2
    assert meshcat.HasPath("planned/0_head camera")
    assert draw_planned_obstacles(meshcat, [SimpleNamespace(scene=Scene())]) == 0
