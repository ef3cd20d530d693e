import json
import shutil

import numpy as np
import pytest

from nicol_drake.collision import CollisionChecker
from nicol_drake.data import representations as rep
from nicol_drake.data.dataset import PlanDataset, load_plans
from nicol_drake.data.generate import DatasetConfig, generate_dataset, iter_shards, load_manifest
from nicol_drake.errors import ConfigError, FormatError, InputError

TINY = dict(scenes=3, plans_per_scene=2, scenes_per_shard=1, seed=3, restarts=1, test_fraction=0.34)


def test_keypoints_recover_polyline_vertices(rng):
    vertices = np.cumsum(rng.normal(0, 0.4, size=(6, 8)), axis=0)
    dense = np.vstack([np.linspace(vertices[i], vertices[i + 1], 37)[:-1] for i in range(5)] + [vertices[-1:]])
    np.testing.assert_allclose(rep.keypoints(dense), vertices, atol=1e-9)
    # a straight line has only its ends
    line = np.linspace(np.zeros(8), np.ones(8), 50)
    assert len(rep.keypoints(line)) == 2
    # a slight bend below the threshold is not a keypoint
    bend = np.array([np.zeros(8), np.r_[1.0, 0.001, np.zeros(6)], np.r_[2.0, 0.0, np.zeros(6)]])
    assert len(rep.keypoints(bend)) == 2


def test_fixed_step_spacing_is_equal(rng):
    path = np.cumsum(rng.normal(0, 0.5, size=(5, 8)), axis=0)
    pts = rep.fixed_step(path, 0.25)
    gaps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    # equal arc-length spacing: chords are <= the step, equal on straight stretches
    assert gaps.max() <= 0.25 + 1e-9
    np.testing.assert_allclose(pts[0], path[0])
    np.testing.assert_allclose(pts[-1], path[-1])
    line = rep.fixed_step(np.array([np.zeros(8), np.full(8, 1.0)]), 0.25)
    np.testing.assert_allclose(np.linalg.norm(np.diff(line, axis=0), axis=1), np.sqrt(8) / (len(line) - 1))


def test_training_samples_pad_with_goal():
    pts = np.arange(5 * 8, dtype=float).reshape(5, 8)
    start, goal, target = rep.training_samples(pts, horizon=16)
    assert start.shape == (4, 8) and target.shape == (4, 16, 8)
    np.testing.assert_array_equal(start, pts[:4])
    np.testing.assert_array_equal(goal, np.repeat(pts[-1:], 4, axis=0))
    np.testing.assert_array_equal(target[0, :4], pts[1:5])
    np.testing.assert_array_equal(target[0, 4:], np.repeat(pts[-1:], 12, axis=0))
    np.testing.assert_array_equal(target[3], np.repeat(pts[-1:], 16, axis=0))
    with pytest.raises(InputError, match="points"):
        rep.training_samples(pts[:1])


def test_hard_threshold():
    assert not rep.is_hard(4) and rep.is_hard(5)


@pytest.fixture(scope="module")
def tiny_dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("data") / "tiny"
    generate_dataset(DatasetConfig(**TINY), out, workers=0, progress=False)
    return out


def _content(out):
    m = load_manifest(out)
    return [(s["shard"], s["content_sha256"], s["plans"]) for s in m["shards"]], m["counts"]


def test_generated_paths_pass_dense_check(tiny_dataset):
    checker = CollisionChecker(threads=1)
    plans = load_plans(tiny_dataset)
    assert len(plans["path"]) == 6
    for path, scene_index in zip(plans["path"], plans["scene_index"]):
        checker.set_scene(plans["scenes"][int(scene_index)])
        assert checker.check_path_sampled(path, 0.005)
    report = json.loads((tiny_dataset / "report.json").read_text())
    assert sum(s["plans"] for s in report["splits"].values()) == 6


def test_resume_after_interruption_gives_same_dataset(tiny_dataset, tmp_path):
    out = tmp_path / "resumed"
    shutil.copytree(tiny_dataset, out)
    # simulate a kill: one shard lost entirely, one shard file written but its sidecar missing
    (out / "shards" / "shard_00001.zarr.zip").unlink()
    (out / "shards" / "shard_00002.zarr.zip.json").unlink()
    manifest = generate_dataset(DatasetConfig(**TINY), out, workers=0, progress=False)
    assert manifest["complete"]
    assert _content(out) == _content(tiny_dataset)


