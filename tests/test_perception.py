"""Perception: the head camera, the cloud filters, the unseen space, and planning from a camera."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nicol_drake.collision import CollisionChecker
from nicol_drake.collision.spheres import SphereModel
from nicol_drake.errors import ConfigError, InputError
from nicol_drake.perception import (
    HEAD_CAMERA,
    DepthCamera,
    DepthNoise,
    PerceptionSettings,
    depth_to_points,
    head_camera_pose,
    perceive_points,
)
from nicol_drake.perception.camera import depth_from_points
from nicol_drake.robot import HOME
from nicol_drake.scene import Cuboid, PointSet, Scene

# a side grasp at about (0.56, -0.10, 0.95) m
GRASP = np.array([1.197, 0.544, 0.214, -0.109, -0.158, -0.107, -0.286, -0.626])


@pytest.fixture(scope="module")
def renderer_of():
    from nicol_drake.systems.camera import DepthRenderer

    made = {}

    def make(scene):
        key = scene.to_json()
        if key not in made:
            made[key] = DepthRenderer(scene)
        return made[key]

    return make


def body_distance(xyz, q=None) -> np.ndarray:
    """An independent numpy reference of the self filter's distance: the exact signed distance
    to NICOL's fixed primitives and the distance to the arm's outer spheres at ``q``."""
    m = SphereModel.load()
    xyz = np.asarray(xyz, float).reshape(-1, 3)
    best = np.full(len(xyz), np.inf)
    for t, R, p, prm in zip(m.fixed_type, m.fixed_R, m.fixed_p, m.fixed_param):
        local = (xyz - p) @ R
        if t == 0:
            a = np.abs(local) - prm
        elif t == 1:
            a = np.stack([np.hypot(local[:, 0], local[:, 1]) - prm[0], np.abs(local[:, 2]) - prm[1]], axis=1)
        else:
            a = (np.linalg.norm(local, axis=1) - prm[0])[:, None]
        np.minimum(best, np.linalg.norm(np.maximum(a, 0), axis=1) + np.minimum(a.max(axis=1), 0), out=best)
    if q is not None:
        _, c, r = m.world_spheres(q, "outer")
        np.minimum(best, (np.linalg.norm(xyz[:, None] - c[None], axis=2) - r).min(axis=1), out=best)
    return best


def test_the_compiled_self_filter_agrees_with_the_reference():
    from nicol_drake.perception.cloud import _away

    rng = np.random.default_rng(4)
    body = SphereModel.load().body_poses(GRASP)[:, :3, 3]
    xyz = np.vstack([body[rng.integers(0, 8, 4000)] + rng.normal(0, 0.05, (4000, 3)),
                     rng.uniform([-0.2, -1.0, 0.7], [1.2, 1.0, 1.9], (4000, 3))])
    for q, margin in ((GRASP, 0.005), (None, 0.02)):
        d = body_distance(xyz, q)
        away = _away(xyz, q, margin)
        clear = np.abs(d - margin) > 1e-9
        np.testing.assert_array_equal(away[clear], d[clear] > margin)
        assert 0.05 < away.mean() < 0.95


def box_distance(xyz, c: Cuboid) -> np.ndarray:
    """Signed distance of points to a cuboid."""
    a = np.abs((xyz - np.array(c.translation)) @ c.rotation()) - np.array(c.size) / 2
    return np.linalg.norm(np.maximum(a, 0), axis=1) + np.minimum(a.max(axis=1), 0)


def test_head_camera_frame_looks_down_at_the_table():
    X = head_camera_pose()
    np.testing.assert_allclose(X[:3, :3] @ X[:3, :3].T, np.eye(3), atol=1e-12)
    assert np.linalg.det(X[:3, :3]) == pytest.approx(1.0)
    assert X[2, 3] == pytest.approx(1.95, abs=0.05)
    assert X[2, 2] < -0.9  # +z_C points down
    assert X[2, 1] < 0  # +y_C (image down) has the world's -z in it
    fx, fy, cx, cy = HEAD_CAMERA.intrinsics
    assert (fx, cx, cy) == pytest.approx((240 / np.tan(np.radians(29)), 423.5, 239.5))


def test_depth_points_lie_on_the_scene_and_reproject_to_the_image(renderer_of):
    box = Cuboid("box", (0.1, 0.2, 0.25), (0.55, -0.3, 0.925))
    obs = renderer_of(Scene((box,))).observe(HOME)[0]
    assert obs.depth.shape == (480, 848)
    xyz = depth_to_points(obs.depth, obs.camera, obs.X_WC)
    near_box = np.abs(box_distance(xyz, box)) < 2e-3
    assert near_box.sum() > 1000
    on_table = np.abs(xyz[:, 2] - 0.8) < 2e-3
    assert (near_box | on_table).mean() > 0.8  # the rest is NICOL itself
    again = depth_from_points(xyz, obs.camera, obs.X_WC)
    seen = np.isfinite(obs.depth)
    np.testing.assert_allclose(again[seen], obs.depth[seen], atol=1e-6)
    assert not np.isfinite(again[~seen]).any()


def arm_distance(xyz, q) -> np.ndarray:
    """Distance of points to the right arm's outer spheres at q."""
    _, c, r = SphereModel.load().world_spheres(q, "outer")
    best = np.full(len(xyz), np.inf)
    for centre, radius in zip(c, r):  # sphere by sphere: an (N, S, 3) array of every pair is GBs
        np.minimum(best, np.linalg.norm(xyz - centre, axis=1) - radius, out=best)
    return best


