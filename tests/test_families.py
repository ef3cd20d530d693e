import dataclasses
import math
import subprocess
import sys
import typing

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from nicol_drake.errors import ConfigError
from nicol_drake.queries import QuerySampler
from nicol_drake.robot import TABLE_TOP_Z, WORKSPACE_LOWER, WORKSPACE_UPPER
from nicol_drake.scene import SCENE_FAMILIES, SceneSamplingConfig, sample_scene
from nicol_drake.scene.families import (
    FAMILY_BLOCKED_FRACTION,
    FamilyScene,
    sample_family_scene,
    scene_family,
    shard_families,
)


@pytest.fixture(scope="module")
def home_is_free():
    from nicol_drake.collision import home_is_free

    return home_is_free


@pytest.fixture(scope="module")
def queries():
    from nicol_drake.collision import CollisionChecker

    return QuerySampler(CollisionChecker(threads=1))


def _scenes(family, home_is_free, n=4):
    config = SceneSamplingConfig(family=family)
    return config, [sample_family_scene(np.random.default_rng([21, k]), config, is_valid=home_is_free)
                    for k in range(n)]


def _inside_any(points, cuboids) -> np.ndarray:
    """bool per point: inside some cuboid."""
    inside = np.zeros(len(points), bool)
    for c in cuboids:
        local = (points - np.array(c.translation)) @ c.rotation()
        inside |= np.all(np.abs(local) < np.array(c.size) / 2, axis=1)
    return inside


def _in_region(p, region, tol=2e-3) -> bool:
    c, s = math.cos(region.yaw), math.sin(region.yaw)
    d = np.asarray(p) - np.asarray(region.center)
    local = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]])
    return bool(np.all(np.abs(local) <= np.asarray(region.half_extents) + tol))


@pytest.mark.parametrize("family", SCENE_FAMILIES)
def test_family_scenes_are_valid(family, home_is_free):
    config, drawn = _scenes(family, home_is_free)
    for fs in drawn:
        assert isinstance(fs, FamilyScene) and fs.family == family
        assert home_is_free(fs.scene)
        for c in fs.scene.cuboids:
            assert np.all(np.array(c.translation[:2]) >= WORKSPACE_LOWER[:2])
            assert np.all(np.array(c.translation[:2]) <= WORKSPACE_UPPER[:2])
            assert c.corners()[:, 2].min() >= TABLE_TOP_Z - 1e-9
        if family in ("shelf", "bin"):  # whole boards inside the workspace, standing on the table
            corners = np.vstack([c.corners() for c in fs.scene.cuboids])
            assert np.all(corners >= WORKSPACE_LOWER - 1e-9) and np.all(corners <= WORKSPACE_UPPER + 1e-9)
            assert corners[:, 2].min() == pytest.approx(TABLE_TOP_Z)
    if family == "tabletop":
        assert all(config.min_cuboids <= len(fs.scene.cuboids) <= config.max_cuboids for fs in drawn)
        assert all(not fs.regions for fs in drawn)
    elif family == "clutter":
        lo, hi = config.clutter_cuboids
        assert all(lo <= len(fs.scene.cuboids) <= hi for fs in drawn) and lo >= 6
        for fs in drawn:
            for c in fs.scene.cuboids:
                assert c.translation[2] - c.size[2] / 2 == pytest.approx(TABLE_TOP_Z)  # resting on the table
    elif family == "shelf":
        for fs in drawn:
            assert all(min(c.size) == pytest.approx(config.board_thickness) for c in fs.scene.cuboids)
            cells = [r for r in fs.regions if r.name.startswith("cell")]
            assert len(cells) >= 2
            for r in cells:  # open towards the robot: nothing between a compartment and the robot (-x)
                ray = np.asarray(r.center) - np.outer(np.linspace(0, 0.4, 81), [1.0, 0.0, 0.0])
                assert not _inside_any(ray, fs.scene.cuboids).any(), r.name
                assert not _inside_any(np.asarray(r.center)[None], fs.scene.cuboids).any()
    elif family == "bin":
        for fs in drawn:
            assert all(min(c.size) == pytest.approx(config.bin_wall_thickness) for c in fs.scene.cuboids)
            inside = [r for r in fs.regions if r.name.endswith("inside")]
            assert len(fs.scene.cuboids) == 5 * len(inside) and 1 <= len(inside) <= 2
            for r in inside:  # open at the top
                column = np.asarray(r.center) + np.outer(np.linspace(-0.02, 0.4, 60), [0.0, 0.0, 1.0])
                assert not _inside_any(column, fs.scene.cuboids).any()


