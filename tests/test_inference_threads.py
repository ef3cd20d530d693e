"""The diffusion planner's inference-thread setting is honoured and restored."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from nicol_drake.collision import CollisionChecker
from nicol_drake.errors import ConfigError
from nicol_drake.learning.checkpoint import load_checkpoint
from nicol_drake.planning.diffusion import DiffusionPlanner, DiffusionSettings
from nicol_drake.robot import HOME


@pytest.mark.parametrize("threads", [1, 2])
def test_inference_runs_with_the_set_threads_and_restores_them(threads):
    model = load_checkpoint("keypoints")
    seen = []
    original = model.sample

    def sample(*args, **kwargs):
        seen.append(torch.get_num_threads())
        return original(*args, **kwargs)

    model.sample = sample
    planner = DiffusionPlanner(model, CollisionChecker(), DiffusionSettings(batch_size=4, steps=2, max_rounds=1,
                                                                             threads=threads))
    before = torch.get_num_threads()
    torch.set_num_threads(3 if before != 3 else 4)
    outside = torch.get_num_threads()
    planner.plan(HOME, HOME + np.r_[0.2, 0, 0, 0, 0, 0, 0, 0])
    assert seen and all(n == threads for n in seen)
    assert torch.get_num_threads() == outside
    torch.set_num_threads(before)


def test_bad_thread_settings_are_config_errors():
    for bad in (0, -1, 1.5, True, "2"):
        with pytest.raises(ConfigError, match="threads"):
            DiffusionSettings(threads=bad)


def test_ddpm_does_not_silently_ignore_steps():
    with pytest.raises(ConfigError, match="steps"):
        DiffusionSettings(sampler="ddpm", steps=50)
    DiffusionSettings(sampler="ddpm")  # the schedule's steps
