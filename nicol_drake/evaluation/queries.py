"""The evaluation's queries: a seeded sample of the test split, plus every hard test plan."""

from __future__ import annotations

import numpy as np

from ..data.dataset import load_plans
from ..errors import ConfigError
from .config import EvalConfig


def select_queries(data_dir, config: EvalConfig) -> dict:
    plans = load_plans(data_dir, "test")
    n = len(plans["start"])
    if n == 0:
        raise ConfigError(f"{data_dir}: the test split has no plans")
    rng = np.random.default_rng(config.seed)
    sample = rng.permutation(n)[: config.max_queries]
    # every hard test plan is added (they are rare), but "all" rates use the random sample only
    hard = np.flatnonzero(plans["num_keypoints"] >= 5)
    idx = np.concatenate([np.sort(sample), np.setdiff1d(hard, sample)])
    q = {k: plans[k][idx] if isinstance(plans[k], np.ndarray) else [plans[k][i] for i in idx]
         for k in ("scene_index", "family", "start", "goal", "blocked", "num_keypoints", "length", "path")}
    q["scenes"] = plans["scenes"]
    q["direct"] = np.array([len(p) == 2 for p in q["path"]])
    q["hard"] = q["num_keypoints"] >= 5
    q["random"] = np.arange(len(idx)) < len(sample)
    return q
