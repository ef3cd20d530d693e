import json

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from nicol_drake.cli import main
from nicol_drake.data.generate import DatasetConfig, generate_dataset
from nicol_drake.evaluation import EvalConfig, evaluate


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    from nicol_drake.learning.checkpoint import save_checkpoint
    from nicol_drake.learning.config import ModelConfig
    from nicol_drake.learning.model import KeypointDiffusionModel

    root = tmp_path_factory.mktemp("eval")
    data = root / "data"
    generate_dataset(DatasetConfig(scenes=4, plans_per_scene=3, scenes_per_shard=2, seed=5, restarts=1,
                                   test_fraction=0.5, mix="blocked"), data, workers=0, progress=False)
    torch.manual_seed(0)
    model = KeypointDiffusionModel(ModelConfig(down_dims=(16, 32), step_embed_dim=16))
    save_checkpoint(model, root / "ckpt", {"note": "untrained, for tests"})
    return root, data, root / "ckpt"


def test_evaluation_produces_every_table_and_plot(tiny):
    root, data, ckpt = tiny
    out = root / "report"
    config = EvalConfig.from_dict({"max_queries": 4, "shootout_queries": 2,
                                   "diffusion": {"batch_size": 4, "steps": 2, "max_rounds": 1},
                                   "numeric": {"time_budget": 1.0}})  # certified edges cost more than sampled ones
    report = evaluate(data, out, variants={"ablation": str(ckpt), "keypoints": str(ckpt)},
                      shootout=("diffusion-ddim", "diffusion-ddpm", "hybrid", "hybrid-no-direct", "rrtconnect", "aorrtc"),
                      shootout_checkpoint=str(ckpt), config=config, progress=False)
    assert report["dense_recheck_failures"] == 0
    for name in ("ablation", "keypoints"):
        v = report["variants"][name]
        for key in ("success_all", "success_hard", "success_blocked", "in_batch_histogram", "length_difference", "times"):
            assert key in v
        ib = v["in_batch_blocked"]  # the paper's loop measures a rate on every query
        assert ib["n"] == v["success_blocked"]["n"] and (ib["n"] == 0 or 0.0 <= ib["mean"] <= 1.0)
    assert set(report["shootout"]) == {"diffusion-ddim", "diffusion-ddpm", "hybrid", "hybrid-no-direct", "rrtconnect",
                                       "aorrtc"}
    for name in ("hybrid", "hybrid-no-direct"):  # the numeric backup solves what diffusion cannot
        assert report["shootout"][name]["success"] == 1.0
        assert sum(report["shootout"][name]["made_by"].values()) == 2
        assert "time_median_vs_rrtconnect" in report["shootout"][name]
    assert "direct" not in report["shootout"]["hybrid-no-direct"]["made_by"]
    assert report["shootout"]["rrtconnect"]["success"] == 1.0
    md = (out / "report.md").read_text()
    assert "| variant (paper's name) |" in md and "| keypoints (ablation) |" in md and "| planner |" in md
    assert (out / "in_batch_success.png").stat().st_size > 1000
    assert (out / "batch_joint_space.png").stat().st_size > 1000
    assert json.loads((out / "report.json").read_text())["queries"] == report["queries"]


def test_plan_cli_batch_round_trip(tiny, tmp_path):
    root, data, ckpt = tiny
    from nicol_drake.data.dataset import load_plans

    plans = load_plans(data, "test")
    queries = []
    for i in range(2):
        scene = plans["scenes"][int(plans["scene_index"][i])]
        queries.append({"scene": scene.to_dict(), "q_start": plans["start"][i].tolist(),
                        "q_goal": plans["goal"][i].tolist()})
    qpath = tmp_path / "queries.json"
    qpath.write_text(json.dumps(queries))
    out = tmp_path / "results.json"
    code = main(["plan", "--queries", str(qpath), "--planner", "hybrid", "--checkpoint", str(ckpt), "--out", str(out)])
    results = json.loads(out.read_text())
    assert code == 0 and len(results) == 2
    for q, r in zip(queries, results):
        assert r["status"] == "success"
        np.testing.assert_allclose(r["path"][0], q["q_start"])
        np.testing.assert_allclose(r["path"][-1], q["q_goal"])
        assert set(r["times"]) >= {"inference", "collision", "total"}
    # the numeric planners work in the same form
    code = main(["plan", "--queries", str(qpath), "--planner", "rrtconnect", "--out", str(out)])
    assert code == 0 and all(r["status"] == "success" for r in json.loads(out.read_text()))
    # a bad query gets its own status naming its field; the good one is still planned
    bad = {"scene": queries[0]["scene"], "q_start": [0] * 7, "q_goal": queries[0]["q_goal"]}
    qpath.write_text(json.dumps([bad, queries[1]]))
    assert main(["plan", "--queries", str(qpath), "--planner", "rrtconnect", "--out", str(out)]) == 1
    results = json.loads(out.read_text())
    assert results[0]["status"] == "invalid_input" and "queries[0].q_start" in results[0]["message"]
    assert results[1]["status"] == "success" and results[1]["certified"]
    # JSON Lines: one line per finished query
    lines = tmp_path / "results.jsonl"
    assert main(["plan", "--queries", str(qpath), "--planner", "rrtconnect", "--out", str(lines)]) == 1
    rows = [json.loads(line) for line in lines.read_text().splitlines()]
    assert [r["index"] for r in rows] == [0, 1] and rows[0]["status"] == "invalid_input"
    # one query whose start is outside the joint limits: an error naming the joint, exit 2
    scene_file = tmp_path / "scene.json"
    scene_file.write_text(json.dumps(queries[0]["scene"]))
    start = list(queries[0]["q_start"])
    start[0] = 3.0
    args = ["plan", "--scene", str(scene_file), "--start", ",".join(map(str, start)),
            "--goal", ",".join(map(str, queries[0]["q_goal"])), "--planner", "rrtconnect", "--out", str(out)]
    assert main(args) == 2


