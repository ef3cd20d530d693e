"""Point obstacles: the scene format, both tiers of the checker, and certification."""

import json
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nicol_drake.collision import CollisionChecker
from nicol_drake.collision.spheres import FREE, UNKNOWN, point_clusters
from nicol_drake.errors import FormatError, InputError
from nicol_drake.robot import HOME
from nicol_drake.scene import Cuboid, PointSet, Scene, load_points
from nicol_drake.scene.points import cover_downsample, sample_triangles, triangle_cover_radius


def board_points(centre, size, spacing):
    """Points every ``spacing`` on the faces of an axis-aligned box."""
    c, h = np.asarray(centre, float), np.asarray(size, float) / 2
    axes = [np.arange(-h[i], h[i] + 1e-12, spacing) for i in range(3)]
    for i in range(3):
        axes[i] = np.unique(np.append(axes[i], h[i]))
    g = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    on_face = np.any(np.isclose(np.abs(g), h), axis=1)
    return g[on_face] + c


def random_arm_configs(n, seed=0):
    from nicol_drake.robot import ARM_LOWER, ARM_UPPER

    rng = np.random.default_rng(seed)
    return ARM_LOWER + rng.random((n, 8)) * (ARM_UPPER - ARM_LOWER)


# --- format ------------------------------------------------------------------------------
def test_version_1_scene_loads_and_is_written_as_version_1(tmp_path):
    d = {"version": 1, "cuboids": [{"name": "a", "size": [0.1, 0.1, 0.1], "translation": [0.5, 0.3, 0.9]}]}
    scene = Scene.from_dict(d)
    assert scene.points == () and scene.to_dict()["version"] == 1
    path = tmp_path / "s.json"
    scene.save(path)
    assert Scene.load(path) == scene


