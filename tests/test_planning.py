from dataclasses import replace

import numpy as np
import pytest

from nicol_drake.collision import CollisionChecker
from nicol_drake.errors import ConfigError, InputError
from nicol_drake.robot import HOME
from nicol_drake.scene import Cuboid, Scene

torch = pytest.importorskip("torch")


@pytest.fixture(scope="module")
def tiny_model():
    from nicol_drake.learning.config import ModelConfig
    from nicol_drake.learning.model import KeypointDiffusionModel

    torch.manual_seed(0)
    return KeypointDiffusionModel(ModelConfig(down_dims=(16, 32), step_embed_dim=16)).eval()


@pytest.fixture(scope="module")
def wall_query():
    """A scene with a wall and a start/goal pair whose straight segment crosses it."""
    scene = Scene((Cuboid("wall", (0.3, 0.04, 0.3), (0.5, -0.3, 0.95)),))
    checker = CollisionChecker(scene)
    a, b = HOME.copy(), HOME.copy()
    a[2], b[2] = -0.2, 0.8  # swing the upper arm forward, through the wall
    a[0], b[0] = 1.4, 1.4
    assert checker.check_config(a) and checker.check_config(b)
    assert not checker.check_path([a, b])
    return checker, a, b


def _hybrid(model, checker, direct_first=True, **kw):
    from nicol_drake.planning.diffusion import DiffusionPlanner, DiffusionSettings
    from nicol_drake.planning.hybrid import HybridPlanner
    from nicol_drake.planning.numeric import NumericPlanner, PlannerSettings

    diffusion = DiffusionPlanner(model, checker, DiffusionSettings(batch_size=4, steps=2, max_rounds=1, **kw))
    return HybridPlanner(diffusion, NumericPlanner(checker, PlannerSettings(seed=1)), direct_first=direct_first)


@pytest.mark.parametrize("direct_first", [True, False])
def test_easy_query_succeeds(tiny_model, direct_first):
    checker = CollisionChecker()
    q_goal = HOME.copy()
    q_goal[3] = 0.5
    res = _hybrid(tiny_model, checker, direct_first).plan(HOME, q_goal)
    assert res.success
    np.testing.assert_allclose(res.keypoints[0], HOME)
    np.testing.assert_allclose(res.keypoints[-1], q_goal)
    assert checker.check_path_sampled(res.keypoints, 0.005)
    if direct_first:  # the free straight line, no network call
        assert res.planner == "direct" and len(res.keypoints) == 2
        assert res.times["inference"] == 0 and res.times["collision"] > 0
    else:
        assert res.planner in ("diffusion", "rrtconnect")


def test_blocked_query_falls_back_to_numeric(tiny_model, wall_query):
    checker, a, b = wall_query
    planner = _hybrid(tiny_model, checker)
    res = planner.plan(a, b)
    assert res.success and res.planner == "rrtconnect"
    assert res.statistics["in_batch_success_rate"] == 0.0
    assert checker.check_path_sampled(res.keypoints, 0.005)
    assert res.times["inference"] > 0 and res.times["total"] >= res.times["inference"]


def test_statuses_and_errors(tiny_model, wall_query):
    checker, a, b = wall_query
    planner = _hybrid(tiny_model, checker)
    inside = HOME.copy()
    inside[0] = 0.8  # hand in the table
    assert planner.plan(inside, b).status == "start_invalid"
    outside = b.copy()
    outside[0] = 3.0
    assert planner.plan(a, outside).status == "goal_invalid"
    with pytest.raises(InputError, match="q_start"):
        planner.plan(np.zeros(7), b)
    with pytest.raises(InputError, match="NaN"):
        planner.plan(a, np.full(8, np.nan))


def test_diffusion_alone_reports_batch_rate(tiny_model, wall_query):
    from nicol_drake.planning.diffusion import DiffusionPlanner, DiffusionSettings

    checker, a, b = wall_query
    res = DiffusionPlanner(tiny_model, checker, DiffusionSettings(batch_size=4, steps=2, max_rounds=2,
                                                                  selection="shortest")).plan(a, b)
    assert res.status in ("success", "no_plan_found")
    assert 0.0 <= res.statistics["in_batch_success_rate"] <= 1.0
    if res.success:
        assert checker.check_path_sampled(res.keypoints, 0.005)


