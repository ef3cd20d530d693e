"""A torch ``Dataset`` of training samples over a generated dataset's shards.

Each item is a dict of float32 tensors: ``start`` (8,), ``goal`` (8,), ``target`` (16, 8) (the
next 16 points of the plan's representation, padded with the goal), ``scene_index`` (int64) and,
with ``point_cloud=True``, ``point_cloud`` (N, 3): points on the scene's cuboid faces, drawn once
per scene from a seed derived from the dataset seed and the scene index.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..scene import Cuboid, Scene
from . import representations as rep
from .config import SPLITS
from .reader import iter_shards, load_manifest
from .storage import unragged

REPRESENTATIONS = {"keypoints": "keypoints", "fixed-step": "fixed_step"}


def scene_from_arrays(arrays: dict, i: int) -> Scene:
    n = int(arrays["scenes/num_cuboids"][i])
    return Scene(tuple(Cuboid(f"box{k}", tuple(arrays["scenes/size"][i, k]), tuple(arrays["scenes/translation"][i, k]),
                              tuple(arrays["scenes/rpy"][i, k])) for k in range(n)))


def load_plans(data_dir, split: str | None = None, *, verify: bool = True) -> dict:
    """All plans of a split (or all splits) as numpy arrays and lists, scenes as :class:`Scene`
    (``family``: each plan's scene family, see :mod:`nicol_drake.families`)."""
    if split is not None and split not in SPLITS:
        raise InputError(f"split: expected one of {list(SPLITS)}, got {split!r}")
    from ..families import shard_families

    out = {"scene_index": [], "split": [], "family": [], "start": [], "goal": [], "blocked": [], "num_keypoints": [],
           "length": [], "path": [], "keypoints": [], "fixed_step": [], "dense": []}
    scenes: dict[int, Scene] = {}
    for arrays, _ in iter_shards(data_dir, verify=verify):
        families = shard_families(arrays)
        scene_split = arrays["scenes/split"]
        plan_scene = arrays["plans/scene"]
        keep = np.ones(len(plan_scene), bool) if split is None else scene_split[plan_scene] == SPLITS.index(split)
        ragged_lists = {name: unragged(arrays[f"plans/{name}"], arrays[f"plans/{name}_offsets"])
                        for name in ("path", "keypoints", "fixed_step", "dense")}
        for p in np.flatnonzero(keep):
            s = int(plan_scene[p])
            gidx = int(arrays["scenes/index"][s])
            if gidx not in scenes:
                scenes[gidx] = scene_from_arrays(arrays, s)
            out["scene_index"].append(gidx)
            out["split"].append(SPLITS[int(scene_split[s])])
            out["family"].append(families[s])
            for name in ("start", "goal", "blocked", "num_keypoints", "length"):
                out[name].append(arrays[f"plans/{name}"][p])
            for name, values in ragged_lists.items():
                out[name].append(np.asarray(values[p], float))
    for name in ("scene_index", "family", "start", "goal", "blocked", "num_keypoints", "length"):
        out[name] = np.asarray(out[name])
    out["scenes"] = scenes
    return out


class PlanDataset:
    """Training samples of one split and representation (a ``torch.utils.data.Dataset``).

    Args:
        data_dir: a dataset made by ``nicol-drake generate-data``.
        split: ``train``, ``val`` or ``test``.
        representation: ``keypoints`` or ``fixed-step``.
        refined: keep only hard plans (at least ``refined_min_keypoints`` keypoints; the paper's
            refined subset: more than four).
        point_cloud: add each scene's point cloud (``num_points`` points).
        embed: with ``point_cloud``, a function mapping a cloud (N, 3) to its embedding (E,) (a
            frozen encoder): items then carry ``scene_embedding`` (computed once per scene)
            instead of the cloud.
    """

    def __init__(self, data_dir, split: str = "train", *, representation: str = "keypoints",
                 refined: bool = False, refined_min_keypoints: int = rep.HARD_MIN_KEYPOINTS,
                 point_cloud: bool = False, num_points: int = 4096, horizon: int = rep.HORIZON,
                 embed=None):
        if representation not in REPRESENTATIONS:
            raise InputError(f"representation: expected one of {list(REPRESENTATIONS)}, got {representation!r}")
        self.manifest = load_manifest(data_dir)
        self.seed = int(self.manifest["seed"])
        self.representation, self.refined = representation, refined
        self.point_cloud, self.num_points, self.horizon = point_cloud, num_points, horizon
        plans = load_plans(data_dir, split)
        self.scenes = plans["scenes"]
        keep = np.ones(len(plans["start"]), bool)
        if refined:
            keep = plans["num_keypoints"] >= refined_min_keypoints
        self.num_plans = int(keep.sum())
        starts, goals, targets, scene_ids = [], [], [], []
        for p in np.flatnonzero(keep):
            s, g, t = rep.training_samples(plans[REPRESENTATIONS[representation]][p], horizon)
            starts.append(s)
            goals.append(g)
            targets.append(t)
            scene_ids.append(np.full(len(s), plans["scene_index"][p]))
        if not starts:
            raise InputError(f"{data_dir}: split {split!r} has no plans"
                             + (f" with >= {refined_min_keypoints} keypoints (refined)" if refined else ""))
        self.start = np.concatenate(starts).astype(np.float32)
        self.goal = np.concatenate(goals).astype(np.float32)
        self.target = np.concatenate(targets).astype(np.float32)
        self.scene_index = np.concatenate(scene_ids).astype(np.int64)
        self._clouds: dict[int, np.ndarray] = {}
        self._embed = embed
        self._embeddings: dict[int, np.ndarray] = {}
        if embed is not None and point_cloud:
            for k in np.unique(self.scene_index):
                self._embeddings[int(k)] = np.asarray(embed(self.cloud(int(k))), np.float32)
            self._clouds.clear()

    def __len__(self) -> int:
        return len(self.start)

    def cloud(self, scene_index: int) -> np.ndarray:
        if scene_index not in self._clouds:
            rng = np.random.default_rng(np.random.SeedSequence([self.seed, int(scene_index), 11]))
            self._clouds[scene_index] = self.scenes[scene_index].point_cloud(self.num_points, rng)
        return self._clouds[scene_index]

    def __getitem__(self, i: int) -> dict:
        import torch

        item = {"start": torch.from_numpy(self.start[i]), "goal": torch.from_numpy(self.goal[i]),
                "target": torch.from_numpy(self.target[i]),
                "scene_index": torch.tensor(self.scene_index[i])}
        if self.point_cloud and self._embeddings:
            item["scene_embedding"] = torch.from_numpy(self._embeddings[int(self.scene_index[i])])
        elif self.point_cloud:
            item["point_cloud"] = torch.from_numpy(self.cloud(int(self.scene_index[i])))
        return item

    @property
    def manifest_hash(self) -> str:
        import hashlib
        import json

        return hashlib.sha256(json.dumps(self.manifest, sort_keys=True).encode()).hexdigest()

    def statistics(self) -> dict:
        """Per-joint min and max over starts, goals and targets (for a dataset normaliser)."""
        allq = np.concatenate([self.start, self.goal, self.target.reshape(-1, 8)])
        return {"min": allq.min(0).tolist(), "max": allq.max(0).tolist(), "samples": len(self),
                "plans": self.num_plans}
