"""The one planner contract: every planner is built from a PlannerSpec by make_planner and
returns the one PlanResult."""

import numpy as np
import pytest

from nicol_drake.collision import CollisionChecker
from nicol_drake.errors import ConfigError
from nicol_drake.planning import TIME_KEYS, Planner, PlannerSpec, PlanResult, make_planner, planner_names
from nicol_drake.robot import HOME
from nicol_drake.scene import Cuboid, Scene

WALL = Scene((Cuboid("wall", (0.2, 0.06, 0.3), (0.6, -0.3, 0.95)),))
GOAL = np.array([1.197, 0.544, 0.214, -0.109, -0.158, -0.107, -0.286, -0.626])


@pytest.fixture(scope="module")
def checker():
    return CollisionChecker(WALL)


@pytest.mark.parametrize("name", ["rrtconnect", "prmstar", "aorrtc"])
def test_numeric_planners_keep_the_contract(checker, name):
    spec = PlannerSpec.from_dict({"name": name, "numeric": {"time_budget": 0.5, "seed": 0}})
    planner = make_planner(spec, checker)
    assert isinstance(planner, Planner) and planner.name == name and planner.checker is checker
    res = planner.plan(HOME, GOAL)
    assert type(res) is PlanResult and res.success and res.certified and res.planner == name
    assert set(res.times) == set(TIME_KEYS) and res.times["total"] >= res.times["planning"] > 0
    assert res.statistics["num_collision_checks"] > 0 and res.statistics["straight_line"] is False
    assert np.array_equal(res.keypoints[0], HOME) and np.array_equal(res.keypoints[-1], GOAL)
    assert len(res.path) >= len(res.keypoints)
    back = PlanResult.from_dict(res.to_dict())
    assert np.array_equal(back.keypoints, res.keypoints) and back.statistics == res.statistics


def test_same_start_and_goal_is_a_two_point_plan(checker):
    res = make_planner("rrtconnect", checker).plan(HOME, HOME)
    assert res.success and len(res.keypoints) == 2 and res.length == 0.0


def test_spec_errors_name_the_field():
    with pytest.raises(ConfigError, match=r"planner\.name: unknown planner 'astar'"):
        PlannerSpec.from_dict({"name": "astar"})
    with pytest.raises(ConfigError, match=r"planner\.diffusion: unknown key.*'stpes'"):
        PlannerSpec.from_dict({"name": "hybrid", "diffusion": {"stpes": 4}})
    with pytest.raises(ConfigError, match=r"planner\.numeric\.time_budget"):
        PlannerSpec.from_dict({"name": "hybrid", "numeric": {"time_budget": "soon"}})
    with pytest.raises(ConfigError, match=r"planner\.smooth: expected true or false"):
        PlannerSpec.from_dict({"name": "hybrid", "smooth": 1})
    assert set(planner_names()) >= {"hybrid", "diffusion", "rrtconnect", "prmstar", "bitstar", "aorrtc"}


def test_a_numeric_spec_names_its_planner():
    spec = PlannerSpec("aorrtc")
    assert spec.numeric.planner == "aorrtc" and not spec.learned and PlannerSpec("hybrid").learned
    assert PlannerSpec.from_dict(spec.to_dict()) == spec


def test_planner_system_builds_a_spec_and_keeps_the_whole_result(checker):
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from nicol_drake.systems import PlannerSystem

    builder = DiagramBuilder()
    system = builder.AddSystem(PlannerSystem(planner=PlannerSpec("rrtconnect"), checker=checker))
    state = builder.AddSystem(ConstantVectorSource(np.r_[HOME, np.zeros(8)]))
    goal = builder.AddSystem(ConstantVectorSource(GOAL))
    builder.Connect(state.get_output_port(), system.GetInputPort("state"))
    builder.Connect(goal.get_output_port(), system.GetInputPort("goal"))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.Initialize()
    plan = system.GetOutputPort("plan").Eval(system.GetMyContextFromRoot(simulator.get_context()))
    assert plan.success and plan.certified
    assert type(plan.result) is PlanResult and plan.result.planner == "rrtconnect"
    assert np.array_equal(plan.keypoints, plan.result.keypoints)