def _straight_plans(starts, goals, horizon=16):
    """(B, horizon, 8): the straight line from each start to its goal, ending on it."""
    f = torch.linspace(1.0 / horizon, 1.0, horizon)[None, :, None]
    return starts[:, None] + f * (goals - starts)[:, None]


def _fake_network(model, plans_fn):
    """Make ``model.sample`` return ``plans_fn(start, goal)`` (counting calls)."""
    calls = []

    def sample(start, goal, *a, **k):
        calls.append(1)
        return plans_fn(torch.as_tensor(start).float(), torch.as_tensor(goal).float())

    model.sample = sample
    return calls


@pytest.mark.parametrize("selection", ["first", "shortest"])
def test_selection_returns_the_shortest_certified_candidate(tiny_model, selection):
    """Both selections return the shortest certified candidate of a round: a batch of straight
    lines and longer detours (all free) gives the straight line; ``first`` certifies fewer."""
    import copy

    from nicol_drake.planning.diffusion import DiffusionPlanner, DiffusionSettings

    checker = CollisionChecker()
    a, b = HOME.copy(), HOME.copy()
    b[3] += 0.4
    model = copy.copy(tiny_model)

    def plans(starts, goals):
        out = _straight_plans(starts, goals)
        bump = torch.zeros_like(out)
        bump[1:, 4:12, 5] = torch.arange(1, len(out)).float()[:, None] * 0.05  # detours, longer each
        return out + bump

    _fake_network(model, plans)
    certified = []
    certify = checker._certify  # what certify_paths and first_certified run
    checker._certify = lambda paths, **k: certified.append(len(paths)) or certify(paths, **k)
    res = DiffusionPlanner(model, checker, DiffusionSettings(batch_size=6, max_rounds=2, student=None,
                                                             selection=selection)).plan(a, b)
    assert res.success and res.certified
    np.testing.assert_allclose(res.keypoints[[0, -1]], np.array([a, b]), atol=1e-9)
    assert res.length == pytest.approx(np.linalg.norm(b - a))  # the straight candidate, not a detour
    rate = res.statistics["in_batch_success_rate"]
    if selection == "shortest":
        assert rate == 1.0 and sum(certified) == 6
    else:
        assert np.isnan(rate) and 0 < sum(certified) <= 4  # one chunk: the straight line is in it


def test_student_checks_is_how_many_student_plans_are_certified_before_refining(tiny_model):
    """The student's shortest plan leaves the joint limits, its second shortest is free: one
    student check refines the round, two accept the second plan without refining."""
    import copy

    from nicol_drake.planning.diffusion import DiffusionPlanner, DiffusionSettings
    from nicol_drake.robot import ARM_UPPER

    checker = CollisionChecker()
    a, b = HOME.copy(), HOME.copy()
    a[6] = b[6] = ARM_UPPER[6] - 0.01  # wrist joint near its upper limit
    b[3] += 0.4

    def detours(starts, goals):
        plans = _straight_plans(starts, goals)
        bump = torch.sin(torch.linspace(0, torch.pi, plans.shape[1]))
        for k, height in enumerate((0.02, -0.03, -0.2, -0.3)[: len(plans)]):  # +0.02 leaves the limit
            plans[k, :, 6] += height * bump
        return plans

    planner = DiffusionPlanner(tiny_model, checker, DiffusionSettings(batch_size=4, max_rounds=1, student=None))
    planner.student = copy.copy(tiny_model)
    _fake_network(planner.student, detours)
    refined = []
    planner.model = copy.copy(tiny_model)
    planner.model.refine = lambda plans, *a, **k: refined.append(1) or plans
    for checks, refines in ((1, 1), (2, 0)):
        planner.settings = DiffusionSettings(batch_size=4, max_rounds=1, student=None, check_student=True,
                                             student_checks=checks)
        refined.clear()
        res = planner.plan(a, b)
        assert res.success and res.certified and len(refined) == refines
        assert res.keypoints[:, 6].max() <= ARM_UPPER[6]
    with pytest.raises(ConfigError, match="student_checks"):
        DiffusionSettings(student_checks=0)


