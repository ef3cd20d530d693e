"""The sphere tier and the certified checks: containment, exactness, certification."""

from __future__ import annotations

import numpy as np
import pytest

from nicol_drake.collision import CollisionChecker, home_is_free
from nicol_drake.collision.spheres import SphereModel
from nicol_drake.errors import ConfigError
from nicol_drake.robot import ARM_LOWER, ARM_UPPER, HOME
from nicol_drake.scene import Cuboid, Scene, sample_scene


@pytest.fixture(scope="module")
def model():
    return SphereModel.load()


def _primitive_points(part, rng, n=4000):
    """Points on the surface and inside a primitive of ``spheres.json`` (body frame)."""
    if part["type"] == "box":
        h = np.asarray(part["half"])
        pts = rng.uniform(-h, h, size=(n, 3))
        face = rng.integers(0, 3, size=n)
        pts[np.arange(n), face] = np.where(rng.random(n) < 0.5, -1, 1) * h[face]
        corners = np.array(np.meshgrid(*[[-x, x] for x in h])).reshape(3, -1).T
        pts = np.vstack([pts, corners, rng.uniform(-h, h, size=(n, 3))])
    elif part["type"] == "cylinder":
        r, hz = part["radius"], part["half_length"]
        a = rng.uniform(0, 2 * np.pi, n)
        rim = np.column_stack([r * np.cos(a), r * np.sin(a), rng.uniform(-hz, hz, n)])
        rr = r * np.sqrt(rng.random(n))
        caps = np.column_stack([rr * np.cos(a), rr * np.sin(a), np.where(rng.random(n) < 0.5, -hz, hz)])
        edge = np.column_stack([r * np.cos(a), r * np.sin(a), np.where(rng.random(n) < 0.5, -hz, hz)])
        pts = np.vstack([rim, caps, edge])
    else:
        u = rng.normal(size=(n, 3))
        pts = part["radius"] * u / np.linalg.norm(u, axis=1, keepdims=True)
    X = np.asarray(part["X_BG"])
    return pts @ X[:3, :3].T + X[:3, 3]


def test_outer_spheres_contain_every_primitive_and_inner_spheres_lie_inside(model, rng):
    import json

    from nicol_drake.resources import models_dir

    data = json.loads((models_dir() / "nicol" / "spheres.json").read_text())
    index = {b: k for k, b in enumerate(model.bodies)}
    for g, part in enumerate(data["moving_primitives"]):
        k = index[part["body"]]
        own = model.outer_primitive == g
        assert own.any() and np.all(model.outer_body[own] == k)
        pts = _primitive_points(part, rng)
        c, r = model.outer_center[own], model.outer_radius[own]
        inside = (np.linalg.norm(pts[:, None, :] - c[None], axis=2) <= r[None] + 1e-12).any(axis=1)
        assert inside.all(), f"primitive {g} of {part['body']}: {np.count_nonzero(~inside)} points outside"
        # inner spheres: their farthest points stay inside the primitive
        inner = model.inner_primitive == g
        X = np.asarray(part["X_BG"])
        local = (model.inner_center[inner] - X[:3, 3]) @ X[:3, :3]
        ri = model.inner_radius[inner]
        if part["type"] == "box":
            assert np.all(np.abs(local) + ri[:, None] <= np.asarray(part["half"]) + 1e-9)
        elif part["type"] == "cylinder":
            assert np.all(np.hypot(local[:, 0], local[:, 1]) + ri <= part["radius"] + 1e-9)
            assert np.all(np.abs(local[:, 2]) + ri <= part["half_length"] + 1e-9)


def test_sphere_model_kinematics_match_drake(model, rng):
    checker = CollisionChecker(threads=1)
    plant = checker.model.plant
    context = plant.CreateDefaultContext()
    for q in rng.uniform(ARM_LOWER, ARM_UPPER, size=(10, 8)):
        plant.SetPositions(context, q)
        poses = model.body_poses(q)
        for k, name in enumerate(model.bodies):
            X = plant.EvalBodyPoseInWorld(context, plant.GetBodyByName(name)).GetAsMatrix4()
            np.testing.assert_allclose(poses[k], X, atol=1e-12)


def test_reach_matrix_bounds_every_sphere_point_from_each_joint_axis(model, rng):
    rho = model.reach_matrix
    for q in rng.uniform(ARM_LOWER, ARM_UPPER, size=(50, 8)):
        T = model.body_poses(q)
        body, c, r = model.world_spheres(q)
        for i in range(8):
            o, axis = T[i][:3, 3], T[i][:3, :3] @ model.axes[i]
            for k in range(i, 8):
                rel = c[body == k] - o
                dist_axis = np.linalg.norm(rel - np.outer(rel @ axis, axis), axis=1) + r[body == k]
                assert dist_axis.max() <= rho[i, k]
    assert np.all(np.tril(rho, -1) == 0) and np.all(model.reach == rho.max(axis=1))


