"""Few-step sampling by distillation: a one-step student of a trained diffusion model.

DDIM is deterministic: for a condition (start, goal) and a starting noise it always gives the
same plan. The student learns that map directly (knowledge distillation of the sampler, Luhman &
Luhman 2021): a pool of (noise, condition, teacher plan) triples is made once with the teacher's
DDIM-``teacher_steps``, and a copy of the teacher's network, switched to predict the clean plan
(``prediction_type = "sample"``) at the first step of the schedule, is trained to reproduce the
teacher's plan from the noise in one network evaluation. The student is saved as an ordinary
checkpoint whose ``sampling_steps`` is 1, so every planner samples it in one step by default.

Conditions are the (start, goal) pairs of a dataset's training samples (starts include the
keypoints a continuation round starts from), so the student sees the teacher's own input
distribution. A teacher conditioned on its queries' line features (``ModelConfig.line_points``,
:mod:`nicol_drake.collision.line_features`) is distilled with each condition's features in its triple; the
student reads them as the teacher does. Point-cloud teachers are not distilled (yet).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import torch

from ..configs import dataclass_from_dict
from ..errors import ConfigError
from ..validate import integer, number, seed


@dataclass(frozen=True)
class DistillConfig:
    """pool: (noise, condition, teacher plan) triples. teacher_steps: the teacher's DDIM steps.
    steps, batch_size, lr, warmup_steps: the student's AdamW run (cosine decay after the warm-up).
    seed: the pool's conditions and noise, and the batches."""

    pool: int = 40_000
    teacher_steps: int = 10
    steps: int = 3000
    batch_size: int = 256
    lr: float = 3e-4
    warmup_steps: int = 100
    seed: int = 0

    def __post_init__(self):
        for name in ("pool", "teacher_steps", "steps", "batch_size"):
            integer(name, getattr(self, name), low=1, numpy=False)
        integer("warmup_steps", self.warmup_steps, low=0, numpy=False)
        seed("seed", self.seed)
        number("lr", self.lr, low=0, low_open=True, numpy=False)

    @classmethod
    def from_dict(cls, d) -> "DistillConfig":
        return dataclass_from_dict(cls, d, "distill config")


def teacher_pool(teacher, starts: np.ndarray, goals: np.ndarray, config: DistillConfig, *, chunk: int = 512,
                 progress=None, lines: np.ndarray | None = None) -> dict:
    """``config.pool`` triples: normalised noise (P, H, D), start and goal (P, D) (and with
    ``lines`` -- the conditions' line features (N, F), or a function of an index array giving
    those conditions' features -- the pool's (P, F)), and the teacher's DDIM plan, normalised
    (P, H, D)."""
    cfg = teacher.config
    rng = np.random.default_rng(config.seed)
    idx = rng.integers(0, len(starts), size=config.pool)
    gen = torch.Generator().manual_seed(config.seed)
    noise = torch.randn(config.pool, cfg.horizon, cfg.action_dim, generator=gen)
    start = torch.from_numpy(np.asarray(starts, np.float32)[idx])
    goal = torch.from_numpy(np.asarray(goals, np.float32)[idx])
    line = None
    if lines is not None:  # a function: the features computed for the pool's conditions only
        line = torch.from_numpy(np.asarray(lines(idx) if callable(lines) else np.asarray(lines)[idx], np.float32))
        if tuple(line.shape) != (config.pool, cfg.line_feature_dim):
            raise ConfigError(f"lines: the pool's features have shape {tuple(line.shape)}, expected "
                              f"({config.pool}, {cfg.line_feature_dim})")
    target = torch.empty_like(noise)
    teacher.eval()
    with torch.no_grad():
        for a in range(0, config.pool, chunk):
            b = min(config.pool, a + chunk)
            plan = teacher.sample(start[a:b], goal[a:b], sampler="ddim", steps=config.teacher_steps,
                                  noise=noise[a:b], line_features=None if line is None else line[a:b])
            target[a:b] = teacher.normalizer.normalize(plan)
            if progress is not None:
                progress(b, config.pool)
    return {"noise": noise, "start": start, "goal": goal, "target": target, "line": line}


def make_student(teacher):
    """A copy of ``teacher`` that predicts the clean plan and is sampled in one step."""
    from .model import KeypointDiffusionModel

    if teacher.config.use_point_cloud:
        raise ConfigError("teacher: a scene-conditioned checkpoint with a point cloud cannot be distilled yet "
                          "(use a start/goal model, or one conditioned on line features)")
    config = replace(teacher.config, prediction_type="sample", sampling_steps=1)
    student = KeypointDiffusionModel(config, normalizer=teacher.normalizer)
    student.load_state_dict(teacher.state_dict())  # same shapes: a warm start from the teacher's features
    return student