def test_check_student_skips_refinement_when_the_students_plan_is_certified(tiny_model):
    import copy

    from nicol_drake.planning.diffusion import DiffusionPlanner, DiffusionSettings

    checker = CollisionChecker()
    a, b = HOME.copy(), HOME.copy()
    b[3] += 0.4
    planner = DiffusionPlanner(tiny_model, checker, DiffusionSettings(batch_size=4, max_rounds=1, student=None))
    planner.student = copy.copy(tiny_model)
    student_calls = _fake_network(planner.student, _straight_plans)
    refined = []
    planner.model = copy.copy(tiny_model)
    planner.model.refine = lambda plans, *a, **k: refined.append(1) or plans
    for check, refines in ((True, 0), (False, 1)):
        planner.settings = DiffusionSettings(batch_size=4, max_rounds=1, student=None, check_student=check)
        student_calls.clear(), refined.clear()
        res = planner.plan(a, b)
        assert res.success and res.certified and len(student_calls) == 1 and len(refined) == refines


def test_traced_sampling_matches_eager_at_any_batch_size(tiny_model):
    g = lambda: torch.Generator().manual_seed(3)  # noqa: E731
    for batch in (4, 7, 1):
        start, goal = torch.zeros(batch, 8), torch.full((batch, 8), 0.3)
        eager = tiny_model.sample(start, goal, steps=3, generator=g())
        traced = tiny_model.sample(start, goal, steps=3, generator=g(), traced=True)
        torch.testing.assert_close(traced, eager, atol=1e-5, rtol=0)
        r_eager = tiny_model.refine(eager, start, goal, t_start=10, generator=g())
        r_traced = tiny_model.refine(eager, start, goal, t_start=10, generator=g(), traced=True)
        torch.testing.assert_close(r_traced, r_eager, atol=1e-5, rtol=0)
    assert len(tiny_model._traces) == 1  # one trace serves every batch size
    # training mode and gradients use the module itself (and training drops the traces)
    with torch.enable_grad():
        assert tiny_model._denoiser(True, torch.zeros(2, 16, 8), torch.zeros(2, 16)) is tiny_model.unet
    tiny_model.train()
    tiny_model.eval()
    assert not tiny_model._traces


def test_settings_validation():
    from nicol_drake.planning import PlannerSpec, make_planner
    from nicol_drake.planning.diffusion import DiffusionSettings

    with pytest.raises(ConfigError, match="sampler"):
        DiffusionSettings(sampler="euler")
    with pytest.raises(ConfigError, match="selection"):
        DiffusionSettings(selection="best")
    with pytest.raises(ConfigError, match="traced"):
        DiffusionSettings(traced="yes")
    with pytest.raises(ConfigError, match="check_student"):
        DiffusionSettings.from_dict({"check_student": 1})
    with pytest.raises(ConfigError, match="unknown key"):
        DiffusionSettings.from_dict({"batch": 3})
    with pytest.raises(ConfigError, match="checkpoint"):
        PlannerSpec("hybrid", checkpoint="")
    with pytest.raises(ConfigError, match="unknown planner"):
        make_planner("astar", CollisionChecker())


def test_partial_shortcuts_shorten_a_certified_plan_and_keep_it_certified():
    from nicol_drake.planning.smoothing import partial_shortcuts, shortcut

    checker, raw = _wall_plan()
    goal = raw[-1]
    kp = shortcut(checker, raw)
    out = partial_shortcuts(checker, kp, rounds=2, candidates=16)
    assert _length(out) < _length(kp) and checker.check_path(out)
    assert np.array_equal(out[0], HOME) and np.array_equal(out[-1], goal)
    assert np.array_equal(partial_shortcuts(checker, np.array([HOME, goal]), rounds=3), np.array([HOME, goal]))