def test_self_filter_removes_the_arm_and_keeps_a_box_beside_the_hand(renderer_of):
    settings = PerceptionSettings(unknown="free")
    # NICOL alone: the camera sees the arm, and none of it is left
    obs = renderer_of(Scene()).observe(GRASP)
    xyz = depth_to_points(obs[0].depth, obs[0].camera, obs[0].X_WC)
    assert (arm_distance(xyz, GRASP) < 0.001).sum() > 1000
    alone = perceive_points(xyz, settings, q=GRASP).sets[0].xyz
    assert arm_distance(alone, GRASP).min() > 0.03  # what is left is NICOL's visual-only frame
    # a box beside the hand is kept, and the grasp stays free in what was seen
    palm = SphereModel.load().body_poses(GRASP)[7, :3, 3]
    box = Cuboid("beside", (0.06, 0.06, 0.2), (palm[0], palm[1] - 0.12, 0.9))
    scene = Scene((box,))
    assert CollisionChecker(scene, threads=1).check_config(GRASP)
    obs = renderer_of(scene).observe(GRASP)
    p = perceive_points(depth_to_points(obs[0].depth, obs[0].camera, obs[0].X_WC), settings, q=GRASP)
    kept = p.sets[0].xyz
    assert (box_distance(kept, box) < 0.009).sum() > 20
    assert len(kept) > len(alone)
    assert CollisionChecker(Scene(points=p.sets), threads=1).check_config(GRASP)


def test_unseen_back_of_a_box_blocks_with_unknown_occupied(renderer_of):
    palm = SphereModel.load().body_poses(GRASP)[7, :3, 3]
    # a big box whose back half (towards the robot, away from the head camera) holds the hand
    box = Cuboid("box", (0.3, 0.3, 0.4), (palm[0] + 0.06, palm[1], 1.0))
    scene = Scene((box,))
    assert not CollisionChecker(scene, threads=1).check_config(GRASP)  # the truth: inside the box
    obs = renderer_of(scene).observe(HOME)
    xyz = depth_to_points(obs[0].depth, obs[0].camera, obs[0].X_WC)
    free = perceive_points(xyz, PerceptionSettings(unknown="free"), q=HOME, observations=obs)
    occupied = perceive_points(xyz, PerceptionSettings(unknown="occupied"), q=HOME, observations=obs)
    assert free.unknown == 0 and occupied.unknown > 100
    ch_free = CollisionChecker(Scene(points=free.sets), threads=1)
    ch_occ = CollisionChecker(Scene(points=occupied.sets), threads=1)
    assert ch_free.check_config(GRASP)  # what was seen alone misses the box's back
    assert not ch_occ.check_config(GRASP)
    assert ch_occ.check_config(HOME)  # NICOL's own shadow is not an obstacle to it
    assert not ch_occ.check_path(np.vstack([HOME, GRASP]))


