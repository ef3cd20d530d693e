"""The command line as a user meets it: hand poses for ``plan``, ``plan --timed``, the
``queries`` command, and the messages that named the wrong option or said nothing useful."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from conftest import run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from nicol_drake.cli import build_parser
from nicol_drake.planning import STATUSES, planner_names
from nicol_drake.planning.batch import parse_query
from nicol_drake.robot import ARM_JOINT_NAMES, ARM_LOWER, ARM_UPPER, HOME, VELOCITY_LIMITS
from nicol_drake.scene import Scene

HOME_TEXT = ",".join(map(str, HOME))
GOAL_TEXT = ",".join(map(str, HOME + [0.1, 0, 0, 0, 0, 0, 0, 0]))
#: One box away from the hand's workspace near HOME.
SCENE = {"version": 1, "cuboids": [{"name": "box", "size": [0.1, 0.1, 0.1], "translation": [0.5, -0.5, 0.85],
                                     "rpy": [0, 0, 0]}]}
#: A box around the hand point at (0.6, -0.4, 1.0): a side grasp there collides.
BOXED = {"version": 1, "cuboids": [{"name": "box", "size": [0.06, 0.06, 0.06], "translation": [0.6, -0.4, 1.0],
                                     "rpy": [0, 0, 0]}]}
NUMERIC = [n for n in planner_names() if n not in ("hybrid", "diffusion")]


run = run_cli


def flat(text: str) -> str:
    """Help text with its line wrapping undone."""
    return " ".join(text.split())


@pytest.fixture
def scene(tmp_path):
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(SCENE))
    return path


# --- help --------------------------------------------------------------------------------------
def test_the_top_level_help_names_every_command(capsys):
    code, out, _ = run(capsys, ["--help"])
    assert code == 0
    for name in ("scene", "queries", "demo", "show", "generate-data", "pretrain-encoder", "distill", "train",
                 "plan", "evaluate", "simulate"):
        assert re.search(rf"^\s+{re.escape(name)}\s+\S", out, re.MULTILINE), (name, out)


def _config_classes():
    from nicol_drake.data.config import DatasetConfig
    from nicol_drake.evaluation import EvalConfig
    from nicol_drake.learning.config import ModelConfig
    from nicol_drake.learning.train_config import TrainConfig
    from nicol_drake.scene import SceneSamplingConfig

    return [("scene", [SceneSamplingConfig]), ("generate-data", [DatasetConfig]), ("evaluate", [EvalConfig]),
            ("train", [ModelConfig, TrainConfig])]


@pytest.mark.parametrize("index", range(4))
def test_config_help_lists_the_fields_of_its_dataclass(capsys, index):
    from dataclasses import fields

    command, classes = _config_classes()[index]
    code, out, _ = run(capsys, [command, "--help"])
    assert code == 0
    text = flat(out)
    for cls in classes:
        assert ", ".join(f.name for f in fields(cls)) in text, (command, cls.__name__, text)


def test_distill_config_help_lists_its_fields(capsys):
    pytest.importorskip("torch")
    from dataclasses import fields

    from nicol_drake.learning.distill import DistillConfig

    code, out, _ = run(capsys, ["distill", "--help"])
    assert code == 0 and ", ".join(f.name for f in fields(DistillConfig)) in flat(out)


def test_help_defaults_are_the_librarys():
    from nicol_drake.data.config import DatasetConfig
    from nicol_drake.planning import DEFAULT_CHECKPOINT, PlannerSpec

    sub = next(a for a in build_parser()._actions if a.dest == "command").choices
    plan = {a.dest: a for a in sub["plan"]._actions}
    assert plan["planner"].default == PlannerSpec().name and DEFAULT_CHECKPOINT in plan["checkpoint"].help
    data = {a.dest: a.default for a in sub["generate-data"]._actions}
    config = DatasetConfig()
    assert (data["planner"], data["time_budget"], data["mix"], data["seed"], data["scenes_per_shard"]) == (
        config.numeric.planner, config.numeric.time_budget, config.mix, config.seed, config.scenes_per_shard)


# --- messages that named the wrong thing -------------------------------------------------------
def test_an_unknown_planner_is_named_as_given(capsys, scene, tmp_path):
    code, _, err = run(capsys, ["plan", "--scene", str(scene), "--start", HOME_TEXT, "--goal", GOAL_TEXT,
                                "--planner", "nope", "--out", str(tmp_path / "r.json")])
    assert code == 2 and "--planner: unknown planner 'nope'" in err and "--planner-config" not in err, err
    code, _, err = run(capsys, ["demo", "--planner", "nope", "--out", str(tmp_path / "demo")])
    assert code == 2 and "--planner: unknown planner 'nope'" in err, err


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(planner=st.sampled_from(NUMERIC), checkpoint=st.sampled_from(["keypoints", "keypoints_line", "runs/x"]))
def test_a_checkpoint_with_a_numeric_planner_is_an_error(capsys, scene, tmp_path, planner, checkpoint):
    code, _, err = run(capsys, ["plan", "--scene", str(scene), "--start", HOME_TEXT, "--goal", GOAL_TEXT,
                                "--planner", planner, "--checkpoint", checkpoint, "--out", str(tmp_path / "r.json")])
    assert code == 2 and "--checkpoint" in err and f"--planner {planner}" in err, err
    assert not (tmp_path / "r.json").exists()


joint_outside = st.integers(0, 7).flatmap(lambda j: st.tuples(st.just(j), st.one_of(
    st.floats(ARM_UPPER[j] + 1e-3, ARM_UPPER[j] + 10), st.floats(ARM_LOWER[j] - 10, ARM_LOWER[j] - 1e-3))))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(bad=joint_outside, option=st.sampled_from(["--start", "--goal"]))
def test_a_joint_outside_its_limits_names_the_option_the_joint_and_the_value(capsys, scene, tmp_path, bad, option):
    j, value = bad
    q = list(HOME)
    q[j] = value
    given_q = {"--start": HOME_TEXT, "--goal": GOAL_TEXT, option: ",".join(map(str, q))}
    # "--start=...": a value that starts with "-" and is not one number reads as an option
    code, _, err = run(capsys, ["plan", "--scene", str(scene), f"--start={given_q['--start']}",
                                f"--goal={given_q['--goal']}", "--planner", "rrtconnect", "--out", str(tmp_path / "r.json")])
    assert code == 2, err
    assert f"{option}: {ARM_JOINT_NAMES[j]} = {value:.6g} outside" in err and "must be 8 numbers" not in err, err


def test_show_names_its_option_for_a_joint_outside_its_limits(capsys, tmp_path):
    code, _, err = run(capsys, ["show", "--q", "9 0 0 0 0 0 0 0", "--out", str(tmp_path / "x.html")])
    assert code == 2 and "--q: r_joint1 = 9 outside" in err, err


@pytest.mark.parametrize("status", [s for s in STATUSES if s != "success"])
def test_a_failed_plan_prints_its_status_and_reason(status):
    from nicol_drake.cli.plan import STATUS_REASONS, summary_line
    from nicol_drake.planning import PlanResult

    line = summary_line(3, {"index": 3, **PlanResult(status, planner="rrtconnect").to_dict()})
    assert line.startswith(f"query 3: {status} (rrtconnect): {STATUS_REASONS[status]}")
    assert "keypoints" not in line and "length" not in line


def test_a_goal_in_collision_says_so(capsys, scene, tmp_path):
    out = tmp_path / "r.json"
    code, printed, _ = run(capsys, ["plan", "--scene", str(scene), "--start", HOME_TEXT, "--goal",
                                    "1.57,1.8,1.5,0,0,0,0,0", "--planner", "rrtconnect", "--out", str(out)])
    assert code == 1
    assert "query 0: goal_invalid (rrtconnect): the goal collides: " in printed and "mm deep" in printed, printed
    assert "0 keypoints" not in printed and json.loads(out.read_text())["status"] == "goal_invalid"


# --- plan --goal-pose / --start-pose, --timed ----------------------------------------------------
def test_a_goal_pose_is_solved_and_the_plan_timed(capsys, scene, tmp_path, checker):
    out = tmp_path / "r.json"
    code, printed, err = run(capsys, ["plan", "--scene", str(scene), "--start", HOME_TEXT, "--goal-pose", "0.6", "-0.4",
                                      "1.0", "--planner", "rrtconnect", "--timed", "--out", str(out)])
    assert code == 0, err
    result = json.loads(out.read_text())
    q_goal = np.array(result["poses"]["goal"]["q"])
    np.testing.assert_allclose(result["keypoints"][-1], q_goal)
    X = checker.model.forward_kinematics(q_goal, "r_laser")
    assert np.linalg.norm(X.translation() - [0.6, -0.4, 1.0]) <= 1e-3
    X_home = checker.model.forward_kinematics(np.array(HOME), "r_laser")  # the side grasp's orientation
    assert X.rotation().multiply(X_home.rotation().inverse()).ToAngleAxis().angle() <= 0.01
    timed = result["timed"]
    assert timed["status"] == "success" and timed["certified"] is True and timed["clearance_floor"] > 0
    t, q, qd = np.array(timed["times"]), np.array(timed["q"]), np.array(timed["qd"])
    assert len(t) >= 2 and q.shape == qd.shape == (len(t), 8)
    assert t[0] == 0 and math.isclose(t[-1], timed["duration"]) and np.all(np.diff(t) > 0)
    np.testing.assert_allclose(q[0], HOME, atol=1e-9)
    np.testing.assert_allclose(q[-1], q_goal, atol=1e-9)
    np.testing.assert_allclose(qd[[0, -1]], 0, atol=1e-9)
    assert np.all(np.abs(qd) <= VELOCITY_LIMITS * (1 + 1e-6))
    assert "timed: success" in printed


def test_a_start_pose_with_an_orientation_and_a_fixed_dt(capsys, scene, tmp_path, checker):
    from pydrake.math import RollPitchYaw

    out = tmp_path / "r.json"
    code, _, err = run(capsys, ["plan", "--scene", str(scene), "--start-pose", "0.6,-0.4,1.0,0,0,1.5708",
                                "--goal", HOME_TEXT, "--planner", "rrtconnect", "--timed", "--timed-dt", "0.1",
                                "--out", str(out)])
    assert code == 0, err
    result = json.loads(out.read_text())
    X = checker.model.forward_kinematics(np.array(result["poses"]["start"]["q"]), "r_laser")
    wanted = RollPitchYaw(0, 0, 1.5708).ToRotationMatrix()
    assert X.rotation().multiply(wanted.inverse()).ToAngleAxis().angle() <= 0.01
    t = np.array(result["timed"]["times"])
    np.testing.assert_allclose(np.diff(t)[:-1], 0.1, atol=1e-12)
    assert 0 < t[-1] - t[-2] <= 0.1 + 1e-12 and result["timed"]["dt"] == 0.1


def test_a_pose_without_a_collision_free_solution_is_an_exit_2(capsys, scene, tmp_path):
    argv = ["plan", "--start", HOME_TEXT, "--planner", "rrtconnect", "--out", str(tmp_path / "r.json")]
    code, _, err = run(capsys, argv + ["--scene", str(scene), "--goal-pose", "2", "2", "2"])
    assert code == 2 and "--goal-pose: no collision-free IK solution" in err and "none reaches it" in err, err
    boxed = tmp_path / "boxed.json"
    boxed.write_text(json.dumps(BOXED))
    code, _, err = run(capsys, argv + ["--scene", str(boxed), "--goal-pose", "0.6", "-0.4", "1.0"])
    assert code == 2 and "--goal-pose: no collision-free IK solution" in err and "collide" in err, err
    assert not (tmp_path / "r.json").exists()


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(tokens=st.lists(st.one_of(st.floats(-2, 2).map("{:.3f}".format), st.sampled_from(["nan", "inf", "x", "1,2"])),
                       min_size=1, max_size=8))
def test_bad_poses_are_usage_errors(capsys, scene, tmp_path, tokens):
    values = " ".join(tokens).replace(",", " ").split()
    try:
        numbers = [float(v) for v in values]
    except ValueError:
        numbers = None
    if numbers is not None and len(numbers) in (3, 6) and all(map(math.isfinite, numbers)):
        return  # a pose: what the IK makes of it is the tests' above
    code, _, err = run(capsys, ["plan", "--scene", str(scene), "--start", HOME_TEXT, "--planner", "rrtconnect",
                                "--out", str(tmp_path / "r.json"), "--goal-pose", *tokens])
    assert code == 2 and re.search(r"(argument )?--goal-pose: ", err), err  # the option's own error


def test_pose_options_conflict_with_their_configurations_and_with_queries(capsys, scene, tmp_path):
    out = str(tmp_path / "r.json")
    code, _, err = run(capsys, ["plan", "--scene", str(scene), "--start", HOME_TEXT, "--goal", GOAL_TEXT,
                                "--goal-pose", "0.6", "-0.4", "1.0", "--out", out])
    assert code == 2 and "not allowed with argument" in err
    queries = tmp_path / "q.json"
    queries.write_text("[]")
    code, _, err = run(capsys, ["plan", "--queries", str(queries), "--goal-pose", "0.6", "-0.4", "1.0", "--out", out])
    assert code == 2 and "not with --queries" in err
    code, _, err = run(capsys, ["plan", "--scene", str(scene), "--start", HOME_TEXT, "--goal", GOAL_TEXT,
                                "--timed-dt", "0.1", "--out", out])
    assert code == 2 and "--timed-dt" in err


# --- nicol-drake queries -----------------------------------------------------------------------
def test_queries_writes_what_plan_reads(capsys, scene, tmp_path, checker):
    out = tmp_path / "q.json"
    argv = ["queries", "--scene", str(scene), "--n", "3", "--seed", "4", "--blocked-fraction", "1", "--out", str(out)]
    code, printed, err = run(capsys, argv)
    assert code == 0, err
    queries = json.loads(out.read_text())
    assert len(queries) == 3 and "3 queries" in printed
    checker.set_scene(Scene.load(scene))
    try:
        for i, query in enumerate(queries):
            assert set(query) == {"scene", "q_start", "q_goal"}
            scene_, q_start, q_goal = parse_query(query, f"queries[{i}]")  # in the joint limits
            assert scene_.to_dict() == Scene.load(scene).to_dict()
            assert checker.check_config(q_start) and checker.check_config(q_goal)
    finally:
        checker.set_scene(None)  # the session's checker: back to the robot alone
    first = out.read_text()
    assert run(capsys, argv)[0] == 0 and out.read_text() == first  # the seed decides
    results = tmp_path / "r.json"
    code, printed, err = run(capsys, ["plan", "--queries", str(out), "--planner", "rrtconnect", "--out", str(results)])
    assert code in (0, 1), printed + err  # 1: a blocked query that RRTConnect did not solve in its budget
    for query, result in zip(queries, json.loads(results.read_text()), strict=True):
        assert result["status"] in ("success", "no_plan_found"), result  # read, start and goal valid
        if result["status"] == "success":
            np.testing.assert_allclose(result["keypoints"][0], query["q_start"])


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(n=st.integers(-3, 0) | st.just(2),
       fraction=st.one_of(st.floats(allow_nan=True).filter(lambda f: not 0 <= f <= 1), st.just(0.5)))
def test_queries_rejects_bad_counts_and_fractions(capsys, scene, tmp_path, n, fraction):
    if n == 2 and fraction == 0.5:
        return
    code, _, err = run(capsys, ["queries", "--scene", str(scene), "--n", str(n), "--blocked-fraction", repr(fraction),
                                "--out", str(tmp_path / "q.json")])
    assert code == 2 and ("--n" in err or "--blocked-fraction" in err), err
    assert not (tmp_path / "q.json").exists()