def test_retreat_plans_between_the_retreat_configurations_when_the_query_fails(tiny_model):
    """A board between two side grasps blocks every straight plan of the (fake) network; with
    ``retreat`` the planner plans between the grasps' retreats (the board's back edge is ahead
    of them) and returns start, retreat, plan, retreat, goal, certified."""
    from nicol_drake.planning.diffusion import DiffusionPlanner, DiffusionSettings
    from nicol_drake.robot.ik import SideGraspSampler

    ik = SideGraspSampler(CollisionChecker())
    a, b = ik.solve(np.array([0.6, -0.45, 1.0])).q, ik.solve(np.array([0.6, -0.2, 1.0])).q
    checker = CollisionChecker(Scene((Cuboid("board", (0.25, 0.02, 0.4), (0.66, -0.325, 1.0)),)))
    assert checker.check_configs(np.array([a, b])).all() and not checker.check_path(np.array([a, b]))
    planner = DiffusionPlanner(tiny_model, checker, DiffusionSettings(batch_size=4, max_rounds=1, student=None,
                                                                      retreat=0.0, repair_steps=0))
    _fake_network(planner.model, _straight_plans)
    assert planner.plan(a, b).status == "no_plan_found"
    planner.settings = DiffusionSettings(batch_size=4, max_rounds=1, student=None, retreat=0.15)
    res = planner.plan(a, b)
    assert res.success and res.certified and res.statistics["retreat"] == 0.15 and res.times["retreat"] > 0
    np.testing.assert_array_equal(res.keypoints[0], a)
    np.testing.assert_array_equal(res.keypoints[-1], b)
    assert checker.certify_path(res.keypoints).certified and len(res.keypoints) >= 4
    for bad in (-0.1, float("nan"), "far", True):
        with pytest.raises(ConfigError, match="retreat"):
            DiffusionSettings(retreat=bad)
    # retreating only from covered ends: these grasps are not covered, so the query fails at once;
    # under a roof they are, and the planner goes through the retreats again
    planner.settings = DiffusionSettings(batch_size=4, max_rounds=1, student=None, retreat=0.15, retreat_where="covered")
    res = planner.plan(a, b)
    assert res.status == "no_plan_found" and res.times["retreat"] < 0.05
    roof = Cuboid("roof", (0.3, 0.6, 0.02), (0.62, -0.325, 1.25))
    covered = DiffusionPlanner(planner.model, CollisionChecker(Scene(checker.scene.cuboids + (roof,))),
                               DiffusionSettings(batch_size=4, max_rounds=1, student=None, retreat=0.15,
                                                 retreat_where="covered", retreat_first=False, repair_steps=0))
    res = covered.plan(a, b)
    assert res.success and res.statistics["retreat"] == 0.15
    assert covered.checker.certify_path(res.keypoints).certified
    assert len(res.candidates) == 8  # the query as it is (4 candidates, none certified), then between the retreats
    covered.settings = replace(covered.settings, retreat_first=True)
    first = covered.plan(a, b)
    assert first.success and len(first.candidates) == 4  # between the retreats at once
    np.testing.assert_array_equal(first.keypoints, res.keypoints)
    for bad in ("sometimes", 1, True):
        with pytest.raises(ConfigError, match="retreat_where"):
            DiffusionSettings(retreat_where=bad)
    # in the hybrid, a query the network fails (its plans never leave the start) goes to the
    # backup after the retreats were tried, with the retreat's time kept in the result's times
    from nicol_drake.planning.hybrid import HybridPlanner
    from nicol_drake.planning.numeric import NumericPlanner, PlannerSettings

    stuck = DiffusionPlanner(tiny_model, covered.checker, DiffusionSettings(
        batch_size=4, max_rounds=1, student=None, retreat=0.15, retreat_where="covered", retreat_first=True,
        repair_steps=0))
    _fake_network(stuck.model, lambda s, g: s[:, None].repeat(1, 16, 1))
    res = HybridPlanner(stuck, NumericPlanner(covered.checker, PlannerSettings(seed=1))).plan(a, b)
    assert res.success and res.planner == "rrtconnect" and res.times["retreat"] > 0
    _fake_network(stuck.model, _straight_plans)  # the shared model as the tests before left it