def test_a_planner_that_breaks_the_contract_is_named():
    from nicol_drake.errors import InputError
    from nicol_drake.systems import PlannerSystem

    with pytest.raises(InputError, match="planner: expected a Planner"):
        PlannerSystem(planner=object(), checker=CollisionChecker())


def test_the_shipped_checkpoint_plans_with_its_shipped_student_by_default(checker):
    from nicol_drake.planning.diffusion import DiffusionSettings
    from nicol_drake.planning.registry import resolve_student

    planner = make_planner(PlannerSpec("diffusion"), checker)
    assert planner.student is not None and planner.student.config.sampling_steps == 1
    off = make_planner(PlannerSpec.from_dict({"name": "diffusion", "diffusion": {"student": None}}), checker)
    assert off.student is None
    assert resolve_student("keypoints_pc", DiffusionSettings()).student is None
    assert resolve_student("keypoints", DiffusionSettings()).student == "keypoints_1step"
    assert resolve_student("keypoints_families", DiffusionSettings()).student == "keypoints_families_1step"
    assert resolve_student("keypoints_line", DiffusionSettings()).student == "keypoints_line_1step"


def test_the_hybrids_backup_gets_its_own_budget(checker):
    hybrid = make_planner(PlannerSpec("hybrid"), checker)
    assert hybrid.numeric.settings.time_budget == 5.0
    spec = PlannerSpec.from_dict({"name": "hybrid", "backup_time_budget": None, "numeric": {"time_budget": 0.5}})
    assert make_planner(spec, checker).numeric.settings.time_budget == 0.5
    with pytest.raises(ConfigError, match="backup_time_budget"):
        PlannerSpec(backup_time_budget=0)


def test_the_hybrid_and_the_diffusion_planner_have_their_own_named_settings(checker):
    """A spec without diffusion settings gets its planner's named instance (HYBRID inside the
    hybrid, ALONE for the diffusion planner alone); a mapping overrides only the fields it names;
    a DiffusionSettings is taken as it is."""
    from dataclasses import asdict, replace

    from nicol_drake.planning.diffusion import ALONE, HYBRID, DiffusionPlanner, DiffusionSettings

    hybrid = make_planner(PlannerSpec("hybrid"), checker)
    alone = make_planner(PlannerSpec("diffusion"), checker)
    assert replace(hybrid.diffusion.settings, student="auto") == HYBRID
    assert replace(alone.settings, student="auto") == ALONE
    assert HYBRID != ALONE and ALONE == DiffusionSettings()
    assert (HYBRID.first_batch, HYBRID.check_student, HYBRID.attempts, HYBRID.repair_steps) == (8, True, 1, 0)
    assert (ALONE.first_batch, ALONE.check_student, ALONE.attempts, ALONE.repair_steps) == (None, False, 3, 20)
    given = PlannerSpec.from_dict({"name": "hybrid", "diffusion": {"batch_size": 8, "check_student": False}})
    s = make_planner(given, checker).diffusion.settings
    assert (s.batch_size, s.check_student) == (8, False)
    assert replace(s, student="auto", batch_size=HYBRID.batch_size, check_student=True) == HYBRID
    direct = DiffusionPlanner(alone.model, checker, DiffusionSettings(student=None))
    assert direct.settings.batch_size == ALONE.batch_size
    assert PlannerSpec("hybrid").to_dict()["diffusion"] == asdict(HYBRID)
    assert PlannerSpec.from_dict(PlannerSpec("hybrid").to_dict()) == PlannerSpec("hybrid")
    with pytest.raises(ConfigError, match="check_student"):
        DiffusionSettings(check_student="yes")