def test_training_cli_and_pretrain(tiny, tmp_path):
    root, data, _ = tiny
    cfg = tmp_path / "cfg.json"
    cfg.write_text(json.dumps({"model": {"down_dims": [16, 32], "step_embed_dim": 16, "num_points": 128,
                                         "point_cloud_embed_dim": 16},
                               "train": {"batch_size": 8, "steps": 6, "warmup_steps": 1, "checkpoint_every": 3,
                                         "eval_every": 3, "log_every": 1}}))
    enc = tmp_path / "encoder"
    assert main(["pretrain-encoder", "--data", str(data), "--out", str(enc), "--steps", "3", "--batch-size", "2",
                 "--num-points", "128"]) == 0
    # the encoder's embedding size must match the model config
    cfg_enc = json.loads((enc / "encoder.json").read_text())
    assert cfg_enc["embed_dim"] == 128
    cfg.write_text(cfg.read_text().replace('"point_cloud_embed_dim": 16', '"point_cloud_embed_dim": 128'))
    run = tmp_path / "run"
    assert main(["train", "--data", str(data), "--out", str(run), "--config", str(cfg), "--point-cloud",
                 "--encoder", str(enc)]) == 0
    from nicol_drake.learning.checkpoint import load_checkpoint

    model = load_checkpoint(run / "final")
    assert model.config.use_point_cloud
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"modle": {}}))
    assert main(["train", "--data", str(data), "--out", str(tmp_path / "r2"), "--config", str(bad)]) == 2
    # two datasets, one of them still being generated (its manifest names some of its shards)
    import shutil

    part = tmp_path / "partial"
    shutil.copytree(data, part)
    manifest = json.loads((part / "manifest.json").read_text())
    manifest["shards"], manifest["complete"] = manifest["shards"][:-1], False
    (part / "manifest.json").write_text(json.dumps(manifest))
    args = ["train", "--data", str(data), str(part), "--out", str(tmp_path / "r3"), "--config", str(cfg), "--steps", "2"]
    assert main(args) == 2  # incomplete, and --partial not given
    assert main(args + ["--partial"]) == 0
    extra = json.loads((tmp_path / "r3" / "final" / "config.json").read_text())["extra"]
    assert extra["dataset"] == [str(data), str(part)]
    assert extra["dataset_shards"][str(part)] == {"shards": [r["shard"] for r in manifest["shards"]],
                                                  "of": manifest["num_shards"], "complete": False}
    assert len(extra["dataset_config"]) == 2
    from nicol_drake.data.dataset import _hash

    written = json.loads((tmp_path / "r3" / "dataset_manifest.json").read_text())  # what was read, for shipping
    assert _hash(written) == extra["dataset_manifest_hash"] and len(written["datasets"][1]["shards"]) == 1
    # the student of a start/goal model on the same two datasets
    student = tmp_path / "student"
    assert main(["distill", "--teacher", str(tmp_path / "r3" / "final"), "--data", str(data), str(part), "--partial",
                 "--out", str(student), "--grasp-pairs", "0", "--config",
                 '{"pool": 16, "steps": 2, "batch_size": 8, "teacher_steps": 2}']) == 0
    assert load_checkpoint(student).config.sampling_steps == 1
    written = json.loads((student / "dataset_manifest.json").read_text())
    assert _hash(written) == json.loads((student / "config.json").read_text())["extra"]["dataset_manifest_hash"]
    # the collision term (the training scenes' cuboids) through the recipe's train section
    with_term = json.loads(cfg.read_text())
    with_term["train"].update(collision_weight=10.0, collision_samples=4)
    cfg_term = tmp_path / "term.json"
    cfg_term.write_text(json.dumps(with_term))
    assert main(["train", "--data", str(data), "--out", str(tmp_path / "r4"), "--config", str(cfg_term),
                 "--steps", "2"]) == 0
    saved = json.loads((tmp_path / "r4" / "final" / "config.json").read_text())["extra"]["train_config"]
    assert saved["collision_weight"] == 10.0 and saved["collision_samples"] == 4