def test_a_camera_that_sees_nothing_says_so():
    p = perceive_points(np.zeros((0, 3)), PerceptionSettings(), q=HOME, label="head camera")
    assert p.sets == () and "no obstacles" in p.describe()
    far = perceive_points(np.array([[5.0, 5.0, 5.0], [np.nan, 0, 0]]), q=HOME)
    assert far.sets == () and far.seen == 0


def test_depth_noise_grows_with_depth_and_drops_pixels():
    depth = np.full((200, 300), 1.0)
    depth[:, 150:] = 2.0
    out = DepthNoise(coefficient=0.002, dropout=0.1).apply(depth, 0)
    assert 0.08 < np.mean(~np.isfinite(out)) < 0.12
    near, far = out[:, :150], out[:, 150:]
    s1, s2 = np.nanstd(np.where(np.isfinite(near), near, np.nan)), np.nanstd(np.where(np.isfinite(far), far, np.nan))
    assert s1 == pytest.approx(0.002, rel=0.1) and s2 == pytest.approx(0.008, rel=0.1)


@pytest.mark.parametrize("kwargs, match", [
    ({"voxel": 0}, "voxel"), ({"unknown": "maybe"}, "unknown"), ({"workspace_lower": (1, 1, 1)}, "below"),
    ({"unknown_depth": float("nan")}, "unknown_depth"), ({"max_points": 0}, "max_points"),
])
def test_bad_perception_settings_are_named(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        PerceptionSettings(**kwargs)


@pytest.mark.parametrize("kwargs, match", [
    ({"width": 2}, "width"), ({"fov_y": 0}, "fov_y"), ({"far": 0.1}, "far"),
    ({"translation": (1, 0, 1)}, "both"), ({"noise": {"dropout": 2}}, "dropout"), ({"name": ""}, "name"),
])
def test_bad_cameras_are_named(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        DepthCamera(**kwargs)


def test_depth_of_the_wrong_shape_is_named():
    with pytest.raises(InputError, match="480 x 848"):
        depth_to_points(np.zeros((10, 10)), HEAD_CAMERA)


def test_closed_loop_plans_from_the_head_camera():
    from nicol_drake.systems.runner import run_closed_loop

    report = run_closed_loop("camera")
    assert report.goal_reached
    plan = report.plans[0]
    assert "head camera" in plan.obstacles and plan.scene.num_points > 100
    assert plan.scene.cuboids == ()  # the planner never saw the wall as a cuboid
    assert not report.arm_contact and not report.self_contact


_garbage = st.recursive(st.one_of(st.none(), st.booleans(), st.floats(allow_nan=True, allow_infinity=True),
                                  st.integers(), st.text(max_size=4)),
                        lambda c: st.one_of(st.lists(c, max_size=3), st.dictionaries(st.text(max_size=12), c,
                                                                                     max_size=3)), max_leaves=8)


_SETTINGS_KEYS = ["voxel", "unknown", "workspace_lower", "table_margin", "self_margin", "unknown_depth", "max_points",
                  "self_shadow", "bogus"]
_CAMERA_KEYS = ["name", "width", "height", "fov_y", "near", "far", "translation", "rpy", "noise", "bogus"]


@settings(max_examples=80, deadline=None)
@given(st.sampled_from([(PerceptionSettings, _SETTINGS_KEYS), (DepthCamera, _CAMERA_KEYS)]).flatmap(
    lambda ck: st.tuples(st.just(ck[0]), st.dictionaries(st.sampled_from(ck[1]), _garbage, max_size=3))))
def test_settings_and_cameras_from_garbage_raise_named_errors(made):
    from nicol_drake.errors import NicolDrakeError

    cls, d = made
    try:
        cls.from_dict(d)
    except NicolDrakeError as exc:
        assert str(exc)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.lists(st.floats(allow_nan=True, allow_infinity=True, width=32), min_size=3, max_size=3),
                max_size=30))
def test_perceive_points_takes_any_finite_or_not_cloud(rows):
    xyz = np.array(rows, dtype=float).reshape(-1, 3)
    p = perceive_points(xyz, PerceptionSettings(unknown="free"), q=HOME)
    for s in p.sets:
        assert np.isfinite(s.xyz).all() and len(s) <= len(xyz)