def test_two_tier_equals_drake_on_random_configurations(rng):
    scenes = [None] + [sample_scene(np.random.default_rng(s), is_valid=home_is_free) for s in range(3)]
    two, drake = CollisionChecker(), CollisionChecker(tier="drake")
    decided = 0
    for scene in scenes:
        two.set_scene(scene)
        drake.set_scene(scene)
        Q = rng.uniform(ARM_LOWER, ARM_UPPER, size=(1500, 8))
        before = two.num_drake_checks
        np.testing.assert_array_equal(two.check_configs(Q), drake.check_configs(Q))
        decided += len(Q) - (two.num_drake_checks - before)
    assert decided > 0.7 * 4 * 1500  # the sphere tier decides most of them


def test_sphere_tier_never_calls_a_colliding_configuration_free(rng):
    from nicol_drake.collision.spheres import COLLIDING, FREE

    two = CollisionChecker(sample_scene(np.random.default_rng(7), is_valid=home_is_free))
    Q = rng.uniform(ARM_LOWER, ARM_UPPER, size=(3000, 8))
    verdict = two.spheres.classify(Q)
    truth = np.asarray(two.drake_checker.CheckConfigsCollisionFree(list(Q)), bool)
    assert not np.any((verdict == FREE) & ~truth)
    assert not np.any((verdict == COLLIDING) & truth)


def _grazing_board(L: float = 0.005):
    """A 2 cm board and a segment of ``L`` rad about joint 1, centred at HOME, whose middle
    penetrates the board by about rho L^2 / 32 (under a micrometre) while both ends clear it:
    the palm's farthest corner from joint 1's axis swings through the board's face and back."""
    import json

    from pydrake.math import RollPitchYaw, RotationMatrix

    from nicol_drake.resources import models_dir

    model = SphereModel.load()
    data = json.loads((models_dir() / "nicol" / "spheres.json").read_text())
    palm = next(p for p in data["moving_primitives"] if p["body"] == "r_palm")
    T = model.body_poses(HOME)
    o, axis = T[0][:3, 3], T[0][:3, :3] @ model.axes[0]
    h = np.asarray(palm["half"])
    corners = np.array(np.meshgrid(*[[-x, x] for x in h])).reshape(3, -1).T
    X = T[7] @ np.asarray(palm["X_BG"])
    world = corners @ X[:3, :3].T + X[:3, 3]
    rel = world - o
    along = rel @ axis
    radial = rel - np.outer(along, axis)
    k = int(np.argmax(np.linalg.norm(radial, axis=1)))
    rho = float(np.linalg.norm(radial[k]))
    n = radial[k] / rho
    face = rho * np.cos(L / 4)  # the board's face, this far from the axis
    thickness = 0.02
    centre = o + along[k] * axis + n * (face + thickness / 2)
    # board frame: x along n (thin), y along the axis
    y = axis
    z = np.cross(n, y)
    R = RotationMatrix(np.column_stack([n, y, z]))
    rpy = RollPitchYaw(R).vector()
    scene = Scene(cuboids=[Cuboid("board", (thickness, 0.25, 0.25), tuple(centre), tuple(rpy))])
    qa, qb = HOME.copy(), HOME.copy()
    qa[0] -= L / 2
    qb[0] += L / 2
    return scene, qa, qb


def test_grazing_segment_is_rejected_by_certification_but_passes_sampled_checks():
    scene, qa, qb = _grazing_board()
    two, drake = CollisionChecker(scene), CollisionChecker(scene, tier="drake")
    qm = (qa + qb) / 2
    assert drake.check_config(qa) and drake.check_config(qb)
    assert not drake.check_config(qm)  # the middle touches the board
    path = np.array([qa, qb])
    assert drake.check_path_sampled(path, step=0.005)  # samples every 0.005 rad: only the ends, both free
    assert not two.check_path(path)
    assert not drake.check_path(path)
    cert = two.certify_path(path)
    assert cert.status in ("collision", "near_contact") and cert.q_fail is not None


def test_free_segment_is_certified_in_few_steps():
    checker = CollisionChecker()
    qa = HOME.copy()
    qb = HOME + np.array([0.3, -0.2, 0.1, 0.0, 0.0, 0.2, 0.0, 0.0])
    cert = checker.certify_path(np.array([qa, qb]))
    assert cert.certified
    assert cert.sphere_steps + cert.drake_steps < 200