def test_a_query_gets_the_same_noise_whatever_was_planned_before(wall_query):
    """The noise is seeded from the settings' seed and the query (``query_seed``): a planner that
    planned another query first samples the same candidates as a fresh one; another seed differs."""
    from nicol_drake.learning.config import ModelConfig
    from nicol_drake.learning.model import KeypointDiffusionModel
    from nicol_drake.planning.diffusion import DiffusionPlanner, DiffusionSettings, query_seed

    torch.manual_seed(0)  # a model of its own: other tests replace the shared one's network
    tiny_model = KeypointDiffusionModel(ModelConfig(down_dims=(16, 32), step_embed_dim=16)).eval()
    checker, a, b = wall_query
    settings = DiffusionSettings(batch_size=4, max_rounds=1, student=None, steps=2, retreat=0.0, repair_steps=0)
    used = DiffusionPlanner(tiny_model, checker, settings)
    used.plan(b, a)
    used.plan(HOME, a)
    fresh = DiffusionPlanner(tiny_model, checker, settings)
    first, second = used.plan(a, b).candidates, fresh.plan(a, b).candidates
    assert len(first) == len(second) > 0
    for (x, _, _), (y, _, _) in zip(first, second):
        np.testing.assert_array_equal(x, y)
    other = DiffusionPlanner(tiny_model, checker, replace(settings, seed=1)).plan(a, b).candidates
    assert not np.array_equal(other[0][0], first[0][0])
    assert query_seed(0, a, b) != query_seed(0, b, a) and query_seed(0, a, b) == query_seed(0, a.copy(), b.copy())
    assert 0 <= query_seed(-5, a, b) < 2 ** 63


def test_attempts_plan_a_failed_query_again_with_noise_of_its_own(tiny_model):
    """``attempts``: a query that finds no plan is planned again, attempt k with the generator
    seeded by ``query_seed(seed, start, goal, k)``; the result carries every attempt's candidates
    and times. Here the (fake) network's plans never leave the start in its first call and are
    straight lines after that: one attempt fails, two succeed; a solved query makes one."""
    import copy

    from nicol_drake.planning.diffusion import DiffusionPlanner, DiffusionSettings, query_seed

    checker = CollisionChecker()
    a, b = HOME.copy(), HOME.copy()
    b[3] += 0.4
    model = copy.copy(tiny_model)
    seeds = []

    def sample(start, goal, *args, generator=None, **k):
        seeds.append(generator.initial_seed())
        start, goal = torch.as_tensor(start).float(), torch.as_tensor(goal).float()
        return start[:, None].repeat(1, 16, 1) if len(seeds) == 1 else _straight_plans(start, goal)

    model.sample = sample
    settings = DiffusionSettings(batch_size=4, max_rounds=1, student=None, retreat=0.0, repair_steps=0, attempts=1,
                                 traced=False)  # no warm-up calls
    res = DiffusionPlanner(model, checker, settings).plan(a, b)
    assert res.status == "no_plan_found" and res.statistics["attempts"] == 1
    seeds.clear()
    res = DiffusionPlanner(model, checker, replace(settings, attempts=3)).plan(a, b)
    assert res.success and res.certified and res.statistics["attempts"] == 2
    assert seeds == [query_seed(0, a, b), query_seed(0, a, b, 1)] and seeds[0] != seeds[1]
    assert len(res.candidates) == 8  # 4 of each attempt: the first's stay at the start, one of the second's wins
    assert all(len(c) == 1 for c, _, _ in res.candidates[:4]) and sum(ok for _, _, ok in res.candidates[4:]) == 1
    assert res.times["total"] >= res.times["inference"] + res.times["collision"]
    res = DiffusionPlanner(model, checker, replace(settings, attempts=3)).plan(a, b)
    assert res.success and res.statistics["attempts"] == 1 and len(seeds) == 3
    assert query_seed(0, a, b, 0) == query_seed(0, a, b)
    for bad in (0, -1, 1.5, True, "3"):
        with pytest.raises(ConfigError, match="attempts"):
            DiffusionSettings(attempts=bad)
    from nicol_drake.planning.diffusion import ALONE, HYBRID

    assert ALONE.attempts == 3 and HYBRID.attempts == 1


