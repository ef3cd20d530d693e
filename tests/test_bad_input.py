"""Bad input from a campaign of hostile files and values: each is a clear error naming the field,
option or file (exit 2 from the CLI), never a traceback, a hang or a replaced device."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
from conftest import run_cli
from hypothesis import given, settings
from hypothesis import strategies as st

from nicol_drake.cli import main
from nicol_drake.configs import dataclass_from_dict
from nicol_drake.errors import ConfigError, FormatError, InputError
from nicol_drake.io import MAX_TEXT_BYTES, atomic_path, atomic_write_json, atomic_write_text, read_json, read_text
from nicol_drake.robot import HOME as _HOME
from nicol_drake.robot import validate_q
from nicol_drake.scene import Cuboid, Scene
from nicol_drake.validate import MAX_SEED, seed

HOME = _HOME.tolist()
HOME_TEXT = ",".join(map(str, HOME))
DEEP = "[" * 100000 + "]" * 100000
SCENE = {"version": 1, "cuboids": [{"name": "box", "size": [0.1, 0.1, 0.1], "translation": [0.5, -0.5, 0.85],
                                     "rpy": [0, 0, 0]}]}


def run(capsys, argv):
    code, out, err = run_cli(capsys, argv)
    return code, err, out


# --- 1. deeply nested JSON ---------------------------------------------------------------------
def test_deeply_nested_json_is_a_format_error_naming_the_file(tmp_path):
    path = tmp_path / "deep.json"
    path.write_text(DEEP)
    with pytest.raises(FormatError, match="deep.json.*nested too deeply"):
        read_json(path, "--queries", expect=list)
    with pytest.raises(FormatError, match="deep.json.*nested too deeply"):
        Scene.load(path)


def test_plan_queries_a_deep_scene_file_is_invalid_input_and_the_batch_goes_on(capsys, tmp_path):
    deep = tmp_path / "deep.json"
    deep.write_text(DEEP)
    queries = tmp_path / "q.json"
    queries.write_text(json.dumps([{"scene": str(deep), "q_start": HOME, "q_goal": HOME},
                                   {"scene": SCENE, "q_start": HOME, "q_goal": [0.1] + HOME[1:]}]))
    out = tmp_path / "out.json"
    code, err, _ = run(capsys, ["plan", "--queries", str(queries), "--planner", "rrtconnect", "--out", str(out)])
    results = json.loads(out.read_text())
    assert len(results) == 2, err
    assert results[0]["status"] == "invalid_input" and "deep.json" in results[0]["message"]
    assert results[1]["status"] != "invalid_input"
    code, err, _ = run(capsys, ["plan", "--queries", str(deep), "--planner", "rrtconnect", "--out", str(out)])
    assert code == 2 and "deep.json" in err and "nested too deeply" in err


# --- 2. bounded reads --------------------------------------------------------------------------
def test_read_text_refuses_a_fifo_and_symlinks_to_devices(tmp_path):
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    with pytest.raises(FormatError, match="fifo.json is a FIFO"):
        read_text(fifo, "scene")  # must not block waiting for a writer
    for device in ("/dev/zero", "/dev/urandom"):
        link = tmp_path / (os.path.basename(device) + ".json")
        link.symlink_to(device)
        with pytest.raises(FormatError, match=f"{link.name} is a device"):
            read_text(link, "scene")
    broken = tmp_path / "broken.json"
    broken.symlink_to(tmp_path / "nowhere")
    with pytest.raises(FormatError, match="broken symlink"):
        read_text(broken)


def test_read_text_refuses_a_file_over_the_limit(tmp_path):
    big = tmp_path / "big.json"
    with open(big, "wb") as f:
        f.truncate(MAX_TEXT_BYTES + 1)  # sparse: no disk used
    with pytest.raises(FormatError, match="big.json is larger than the limit .*64 MiB"):
        read_text(big, "scene")
    small = tmp_path / "small.json"
    small.write_text("x" * 11)
    with pytest.raises(FormatError, match="limit of 10 bytes"):
        read_text(small, max_bytes=10)
    assert read_text(small, max_bytes=11) == "x" * 11


def test_cli_refuses_a_fifo_scene_and_a_dev_zero_symlink(capsys, tmp_path):
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    link = tmp_path / "zero.json"
    link.symlink_to("/dev/zero")
    for path, message in ((fifo, "is a FIFO"), (link, "is a device")):
        for argv in (["plan", "--scene", str(path), "--start", HOME_TEXT, "--goal", HOME_TEXT, "--planner",
                      "rrtconnect", "--out", str(tmp_path / "out.json")],
                     ["plan", "--queries", str(path), "--out", str(tmp_path / "out.json")],
                     ["simulate", "--scenario", str(path)]):
            code, err, _ = run(capsys, argv)
            assert code == 2 and str(path) in err and message in err, (argv, err)
            assert "no such file" not in err


# --- 3. atomic writes only to regular files or new paths ---------------------------------------
def test_atomic_writes_refuse_fifos_symlinks_and_directories(tmp_path):
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    target = tmp_path / "target.txt"
    target.write_text("keep")
    link = tmp_path / "link.json"
    link.symlink_to(target)
    for path, kind in ((fifo, "a FIFO"), (link, "a symlink"), (tmp_path, "a directory")):
        for write in (lambda p: atomic_write_text(p, "x"), lambda p: atomic_write_json(p, {})):
            with pytest.raises(FormatError, match=f"{path.name} is {kind}"):
                write(path)
        with pytest.raises(FormatError, match=kind), atomic_path(path):
            pass
    assert os.path.islink(link) and target.read_text() == "keep"
    assert os.stat(fifo).st_mode & 0o170000 == 0o010000  # still a FIFO
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fifo", "link.json", "target.txt"]  # no temp files
    with pytest.raises(FormatError, match="the directory .*missing does not exist"):
        atomic_write_text(tmp_path / "missing" / "x.json", "x")
    atomic_write_text(target, "new")  # a regular file is replaced as before
    assert target.read_text() == "new"


def test_cli_out_refuses_a_fifo_a_symlink_and_a_missing_directory(capsys, tmp_path):
    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps(SCENE))
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    link = tmp_path / "link.json"
    link.symlink_to(tmp_path / "elsewhere.json")
    missing = tmp_path / "missing" / "out.json"
    for out, message in ((fifo, "is a FIFO"), (link, "is a symlink"), (missing, "missing does not exist")):
        for argv in (["scene", "--out", str(out)],
                     ["plan", "--scene", str(scene), "--start", HOME_TEXT, "--goal", HOME_TEXT, "--planner",
                      "rrtconnect", "--out", str(out)]):
            code, err, stdout = run(capsys, argv)
            assert code == 2 and "--out" in err and message in err, (argv, err)
            assert "query 0" not in stdout  # refused before any planning
    assert os.path.islink(link) and not (tmp_path / "elsewhere.json").exists()


# --- 4. the checker's and the scene's arguments ------------------------------------------------
def test_checker_arguments_are_input_errors():
    from nicol_drake.collision import CollisionChecker

    for threads in (-1, 0, 1.5, "2", True):
        with pytest.raises(InputError, match="threads"):
            CollisionChecker(threads=threads)
    with pytest.raises(InputError, match="scene: expected a Scene or None"):
        CollisionChecker("foo")
    checker = CollisionChecker(threads=1)
    with pytest.raises(InputError, match="scene: expected a Scene or None"):
        checker.set_scene({"cuboids": []})
    with pytest.raises(InputError, match=r"cuboids\[0\]: expected a Cuboid"):
        Scene(({"name": "a"},))
    with pytest.raises(InputError, match="cuboids: expected a sequence"):
        Scene(5)


# --- 5. seeds ----------------------------------------------------------------------------------
@pytest.mark.parametrize("value", ["-1", str(10**30), str(2**63), "1.5"])
@pytest.mark.parametrize("command", [["scene", "--out", "x.json"], ["demo"],
                                     ["generate-data", "--scenes", "1", "--plans-per-scene", "1", "--out", "d"],
                                     ["queries", "--scene", "s.json", "--out", "q.json"]])
def test_seed_out_of_range_exits_2_naming_the_option(capsys, tmp_path, monkeypatch, command, value):
    monkeypatch.chdir(tmp_path)
    code, err, _ = run(capsys, command + ["--seed", value])
    assert code == 2 and "--seed" in err and value in err, err
    assert list(tmp_path.iterdir()) == []


@given(st.integers())
@settings(max_examples=200, deadline=None)
def test_seed_range(value):
    if 0 <= value <= MAX_SEED:
        assert seed("seed", value) == value
    else:
        with pytest.raises(ConfigError, match="seed: expected a seed"):
            seed("seed", value)


def test_dataset_config_seed_and_scenes_are_bounded(tmp_path):
    from nicol_drake.data.config import MAX_SCENES, DatasetConfig
    from nicol_drake.data.generate import generate_dataset

    for bad in (-1, 2**63, 10**30):
        with pytest.raises(ConfigError, match="seed"):
            DatasetConfig(seed=bad)
    with pytest.raises(ConfigError, match="scenes.*10000000"):
        DatasetConfig(scenes=MAX_SCENES + 1)
    # a failed run's manifest that lists nothing does not refuse the corrected run
    out = tmp_path / "d"
    (out / "shards").mkdir(parents=True)
    atomic_write_json(out / "manifest.json", {"config": {"seed": 5, "scenes": 3}, "shards": []})
    manifest = generate_dataset(DatasetConfig(scenes=1, plans_per_scene=1, scenes_per_shard=1), out, workers=0,
                                progress=False)
    assert manifest["seed"] == 0


def test_plan_numeric_seed_exits_2(capsys, tmp_path):
    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps(SCENE))
    code, err, _ = run(capsys, ["plan", "--scene", str(scene), "--start", HOME_TEXT, "--goal", HOME_TEXT,
                                "--planner", "rrtconnect", "--planner-config", '{"numeric": {"seed": -5}}',
                                "--out", str(tmp_path / "o.json")])
    assert code == 2 and "numeric.seed" in err and "-5" in err


# --- 6. missing required fields ----------------------------------------------------------------
def test_missing_required_field_is_a_config_error_naming_the_dotted_key(tmp_path):
    from nicol_drake.systems.scenario import scenario_from_yaml

    with pytest.raises(ConfigError, match=r"scenario\.scene\.cuboids\[0\]\.size: missing"):
        scenario_from_yaml("goal: [0, 0, 0, 0, 0, 0, 0, 0]\n"
                           "scene: {cuboids: [{name: box, translation: [0.5, -0.5, 0.9]}]}\n")
    with pytest.raises(ConfigError, match=r"c\.size: missing.*also missing: translation"):
        dataclass_from_dict(Cuboid, {"name": "box"}, "c")


def test_scenario_yaml_reads_exponents_without_a_sign_as_numbers():
    from nicol_drake.systems.scenario import scenario_from_yaml

    goal = "goal: [" + ", ".join(map(str, HOME)) + "]\n"
    scenario = scenario_from_yaml(goal + "goal_tolerance: 1.0e-2\nduration: 1e1\n")
    assert scenario.goal_tolerance == 0.01 and scenario.duration == 10.0
    assert scenario_from_yaml(goal + "_anchor: &a 1\n").duration == 5.0  # private root keys dropped


# --- 7. .json batches --------------------------------------------------------------------------
def test_json_batch_is_not_rewritten_per_result_and_an_empty_batch_writes_an_empty_file(capsys, tmp_path,
                                                                                       monkeypatch):
    import nicol_drake.cli.plan as plan_cli

    writes = []
    real = plan_cli.atomic_write_text
    monkeypatch.setattr(plan_cli, "atomic_write_text", lambda p, t: (writes.append(str(p)), real(p, t)))
    queries = tmp_path / "q.json"
    queries.write_text(json.dumps([{"scene": SCENE, "q_start": HOME, "q_goal": "bad"}] * 50))
    out = tmp_path / "out.json"
    code, _, _ = run(capsys, ["plan", "--queries", str(queries), "--planner", "rrtconnect", "--out", str(out)])
    results = json.loads(out.read_text())
    assert [r["status"] for r in results] == ["invalid_input"] * 50
    assert writes.count(str(out)) <= 2, writes  # at the end (and every JSON_REWRITE_PERIOD s), not 50 times
    assert not (tmp_path / "out.json.partial.jsonl").exists()
    queries.write_text("[]")
    out.unlink()
    code, _, stdout = run(capsys, ["plan", "--queries", str(queries), "--planner", "rrtconnect", "--out", str(out)])
    assert code == 0 and json.loads(out.read_text()) == [] and "no queries" in stdout


def test_json_batch_sidecar_keeps_finished_results(capsys, tmp_path, monkeypatch):
    import nicol_drake.cli.plan as plan_cli

    def killed(queries, spec, on_result, **kwargs):
        on_result(0, {"index": 0, "status": "invalid_input", "message": "x"})
        raise KeyboardInterrupt

    monkeypatch.setattr(plan_cli, "run_plan_queries", killed)
    queries = tmp_path / "q.json"
    queries.write_text("[]")
    out = tmp_path / "out.json"
    with pytest.raises(KeyboardInterrupt):
        main(["plan", "--queries", str(queries), "--planner", "rrtconnect", "--out", str(out)])
    lines = (tmp_path / "out.json.partial.jsonl").read_text().splitlines()
    assert [json.loads(line)["index"] for line in lines] == [0]


# --- 8. bounds on huge values ------------------------------------------------------------------
def test_scenario_duration_and_time_step_are_bounded():
    from nicol_drake.systems.scenario import scenario_from_yaml

    goal = "goal: [" + ", ".join(map(str, HOME)) + "]\n"
    with pytest.raises(ConfigError, match="duration: at most 3600 s"):
        scenario_from_yaml(goal + "duration: 1e9\n")
    with pytest.raises(ConfigError, match="time_step: at least 1e-05 s"):
        scenario_from_yaml(goal + "time_step: 1e-9\n")


def test_scene_max_attempts_is_bounded(capsys, tmp_path):
    from nicol_drake.scene import SceneSamplingConfig

    with pytest.raises(ConfigError, match="max_attempts: expected an integer in \\[1, 100000\\]"):
        SceneSamplingConfig(max_attempts=10**9)
    code, err, _ = run(capsys, ["scene", "--config", '{"max_attempts": 1000000000}', "--out",
                                str(tmp_path / "s.json")])
    assert code == 2 and "max_attempts" in err


# --- 9. smaller --------------------------------------------------------------------------------
@pytest.mark.parametrize("field, value", [("size", [True, True, True]), ("size", [1e300, 1, 1]),
                                          ("rpy", [1e20, 0, 0]), ("translation", ["0.5", 0, 0]),
                                          ("size", "abc")])
def test_cuboid_values_are_refused_with_the_field_named(field, value):
    d = {**SCENE["cuboids"][0], field: value}
    with pytest.raises(InputError, match=f"'box'.{field}"):
        Cuboid.from_dict(d)


@pytest.mark.parametrize("q", [[str(v) for v in HOME], [True] * 8, [None] * 8, "abcdefgh", [[0.0]] * 8])
def test_validate_q_refuses_strings_and_bools(q):
    with pytest.raises(InputError, match="q_start"):
        validate_q(q, "q_start")


def test_joint_limit_message_is_short():
    with pytest.raises(InputError) as info:
        validate_q([1e308] + HOME[1:], "q", check_limits=True)
    assert len(str(info.value)) < 120 and "1e+308" in str(info.value)


def test_planner_system_update_period_must_be_finite_and_positive():
    from types import SimpleNamespace

    from nicol_drake.systems.planner_system import PlannerSystem

    checker = SimpleNamespace(set_scene=lambda scene: None)
    planner = SimpleNamespace(plan=lambda q_start, q_goal: None)
    for period in (float("inf"), float("nan"), 0.0, -1.0, "0.1"):
        with pytest.raises(InputError, match="update_period"):
            PlannerSystem(planner=planner, checker=checker, update_period=period)


# --- 6. sizes and counts that must be >= 1, and --out naming a file -----------------------------
@pytest.mark.parametrize("option", ["--scenes", "--steps", "--batch-size"])
@pytest.mark.parametrize("value", ["0", "-3"])
def test_pretrain_encoder_counts_must_be_positive(capsys, tmp_path, monkeypatch, option, value):
    import nicol_drake.cli.pretrain_encoder as cmd

    def no_work(*args, **kwargs):
        raise AssertionError("work started")

    monkeypatch.setattr(cmd, "sample_scene", no_work)
    code, err, _ = run(capsys, ["pretrain-encoder", "--out", str(tmp_path / "enc"), option, value])
    assert code == 2 and option in err and value in err, err
    assert not (tmp_path / "enc").exists()


def test_pretrain_encoder_library_refuses_zero_steps_and_batch():
    import numpy as np

    from nicol_drake.learning.pretrain import pretrain_encoder

    clouds = np.zeros((2, 8, 3), np.float32)
    for kwargs in ({"steps": 0}, {"batch_size": 0}):
        with pytest.raises(ConfigError, match=next(iter(kwargs))):
            pretrain_encoder(clouds, "unused", **kwargs)
    with pytest.raises(InputError, match="clouds"):
        pretrain_encoder(np.zeros((0, 8, 3), np.float32), "unused", steps=1)


@pytest.mark.parametrize("command", [["train", "--data", "d"], ["evaluate", "--data", "d"], ["demo"],
                                     ["pretrain-encoder", "--steps", "1"]])
def test_out_naming_a_file_exits_2_before_any_work(capsys, tmp_path, command):
    out = tmp_path / "taken"
    out.write_text("mine")
    code, err, _ = run(capsys, command + ["--out", str(out)])
    assert code == 2 and "--out" in err and "is a file" in err, err
    assert out.read_text() == "mine"


def test_generate_data_negative_workers_exits_2(capsys, tmp_path):
    code, err, _ = run(capsys, ["generate-data", "--scenes", "1", "--plans-per-scene", "1",
                                "--out", str(tmp_path / "d"), "--workers", "-1"])
    assert code == 2 and "--workers" in err and "-1" in err, err
    assert not (tmp_path / "d").exists()


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_generate_data_ray_address_where_nothing_listens_is_refused_at_once(capsys, tmp_path):
    import time

    from nicol_drake.data.generate import check_ray_address

    address = f"127.0.0.1:{_free_port()}"
    t = time.perf_counter()
    code, err, _ = run(capsys, ["generate-data", "--scenes", "1", "--plans-per-scene", "1",
                                "--out", str(tmp_path / "d"), "--ray-address", address])
    assert code == 2 and "--ray-address" in err and address in err, err
    assert time.perf_counter() - t < 10
    for bad in ("nohost", "host:", ":80", "host:notaport", "host:99999"):
        with pytest.raises(ConfigError, match="--ray-address"):
            check_ray_address(bad)
    for passes in (None, "auto", "ray://127.0.0.1:1"):
        check_ray_address(passes)


def test_generate_data_refuses_a_second_writer_of_the_same_out(tmp_path):
    import fcntl

    from nicol_drake.data.config import DatasetConfig
    from nicol_drake.data.generate import generate_dataset

    out = tmp_path / "d"
    out.mkdir()
    with open(out / ".lock", "w") as held:
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        held.write("4242\n")
        held.flush()
        with pytest.raises(ConfigError, match=r"is being written by another generate-data \(pid 4242\)"):
            generate_dataset(DatasetConfig(scenes=1, plans_per_scene=1, scenes_per_shard=1), out, workers=0,
                             progress=False)
    assert not (out / "manifest.json").exists()


def test_diffusion_settings_have_upper_bounds():
    from nicol_drake.planning.diffusion import DiffusionSettings

    for name, value in (("batch_size", 10**8), ("first_batch", 4097), ("max_rounds", 101), ("attempts", 1000)):
        with pytest.raises(ConfigError, match=name):
            DiffusionSettings(**{name: value})
    DiffusionSettings(batch_size=4096, first_batch=4096, max_rounds=100, attempts=100)


def test_training_resumes_from_the_newest_intact_checkpoint(tmp_path, caplog):
    from test_learning import InterpolationDataset, quick_train_config, tiny_config

    from nicol_drake.learning.train import train

    dataset, config, run_dir = InterpolationDataset(40), tiny_config(), tmp_path / "run"
    train(config, quick_train_config(steps=10, checkpoint_every=5, keep_checkpoints=3), dataset, None, run_dir, "a")
    newest = run_dir / "checkpoints" / "step_000010" / "training_state.safetensors"
    newest.write_bytes(newest.read_bytes()[:100])  # truncated
    with caplog.at_level("WARNING"):
        resumed = train(config, quick_train_config(steps=10, checkpoint_every=5, keep_checkpoints=3), dataset, None,
                        run_dir, "b")
    assert resumed.start_step == 5 and resumed.end_step == 10
    assert "step_000010" in caplog.text
    # none intact: refused (never a fresh start over checkpoints that cannot be read)
    for step in ("step_000005", "step_000010"):
        state = run_dir / "checkpoints" / step / "training_state.safetensors"
        state.write_bytes(state.read_bytes()[:100])
    with pytest.raises(FormatError, match="SHA-256"):
        train(config, quick_train_config(steps=10, checkpoint_every=5, keep_checkpoints=3), dataset, None, run_dir, "c")


# --- the rest of the campaign's list ---------------------------------------------------------
def test_a_scenario_scene_seed_outside_the_range_is_named():
    from nicol_drake.systems import scenario_from_yaml

    goal = "goal: [1.42, 0.25, -0.2, 0.1, 0.0, 0.1, 0.1, 0.0]\n"
    for value in ("-1", str(MAX_SEED + 1), "1.5"):
        with pytest.raises(ConfigError, match="seed"):
            scenario_from_yaml(f"scene: {{seed: {value}}}\n" + goal)
    assert scenario_from_yaml("scene: {seed: 3}\n" + goal).scene.seed == 3


def test_a_checkpoint_with_a_numeric_planner_is_refused():
    from nicol_drake.planning import PlannerSpec

    with pytest.raises(ConfigError, match="checkpoint.*rrtconnect"):
        PlannerSpec("rrtconnect", checkpoint="keypoints")
    with pytest.raises(ConfigError, match="checkpoint"):
        PlannerSpec.from_dict({"name": "aorrtc", "checkpoint": "keypoints_line"})
    assert PlannerSpec("diffusion", checkpoint="keypoints").checkpoint == "keypoints"


def test_a_plan_that_stays_put_is_certified_when_its_configuration_keeps_the_floor(checker):
    from nicol_drake.timing import time_parameterize

    checker.set_scene(None)
    timed = time_parameterize(np.vstack([_HOME, _HOME]), checker=checker)
    assert timed.success and timed.duration == 0 and timed.certified
    p = checker.model.plant
    ctx = p.CreateDefaultContext()
    p.SetPositions(ctx, _HOME)
    palm = p.GetFrameByName("r_palm").CalcPoseInWorld(ctx).translation()
    checker.set_scene(Scene((Cuboid("touching", (0.3, 0.3, 0.3), tuple(palm)),)))
    assert time_parameterize(_HOME[None], checker=checker).status == "collision"
    checker.set_scene(None)


def test_time_budgets_have_a_documented_limit():
    from nicol_drake.planning import PlannerSpec
    from nicol_drake.planning.numeric import MAX_TIME_BUDGET, PlannerSettings

    for value in (1e9, 1e308, MAX_TIME_BUDGET * 1.01):
        with pytest.raises(ConfigError, match="time_budget.*3600"):
            PlannerSettings(time_budget=value)
        with pytest.raises(ConfigError, match="backup_time_budget"):
            PlannerSpec(backup_time_budget=value)
    assert PlannerSettings(time_budget=MAX_TIME_BUDGET).time_budget == MAX_TIME_BUDGET


def test_a_nul_byte_in_a_path_or_option_is_named(capsys, tmp_path):
    for argv in (["scene", "--out", "a\x00b"], ["show", "--scene", "x\x00", "--out", str(tmp_path / "s.html")],
                 ["plan", "--scene", "s\x00.json", "--start", HOME_TEXT, "--goal", HOME_TEXT, "--out",
                  str(tmp_path / "r.json")]):
        code, err, _ = run(capsys, argv)
        assert code == 2 and "NUL byte" in err, err
    with pytest.raises(FormatError, match="NUL byte"):
        read_text("a\x00", "scene")
    with pytest.raises(FormatError, match="NUL byte"):
        atomic_write_text(tmp_path / "a\x00", "x")


def test_cameras_files_are_checked(capsys, tmp_path):
    scene = tmp_path / "scene.json"
    scene.write_text(json.dumps(SCENE))
    base = ["plan", "--scene", str(scene), "--start", HOME_TEXT, "--goal", HOME_TEXT, "--out", str(tmp_path / "r.json")]
    good = tmp_path / "cams.yaml"
    good.write_text("- {name: head}\n")
    for extra, expected in ((["--cameras", str(good)], "--perceive cameras"),
                            (["--perceive", "cameras"], "--cameras"),
                            (["--perceive", "cameras", "--cameras", str(scene)], "non-empty list of cameras"),
                            (["--perceive", "cameras", "--cameras", str(tmp_path / "none.yaml")], "no such file")):
        code, err, _ = run(capsys, base + extra)
        assert code == 2 and expected in err, err
    code, err, _ = run(capsys, base + ["--look"])
    assert code == 2 and "--look: given without --perceive" in err, err
    code, _, out = run(capsys, base + ["--perceive", "head", "--look"])
    assert code == 0 and "head camera (2 frames)" in out, out
    bad = tmp_path / "bad.yaml"
    bad.write_text("- {name: side, translation: [0, 0, 1]}\n")
    code, err, _ = run(capsys, base + ["--perceive", "cameras", "--cameras", str(bad)])
    assert code == 2 and "rpy" in err and "bad.yaml" in err, err


def test_dataset_steps_are_named():
    from nicol_drake.data.config import DatasetConfig

    for name in ("dense_step", "keypoint_threshold", "fixed_step"):
        for value in (0, -0.1, float("nan")):
            with pytest.raises(ConfigError, match=name):
                DatasetConfig(**{name: value})


def test_configuration_arrays_of_text_or_bools_are_refused():
    from nicol_drake.robot.model import validate_configs
    from nicol_drake.timing import time_parameterize

    for bad in ([["1"] * 8], [[True] * 8], np.array([["0.1"] * 8, ["0.2"] * 8])):
        with pytest.raises(InputError, match="numbers"):
            validate_configs(bad, "path")
        with pytest.raises(InputError, match="path"):
            time_parameterize(bad)
    assert validate_configs(np.ones((2, 8), np.float32)).dtype == np.float64