def test_version_2_points_inline_and_from_files(tmp_path):
    xyz = np.array([[0.5, 0.3, 0.9], [0.6, 0.3, 0.9]])
    np.save(tmp_path / "c.npy", xyz)
    (tmp_path / "c.ply").write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty float x\n"
                                     b"property float y\nproperty float z\nproperty uchar red\nend_header\n"
                                     + np.array([(x, y, z, 7) for x, y, z in xyz],
                                                dtype=[("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("r", "u1")]).tobytes())
    (tmp_path / "a.ply").write_text("ply\nformat ascii 1.0\nelement vertex 2\nproperty double x\nproperty double y\n"
                                    "property double z\nend_header\n0.5 0.3 0.9\n0.6 0.3 0.9\n")
    (tmp_path / "c.pcd").write_text("# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\n"
                                    "WIDTH 2\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n0.5 0.3 0.9\n0.6 0.3 0.9\n")
    (tmp_path / "b.pcd").write_bytes(b"VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\n"
                                     b"POINTS 3\nDATA binary\n"
                                     + np.array([[0.5, 0.3, 0.9], [np.nan] * 3, [0.6, 0.3, 0.9]], "<f4").tobytes())
    for name in ("c.npy", "c.ply", "a.ply", "c.pcd", "b.pcd"):
        scene_path = tmp_path / f"scene_{name}.json"
        scene_path.write_text(json.dumps({"version": 2, "cuboids": [], "points": {"path": name, "radius": 0.01}}))
        scene = Scene.load(scene_path)
        assert scene.num_points == 2, name
        np.testing.assert_allclose(scene.points[0].xyz, xyz, atol=1e-6)
        # written back with an absolute path, read back equal from anywhere
        again = Scene.from_dict(json.loads(scene.to_json()))
        assert again == scene
    inline = Scene.from_dict({"version": 2, "cuboids": [], "points": [{"xyz": xyz.tolist(), "radius": 0.01}]})
    assert inline.num_points == 2 and Scene.from_json(inline.to_json()) == inline
    assert "2 points" in inline.describe()


@pytest.mark.parametrize("points, match", [
    ({"xyz": [[0, 0, "a"]], "radius": 0.01}, "xyz"),
    ({"xyz": [[0, 0]], "radius": 0.01}, r"shape \(1, 2\)"),
    ({"xyz": [], "radius": 0.01}, "no points"),
    ({"xyz": [[0, 0, float("nan")]], "radius": 0.01}, "NaN or inf"),
    ({"xyz": [[0, 0, 1e9]], "radius": 0.01}, "beyond"),
    ({"xyz": [[0, 0, 0]], "radius": 0}, "radius"),
    ({"xyz": [[0, 0, 0]], "radius": float("nan")}, "radius"),
    ({"xyz": [[0, 0, 0]], "radius": -1}, "radius"),
    ({"xyz": [[0, 0, 0]], "radius": True}, "radius"),
    ({"xyz": [[0, 0, 0]]}, "radius"),
    ({"path": "x.npy", "xyz": [[0, 0, 0]], "radius": 0.01}, "exactly one"),
    ({"path": 3, "radius": 0.01}, "path"),
    ("cloud.ply", "expected an object"),
])
def test_bad_points_are_named(points, match):
    with pytest.raises((InputError, FormatError), match=match):
        Scene.from_dict({"version": 2, "cuboids": [], "points": points})


def test_points_need_version_2():
    with pytest.raises(FormatError, match="version 2"):
        Scene.from_dict({"version": 1, "cuboids": [], "points": {"xyz": [[0, 0, 0]], "radius": 0.01}})


def test_bad_files_are_named(tmp_path):
    (tmp_path / "empty.ply").write_bytes(b"")
    (tmp_path / "trunc.ply").write_bytes(b"ply\nformat binary_little_endian 1.0\nelement vertex 5\nproperty float x\n"
                                         b"property float y\nproperty float z\nend_header\n" + b"\0" * 20)
    (tmp_path / "wide.npy").write_bytes(b"")
    np.save(tmp_path / "wide.npy", np.zeros((4, 4)))
    np.save(tmp_path / "nan.npy", np.array([[0.0, 0.0, np.inf]]))
    (tmp_path / "z.pcd").write_text("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 1\nDATA binary_compressed\n")
    (tmp_path / "cloud.xyz").write_text("0 0 0\n")
    (tmp_path / "bad.stl").write_bytes(b"solid nothing\n")
    for name, match in (("empty.ply", "not a PLY"), ("trunc.ply", "truncated"), ("wide.npy", r"\(N, 3\)"),
                        ("nan.npy", "NaN or inf"), ("z.pcd", "binary_compressed"), ("cloud.xyz", "unknown kind"),
                        ("missing.npy", "no such file"), ("bad.stl", "mesh")):
        with pytest.raises((FormatError, InputError), match=match) as info:
            load_points(tmp_path / name, 0.01)
        assert name in str(info.value)


def test_too_many_points_are_merged_so_the_balls_still_cover_them(caplog):
    rng = np.random.default_rng(0)
    xyz = rng.random((5000, 3))
    ps = PointSet(xyz, 0.002, max_points=1000)
    assert len(ps) <= 1000 and "merged" in caplog.text
    # every original ball lies inside some new ball
    d = np.linalg.norm(xyz[:, None] - ps.xyz[None], axis=2).min(axis=1)
    assert np.all(d + 0.002 <= ps.radius + 1e-12)
    merged, r = cover_downsample(xyz, 0.002, 0.05)
    assert np.all(np.linalg.norm(xyz[:, None] - merged[None], axis=2).min(axis=1) + 0.002 <= r + 1e-12)


def test_triangle_sampling_gap_covers_the_surface():
    rng = np.random.default_rng(1)
    tri = rng.random((20, 3, 3))
    tri[0] = [[0, 0, 0], [1, 0, 0], [0.5, 0.01, 0]]  # very obtuse
    pts, gap = sample_triangles(tri, 0.05)
    u, v = rng.random((2, 20, 200))
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    probe = tri[:, None, 0] + u[..., None] * (tri[:, None, 1] - tri[:, None, 0]) + v[..., None] * (tri[:, None, 2] - tri[:, None, 0])
    d = np.linalg.norm(probe.reshape(-1, 1, 3) - pts[None], axis=2).min(axis=1)
    assert d.max() <= gap
    # the cover radius of a single triangle is attained (checked densely)
    one = np.array([[[0, 0, 0], [1, 0, 0], [0.3, 0.8, 0]]])
    g = np.stack(np.meshgrid(np.linspace(0, 1, 301), np.linspace(0, 1, 301)), -1).reshape(-1, 2)
    g = g[g.sum(1) <= 1]
    p = one[0, 0] + g[:, :1] * (one[0, 1] - one[0, 0]) + g[:, 1:] * (one[0, 2] - one[0, 0])
    worst = np.linalg.norm(p[:, None] - one[0][None], axis=2).min(axis=1).max()
    assert worst <= triangle_cover_radius(one)[0] <= worst + 0.01


def test_a_mesh_becomes_covering_points(tmp_path):
    import trimesh

    trimesh.creation.box(extents=[0.2, 0.1, 0.3]).export(tmp_path / "box.stl")
    ps = load_points(tmp_path / "box.stl", 0.002)
    assert ps.radius > 0.002 and ps.radius < 0.002 + 0.01
    assert np.abs(ps.xyz).max(axis=0) == pytest.approx([0.1, 0.05, 0.15])


# --- the checker ----------------------------------------------------------------------------
def drake_point_distances(q, xyz, radius):
    """Per moving body, Drake's signed distance from its collision geometry to spheres of
    ``radius`` at ``xyz`` (Drake's own sphere geometries)."""
    from pydrake.geometry import Sphere
    from pydrake.math import RigidTransform

    from nicol_drake.collision.spheres import SphereModel

    ch = CollisionChecker(threads=1, tier="drake")
    drake = ch.drake_checker
    world = ch.model.plant.world_body()
    before = ch._world_proximity_geometries()
    for x in xyz:
        drake.AddCollisionShapeToBody("pts", world, Sphere(radius), RigidTransform(x))
    balls = ch._world_proximity_geometries() - before
    plant = ch.model.plant
    drake.UpdatePositions(q)
    query = ch.model.scene_graph.get_query_output_port().Eval(drake.model_context().scene_graph_context())
    inspector = query.inspector()
    names = SphereModel.load().bodies
    out = np.full(8, np.inf)
    for pair in query.ComputeSignedDistancePairwiseClosestPoints(1.0):
        a, b = pair.id_A, pair.id_B
        if (a in balls) == (b in balls):
            continue
        robot = b if a in balls else a
        body = plant.GetBodyFromFrameId(inspector.GetFrameId(robot)).name()
        if body in names:
            k = names.index(body)
            out[k] = min(out[k], pair.distance)
    return out


def test_point_distances_equal_drakes_sphere_geometry():
    ch = CollisionChecker(threads=1)
    rng = np.random.default_rng(3)
    for q in random_arm_configs(6, seed=4):
        # points near the hand and forearm, so that every kind of primitive is close to one
        poses = ch.spheres.model.body_poses(q)
        xyz = poses[rng.integers(0, 8, 5), :3, 3] + rng.normal(0, 0.06, (5, 3))
        r = 0.01
        ch.set_scene(Scene(points=(PointSet(xyz, r),)))
        ours = ch.point_clearance(q[None], cap=1.0)[0]
        theirs = drake_point_distances(q, xyz, r)
        close = theirs < 1.0
        np.testing.assert_allclose(ours[close], theirs[close], atol=2e-6)


def test_two_tiers_and_drake_tier_agree_on_a_cloud_scene():
    box = Cuboid("b", (0.1, 0.3, 0.25), (0.55, -0.25, 0.95))
    xyz = board_points((0.6, 0.2, 1.0), (0.04, 0.3, 0.3), 0.01)
    scene = Scene((box,), (PointSet(xyz, 0.005),))
    two, drake = CollisionChecker(scene, threads=1), CollisionChecker(scene, threads=1, tier="drake")
    Q = random_arm_configs(400, seed=5)
    a, b = two.check_configs(Q), drake.check_configs(Q)
    np.testing.assert_array_equal(a, b)
    assert 0 < a.sum() < len(Q)
    # the sphere tier's decided rows agree with the exact answer
    verdict = two.spheres.classify(Q)
    assert np.all(a[verdict == FREE]) and not np.any(a[verdict == 0])
    assert (verdict != UNKNOWN).mean() > 0.5


def test_a_board_seen_only_as_points_blocks_a_segment_through_it():
    ch = CollisionChecker(threads=1)
    q1 = HOME.copy()
    q2 = HOME.copy()
    q2[0] += 0.9
    assert ch.check_path(np.vstack([q1, q2]))
    # a board across the hand's sweep, found where the hand passes halfway
    mid = ch.spheres.model.body_poses(q1 + 0.5 * (q2 - q1))[7, :3, 3]
    board = board_points(mid, (0.3, 0.01, 0.3), 0.01)
    ch.set_scene(Scene(points=(PointSet(board, 0.005),)))
    assert ch.check_configs(np.vstack([q1, q2])).all()
    assert not ch.check_path(np.vstack([q1, q2]))
    cert = ch.certify_path(np.vstack([q1, q2]))
    assert cert.status in ("collision", "near_contact")
    assert not ch.check_edge_sampled(q1, q2)
    drake = CollisionChecker(ch.scene, threads=1, tier="drake")
    assert not drake.check_path(np.vstack([q1, q2]))
    # with the board elsewhere the same motion is certified again
    ch.set_scene(Scene(points=(PointSet(board + [0, 0, 3.0], 0.005),)))
    assert ch.check_path(np.vstack([q1, q2]))


def test_certified_paths_keep_the_floor_from_every_ball():
    xyz = board_points((0.6, 0.0, 1.0), (0.05, 0.4, 0.4), 0.01)
    ch = CollisionChecker(Scene(points=(PointSet(xyz, 0.005),)), threads=1)
    rng = np.random.default_rng(7)
    Q = random_arm_configs(200, seed=8)
    Q = Q[ch.check_configs(Q)]
    checked = 0
    for i in range(0, len(Q) - 1, 2):
        path = np.vstack([Q[i], Q[i + 1]])
        if ch.check_path(path):
            t = rng.random(200)[:, None]
            dense = Q[i] + t * (Q[i + 1] - Q[i])
            assert ch.point_clearance(dense, 1.0).min() >= ch.clearance_floor
            checked += 1
    assert checked >= 5


def test_clusters_hold_every_point_inside_their_spheres():
    rng = np.random.default_rng(2)
    xyz = rng.random((3000, 3)) * [1.0, 1.0, 0.3]
    r = rng.random(3000) * 0.01
    pc = point_clusters(xyz, r)
    assert len(pc.xyz) == 3000 and sorted(map(tuple, pc.xyz)) == sorted(map(tuple, xyz))
    for f in range(len(pc.fine_radius)):
        a, b = pc.fine_start[f], pc.fine_start[f + 1]
        d = np.linalg.norm(pc.xyz[a:b] - pc.fine_centre[f], axis=1) + pc.radius[a:b]
        assert d.max() <= pc.fine_radius[f]
    for c in range(len(pc.coarse_radius)):
        a, b = pc.coarse_start[c], pc.coarse_start[c + 1]
        d = np.linalg.norm(pc.fine_centre[a:b] - pc.coarse_centre[c], axis=1) + pc.fine_radius[a:b]
        assert d.max() <= pc.coarse_radius[c]


def test_unreachable_points_are_left_out_and_padding_counts():
    near = np.array([[0.6, 0.0, 1.0]])
    ch = CollisionChecker(Scene(points=(PointSet(np.vstack([near, [[20.0, 0, 0]]]), 0.01),)), threads=1)
    assert ch.spheres.num_points == 1
    padded = CollisionChecker(ch.scene, threads=1, padding=0.02)
    Q = random_arm_configs(50, seed=1)
    np.testing.assert_allclose(padded.point_clearance(Q, 5.0), ch.point_clearance(Q, 5.0) - 0.02, atol=1e-12)


# --- the CLI -------------------------------------------------------------------------------
START = "1.57,0,0,0,0,0,0,0"
GOAL = "2.0,0,0,0,0,0,0,0"


def _plan(capsys, tmp_path, *extra):
    from conftest import run_cli

    return run_cli(capsys, ["plan", "--start", START, "--goal", GOAL, "--planner", "rrtconnect",
                            "--out", str(tmp_path / "r.json"), *extra])


@pytest.mark.parametrize("make, match", [
    (lambda p: np.save(p / "c.npy", np.array([[0.5, 0.0, 1.0], [np.nan, 0, 0]])), "NaN or inf"),
    (lambda p: np.save(p / "c.npy", np.zeros((3, 2))), r"\(N, 3\)"),
    (lambda p: (p / "c.npy").write_bytes(b""), "c.npy"),
    (lambda p: (p / "c.npy").write_bytes(b"\x93NUMPY\x01\x00v\x00{'descr'"), "c.npy"),
    (lambda p: np.save(p / "c.npy", np.array([[5e3, 0.0, 0.0]])), "beyond"),
])
def test_plan_with_a_bad_cloud_exits_2_naming_it(capsys, tmp_path, make, match):
    make(tmp_path)
    code, out, err = _plan(capsys, tmp_path, "--cloud", str(tmp_path / "c.npy"))
    assert code == 2 and re.search(match, err), err


@pytest.mark.parametrize("radius", ["0", "-1", "nan", "inf"])
def test_plan_with_a_bad_cloud_radius_exits_2(capsys, tmp_path, radius):
    np.save(tmp_path / "c.npy", np.array([[0.5, 0.0, 1.0]]))
    code, out, err = _plan(capsys, tmp_path, "--cloud", str(tmp_path / "c.npy"), "--cloud-radius", radius)
    assert code == 2 and "radius" in err, err


def test_plan_with_a_cloud_says_what_it_planned_against(capsys, tmp_path):
    far = board_points((0.3, 0.6, 1.5), (0.1, 0.1, 0.1), 0.01)  # beside the robot, out of this motion's way
    np.save(tmp_path / "c.npy", far)
    code, out, err = _plan(capsys, tmp_path, "--cloud", str(tmp_path / "c.npy"))
    assert code == 0, err
    result = json.loads((tmp_path / "r.json").read_text())
    assert result["status"] == "success" and f"{len(far):,} points (c.npy)" in result["obstacles"]
    code, out, err = _plan(capsys, tmp_path, "--cloud-radius", "0.01")
    assert code == 2 and "--cloud-radius" in err


@settings(max_examples=60, deadline=None)
@given(st.recursive(st.one_of(st.none(), st.booleans(), st.floats(allow_nan=True), st.integers(), st.text(max_size=5)),
                    lambda c: st.one_of(st.lists(c, max_size=4), st.dictionaries(st.sampled_from(
                        ["xyz", "radius", "path", "x"]), c, max_size=3)), max_leaves=12))
def test_scene_points_from_garbage_raise_named_errors(value):
    from nicol_drake.errors import NicolDrakeError

    try:
        Scene.from_dict({"version": 2, "cuboids": [], "points": value})
    except NicolDrakeError as exc:
        assert str(exc)