def test_first_batch_samples_a_few_then_the_rest_from_the_start(tiny_model, wall_query):
    """``first_batch``: the first round samples that many; when none survives (straight plans
    through the wall), the rest of the batch starts from the start, once; a free query is
    answered by the first few alone. The shortest-selection loop ignores it."""
    from nicol_drake.planning.diffusion import DiffusionPlanner, DiffusionSettings

    checker, a, b = wall_query
    settings = DiffusionSettings(batch_size=6, first_batch=2, max_rounds=3, student=None, retreat=0.0, repair_steps=0,
                                 attempts=1)
    planner = DiffusionPlanner(tiny_model, checker, settings)
    _fake_network(planner.model, _straight_plans)
    res = planner.plan(a, b)
    assert res.status == "no_plan_found" and res.statistics["rounds"] == 2
    assert [r for _, r, _ in res.candidates] == [1, 1] + [2] * 4
    free = DiffusionPlanner(tiny_model, CollisionChecker(), settings)
    res = free.plan(a, b)
    assert res.success and len(res.candidates) == 2 and res.statistics["rounds"] == 1
    loop = DiffusionPlanner(tiny_model, checker, DiffusionSettings(
        batch_size=6, first_batch=2, max_rounds=1, student=None, retreat=0.0, repair_steps=0, selection="shortest",
        attempts=1))
    assert len(loop.plan(a, b).candidates) == 6
    for bad in (0, -1, 1.5, True):
        with pytest.raises(ConfigError, match="first_batch"):
            DiffusionSettings(first_batch=bad)


def _wall_plan():
    """A certified RRTConnect plan around a wall (unsimplified) and its checker."""
    from nicol_drake.planning import PlannerSpec, make_planner

    wall = Scene((Cuboid("wall", (0.2, 0.06, 0.3), (0.6, -0.3, 0.95)),))
    goal = np.array([1.197, 0.544, 0.214, -0.109, -0.158, -0.107, -0.286, -0.626])
    checker = CollisionChecker(wall)
    res = make_planner(PlannerSpec.from_dict({"name": "rrtconnect", "numeric": {"simplify": False, "seed": 0}}),
                       checker).plan(HOME, goal)
    assert res.success
    return checker, res.keypoints


def _length(kp) -> float:
    return float(np.linalg.norm(np.diff(kp, axis=0), axis=1).sum())


def test_corner_cuts_shorten_a_certified_plan_and_keep_it_certified():
    from nicol_drake.planning.smoothing import corner_cuts, shortcut

    checker, raw = _wall_plan()
    kp = shortcut(checker, raw)
    assert len(kp) >= 3  # a corner to cut
    for out in (corner_cuts(checker, kp), corner_cuts(checker, kp, rounds=3, drake_steps=1, min_gain=0.001),
                corner_cuts(checker, kp, rounds=4, fractions=(0.5, 0.2), freeze=True)):
        assert checker.certify_paths([out])[0].certified
        np.testing.assert_array_equal(out[0], kp[0])
        np.testing.assert_array_equal(out[-1], kp[-1])
    assert _length(corner_cuts(checker, kp, rounds=2)) < _length(kp)
    # more rounds never lengthen; a cut that saves too little is not made; a straight line stays
    one, three = corner_cuts(checker, kp, rounds=1), corner_cuts(checker, kp, rounds=3)
    assert _length(three) <= _length(one) + 1e-12
    np.testing.assert_array_equal(corner_cuts(checker, kp, min_gain=1.0), kp)
    line = np.array([kp[0], kp[-1]])
    np.testing.assert_array_equal(corner_cuts(checker, line), line)
    for bad in ((0.6,), (), (0.0, 0.25), (float("nan"),)):
        with pytest.raises(ConfigError, match="fractions"):
            corner_cuts(checker, kp, fractions=bad)
    for field, value in (("rounds", -1), ("rounds", 1.5), ("rounds", True), ("min_gain", -0.1),
                         ("min_gain", float("inf")), ("drake_steps", 0)):
        with pytest.raises(ConfigError, match=field):
            corner_cuts(checker, kp, **{field: value})
    for bad in (kp[:, :7], np.where(np.arange(8) == 3, np.nan, kp)):
        with pytest.raises(InputError, match="keypoints"):
            corner_cuts(checker, bad)


