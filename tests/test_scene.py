import numpy as np
import pytest

from nicol_drake.collision import home_is_free
from nicol_drake.errors import ConfigError, FormatError, InputError
from nicol_drake.robot import TABLE_TOP_Z
from nicol_drake.scene import Cuboid, Scene, SceneSamplingConfig, sample_scene


def _scene():
    return Scene((Cuboid("a", (0.1, 0.2, 0.3), (0.5, -0.3, 0.95), (0.1, 0.0, 0.7)),
                  Cuboid("b", (0.05, 0.05, 0.05), (0.4, 0.2, 0.825))))


def test_json_round_trip(tmp_path):
    scene = _scene()
    path = tmp_path / "s.json"
    scene.save(path)
    assert Scene.load(path) == scene
    assert Scene.from_json(scene.to_json()).to_dict() == scene.to_dict()


@pytest.mark.parametrize("mutate, match", [
    (lambda d: d["cuboids"][0].update(colour="red"), r"cuboids\[0\]: unknown key"),
    (lambda d: d.update(extra=1), r"scene: unknown key"),
    (lambda d: d["cuboids"][0].update(size=[0.1, 0.2]), r"'a'.size: expected 3 numbers"),
    (lambda d: d["cuboids"][0].update(translation=[0.1, float("nan"), 0.2]), r"'a'.translation: NaN"),
    (lambda d: d["cuboids"][0].update(size=[0.1, 0.0, 0.2]), r"'a'.size: edge lengths must be > 0"),
    (lambda d: d["cuboids"][0].update(size=[0.1, -1, 0.2]), r"'a'.size: edge lengths must be > 0"),
    (lambda d: d["cuboids"][1].pop("translation"), r"cuboids\[1\]: missing key"),
    (lambda d: d["cuboids"][1].update(name="a"), r"names must be unique"),
])
def test_bad_scene_json_is_a_clear_error(mutate, match):
    d = _scene().to_dict()
    mutate(d)
    with pytest.raises(InputError, match=match):
        Scene.from_dict(d)


def test_bad_version_and_corrupt_file(tmp_path):
    d = _scene().to_dict()
    d["version"] = 7
    with pytest.raises(FormatError, match="version"):
        Scene.from_dict(d)
    path = tmp_path / "bad.json"
    path.write_text('{"version": 1, "cuboids": [')
    with pytest.raises(FormatError, match="not valid JSON"):
        Scene.load(path)


def test_sampled_scenes_meet_constraints(rng):
    config = SceneSamplingConfig()
    from nicol_drake.collision import home_is_free

    for _ in range(200):
        scene = sample_scene(rng, config, is_valid=home_is_free)
        assert config.min_cuboids <= len(scene.cuboids) <= config.max_cuboids
        centers = np.array([c.translation for c in scene.cuboids])
        for i in range(len(centers)):
            for j in range(i + 1, len(centers)):
                assert np.linalg.norm(centers[i, :2] - centers[j, :2]) >= config.min_center_distance
        for c in scene.cuboids:
            assert config.x_range[0] <= c.translation[0] <= config.x_range[1]
            assert config.y_range[0] <= c.translation[1] <= config.y_range[1]
            assert np.all(np.array(c.size) >= config.size_lower) and np.all(np.array(c.size) <= config.size_upper)
            bottom = c.translation[2] - c.size[2] / 2
            assert TABLE_TOP_Z - 1e-9 <= bottom <= TABLE_TOP_Z + config.max_lift + 1e-9
        assert home_is_free(scene)


def test_sampling_is_seeded():
    a = sample_scene(np.random.default_rng(5), is_valid=home_is_free)
    b = sample_scene(np.random.default_rng(5), is_valid=home_is_free)
    assert a == b


def test_sampling_config_validation():
    with pytest.raises(ConfigError, match="unknown key"):
        SceneSamplingConfig.from_dict({"n_boxes": 3})
    with pytest.raises(ConfigError, match="min_cuboids"):
        SceneSamplingConfig(min_cuboids=5, max_cuboids=4)


def test_point_cloud_on_faces_exact_count(rng):
    scene = _scene()
    pts = scene.point_cloud(4096, rng)
    assert pts.shape == (4096, 3) and pts.dtype == np.float32
    on_face = np.zeros(len(pts), bool)
    for c in scene.cuboids:
        local = (pts.astype(float) - np.array(c.translation)) @ c.rotation()
        half = np.array(c.size) / 2
        inside = np.all(np.abs(local) <= half + 1e-5, axis=1)
        on_surface = np.any(np.abs(np.abs(local) - half) <= 1e-5, axis=1)
        on_face |= inside & on_surface
    assert on_face.all()
    # uniform by area: the share of points on each cuboid follows its surface area
    areas = [2 * (c.size[0] * c.size[1] + c.size[1] * c.size[2] + c.size[0] * c.size[2]) for c in scene.cuboids]
    near_b = np.linalg.norm(pts - np.array(scene.cuboids[1].translation, np.float32), axis=1) < 0.05
    assert near_b.mean() == pytest.approx(areas[1] / sum(areas), abs=0.02)
    with pytest.raises(InputError, match="n: expected a positive integer"):
        scene.point_cloud(0)