def test_a_scenario_names_a_bad_perception_key():
    from nicol_drake.systems.scenario import scenario_from_yaml

    text = "goal: [1.2, 0.5, 0.2, -0.1, -0.2, -0.1, -0.3, -0.6]\nperception: {{cameras: [{cam}], settings: {{{st}}}}}\n"
    with pytest.raises(ConfigError, match="perception.cameras"):
        scenario_from_yaml(text.format(cam="{name: head, zoom: 2}", st=""))
    with pytest.raises(ConfigError, match="unknown"):
        scenario_from_yaml(text.format(cam="{name: head}", st="unknown: maybe"))
    ok = scenario_from_yaml(text.format(cam="{name: head}, {name: side, translation: [1.5, 0, 1.5], rpy: [0, 2.5, 1.57]}",
                                        st="unknown: free"))
    assert [c.name for c in ok.perception.cameras] == ["head", "side"] and ok.perception.settings.unknown == "free"


def test_a_drake_camera_with_depth_noise_drops_pixels():
    from pydrake.planning import RobotDiagramBuilder

    from nicol_drake.robot.model import build_robot_diagram
    from nicol_drake.systems.camera import add_depth_camera

    counts = []
    for noise in (None, DepthNoise(coefficient=0.002, dropout=0.2)):
        builder = RobotDiagramBuilder(time_step=0.0)
        model = build_robot_diagram(Scene(), builder=builder)
        cam = DepthCamera(width=160, height=90, noise=noise)
        _, to_cloud = add_depth_camera(builder.builder(), model.plant, builder.scene_graph(), cam)
        diagram = builder.Build()
        context = diagram.CreateDefaultContext()
        cloud = to_cloud.point_cloud_output_port().Eval(to_cloud.GetMyContextFromRoot(context))
        xyz = np.asarray(cloud.xyzs()).T
        counts.append(int(np.isfinite(xyz).all(axis=1).sum()))
    assert counts[0] > 1000 and 0.7 * counts[0] < counts[1] < 0.9 * counts[0]


def test_an_external_camera_looking_at_a_target():
    cam = DepthCamera.looking_at("side", (0.5, -1.5, 1.6), (0.5, -0.4, 0.9))
    X = cam.pose()
    np.testing.assert_allclose(X[:3, :3] @ X[:3, :3].T, np.eye(3), atol=1e-9)
    axis = np.array([0.5, -0.4, 0.9]) - X[:3, 3]
    np.testing.assert_allclose(X[:3, 2], axis / np.linalg.norm(axis), atol=1e-9)
    assert X[2, 1] < 0  # image down has the world's -z in it
    assert DepthCamera.from_dict({"name": "side", "translation": list(cam.translation), "rpy": list(cam.rpy)}) == cam
    with pytest.raises(ConfigError, match="distinct"):
        DepthCamera.looking_at("x", (1, 1, 1), (1, 1, 1))


def test_the_look_pose_is_free_and_out_of_the_head_cameras_view(renderer_of):
    from nicol_drake.robot import LOOK

    assert CollisionChecker(Scene(), threads=1).check_config(LOOK)
    obs = renderer_of(Scene()).observe(LOOK)[0]
    xyz = depth_to_points(obs.depth, obs.camera, obs.X_WC)
    assert arm_distance(xyz, LOOK).min() > 0.01  # not one pixel of the arm
    shown = renderer_of(Scene()).observe(GRASP)[0]  # while the arm over the table is in view
    assert (arm_distance(depth_to_points(shown.depth, shown.camera, shown.X_WC), GRASP) < 0.001).sum() > 1000


