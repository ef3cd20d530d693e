"""Bad input at the command line: exit status 2 with the file, field and value, never a
traceback; generated garbage (hypothesis) at every parser-facing entry point."""

from __future__ import annotations

import json

import pytest
from conftest import run_cli
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from nicol_drake.robot import HOME

HOME_TEXT = ",".join(map(str, HOME))
GOAL_TEXT = ",".join(map(str, HOME + [0.1, 0, 0, 0, 0, 0, 0, 0]))
SCENE = {"version": 1, "cuboids": [{"name": "box", "size": [0.1, 0.1, 0.1], "translation": [0.5, -0.5, 0.85],
                                     "rpy": [0, 0, 0]}]}


def run(capsys, argv):
    code, _, err = run_cli(capsys, argv)
    return code, err


@pytest.fixture
def files(tmp_path):
    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps(SCENE))
    latin = tmp_path / "latin1.json"
    latin.write_bytes(b'{"version": 1, "cuboids": [], "note": "\xe9"}')
    return tmp_path, scene, latin


def test_files_that_are_not_utf8_or_are_directories(capsys, files):
    tmp, scene, latin = files
    out = tmp / "out.json"
    cases = [
        (["plan", "--scene", str(latin), "--start", HOME_TEXT, "--goal", GOAL_TEXT, "--planner", "rrtconnect",
          "--out", str(out)], "UTF-8"),
        (["plan", "--queries", str(latin), "--planner", "rrtconnect", "--out", str(out)], "UTF-8"),
        (["plan", "--scene", str(tmp), "--start", HOME_TEXT, "--goal", GOAL_TEXT, "--planner", "rrtconnect",
          "--out", str(out)], "directory"),
        (["plan", "--queries", str(tmp), "--planner", "rrtconnect", "--out", str(out)], "directory"),
        (["plan", "--scene", str(scene), "--start", HOME_TEXT, "--goal", GOAL_TEXT, "--planner", "rrtconnect",
          "--out", str(tmp)], "directory"),
        (["simulate", "--scenario", str(latin)], "UTF-8"),
        (["train", "--data", str(tmp), "--out", str(tmp / "run"), "--config", str(latin)], "UTF-8|manifest"),
    ]
    for argv, message in cases:
        code, err = run(capsys, argv)
        assert code == 2, (argv, err)
        assert any(m in err for m in message.split("|")), (argv, err)


def test_bad_config_options_and_outputs(capsys, tmp_path):
    code, err = run(capsys, ["scene", "--seed", "0", "--config", "{foo", "--out", str(tmp_path / "s.json")])
    assert code == 2 and "--config" in err
    code, err = run(capsys, ["scene", "--seed", "0", "--config", '{"min_cuboids": "a"}', "--out", str(tmp_path / "s.json")])
    assert code == 2 and "min_cuboids" in err
    a_file = tmp_path / "not_a_dir"
    a_file.write_text("x")
    code, err = run(capsys, ["generate-data", "--scenes", "1", "--plans-per-scene", "1", "--out", str(a_file)])
    assert code == 2 and "--out" in err


def test_a_manifest_of_the_wrong_shape(capsys, tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    (data / "manifest.json").write_text("[1, 2, 3]")
    code, err = run(capsys, ["evaluate", "--data", str(data), "--out", str(tmp_path / "r"), "--variants",
                             "ablation=keypoints"])
    assert code == 2 and "manifest" in err


def test_a_query_with_text_for_a_configuration(capsys, files):
    tmp, scene, _ = files
    q = tmp / "q.json"
    q.write_text(json.dumps([{"scene": SCENE, "q_start": "abc", "q_goal": list(HOME)}]))
    out = tmp / "r.json"
    code, _ = run(capsys, ["plan", "--queries", str(q), "--planner", "rrtconnect", "--out", str(out)])
    assert code == 1
    (result,) = json.loads(out.read_text())
    assert result["status"] == "invalid_input" and "q_start" in result["message"]


json_values = st.recursive(st.none() | st.booleans() | st.floats(allow_nan=True) | st.integers() | st.text(max_size=8),
                           lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=8), inner, max_size=4),
                           max_leaves=12)
