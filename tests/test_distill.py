"""Few-step sampling: a one-step student distilled from a (tiny) teacher."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from nicol_drake.errors import ConfigError
from nicol_drake.learning.config import ModelConfig
from nicol_drake.learning.distill import DistillConfig, distill, make_student, teacher_pool
from nicol_drake.learning.model import KeypointDiffusionModel
from nicol_drake.robot import ARM_LOWER, ARM_UPPER, HOME


@pytest.fixture(scope="module")
def teacher():
    torch.manual_seed(0)
    return KeypointDiffusionModel(ModelConfig(down_dims=(16, 32), step_embed_dim=16)).eval()


def _conditions(n=64, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(ARM_LOWER, ARM_UPPER, (n, 8)), rng.uniform(ARM_LOWER, ARM_UPPER, (n, 8))


def test_the_student_learns_the_teachers_map_and_samples_in_one_step(teacher, tmp_path):
    from nicol_drake.learning.checkpoint import load_checkpoint

    starts, goals = _conditions()
    config = DistillConfig(pool=512, steps=300, batch_size=64, lr=2e-3, warmup_steps=10)
    pool = teacher_pool(teacher, starts, goals, config)
    untrained = make_student(teacher)
    t = torch.full((512,), untrained.scheduler.timesteps(1)[0], dtype=torch.long)

    def error(model):
        with torch.no_grad():
            cond = model.global_condition(pool["start"], pool["goal"], None)
            return float(torch.nn.functional.mse_loss(model.unet(pool["noise"], t, cond), pool["target"]))

    before = error(untrained)
    summary = distill(teacher, starts, goals, tmp_path / "student", config, log=lambda *_: None)
    student = load_checkpoint(tmp_path / "student")
    assert student.config.sampling_steps == 1 and student.config.prediction_type == "sample"
    assert error(student) < 0.7 * before and summary["final_loss"] < before
    # one network evaluation: the planners' default steps for this checkpoint
    calls = []
    hook = student.unet.register_forward_hook(lambda *a: calls.append(1))
    plans = student.sample(torch.tensor(starts[:4]).float(), torch.tensor(goals[:4]).float())
    hook.remove()
    assert len(calls) == 1 and plans.shape == (4, 16, 8)
    assert torch.all(plans >= torch.tensor(ARM_LOWER).float() - 1e-5)
    assert torch.all(plans <= torch.tensor(ARM_UPPER).float() + 1e-5)


def test_bad_distill_settings_are_config_errors(teacher):
    with pytest.raises(ConfigError, match="pool"):
        DistillConfig(pool=0)
    with pytest.raises(ConfigError, match="distill config: unknown key"):
        DistillConfig.from_dict({"pools": 3})
    pc = KeypointDiffusionModel(ModelConfig(down_dims=(16, 32), step_embed_dim=16, use_point_cloud=True,
                                            freeze_encoder=False, num_points=64))
    with pytest.raises(ConfigError, match="scene-conditioned"):
        make_student(pc)
    with pytest.raises(ConfigError, match="starts/goals"):
        distill(teacher, np.zeros((3, 7)), np.zeros((3, 7)), "/tmp/never")


def test_the_planner_samples_the_student_and_refines_with_the_teacher(teacher, tmp_path):
    from nicol_drake.collision import CollisionChecker
    from nicol_drake.learning.checkpoint import save_checkpoint
    from nicol_drake.planning.diffusion import DiffusionPlanner, DiffusionSettings

    save_checkpoint(make_student(teacher), tmp_path / "student")
    calls = {"student": 0, "teacher": 0}
    planner = DiffusionPlanner(teacher, CollisionChecker(), DiffusionSettings(
        batch_size=4, max_rounds=1, student=str(tmp_path / "student"), refine_from=10, refine_steps=2, traced=False,
        check_student=False, retreat=0.0, attempts=1))
    h1 = planner.student.unet.register_forward_hook(lambda *a: calls.__setitem__("student", calls["student"] + 1))
    h2 = teacher.unet.register_forward_hook(lambda *a: calls.__setitem__("teacher", calls["teacher"] + 1))
    res = planner.plan(HOME, HOME + np.r_[0.3, 0, 0, 0, 0, 0, 0, 0])
    h1.remove(), h2.remove()
    assert calls == {"student": 1, "teacher": 2} and res.status in ("success", "no_plan_found")
    with pytest.raises(ConfigError, match="refine_steps"):
        DiffusionSettings(refine_from=1, refine_steps=3)
    with pytest.raises(ConfigError, match="student"):
        DiffusionSettings(student="")
    plans = teacher.refine(torch.zeros(2, 16, 8), torch.zeros(2, 8), torch.zeros(2, 8), t_start=5, steps=2)
    assert plans.shape == (2, 16, 8)
    with pytest.raises(Exception, match="t_start"):
        teacher.refine(torch.zeros(2, 16, 8), torch.zeros(2, 8), torch.zeros(2, 8), t_start=100)


def test_distillation_goes_on_from_a_student(teacher, tmp_path):
    """init= starts from a student's weights (its loss lower than a fresh start's on a new pool),
    and refuses a checkpoint that is not a one-step student of the same network."""
    from nicol_drake.learning.checkpoint import load_checkpoint

    starts, goals = _conditions()
    first = DistillConfig(pool=512, steps=120, batch_size=64, lr=2e-3, warmup_steps=10)
    distill(teacher, starts, goals, tmp_path / "a", first, log=lambda *_: None)
    student = load_checkpoint(tmp_path / "a")
    again = DistillConfig(pool=512, steps=1, batch_size=64, lr=1e-9, warmup_steps=0, seed=5)
    went_on = distill(teacher, starts, goals, tmp_path / "b", again, init=student, log=lambda *_: None)
    fresh = distill(teacher, starts, goals, tmp_path / "c", again, log=lambda *_: None)
    assert went_on["final_loss"] < 0.7 * fresh["final_loss"]
    with pytest.raises(ConfigError, match="one-step student"):
        distill(teacher, starts, goals, tmp_path / "d", again, init=teacher, log=lambda *_: None)
    other = make_student(KeypointDiffusionModel(ModelConfig(down_dims=(8, 16), step_embed_dim=16)))
    with pytest.raises(ConfigError, match="another architecture"):
        distill(teacher, starts, goals, tmp_path / "e", again, init=other, log=lambda *_: None)


def test_a_line_teacher_is_distilled_with_its_conditions_features(tmp_path):
    """A teacher conditioned on line features: the pool carries each condition's features, the
    student reads them (its plans move with them), the planner gives them to both; a teacher
    without them refuses features, one with them needs them."""
    from nicol_drake.collision import CollisionChecker
    from nicol_drake.learning.checkpoint import load_checkpoint
    from nicol_drake.planning.diffusion import DiffusionPlanner, DiffusionSettings

    torch.manual_seed(0)
    line = KeypointDiffusionModel(ModelConfig(down_dims=(16, 32), step_embed_dim=16, line_points=2)).eval()
    starts, goals = _conditions(32)
    lines = np.random.default_rng(1).uniform(0, 1, (32, line.config.line_feature_dim))
    config = DistillConfig(pool=64, steps=5, batch_size=16, warmup_steps=1)
    distill(line, starts, goals, tmp_path / "student", config, log=lambda *_: None, lines=lines)
    student = load_checkpoint(tmp_path / "student")
    assert student.config.line_points == 2 and student.line_encoder is not None
    s, g = torch.tensor(starts[:2]).float(), torch.tensor(goals[:2]).float()
    a = student.sample(s, g, generator=torch.Generator().manual_seed(0), line_features=torch.tensor(lines[:2]).float())
    b = student.sample(s, g, generator=torch.Generator().manual_seed(0), line_features=torch.zeros(2, 144))
    assert not torch.allclose(a, b)
    with pytest.raises(ConfigError, match="lines: required"):
        distill(line, starts, goals, tmp_path / "x", config, log=lambda *_: None)
    with pytest.raises(ConfigError, match="lines: expected shape"):
        distill(line, starts, goals, tmp_path / "x", config, log=lambda *_: None, lines=lines[:3])
    with pytest.raises(ConfigError, match="pool's features have shape"):
        distill(line, starts, goals, tmp_path / "x", config, log=lambda *_: None, lines=lambda idx: lines[:3])
    plain = KeypointDiffusionModel(ModelConfig(down_dims=(16, 32), step_embed_dim=16)).eval()
    with pytest.raises(ConfigError, match="lines: given"):
        distill(plain, starts, goals, tmp_path / "x", config, log=lambda *_: None, lines=lines)
    planner = DiffusionPlanner(line, CollisionChecker(threads=1), DiffusionSettings(
        batch_size=4, max_rounds=1, student=str(tmp_path / "student"), refine_from=10, refine_steps=1,
        retreat=0.0, attempts=1))
    res = planner.plan(HOME, HOME + np.r_[0.3, 0, 0, 0, 0, 0, 0, 0])
    assert res.status in ("success", "no_plan_found")
    with pytest.raises(ConfigError, match="student: it reads line features"):
        DiffusionPlanner(plain, CollisionChecker(threads=1), DiffusionSettings(student=str(tmp_path / "student")))