def test_a_frame_at_look_reveals_what_the_arm_hid_and_nothing_no_frame_saw(renderer_of):
    from nicol_drake.perception import perceive_depth
    from nicol_drake.robot import LOOK

    # an empty table: with the arm over it, what the arm hides is unseen space; a frame taken
    # with the arm at LOOK saw that space free
    empty = renderer_of(Scene())
    one = perceive_depth(empty.observe(GRASP), PerceptionSettings(), q=GRASP)
    both = perceive_depth(empty.observe(LOOK) + empty.observe(GRASP), PerceptionSettings(), q=GRASP)
    palm = SphereModel.load().body_poses(GRASP)[7, :3, 3]
    under = lambda p: sum(int((np.linalg.norm(s.xyz[:, :2] - palm[:2], axis=1) < 0.1).sum())
                          for s in p.sets if "unseen" in s.label)
    assert under(one) > 20 and under(both) == 0
    # each frame's arm is filtered where it was: no kept voxel near the arm at GRASP or at LOOK
    seen = [s.xyz for s in both.sets if "seen)" in s.label]
    if seen:
        assert arm_distance(seen[0], GRASP).min() > 0.005 and arm_distance(seen[0], LOOK).min() > 0.005
    # the back of a box no frame saw still blocks with both frames fused
    box = Cuboid("box", (0.3, 0.3, 0.4), (palm[0] + 0.06, palm[1], 1.0))
    r = renderer_of(Scene((box,)))
    fused = perceive_depth(r.observe(LOOK) + r.observe(HOME), PerceptionSettings(), q=HOME)
    checker = CollisionChecker(Scene(points=fused.sets), threads=1)
    assert not checker.check_config(GRASP) and checker.check_config(HOME)


def test_perceive_scene_with_earlier_frames_names_a_bad_configuration():
    from nicol_drake.systems.camera import perceive_scene

    with pytest.raises(InputError, match=r"earlier\[0\]"):
        perceive_scene(Scene(), HOME, earlier=(np.zeros(3),))
    with pytest.raises(InputError, match="observation.q"):
        from nicol_drake.perception import Observation, perceive_depth

        perceive_depth([Observation(np.ones((480, 848)), HEAD_CAMERA, head_camera_pose(), np.full(8, 9.0))], q=HOME)


def kept_points(xyz, settings, q):
    """The points the filters keep (inside the grid, off the table top, away from NICOL)."""
    from nicol_drake.perception.cloud import TABLE_HI, TABLE_LO, _away

    lo, hi = np.array(settings.workspace_lower), np.array(settings.workspace_upper)
    xyz = xyz[np.isfinite(xyz).all(axis=1)]
    inside = np.all((xyz >= lo) & (xyz < hi - 1e-9), axis=1)
    table = (xyz[:, 2] <= 0.8 + settings.table_margin) & np.all((xyz[:, :2] >= TABLE_LO) & (xyz[:, :2] <= TABLE_HI),
                                                                 axis=1)
    xyz = xyz[inside & ~table]
    return xyz[_away(xyz, q, settings.self_margin + 1e-6)]


def uncovered(xyz, sets) -> np.ndarray:
    """bool (N,): points inside no ball of the sets."""
    gap = np.full(len(xyz), np.inf)
    for s in sets:
        for chunk in range(0, len(s.xyz), 2000):
            c = s.xyz[chunk:chunk + 2000]
            np.minimum(gap, (np.linalg.norm(xyz[:, None] - c[None], axis=2) - s.radius).min(axis=1), out=gap)
    return gap > 1e-12