def test_drake_only_switch_gives_the_same_answers(rng):
    scene = sample_scene(np.random.default_rng(2), is_valid=home_is_free)
    two, drake = CollisionChecker(scene), CollisionChecker(scene, tier="drake")
    free = [q for q in HOME + rng.normal(0, 0.25, size=(60, 8)) if two.check_config(q)]
    paths = [np.array([free[i], free[i + 1]]) for i in range(0, len(free) - 1, 2)][:15]
    a = [c.status for c in two.certify_paths(paths)]
    b = [c.status for c in drake.certify_paths(paths)]
    # both tiers prove the same facts; a path one certifies the other certifies
    assert [s == "certified" for s in a] == [s == "certified" for s in b]


def test_certified_trajectory_and_timing(rng):
    from nicol_drake.timing import time_parameterize

    checker = CollisionChecker()
    path = np.array([HOME, HOME + np.array([0.3, -0.2, 0.1, 0.0, 0.0, 0.2, 0.0, 0.0]),
                     HOME + np.array([0.5, -0.1, 0.2, 0.1, 0.0, 0.1, 0.0, 0.0])])
    timed = time_parameterize(path, checker=checker)
    assert timed.success and timed.certified and timed.clearance_floor == checker.clearance_floor


def test_bad_settings_are_clear_errors():
    from nicol_drake.errors import InputError

    with pytest.raises(InputError, match="tier"):
        CollisionChecker(tier="spheres-only")
    with pytest.raises(InputError, match="clearance_floor"):
        CollisionChecker(clearance_floor=float("nan"))
    with pytest.raises(InputError, match="padding"):
        CollisionChecker(padding=-1.0)


def test_large_scenes_are_rebuilt_and_switching_back_works(rng):
    many = Scene(cuboids=tuple(Cuboid(f"c{i}", (0.03, 0.03, 0.03), tuple(rng.uniform([0.2, -0.9, 0.8], [0.85, 0.4, 1.4])))
                               for i in range(CollisionChecker.REBUILD_ABOVE + 16)))
    small = sample_scene(np.random.default_rng(4), is_valid=home_is_free)
    two, drake = CollisionChecker(), CollisionChecker(tier="drake")
    for scene in (many, small, many, None):
        two.set_scene(scene)
        drake.set_scene(scene)
        Q = rng.uniform(ARM_LOWER, ARM_UPPER, size=(400, 8))
        np.testing.assert_array_equal(two.check_configs(Q), drake.check_configs(Q))
        n = 0 if scene is None else len(scene.cuboids)
        assert (two._plant_scene is not None) == (n > CollisionChecker.REBUILD_ABOVE)


def test_check_edge_screens_first_and_answers_as_certification(rng):
    """check_edge rejects an edge the sphere tier proves colliding at a screening sample before
    advancing; its answer is certify_paths' on every edge (free, colliding, grazing)."""
    from nicol_drake.collision import home_is_free, interpolate_path
    from nicol_drake.collision.certify import SCREEN_STEP
    from nicol_drake.scene import SceneSamplingConfig
    from nicol_drake.scene.families import sample_family_scene

    scene = sample_family_scene(np.random.default_rng([21, 2]), SceneSamplingConfig(family="shelf"),
                                is_valid=home_is_free).scene
    checker = CollisionChecker(scene)
    free = [q for q in HOME + rng.normal(0, 0.6, size=(200, 8)) if checker.check_config(q)][:40]
    edges = [(free[i], free[i + 1]) for i in range(0, len(free) - 1)]
    answers = [checker.check_edge(a, b) for a, b in edges]
    expected = [checker.certify_paths([np.vstack([a, b])])[0].certified for a, b in edges]
    assert answers == expected
    assert any(answers) and not all(answers)
    # a colliding edge whose screen proves it: no advancement is asked for
    screened = [(a, b) for (a, b), ok in zip(edges, answers) if not ok and checker.spheres.classify_paths(
        d := interpolate_path(np.vstack([a, b]), SCREEN_STEP), np.array([0, len(d)]))[0] == 0]
    assert screened
    calls = []
    advance = checker.spheres.advance
    checker.spheres.advance = lambda *a, **k: calls.append(1) or advance(*a, **k)
    try:
        assert checker.check_edge(*screened[0]) is False
    finally:
        checker.spheres.advance = advance
    assert not calls