def test_shootout_metrics_by_hand():
    from nicol_drake.evaluation import shootout_metrics

    def row(ok, length, t, planner):
        return {"success": ok, "status": "success" if ok else "no_plan_found", "length": length,
                "times": {"total": t}, "planner": planner}

    rows = {"hybrid": [row(True, 1.0, 0.01, "direct"), row(True, 3.0, 0.5, "diffusion"), row(True, 4.0, 0.9, "rrtconnect")],
            "rrtconnect": [row(True, 1.2, 0.02, "rrtconnect"), row(True, 3.3, 0.1, "rrtconnect"), row(False, 0, 1.0, "rrtconnect")],
            "aorrtc": [row(True, 1.0, 1.0, "aorrtc"), row(True, 2.0, 1.0, "aorrtc"), row(True, 4.0, 1.0, "aorrtc")]}
    m = shootout_metrics(rows, [False, True, True], "ckpt")
    h = m["hybrid"]
    assert h["made_by"] == {"diffusion": 1, "direct": 1, "rrtconnect": 1} and h["numeric_fallbacks"] == 1
    assert h["time_median"] == 0.5 and h["time_median_blocked"] == pytest.approx(0.7)
    assert h["time_median_vs_rrtconnect"] == pytest.approx(0.5 / 0.1)
    assert h["time_median_blocked_vs_rrtconnect"] == pytest.approx(0.7 / 0.55)
    assert h["length_median_vs_aorrtc"] == pytest.approx(1.0)  # ratios 1.0, 1.5, 1.0
    assert h["length_median_vs_aorrtc_blocked"] == pytest.approx(1.25)
    assert h["length_ratio_median_blocked"] == pytest.approx(1.25)  # 3 / 2 and 4 / 4
    assert [q["planner"] for q in h["queries"]] == ["direct", "diffusion", "rrtconnect"]
    assert m["rrtconnect"]["success"] == pytest.approx(2 / 3)
    assert m["aorrtc"]["length_ratio_median"] == pytest.approx(1.0) and m["aorrtc"]["checkpoint"] is None
    assert m["rrtconnect"]["length_ratio_median"] == pytest.approx(np.median([1.2, 1.65]))


def test_evaluation_reports_every_metric_per_scene_family(tmp_path, tiny):
    _, _, ckpt = tiny
    data = tmp_path / "data"
    # seed 4: one tabletop and one bin scene in the test split
    generate_dataset(DatasetConfig(scenes=4, plans_per_scene=2, scenes_per_shard=2, seed=4, restarts=1,
                                   test_fraction=0.5, families={"tabletop": 0.5, "bin": 0.5}),
                     data, workers=0, progress=False)
    config = EvalConfig.from_dict({"max_queries": 6, "shootout_queries": 6,
                                   "diffusion": {"batch_size": 4, "steps": 2, "max_rounds": 1}})
    from nicol_drake.planning import PlannerSpec

    report = evaluate(data, tmp_path / "report", variants={"ablation": str(ckpt)}, shootout=("rrtconnect",),
                      extra_shootout={"rrt-half-second": PlannerSpec.from_dict(
                          {"name": "rrtconnect", "numeric": {"time_budget": 0.5}})},
                      config=config, progress=False)
    assert list(report["shootout"]) == ["rrtconnect", "rrt-half-second"]
    by_family = report["variants"]["ablation"]["by_family"]
    assert set(by_family) == set(report["queries_by_family"]) and sum(report["queries_by_family"].values()) == \
        report["queries"]
    for fam, m in by_family.items():
        assert set(m) >= {"success_all", "success_blocked", "success_hard", "length_difference", "times"}
        assert m["success_all"]["n"] == report["queries_by_family"][fam]
    shoot = report["shootout_by_family"]
    assert set(shoot) == set(by_family)
    assert sum(s["rrtconnect"]["n"] for s in shoot.values()) == report["shootout"]["rrtconnect"]["n"]
    assert set(by_family) == {"tabletop", "bin"}
    text = (tmp_path / "report" / "report.md").read_text()
    assert "Per scene family" in text and "Shoot-out per scene family" in text