def test_truncated_shard_is_detected_and_regenerated(tiny_dataset, tmp_path):
    out = tmp_path / "corrupt"
    shutil.copytree(tiny_dataset, out)
    shard = out / "shards" / "shard_00000.zarr.zip"
    shard.write_bytes(shard.read_bytes()[: shard.stat().st_size // 2])
    with pytest.raises(FormatError, match="checksum mismatch"):
        list(iter_shards(out))
    generate_dataset(DatasetConfig(**TINY), out, workers=0, progress=False)
    assert _content(out) == _content(tiny_dataset)
    assert len(list(iter_shards(out))) == 3


def test_other_config_in_same_dir_is_refused(tiny_dataset):
    with pytest.raises(ConfigError, match="another config"):
        generate_dataset(DatasetConfig(**{**TINY, "seed": 4}), tiny_dataset, workers=0, progress=False)


def test_bad_arguments():
    with pytest.raises(ConfigError, match="unknown key"):
        DatasetConfig.from_dict({"scnee": 3})
    with pytest.raises(ConfigError, match=r"dataset config\.scene: expected a mapping, got 3"):
        DatasetConfig.from_dict({"scene": 3})
    with pytest.raises(ConfigError, match="mix"):
        DatasetConfig(mix="hard")
    with pytest.raises(ConfigError, match="scenes"):
        DatasetConfig(scenes=0)
    with pytest.raises(ConfigError, match=r"dataset config\.numeric\.planner: unknown planner 'astar'"):
        DatasetConfig.from_dict({"numeric": {"planner": "astar"}})
    with pytest.raises(ConfigError, match="planner"):
        DatasetConfig.from_dict({"planner": "astar"})  # the flat key of older manifests


def test_torch_dataset(tiny_dataset):
    ds = PlanDataset(tiny_dataset, "train", representation="keypoints", point_cloud=True, num_points=256)
    item = ds[0]
    assert item["start"].shape == (8,) and item["target"].shape == (16, 8)
    assert item["point_cloud"].shape == (256, 3)
    stats = ds.statistics()
    assert len(stats["min"]) == 8 and all(lo <= hi for lo, hi in zip(stats["min"], stats["max"]))
    fixed = PlanDataset(tiny_dataset, "train", representation="fixed-step")
    assert len(fixed) >= len(ds)
    with pytest.raises(InputError, match="representation"):
        PlanDataset(tiny_dataset, representation="splines")


@pytest.mark.slow
def test_ray_two_workers_match_one_worker(tiny_dataset, tmp_path):
    out = tmp_path / "ray2"
    generate_dataset(DatasetConfig(**TINY), out, workers=2, progress=False)
    assert _content(out) == _content(tiny_dataset)
    a = load_plans(out)
    b = load_plans(tiny_dataset)
    for name in ("start", "goal", "length"):
        np.testing.assert_array_equal(a[name], b[name])
    for pa, pb in zip(a["path"], b["path"]):
        np.testing.assert_array_equal(pa, pb)


def test_flat_manifest_configs_of_older_datasets_still_read():
    old = {"scenes": 4, "plans_per_scene": 2, "planner": "rrtconnect", "time_budget": 5.0, "simplify": True,
           "simplify_time": 5.0, "scene_config": {"min_cuboids": 3}, "ik_config": {}}
    config = DatasetConfig.from_dict(old)
    assert config == DatasetConfig(scenes=4, plans_per_scene=2)
    assert config.numeric.time_budget == 5.0 and config.scene.min_cuboids == 3
    assert DatasetConfig.from_dict(config.to_dict()) == config
    with pytest.raises(ConfigError, match=r"dataset config.numeric.time_budget"):
        DatasetConfig.from_dict({"numeric": {"time_budget": "soon"}})


def test_several_datasets_and_one_still_being_generated(tiny_dataset, tmp_path):
    from nicol_drake.data.dataset import _hash

    part = tmp_path / "partial"
    shutil.copytree(tiny_dataset, part)
    manifest = json.loads((part / "manifest.json").read_text())
    manifest["shards"], manifest["complete"] = manifest["shards"][:2], False  # as while generating
    (part / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(FormatError, match=r"incomplete \(2 of 3 shards\)"):
        PlanDataset(part, "train")
    kw = dict(point_cloud=True, num_points=64)
    one = PlanDataset(tiny_dataset, "train", **kw)
    partial = PlanDataset(part, "train", partial=True, **kw)
    assert 0 < partial.num_plans < one.num_plans and partial.shards == [[0, 1]]
    both = PlanDataset([tiny_dataset, part], "train", partial=True, **kw)
    assert len(both) == len(one) + len(partial) and both.num_plans == one.num_plans + partial.num_plans
    np.testing.assert_array_equal(both.target, np.concatenate([one.target, partial.target]))
    first, second = set(both.scene_index[:len(one)]), set(both.scene_index[len(one):])
    assert first == set(one.scene_index) and not first & second  # the second's scenes renumbered after
    # each scene keeps the cloud its own dataset draws for it
    np.testing.assert_array_equal(both[len(one)]["point_cloud"], partial[0]["point_cloud"])
    assert both.scenes[int(both.scene_index[len(one)])] == partial.scenes[int(partial.scene_index[0])]
    assert one.manifest_hash == _hash(load_manifest(tiny_dataset))  # one dataset: as before
    assert both.manifest_hash not in (one.manifest_hash, partial.manifest_hash)
    assert both.dataset_configs == [one.dataset_configs, partial.dataset_configs]
    with pytest.raises(InputError, match="same dataset"):
        PlanDataset([tiny_dataset, tiny_dataset], "train")
    for bad in ([], 123, [tiny_dataset, 4], None):
        with pytest.raises(InputError, match="data_dir"):
            PlanDataset(bad, "train")


def test_a_learned_label_planner_labels_the_blocked_queries(tmp_path):
    """``label_planner``: the blocked queries are planned by the hybrid (the shipped checkpoint,
    named in the manifest), every stored path certified; the same config gives the same plans
    (its noise and its backup's seed come from the plan); bad specs are named."""
    pytest.importorskip("torch")
    config = DatasetConfig(**{**TINY, "scenes": 2, "mix": "blocked"}, label_planner={"name": "hybrid"})
    assert config.label_planner["checkpoint"] == "keypoints_families"
    out = tmp_path / "labelled"
    manifest = generate_dataset(config, out, workers=0, progress=False)
    assert manifest["config"]["label_planner"] == {"name": "hybrid", "checkpoint": "keypoints_families"}
    weights = manifest["config"]["label_weights"]
    assert set(weights) == {"keypoints_families", "keypoints_families_1step"} and all(len(h) == 64 for h in weights.values())
    assert not {"label_planner", "label_weights"} & set(DatasetConfig(**TINY).to_dict())  # numeric manifests as before
    plans = load_plans(out)
    assert len(plans["path"]) == 4 and plans["blocked"].any()
    checker = CollisionChecker(threads=1)
    for path, scene_index in zip(plans["path"], plans["scene_index"]):
        checker.set_scene(plans["scenes"][int(scene_index)])
        assert checker.certify_path(path).certified
    again = generate_dataset(config, tmp_path / "again", workers=0, progress=False)
    assert [s["content_sha256"] for s in again["shards"]] == [s["content_sha256"] for s in manifest["shards"]]
    assert DatasetConfig.from_dict(config.to_dict()) == config
    for bad, match in (({"name": "rrtconnect"}, "learned planner"), ("hybrid", "planner spec mapping"),
                       ({"name": "hybrid", "diffusion": {"steps": "x"}}, r"label_planner\.diffusion\.steps"),
                       ({"name": "nope"}, "unknown planner")):
        with pytest.raises(ConfigError, match=match):
            DatasetConfig(label_planner=bad)
    with pytest.raises(ConfigError, match="label_weights"):
        DatasetConfig(label_weights=weights)
    # other weights than the dataset's (a retrained checkpoint under the same name): refused
    from nicol_drake.data.shards import generate_shard

    other = DatasetConfig(**{**TINY, "scenes": 2, "mix": "blocked", "seed": 9}, label_planner={"name": "hybrid"},
                          label_weights={**weights, "keypoints_families": "0" * 64})
    with pytest.raises(ConfigError, match="label_weights"):
        generate_shard(other, 0)


def test_labels_kept_clear_where_they_can(tmp_path):
    """``label_clearance``: a blocked query is labelled at the raised floor (at most 0.8x its
    nearer end's clearance), certified at it; the floor each plan kept is stored; a query whose
    ends leave no room is planned at ``clearance_floor``; bad values are named."""
    pytest.importorskip("torch")
    from nicol_drake.data.reader import iter_shards
    from nicol_drake.data.shards import label_floors

    config = DatasetConfig(**{**TINY, "scenes": 2, "mix": "blocked"}, label_planner={"name": "hybrid"},
                           label_clearance=0.006)
    out = tmp_path / "clear"
    manifest = generate_dataset(config, out, workers=0, progress=False)
    assert manifest["config"]["label_clearance"] == 0.006
    assert "label_clearance" not in DatasetConfig(**TINY, label_planner={"name": "hybrid"}).to_dict()
    floors = np.concatenate([a["plans/label_floor"] for a, _ in iter_shards(out)])
    plans = load_plans(out)
    assert len(floors) == len(plans["path"]) == 4
    assert (floors >= config.clearance_floor).all() and (floors <= 0.006 + 1e-12).all()
    assert (floors[plans["blocked"]] > config.clearance_floor).any()
    checker = CollisionChecker(threads=1)
    for path, scene_index, floor in zip(plans["path"], plans["scene_index"], floors):
        checker.set_scene(plans["scenes"][int(scene_index)])
        with checker.raised_floor(float(floor)):
            assert checker.certify_path(path).certified
        assert checker.clearance_floor == config.clearance_floor  # restored
        ends = min(checker.clearance(path[0]), checker.clearance(path[-1]))
        assert floor == config.clearance_floor or floor <= 0.8 * ends + 1e-12
    # a start 2 mm from an obstacle: raised to 0.8 x 2 mm; one closer than 1.25 mm: not raised
    start, goal = plans["start"][0], plans["goal"][0]
    checker.clearance = lambda q, cap=1.0: 0.002 if q is start else 0.05
    assert label_floors(checker, config, start, goal) == pytest.approx([0.0016, config.clearance_floor])
    checker.clearance = lambda q, cap=1.0: 0.0012 if q is start else 0.05
    assert label_floors(checker, config, start, goal) == [config.clearance_floor]
    assert label_floors(checker, DatasetConfig(**TINY), start, goal) == [config.clearance_floor]
    for bad in (0.0005, 0.001, float("nan"), "x", True, -1.0):
        with pytest.raises(ConfigError, match="label_clearance"):
            DatasetConfig(label_planner={"name": "hybrid"}, label_clearance=bad)
    with pytest.raises(ConfigError, match="label_clearance: given without"):
        DatasetConfig(label_clearance=0.005)


def test_raised_floor_is_restored_and_never_lowered():
    checker = CollisionChecker(threads=1)
    own = checker.clearance_floor
    with pytest.raises(RuntimeError):
        with checker.raised_floor(0.01):
            assert checker.clearance_floor == 0.01 == checker.settings.clearance_floor
            raise RuntimeError
    assert checker.clearance_floor == own == checker.settings.clearance_floor
    for bad in (own / 2, float("inf"), "1", None):
        with pytest.raises(ConfigError, match="floor"):
            with checker.raised_floor(bad):
                pass


def _ray_processes(marker: bytes = b"raylet") -> set[int]:
    """PIDs of the processes whose command starts with ``marker`` in its first word (the raylet;
    ``ray::`` for Ray's task workers)."""
    import os

    out = set()
    for pid in os.listdir("/proc"):
        if pid.isdigit():
            try:
                with open(f"/proc/{pid}/cmdline", "rb") as f:
                    if marker in f.read().split(b"\0")[0]:
                        out.add(int(pid))
            except OSError:
                pass
    return out


def _raylets() -> set[int]:
    return _ray_processes(b"raylet")


@pytest.mark.slow
def test_sigterm_stops_the_local_ray_of_generate_data(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    before = _raylets()
    proc = subprocess.Popen([sys.executable, "-m", "nicol_drake.cli", "generate-data", "--scenes", "200",
                             "--plans-per-scene", "3", "--workers", "1", "--no-progress", "--out", str(tmp_path / "d")],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    workers_before = _ray_processes(b"ray::")
    deadline = time.time() + 120  # until its tasks run (ray.init has returned)
    while time.time() < deadline and not (_ray_processes(b"ray::") - workers_before):
        time.sleep(0.5)
    assert _raylets() - before, "no local Ray started"
    time.sleep(1)
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(timeout=60) == 128 + signal.SIGTERM  # not 1, nor an abort in Ray's handler
    deadline = time.time() + 30
    while time.time() < deadline and (_raylets() - before):
        time.sleep(0.5)
    assert not (_raylets() - before), "the local Ray outlived the run"