def test_corner_cuts_keep_random_certified_polylines_certified():
    """Random certified polylines near a wall: the corner cuts' result is certified, keeps the
    ends and is never longer (hypothesis draws the polylines)."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    from nicol_drake.planning.smoothing import corner_cuts

    checker, raw = _wall_plan()
    tried = []

    @settings(max_examples=15, deadline=None, derandomize=True)
    @given(st.integers(0, 2**32 - 1), st.integers(3, 6), st.floats(0.05, 0.5))
    def check(seed, k, scale):
        rng = np.random.default_rng(seed)
        i = rng.integers(0, len(raw))
        kp = raw[i] + np.vstack([np.zeros(8), rng.normal(0, scale, (k - 1, 8))]).cumsum(axis=0)
        if not checker.certify_paths([kp])[0].certified:
            return
        tried.append(seed)
        out = corner_cuts(checker, kp, rounds=3, drake_steps=2, freeze=bool(seed % 2))
        assert checker.certify_paths([out])[0].certified
        np.testing.assert_array_equal(out[0], kp[0])
        np.testing.assert_array_equal(out[-1], kp[-1])
        assert _length(out) <= _length(kp) + 1e-9

    check()
    assert len(tried) >= 3  # enough drawn polylines were certified for the property to mean something


def test_hybrid_corner_rounds_setting(tiny_model, wall_query):
    """The hybrid's backup plan around the wall, with and without corner cuts: both certified,
    the cut one shorter; the spec's field is checked."""
    from nicol_drake.planning import PlannerSpec

    checker, a, b = wall_query
    planner = _hybrid(tiny_model, checker)
    planner.corner_rounds = 0
    plain = planner.plan(a, b)
    planner.corner_rounds = 4
    cut = planner.plan(a, b)
    assert plain.success and cut.success and checker.certify_paths([plain.keypoints, cut.keypoints])[1].certified
    assert cut.length < plain.length and cut.times["smoothing"] > 0
    assert PlannerSpec().corner_rounds == 4 and PlannerSpec().smooth_rounds == 0
    assert PlannerSpec.from_dict({"name": "hybrid", "corner_rounds": 0}).corner_rounds == 0
    for bad in (-1, 1.5, True, "4"):
        with pytest.raises(ConfigError, match="corner_rounds"):
            PlannerSpec.from_dict({"name": "hybrid", "corner_rounds": bad})


def test_time_budget_stops_a_failing_query_between_rounds_and_says_so(tiny_model):
    """``time_budget``: past it no new round, attempt or repair starts; the failure says so. The
    (fake) network never leaves the start, so every round fails; with a budget spent at once,
    one round of one attempt runs where three of three ran without."""
    import copy

    from nicol_drake.planning.diffusion import DiffusionPlanner, DiffusionSettings

    checker = CollisionChecker()
    a, b = HOME.copy(), HOME.copy()
    b[3] += 0.4
    model = copy.copy(tiny_model)
    calls = []

    def sample(start, goal, *args, **k):
        calls.append(1)
        return torch.as_tensor(start).float()[:, None].repeat(1, 16, 1)

    model.sample = sample
    settings = DiffusionSettings(batch_size=4, max_rounds=3, student=None, retreat=0.0, attempts=3, traced=False)
    res = DiffusionPlanner(model, checker, settings).plan(a, b)
    assert res.status == "no_plan_found" and res.statistics["attempts"] == 3 and len(calls) == 9
    assert "time budget" not in res.reason and "reached the goal" in res.reason
    calls.clear()
    res = DiffusionPlanner(model, checker, replace(settings, time_budget=1e-9)).plan(a, b)
    assert res.status == "no_plan_found" and res.statistics["attempts"] == 1 and len(calls) == 1
    assert res.statistics["rounds"] == 1 and res.reason.startswith("stopped at its 1e-09 s time budget")
    for bad in (0, -1.0, float("nan"), "1", 1e9):
        with pytest.raises(ConfigError, match="time_budget"):
            DiffusionSettings(time_budget=bad)