def test_the_default_shootout_names_every_row():
    from nicol_drake.evaluation import SHOOTOUT, shootout_specs

    assert list(shootout_specs(EvalConfig(), "keypoints")) == list(SHOOTOUT)


def test_the_default_shootout_measures_the_default_planners():
    """The ``diffusion`` and ``hybrid`` rows are the planners make_planner builds by default (the
    default checkpoint, its student, the planners' own settings); no requested row is dropped."""
    from nicol_drake.evaluation import shootout_specs
    from nicol_drake.planning import DEFAULT_CHECKPOINT, PlannerSpec

    specs = shootout_specs(EvalConfig())
    assert specs["hybrid"] == PlannerSpec("hybrid", DEFAULT_CHECKPOINT, numeric=EvalConfig().numeric)
    assert specs["diffusion"] == PlannerSpec("diffusion", DEFAULT_CHECKPOINT)
    assert all(spec.checkpoint == DEFAULT_CHECKPOINT for spec in specs.values() if spec.learned)
    from nicol_drake.evaluation.run import _shootout

    assert list(_shootout(("rrtconnect", "hybrid"), EvalConfig(), None)) == ["rrtconnect", "hybrid"]


def test_the_recheck_sees_each_querys_true_scene():
    """A planner that returns a certified-looking plan through a cuboid is caught by the
    independent re-check (it is given the query's scene, not the robot alone)."""
    from nicol_drake.collision import CheckerSettings, CollisionChecker
    from nicol_drake.evaluation.run import _Recheck, _run
    from nicol_drake.planning.result import PlanResult
    from nicol_drake.robot import HOME
    from nicol_drake.scene import Cuboid, Scene

    q2 = HOME.copy()
    q2[0] += 0.9
    checker = CollisionChecker(threads=1)
    mid = checker.spheres.model.body_poses(HOME + 0.5 * (q2 - HOME))[7, :3, 3]
    scene = Scene((Cuboid("wall", (0.3, 0.02, 0.3), tuple(mid)),))

    class Liar:
        def plan(self, q_start, q_goal):
            path = np.vstack([q_start, q_goal])
            return PlanResult(status="success", path=path, keypoints=path, certified=True, planner="liar")

    queries = {"scenes": [scene], "scene_index": np.array([0]), "start": HOME[None], "goal": q2[None]}
    recheck = _Recheck(CheckerSettings(tier="drake").make_checker(threads=1), 0.005)
    rows = _run(Liar(), checker, queries, 1, recheck)
    assert not rows[0]["success"] and recheck.failed == 1


def test_evaluation_from_the_head_camera(tiny):
    root, data, ckpt = tiny
    config = EvalConfig.from_dict({"max_queries": 2, "shootout_queries": 2, "perceive": "head", "look": True,
                                   "diffusion": {"batch_size": 4, "steps": 2, "max_rounds": 1},
                                   "numeric": {"time_budget": 1.0}})
    report = evaluate(data, root / "report_head", variants={}, shootout=("rrtconnect",), config=config,
                      progress=False)
    assert report["config"]["perceive"] == "head" and report["config"]["look"] is True
    assert report["dense_recheck_failures"] == 0
    with pytest.raises(Exception, match="perceive"):
        EvalConfig.from_dict({"perceive": "tail"})
    with pytest.raises(Exception, match="look: needs perceive"):
        EvalConfig.from_dict({"look": True})
    with pytest.raises(Exception, match="look: expected true or false"):
        EvalConfig.from_dict({"perceive": "head", "look": "yes"})


def test_evaluation_from_external_cameras(tiny):
    root, data, ckpt = tiny
    cameras = [{"name": "head"}, {"name": "side", "translation": [0.6, -1.4, 1.5], "rpy": [-2.2, 0.0, 0.0]}]
    config = EvalConfig.from_dict({"max_queries": 2, "shootout_queries": 2, "perceive": "cameras", "cameras": cameras,
                                   "numeric": {"time_budget": 1.0}})
    assert [c.name for c in config.depth_cameras()] == ["head", "side"]
    report = evaluate(data, root / "report_cameras", variants={}, shootout=("rrtconnect",), config=config,
                      progress=False)
    assert report["config"]["perceive"] == "cameras" and report["config"]["cameras"][1]["name"] == "side"
    assert report["dense_recheck_failures"] == 0
    with pytest.raises(Exception, match=r"cameras\[1\]"):
        EvalConfig.from_dict({"perceive": "cameras", "cameras": [{"name": "head"}, {"name": "x", "translation": [0, 0]}]})
    with pytest.raises(Exception, match="unique"):
        EvalConfig.from_dict({"perceive": "cameras", "cameras": [{"name": "head"}, {"name": "head"}]})