@pytest.mark.parametrize("family", SCENE_FAMILIES)
def test_family_queries(family, home_is_free, queries):
    checker = queries.checker
    fs = sample_family_scene(np.random.default_rng([22, 0]), SceneSamplingConfig(family=family), is_valid=home_is_free)
    queries.set_scene(fs)
    drawn = queries.sample(np.random.default_rng(3), 20)
    blocked = np.array([q.blocked for q in drawn])
    for q in drawn:
        assert checker.check_config(q.q_start) and checker.check_config(q.q_goal)
    for q in drawn[:4]:  # the certified test on the 2-point path
        assert q.blocked == (not checker.check_path(np.array([q.q_start, q.q_goal])))
    assert blocked.any()
    assert blocked.mean() >= FAMILY_BLOCKED_FRACTION[family] - 0.25
    if fs.regions:  # shelf and bin: every hand in one of the family's grasp regions
        for q in drawn:
            for qq in (q.q_start, q.q_goal):
                p = checker.model.forward_kinematics(qq, "r_laser").translation()
                assert any(_in_region(p, r) for r in fs.regions)
        names = {r.name for r in fs.regions}
        assert any("cell" in n or "inside" in n for n in names)
        assert "top" in names or any("beside" in n for n in names)


def test_tabletop_is_the_former_sampler(home_is_free):
    a = sample_scene(np.random.default_rng(11), is_valid=home_is_free)
    b = sample_family_scene(np.random.default_rng(11), SceneSamplingConfig(family="tabletop"), is_valid=home_is_free)
    assert a == b.scene


def test_validity_callback_decides():
    calls = []

    def every_third(scene):
        calls.append(scene)
        return len(calls) % 3 == 0

    scene = sample_scene(np.random.default_rng(0), SceneSamplingConfig(family="bin"), is_valid=every_third)
    assert len(calls) == 3 and scene == calls[-1]
    from nicol_drake.errors import InputError, SamplingError

    with pytest.raises(SamplingError, match="shelf"):
        sample_scene(0, SceneSamplingConfig(family="shelf", max_attempts=5), is_valid=lambda s: False)
    with pytest.raises(InputError, match="is_valid"):
        sample_scene(0, is_valid="home")
    with pytest.raises(TypeError, match="is_valid"):
        sample_scene(0)  # the caller says what a valid scene is


def test_scene_module_does_not_import_collision():
    code = ("import sys, numpy as np\n"
            "from nicol_drake.scene import SceneSamplingConfig, sample_scene\n"
            "for family in ('tabletop', 'clutter', 'shelf', 'bin'):\n"
            "    sample_scene(np.random.default_rng(0), SceneSamplingConfig(family=family), is_valid=lambda s: True)\n"
            "heavy = [m for m in ('nicol_drake.collision', 'pydrake', 'torch') if m in sys.modules]\n"
            "assert not heavy, heavy\n")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_bad_family_is_a_config_error():
    with pytest.raises(ConfigError, match=r"family: expected one of .*'forest'"):
        SceneSamplingConfig(family="forest")
    with pytest.raises(ConfigError, match="family"):
        SceneSamplingConfig.from_dict({"family": "forest"})
    with pytest.raises(ConfigError, match="board_thickness"):
        SceneSamplingConfig(board_thickness=0.0)
    with pytest.raises(ConfigError, match="shelf_rows/shelf_columns"):
        SceneSamplingConfig(shelf_rows=(1, 1), shelf_columns=(1, 1))
    from nicol_drake.data.generate import DatasetConfig

    with pytest.raises(ConfigError, match="families: unknown family 'forest'"):
        DatasetConfig(families={"forest": 1.0})
    with pytest.raises(ConfigError, match=r"families.shelf: expected a finite weight"):
        DatasetConfig(families={"shelf": -1.0})
    with pytest.raises(ConfigError, match="families: the weights must not all be 0"):
        DatasetConfig(families={"shelf": 0.0})
    with pytest.raises(ConfigError, match="scene.family"):
        DatasetConfig.from_dict({"scene": {"family": "shelf"}})