@settings(max_examples=8, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_focus_balls_cover_every_kept_point(seed):
    # points around the hand at the grasp and anywhere in the workspace: each one the filters
    # keep lies in a ball, the fine ones near the focus, the coarse ones elsewhere
    rng = np.random.default_rng(seed)
    palm = SphereModel.load().body_poses(GRASP)[7, :3, 3]
    xyz = np.vstack([palm + rng.normal(0, 0.06, (600, 3)), rng.uniform([0, -1, 0.78], [1.2, 0.7, 1.6], (600, 3))])
    s = PerceptionSettings(unknown="free")
    p = perceive_points(xyz, s, q=HOME, focus=(HOME, GRASP))
    labels = [x.label for x in p.sets]
    assert any("near the ends" in x for x in labels)
    kept = kept_points(xyz, s, HOME)
    assert len(kept) > 300 and not uncovered(kept, p.sets).any()


def test_focus_frees_a_grasp_a_few_millimetres_from_a_board():
    palm = SphereModel.load().body_poses(GRASP)[7, :3, 3]
    u = np.arange(-0.04, 0.0401, 0.002)
    X, Z = np.meshgrid(u, u)

    def board(off):  # a 8 x 8 cm board of points every 2 mm, ``off`` m beyond the palm in -y
        return np.column_stack([palm[0] + X.ravel(), np.full(X.size, palm[1] - off), palm[2] + Z.ravel()])

    def gap(off):
        return float(CollisionChecker(Scene(points=[PointSet(board(off), 1e-6)]), threads=1)
                     .point_clearance(GRASP[None], 0.2).min())

    lo, hi = 0.08, 0.1  # the offset at which the hand is 4 mm from the board (bisection)
    for _ in range(12):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if gap(mid) < 0.004 else (lo, mid)
    xyz = board(hi)
    assert gap(hi) == pytest.approx(0.004, abs=1e-4)
    s = PerceptionSettings(unknown="free")
    coarse = perceive_points(xyz, s, q=HOME)
    fine = perceive_points(xyz, s, q=HOME, focus=(HOME, GRASP))
    assert not CollisionChecker(Scene(points=coarse.sets), threads=1).check_config(GRASP)
    checker = CollisionChecker(Scene(points=fine.sets), threads=1)
    assert checker.check_config(GRASP) and checker.check_config(HOME)
    assert not uncovered(xyz, fine.sets).any() and not uncovered(xyz, coarse.sets).any()


def test_focus_divides_only_unseen_voxels_and_only_near_the_arm(renderer_of):
    from nicol_drake.perception import perceive_depth
    from nicol_drake.perception.cloud import _arm_arrays, _near, _shadow_masks, _unseen

    box = Cuboid("box", (0.3, 0.3, 0.4), (0.6, -0.25, 1.0))
    obs = renderer_of(Scene((box,))).observe(HOME)
    s = PerceptionSettings()
    focused = perceive_depth(obs, s, q=HOME, focus=(HOME, GRASP))
    levels = [x for x in focused.sets if "unseen" in x.label]
    assert [x.label.split("(")[-1] for x in levels] == [
        "unseen space)", "unseen space, 10 mm near the ends)", "unseen space, 5 mm near the ends)"]
    h = s.unknown_voxel
    lo = np.array(s.workspace_lower) + [0, 0, 0.8 + s.table_margin - s.workspace_lower[2]]
    parent = lambda c: (np.floor((c - lo) / h + 1e-9) + 0.5) * h + lo
    masks = _shadow_masks(obs, s, HOME, None)
    for finer in levels[1:]:  # inside a coarse voxel that is unseen itself, near the arm at the focus
        assert len(finer.xyz) > 50
        assert _unseen(np.unique(parent(finer.xyz), axis=0), obs, masks, s, h * np.sqrt(3) / 2).all()
        reach = h * np.sqrt(3) / 2 + s.focus_clearance + h * np.sqrt(3) + 1e-9
        assert _near(finer.xyz, reach, _arm_arrays([HOME, GRASP])).all()
    # the coarse voxels kept stay focus_clearance away from the arm at the focus
    assert not _near(levels[0].xyz, h * np.sqrt(3) / 2 + s.focus_clearance - 1e-9, _arm_arrays([HOME, GRASP])).any()
    # next to the arm at q the unseen space stops self_margin and a fine voxel short of it
    finest = levels[-1]
    assert not _near(finest.xyz, s.self_margin + finest.radius - 1e-9, _arm_arrays([HOME])).any()
    assert _near(finest.xyz, s.self_margin + finest.radius + 0.01, _arm_arrays([HOME])).any()


def test_focus_with_no_frames_or_points_perceives_nothing():
    from nicol_drake.perception import perceive_depth

    for p in (perceive_depth([], PerceptionSettings(), q=HOME, focus=(HOME, GRASP)),
              perceive_points(np.zeros((0, 3)), PerceptionSettings(), q=HOME, focus=(HOME, GRASP))):
        assert p.sets == () and "no obstacles" in p.describe()
    with pytest.raises(InputError, match=r"focus\[1\]"):
        perceive_points(np.zeros((0, 3)), PerceptionSettings(), q=HOME, focus=(HOME, [0.0] * 7))