queries = st.lists(st.one_of(json_values, st.fixed_dictionaries(
    {"scene": st.one_of(json_values, st.just(SCENE)), "q_start": st.one_of(json_values, st.lists(
        st.floats(-4, 4), min_size=8, max_size=8)), "q_goal": json_values})), max_size=3)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(batch=queries)
def test_garbage_query_batches(capsys, tmp_path, batch):
    q = tmp_path / "q.json"
    q.write_text(json.dumps(batch))
    code, _ = run(capsys, ["plan", "--queries", str(q), "--planner", "rrtconnect", "--out", str(tmp_path / "r.json")])
    assert code in (0, 1, 2)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(content=st.one_of(st.binary(max_size=64), json_values.map(lambda v: json.dumps(v).encode())))
def test_garbage_scene_files(capsys, tmp_path, content):
    scene = tmp_path / "scene.json"
    scene.write_bytes(content)
    code, _ = run(capsys, ["plan", "--scene", str(scene), "--start", HOME_TEXT, "--goal", GOAL_TEXT,
                           "--planner", "rrtconnect", "--out", str(tmp_path / "r.json")])
    assert code in (0, 1, 2)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=st.text(max_size=40))
def test_garbage_config_options(capsys, tmp_path, text):
    code, _ = run(capsys, ["scene", "--seed", "0", "--config", text, "--out", str(tmp_path / "s.json")])
    assert code in (0, 2)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=st.one_of(st.text(max_size=80), st.dictionaries(st.sampled_from(
    ["goal", "start", "duration", "planner", "scene", "time_step", "goals"]), json_values, max_size=3).map(json.dumps)))
def test_garbage_scenarios(capsys, tmp_path, text):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    code, _ = run(capsys, ["simulate", "--scenario", str(path), "--duration", "0.05"])
    assert code in (0, 1, 2)


spec_dicts = st.dictionaries(st.sampled_from(["numeric", "diffusion", "smooth", "direct_first", "speed", "smooth_rounds"]),
                             st.one_of(json_values, st.dictionaries(st.sampled_from(
                                 ["time_budget", "seed", "steps", "batch_size", "sampler", "tme", "check_student",
                                  "student_checks", "retreat", "retreat_where", "retreat_first", "first_batch",
                                  "attempts"]), json_values, max_size=2)), max_size=3)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=st.one_of(st.text(max_size=40), spec_dicts.map(json.dumps)))
def test_garbage_planner_configs(capsys, files, text):
    tmp, scene, _ = files
    code, _ = run(capsys, ["plan", "--scene", str(scene), "--start", HOME_TEXT, "--goal", GOAL_TEXT,
                           "--planner", "rrtconnect", "--planner-config", text, "--out", str(tmp / "r.json")])
    assert code in (0, 1, 2)


def test_planner_config_errors_name_the_key(capsys, files):
    tmp, scene, _ = files
    argv = ["plan", "--scene", str(scene), "--start", HOME_TEXT, "--goal", GOAL_TEXT, "--planner", "rrtconnect",
            "--out", str(tmp / "r.json"), "--planner-config"]
    code, err = run(capsys, argv + ['{"numeric": {"tme_budget": 1}}'])
    assert code == 2 and "--planner-config.numeric: unknown key(s) ['tme_budget']" in err
    code, err = run(capsys, argv + ['{"numeric": {"time_budget": 0.5, "seed": 0}}'])
    assert code == 0, err
    result = json.loads((tmp / "r.json").read_text())
    assert result["status"] == "success" and result["planner"] == "rrtconnect"