def test_family_choice_is_deterministic_and_follows_weights():
    weights = {"tabletop": 1.0, "shelf": 3.0}
    drawn = [scene_family(0, i, weights) for i in range(400)]
    assert drawn == [scene_family(0, i, weights) for i in range(400)]
    assert set(drawn) == {"tabletop", "shelf"}
    assert drawn.count("shelf") / 400 == pytest.approx(0.75, abs=0.07)
    assert {scene_family(0, i, {"bin": 1.0}) for i in range(20)} == {"bin"}


def test_default_dataset_config_is_unchanged():
    from nicol_drake.data.generate import DatasetConfig

    config = DatasetConfig()
    assert "families" not in config.to_dict()  # manifests of one-family datasets as before
    assert DatasetConfig.from_dict(config.to_dict()) == config
    mixed = DatasetConfig(families={"tabletop": 1, "bin": 2})
    assert mixed.to_dict()["families"] == {"tabletop": 1.0, "bin": 2.0}
    assert DatasetConfig.from_dict(mixed.to_dict()) == mixed


def test_dataset_mixing_two_families(tmp_path):
    from nicol_drake.data.dataset import load_plans, scene_from_arrays
    from nicol_drake.data.generate import DatasetConfig, generate_dataset, iter_shards, load_manifest

    weights = {"tabletop": 1.0, "bin": 1.0}
    seed = next(s for s in range(100) if {scene_family(s, i, weights) for i in range(2)} == set(weights))
    config = DatasetConfig(scenes=2, plans_per_scene=1, scenes_per_shard=1, seed=seed, restarts=1, mix="paper",
                           test_fraction=0.0, families=weights)
    generate_dataset(config, tmp_path / "mixed", workers=0, progress=False)
    manifest = load_manifest(tmp_path / "mixed")
    assert manifest["complete"] and manifest["config"]["families"] == weights
    recorded = {}
    for arrays, _ in iter_shards(tmp_path / "mixed"):
        for i, (index, family) in enumerate(zip(arrays["scenes/index"], shard_families(arrays))):
            recorded[int(index)] = family
            scene = scene_from_arrays(arrays, i)
            assert len(scene.cuboids) == int(arrays["scenes/num_cuboids"][i])
            if family == "bin":
                assert len(scene.cuboids) in (5, 10) and arrays["scenes/size"].shape[1] >= len(scene.cuboids)
    assert recorded == {i: scene_family(seed, i, weights) for i in range(2)}
    assert len(load_plans(tmp_path / "mixed")["start"]) == manifest["counts"]["plans"] >= 1


# --- configs from random dicts ---------------------------------------------------------------
_HINTS = typing.get_type_hints(SceneSamplingConfig)
_FIELDS = [f.name for f in dataclasses.fields(SceneSamplingConfig)]
_number = st.one_of(st.floats(-2, 2), st.integers(-3, 12), st.just(float("nan")), st.just(float("inf")))
_garbage = st.one_of(st.none(), st.booleans(), st.text(max_size=6), _number, st.lists(_number, max_size=4),
                     st.dictionaries(st.text(max_size=3), _number, max_size=2))


def _value(name):
    hint = _HINTS[name]
    args = typing.get_args(hint)
    if hint is str:
        plausible = st.sampled_from(SCENE_FAMILIES + ("", "forest"))
    elif hint is int:
        plausible = st.integers(-2, 12)
    elif hint is float:
        plausible = st.floats(-0.5, 2.0)
    elif args and args[0] is int:
        plausible = st.lists(st.integers(-1, 5), min_size=len(args) - 1, max_size=len(args) + 1)
    else:
        plausible = st.lists(st.floats(-0.5, 1.5), min_size=len(args) - 1, max_size=len(args) + 1)
    return st.one_of(plausible, _garbage)


_config_dicts = st.fixed_dictionaries({}, optional={name: _value(name) for name in _FIELDS}).flatmap(
    lambda d: st.one_of(st.just(d), st.just({**d, "colour": "red"})))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_config_dicts)
def test_random_scene_config_dicts_construct_or_raise_config_error(d):
    try:
        config = SceneSamplingConfig.from_dict(d)
    except ConfigError:
        return
    assert config.family in SCENE_FAMILIES
    assert config.clutter_cuboids[0] <= config.clutter_cuboids[1]
