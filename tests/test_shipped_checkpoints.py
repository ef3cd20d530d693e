import numpy as np
import pytest

torch = pytest.importorskip("torch")

from nicol_drake.collision import CollisionChecker
from nicol_drake.learning.checkpoint import load_checkpoint
from nicol_drake.robot import ARM_LOWER, ARM_UPPER
from nicol_drake.scene import Cuboid, Scene


@pytest.fixture(scope="module")
def easy_query():
    """Two side-grasp configurations (the training distribution) joined by a free straight line."""
    from nicol_drake.robot.ik import SideGraspSampler

    checker = CollisionChecker()
    sampler = SideGraspSampler(checker)
    rng = np.random.default_rng(3)
    for _ in range(50):
        a, b = (s.q for s in sampler.sample(rng, 2))
        if checker.check_path_sampled([a, b], 0.005):
            return checker, a, b
    raise AssertionError("no free side-grasp pair found")


@pytest.mark.parametrize("name", ["keypoints", "keypoints_pc", "keypoints_families", "keypoints_line"])
def test_shipped_checkpoint_loads_and_samples(name, easy_query):
    checker, a, b = easy_query
    model = load_checkpoint(name)
    assert model.config.use_point_cloud == (name == "keypoints_pc")
    assert bool(model.config.line_points) == (name == "keypoints_line")
    start = torch.tensor(a, dtype=torch.float32).repeat(4, 1)
    goal = torch.tensor(b, dtype=torch.float32).repeat(4, 1)
    kw = {}
    if model.config.use_point_cloud:
        scene = Scene((Cuboid("box", (0.1, 0.1, 0.2), (0.5, 0.2, 0.9)),))
        kw["point_cloud"] = torch.from_numpy(scene.point_cloud(model.config.num_points, np.random.default_rng(0)))[None]
    if model.config.line_points:
        from nicol_drake.collision.line_features import line_features

        f = line_features(checker.spheres, a[None], b[None], model.config.line_points, model.config.line_cap)
        kw["line_features"] = torch.from_numpy(f).repeat(4, 1)
    out = model.sample(start, goal, sampler="ddim", steps=10, generator=torch.Generator().manual_seed(0), **kw)
    assert out.shape == (4, 16, 8)
    q = out.numpy()
    assert np.all(q >= ARM_LOWER - 1e-5) and np.all(q <= ARM_UPPER + 1e-5)
    # a trained model heads for the goal: its last point is near it for an easy query
    assert np.linalg.norm(q[:, -1] - goal.numpy(), axis=1).min() < 0.2


def test_easy_query_succeeds_with_the_diffusion_planner_alone(easy_query):
    from nicol_drake.planning.diffusion import DiffusionPlanner, DiffusionSettings

    checker, q_start, q_goal = easy_query
    res = DiffusionPlanner(load_checkpoint("keypoints"), checker, DiffusionSettings(selection="shortest")).plan(q_start, q_goal)
    assert res.success and res.planner == "diffusion"
    assert res.statistics["in_batch_success_rate"] > 0.5
    assert checker.check_path_sampled(res.keypoints, 0.005)


def test_the_shipped_student_plans_the_easy_query_in_two_network_evaluations(easy_query):
    from nicol_drake.planning.diffusion import DiffusionPlanner, DiffusionSettings

    checker, q_start, q_goal = easy_query
    teacher = load_checkpoint("keypoints")
    planner = DiffusionPlanner(teacher, checker, DiffusionSettings(student="keypoints_1step", traced=False,
                                                                   selection="shortest"))
    assert planner.student.config.sampling_steps == 1 and planner.student.config.prediction_type == "sample"
    calls = []
    hooks = [m.unet.register_forward_hook(lambda *a: calls.append(1)) for m in (teacher, planner.student)]
    res = planner.plan(q_start, q_goal)
    for h in hooks:
        h.remove()
    assert res.success and res.certified and len(calls) == 2 * res.statistics["rounds"]
    assert res.statistics["in_batch_success_rate"] > 0.5


def test_the_shipped_line_pair_plans_a_blocked_query():
    """``--checkpoint keypoints_line``: the student resolves to ``keypoints_line_1step``, both read
    the query's line features; a blocked side-grasp query in a cluttered scene (seed 3) is planned
    and certified by the network alone (no backup)."""
    from nicol_drake.collision import home_is_free
    from nicol_drake.planning.registry import PlannerSpec, make_planner
    from nicol_drake.robot.ik import SideGraspSampler
    from nicol_drake.scene import SceneSamplingConfig
    from nicol_drake.scene.families import sample_family_scene

    checker = CollisionChecker(threads=1)
    rng = np.random.default_rng(3)
    scene = sample_family_scene(rng, SceneSamplingConfig(family="clutter"), is_valid=home_is_free)
    checker.set_scene(scene.scene)
    grasps = SideGraspSampler(checker).with_targets(scene.targets())
    a, b = grasps.sample(rng, 1)[0].q, grasps.sample(rng, 1)[0].q
    assert not checker.check_path([a, b])  # blocked
    planner = make_planner(PlannerSpec("diffusion", "keypoints_line"), checker)
    assert planner.student is not None and planner.student.config.line_points == planner.model.config.line_points == 8
    res = planner.plan(a, b)
    assert res.success and res.certified and res.planner == "diffusion"