def test_a_paper_variant_name_says_which_variant_it_is(capsys, tmp_path):
    code, err = run(capsys, ["evaluate", "--data", str(tmp_path), "--out", str(tmp_path / "r"), "--variants", "ablation"])
    assert code == 2 and "'ablation' is the paper's name of the variant 'keypoints'" in err


def test_train_defaults_to_the_shipped_recipe_and_names_unknown_ones(capsys, tmp_path):
    from nicol_drake.cli.train import read_config_file

    recipe = read_config_file("cpu_small")
    assert recipe["model"]["down_dims"] == [32, 64, 128] and recipe["train"]["steps"] == 4000
    code, err = run(capsys, ["train", "--data", str(tmp_path), "--out", str(tmp_path / "r"), "--config", "gpu_huge"])
    assert code == 2 and "no shipped recipe of that name (shipped: ['cpu_small', 'cpu_small_voxel'])" in err


def test_fine_tuning_a_point_cloud_model_keeps_its_encoder(capsys, tmp_path):
    code, err = run(capsys, ["train", "--data", str(tmp_path), "--out", str(tmp_path / "r"), "--point-cloud",
                             "--init", "keypoints_pc", "--encoder", str(tmp_path)])
    assert code == 2 and "keeps the encoder of --init" in err
    code, err = run(capsys, ["train", "--data", str(tmp_path), "--out", str(tmp_path / "r"), "--point-cloud",
                             "--init", "keypoints"])
    assert code == 2 and "'keypoints' is a start/goal model; a scene model grown from it needs --encoder" in err
    code, err = run(capsys, ["train", "--data", str(tmp_path), "--out", str(tmp_path / "r"), "--point-cloud",
                             "--init", "keypoints", "--encoder", "keypoints_families"])
    assert code == 2 and "'keypoints_families' is a checkpoint without a point-cloud encoder" in err


def test_a_bad_shootout_spec_names_its_label(capsys, tmp_path):
    code, err = run(capsys, ["evaluate", "--data", str(tmp_path), "--out", str(tmp_path / "r"),
                             "--shootout-spec", 'fast={"name": "rrtconnect", "numeric": {"tme": 1}}'])
    assert code == 2 and "--shootout-spec fast.numeric: unknown key(s) ['tme']" in err


def test_distill_names_a_bad_init(capsys, tmp_path):
    code, err = run(capsys, ["distill", "--teacher", "keypoints", "--init", str(tmp_path / "no_student"),
                             "--data", str(tmp_path), "--out", str(tmp_path / "out")])
    assert code == 2 and "no_student" in err


@settings(max_examples=40, deadline=None)
@given(value=st.one_of(json_values, spec_dicts.map(lambda d: {"name": "hybrid", **d})),
       weights=st.one_of(st.none(), json_values), clearance=st.one_of(st.none(), st.floats(), json_values))
def test_garbage_label_planners(value, weights, clearance):
    """``DatasetConfig.label_planner`` / ``label_weights`` / ``label_clearance``: a config or a
    ConfigError, nothing else."""
    from nicol_drake.data.config import DatasetConfig
    from nicol_drake.errors import ConfigError

    try:
        config = DatasetConfig.from_dict({"label_planner": value, "label_weights": weights,
                                          "label_clearance": clearance})
    except ConfigError:
        return
    assert (config.label_planner is None) == (config.label_weights is None)
    assert config.label_clearance is None or config.label_clearance > config.clearance_floor


def test_a_bad_line_points_is_named(capsys, tmp_path):
    for bad in ("1", "-3"):
        code, err = run(capsys, ["train", "--data", str(tmp_path), "--out", str(tmp_path / "r"), "--line-points", bad])
        assert code == 2 and "line_points: expected 0 (off) or an integer >= 2" in err
    code, err = run(capsys, ["train", "--data", str(tmp_path), "--out", str(tmp_path / "r"), "--line-points", "x"])
    assert code == 2 and "--line-points" in err