def test_first_certified_returns_a_certified_path_cheap_first(rng, monkeypatch):
    """first_certified returns a path certify_paths certifies (-1 only when none is); with the
    first pass given the full Drake budget it is exactly the first certified path in order; a
    grazing path that needs more Drake steps than the first pass gives is passed over for a
    cheaper one, and is still found when it is the only certified path."""
    from nicol_drake.scene import SceneSamplingConfig
    from nicol_drake.scene.families import sample_family_scene

    scene = sample_family_scene(np.random.default_rng([21, 2]), SceneSamplingConfig(family="shelf"),
                                is_valid=home_is_free).scene
    checker = CollisionChecker(scene)
    free = [q for q in HOME + rng.normal(0, 0.6, size=(200, 8)) if checker.check_config(q)][:24]
    paths = [np.vstack([free[i], free[i + 1]]) for i in range(len(free) - 1)]
    truth = [c.certified for c in checker.certify_paths(paths)]
    assert any(truth) and not all(truth)
    for k in range(len(paths)):
        got = checker.first_certified(paths[k:], chunk=3)
        if any(truth[k:]):
            assert got >= 0 and truth[k + got]
        else:
            assert got == -1
    monkeypatch.setattr(CollisionChecker, "FIRST_PASS_DRAKE_STEPS", CollisionChecker.DRAKE_STEPS)
    for k in range(len(paths)):
        first = next((i - k for i in range(k, len(paths)) if truth[i]), -1)
        assert checker.first_certified(paths[k:], chunk=2) == first
    assert checker.first_certified([]) == -1
    with pytest.raises(ConfigError, match="chunk"):
        checker.first_certified(paths, chunk=0)


def _shelf_segments(rng, samples: int, keep: int):
    """A shelf scene's checker and segments between consecutive free configurations near HOME
    (the first ``keep`` free of ``samples``): some free, some colliding, some grazing a board."""
    from nicol_drake.scene import SceneSamplingConfig
    from nicol_drake.scene.families import sample_family_scene

    scene = sample_family_scene(np.random.default_rng([21, 2]), SceneSamplingConfig(family="shelf"),
                                is_valid=home_is_free).scene
    checker = CollisionChecker(scene)
    free = [q for q in HOME + rng.normal(0, 0.6, size=(samples, 8)) if checker.check_config(q)][:keep]
    return checker, [np.vstack([free[i], free[i + 1]]) for i in range(len(free) - 1)]


def test_first_certified_defers_a_path_that_needs_drakes_steps(rng, monkeypatch):
    """A certified path that needs Drake's exact steps (it passes an obstacle closely) waits for
    the paths the sphere tier certifies alone in the first pass, and is found when it is the only
    certified one."""
    checker, paths = _shelf_segments(rng, 400, 60)
    certs = checker.certify_paths(paths)
    close = [p for p, c in zip(paths, certs) if c.certified and c.drake_steps > 0]
    clear = [p for p, c in zip(paths, certs) if c.certified and c.drake_steps == 0]
    assert close and clear
    monkeypatch.setattr(CollisionChecker, "FIRST_PASS_DRAKE_STEPS", 0)  # no Drake step in the first pass
    assert checker.first_certified([close[0], clear[0]]) == 1
    assert checker.first_certified([close[0]]) == 0


def test_certify_paths_with_fewer_drake_steps_certifies_a_subset(rng):
    """A lower cap on Drake's steps certifies only paths the full cap certifies too (a grazing
    path comes back undecided), the cheap ones alike; a bad cap is a clear error."""
    checker, paths = _shelf_segments(rng, 1200, 180)
    full = checker.certify_paths(paths)
    capped = checker.certify_paths(paths, drake_steps=1)
    assert any(c.certified and c.drake_steps > 1 for c in full)  # the cap matters here
    for f, c in zip(full, capped):
        assert not c.certified or f.certified
        if f.certified and f.drake_steps <= 1:
            assert c.certified
        if f.certified and f.drake_steps > 1:
            assert c.status == "undecided"
    for bad in (0, -2, 1.5, True, "2"):
        with pytest.raises(ConfigError, match="drake_steps"):
            checker.certify_paths(paths[:1], drake_steps=bad)


def test_obstacle_clusters_are_the_greedy_definitions_and_contain_their_members(rng):
    from nicol_drake.collision.spheres import _clusters, _clusters_one_at_a_time

    for case in range(200):
        n = int(rng.integers(0, 60))
        centres = rng.uniform(-1, 1, (n, 3))
        radii = rng.uniform(0.001, 0.4, n)
        if case % 3 == 0 and n:
            radii[rng.integers(0, n, n // 2)] = 0.05  # equal radii: the stable order decides
        got = _clusters(centres, radii)
        for a, b in zip(got, _clusters_one_at_a_time(centres, radii)):
            assert a.shape == b.shape and np.array_equal(a, b)
        order, cc, cr, start = got
        assert sorted(order.tolist()) == list(range(n))
        for g in range(len(cc)):
            items = order[start[g]:start[g + 1]]
            assert np.all(np.linalg.norm(centres[items] - cc[g], axis=1) + radii[items] <= cr[g])
            assert cr[g] <= 0.3 or len(items) == 1