def _check_init(student, teacher):
    """``student`` (the ``init`` of :func:`distill`) as a student of ``teacher``: a one-step,
    clean-plan checkpoint of the same network and normaliser."""
    c, t = student.config, teacher.config
    if c.sampling_steps != 1 or c.prediction_type != "sample":
        raise ConfigError(f"init: expected a one-step student (sampling_steps 1, prediction_type 'sample'), got "
                          f"sampling_steps {c.sampling_steps}, prediction_type {c.prediction_type!r}")
    if replace(c, prediction_type=t.prediction_type, sampling_steps=t.sampling_steps) != t:
        raise ConfigError("init: its network differs from the teacher's (a student of another architecture)")
    if not torch.equal(student.normalizer.lower, teacher.normalizer.lower) or not torch.equal(
            student.normalizer.upper, teacher.normalizer.upper):
        raise ConfigError("init: its normaliser differs from the teacher's")
    return student


def distill(teacher, starts, goals, out_dir, config: DistillConfig | None = None, *, extra: dict | None = None,
            log=print, init=None, lines=None) -> dict:
    """Train a one-step student of ``teacher`` on (start, goal) conditions; save it to
    ``out_dir`` (a checkpoint) and return a summary (pool time, losses, final loss). ``init``: a
    student of ``teacher`` (a loaded checkpoint) to go on training from, instead of the teacher's
    weights (a new pool: give it another ``seed``). ``lines``: each condition's line features
    (N, F), or a function of an index array giving them (only the pool's conditions are then
    computed), required for (and only for) a teacher conditioned on them."""
    from .checkpoint import save_checkpoint

    config = config or DistillConfig()
    starts, goals = np.asarray(starts, np.float32), np.asarray(goals, np.float32)
    if starts.ndim != 2 or starts.shape != goals.shape or starts.shape[1] != teacher.config.action_dim or not len(starts):
        raise ConfigError(f"starts/goals: expected two (N, {teacher.config.action_dim}) arrays of the same shape, "
                          f"got {starts.shape} and {goals.shape}")
    width = teacher.config.line_feature_dim
    if (lines is None) != (width == 0):
        raise ConfigError(f"lines: {'required' if width else 'given'}: the teacher is "
                          f"{'' if width else 'not '}conditioned on line features")
    if lines is not None and not callable(lines):
        lines = np.asarray(lines, np.float32)
        if lines.shape != (len(starts), width):
            raise ConfigError(f"lines: expected shape ({len(starts)}, {width}), got {lines.shape}")
    student = make_student(teacher) if init is None else _check_init(init, teacher)
    t0 = time.perf_counter()
    pool = teacher_pool(teacher, starts, goals, config, lines=lines)
    pool_seconds = time.perf_counter() - t0
    log(f"[distill] pool of {config.pool} teacher plans (DDIM-{config.teacher_steps}) in {pool_seconds:.0f} s")
    t_first = student.scheduler.timesteps(1)[0]
    params = [p for p in student.parameters() if p.requires_grad]
    opt = torch.optim.AdamW(params, lr=config.lr, weight_decay=1e-6)
    gen = torch.Generator().manual_seed(config.seed + 1)
    losses = []
    student.train()
    t1 = time.perf_counter()
    for step in range(config.steps):
        warm = min(1.0, (step + 1) / max(1, config.warmup_steps))
        frac = max(0.0, (step - config.warmup_steps) / max(1, config.steps - config.warmup_steps))
        for group in opt.param_groups:
            group["lr"] = config.lr * warm * 0.5 * (1 + math.cos(math.pi * frac))
        i = torch.randint(0, config.pool, (config.batch_size,), generator=gen)
        cond = student.global_condition(pool["start"][i], pool["goal"][i], None,
                                        line_features=None if pool["line"] is None else pool["line"][i])
        t = torch.full((config.batch_size,), t_first, dtype=torch.long)
        prediction = student.unet(pool["noise"][i], t, cond)
        loss = torch.nn.functional.mse_loss(prediction, pool["target"][i])
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        losses.append(loss.item())
        if (step + 1) % max(1, config.steps // 10) == 0:
            log(f"[distill] step {step + 1}/{config.steps}: loss {np.mean(losses[-50:]):.5f}")
    student.eval()
    summary = {"pool_seconds": pool_seconds, "train_seconds": time.perf_counter() - t1,
               "final_loss": float(np.mean(losses[-50:])), "config": config.__dict__ | {}}
    save_checkpoint(student, Path(out_dir), {"distilled": summary, **(extra or {})})
    return summary


__all__ = ["DistillConfig", "distill", "make_student", "teacher_pool"]
