"""A torch ``Dataset`` of training samples over a generated dataset's shards.

Each item is a dict of float32 tensors: ``start`` (8,), ``goal`` (8,), ``target`` (16, 8) (the
next 16 points of the plan's representation, padded with the goal), ``scene_index`` (int64) and,
with ``point_cloud=True``, ``point_cloud`` (N, 3): points on the scene's cuboid faces, drawn once
per scene from a seed derived from the dataset seed and the scene index.
"""

from __future__ import annotations

import os

import numpy as np

from ..collision.line_features import feature_dim, line_features
from ..collision.spheres import SphereTier
from ..errors import InputError
from ..scene import Cuboid, Scene
from ..scene.families import shard_families
from . import representations as rep
from .config import SPLITS
from .reader import iter_shards, load_manifest
from .storage import unragged

REPRESENTATIONS = {"keypoints": "keypoints", "fixed-step": "fixed_step"}


def scene_from_arrays(arrays: dict, i: int) -> Scene:
    n = int(arrays["scenes/num_cuboids"][i])
    return Scene(tuple(Cuboid(f"box{k}", tuple(arrays["scenes/size"][i, k]), tuple(arrays["scenes/translation"][i, k]),
                              tuple(arrays["scenes/rpy"][i, k])) for k in range(n)))


def load_plans(data_dir, split: str | None = None, *, verify: bool = True, partial: bool = False,
               manifest: dict | None = None) -> dict:
    """All plans of a split (or all splits) as numpy arrays and lists, scenes as :class:`Scene`
    (``family``: each plan's scene family, see :mod:`nicol_drake.scene.families`). ``partial`` and
    ``manifest``: as in :func:`~nicol_drake.data.reader.iter_shards`."""
    if split is not None and split not in SPLITS:
        raise InputError(f"split: expected one of {list(SPLITS)}, got {split!r}")

    out = {"scene_index": [], "split": [], "family": [], "start": [], "goal": [], "blocked": [], "num_keypoints": [],
           "length": [], "path": [], "keypoints": [], "fixed_step": [], "dense": []}
    scenes: dict[int, Scene] = {}
    for arrays, _ in iter_shards(data_dir, verify=verify, partial=partial, manifest=manifest):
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
        data_dir: a dataset made by ``nicol-drake generate-data``, or a sequence of them (their
            samples together; scene indices are renumbered, the first dataset's first).
        split: ``train``, ``val`` or ``test``.
        representation: ``keypoints`` or ``fixed-step``.
        refined: keep only hard plans (at least ``refined_min_keypoints`` keypoints; the paper's
            refined subset: more than four).
        point_cloud: add each scene's point cloud (``num_points`` points).
        embed: with ``point_cloud``, a function mapping a cloud (N, 3) to its embedding (E,) (a
            frozen encoder): items then carry ``scene_embedding`` (computed once per scene)
            instead of the cloud.
        partial: read the shards written so far of a dataset that is not complete (its manifest
            as read then is what :attr:`manifest_hash` covers).
        line_points, line_cap: with ``line_points`` > 0 items carry ``line_features``, those of
            the sample's start and goal in its scene (:func:`nicol_drake.collision.line_features.line_features`;
            computed for every sample here, about 1 ms each).
    """

    def __init__(self, data_dir, split: str = "train", *, representation: str = "keypoints",
                 refined: bool = False, refined_min_keypoints: int = rep.HARD_MIN_KEYPOINTS,
                 point_cloud: bool = False, num_points: int = 4096, horizon: int = rep.HORIZON,
                 embed=None, partial: bool = False, line_points: int = 0, line_cap: float = 0.1):
        if representation not in REPRESENTATIONS:
            raise InputError(f"representation: expected one of {list(REPRESENTATIONS)}, got {representation!r}")
        try:
            dirs = [data_dir] if isinstance(data_dir, (str, os.PathLike)) else list(data_dir)
        except TypeError:
            dirs = None
        if dirs is None or not all(isinstance(d, (str, os.PathLike)) for d in dirs):
            raise InputError(f"data_dir: expected a dataset directory or a sequence of them, got {data_dir!r}")
        if not dirs:
            raise InputError("data_dir: expected a dataset directory or a non-empty sequence of them, got none")
        self.data_dirs = [str(d) for d in dirs]
        self.manifests = [load_manifest(d) for d in dirs]
        hashes = [_hash(m) for m in self.manifests]
        for k, h in enumerate(hashes):
            if h in hashes[:k]:
                raise InputError(f"data_dir: {self.data_dirs[k]} is the same dataset as "
                                 f"{self.data_dirs[hashes.index(h)]} (the same manifest)")
        self.seeds = [int(m["seed"]) for m in self.manifests]
        self.representation, self.refined = representation, refined
        self.point_cloud, self.num_points, self.horizon = point_cloud, num_points, horizon
        self.scenes: dict[int, Scene] = {}
        self._scene_origin: dict[int, tuple[int, int]] = {}  # global index -> (dataset, its own index)
        self.num_plans = 0
        self.shards = []  # per dataset: the shard indices read
        starts, goals, targets, scene_ids = [], [], [], []
        offset = 0
        for k, d in enumerate(dirs):
            plans = load_plans(d, split, partial=partial, manifest=self.manifests[k])
            self.shards.append([int(r["shard"]) for r in self.manifests[k]["shards"]])
            for local, scene in plans["scenes"].items():
                self.scenes[offset + local] = scene
                self._scene_origin[offset + local] = (k, local)
            keep = np.ones(len(plans["start"]), bool)
            if refined:
                keep = plans["num_keypoints"] >= refined_min_keypoints
            self.num_plans += int(keep.sum())
            for p in np.flatnonzero(keep):
                s, g, t = rep.training_samples(plans[REPRESENTATIONS[representation]][p], horizon)
                starts.append(s)
                goals.append(g)
                targets.append(t)
                scene_ids.append(np.full(len(s), offset + plans["scene_index"][p]))
            offset += 1 + max(plans["scenes"], default=-1)
        if not starts:
            where = ", ".join(self.data_dirs)
            raise InputError(f"{where}: split {split!r} has no plans"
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
        self.line_features = self.line_features_of(np.arange(len(self.start)), line_points, line_cap) \
            if line_points else None

    def line_features_of(self, indices, points: int, cap: float) -> np.ndarray:
        """(len(indices), F) line features of those samples (their start, goal and scene;
        :func:`nicol_drake.collision.line_features.line_features`), computed scene by scene."""

        indices = np.asarray(indices, np.int64)
        tier = SphereTier(threads=1)
        out = np.empty((len(indices), feature_dim(points)), np.float32)
        scene = self.scene_index[indices]
        order = np.argsort(scene, kind="stable")
        bounds = np.flatnonzero(np.diff(scene[order])) + 1
        for rows in np.split(order, bounds) if len(order) else []:
            tier.set_scene(self.scenes[int(scene[rows[0]])])
            out[rows] = line_features(tier, self.start[indices[rows]], self.goal[indices[rows]], points, cap)
        return out

    @property
    def manifest(self) -> dict:
        """The dataset's manifest (several datasets: ``{"datasets": [their manifests]}``)."""
        return self.manifests[0] if len(self.manifests) == 1 else {"datasets": self.manifests}

    @property
    def seed(self) -> int:
        """The (first) dataset's seed."""
        return self.seeds[0]

    @property
    def dataset_configs(self):
        """The dataset's generation config (several datasets: a list of them)."""
        configs = [m["config"] for m in self.manifests]
        return configs[0] if len(configs) == 1 else configs

    def __len__(self) -> int:
        return len(self.start)

    def cloud(self, scene_index: int) -> np.ndarray:
        if scene_index not in self._clouds:
            k, local = self._scene_origin[int(scene_index)]
            rng = np.random.default_rng(np.random.SeedSequence([self.seeds[k], local, 11]))
            self._clouds[scene_index] = self.scenes[scene_index].point_cloud(self.num_points, rng)
        return self._clouds[scene_index]

    def __getitem__(self, i: int) -> dict:
        import torch

        item = {"start": torch.from_numpy(self.start[i]), "goal": torch.from_numpy(self.goal[i]),
                "target": torch.from_numpy(self.target[i]),
                "scene_index": torch.tensor(self.scene_index[i])}
        if self.line_features is not None:
            item["line_features"] = torch.from_numpy(self.line_features[i])
        if self.point_cloud and self._embeddings:
            item["scene_embedding"] = torch.from_numpy(self._embeddings[int(self.scene_index[i])])
        elif self.point_cloud:
            item["point_cloud"] = torch.from_numpy(self.cloud(int(self.scene_index[i])))
        return item

    @property
    def manifest_hash(self) -> str:
        """SHA-256 of the manifest (several datasets: of ``{"datasets": [...]}``, in order)."""
        return _hash(self.manifest)

    def statistics(self) -> dict:
        """Per-joint min and max over starts, goals and targets (for a dataset normaliser)."""
        allq = np.concatenate([self.start, self.goal, self.target.reshape(-1, 8)])
        return {"min": allq.min(0).tolist(), "max": allq.max(0).tolist(), "samples": len(self),
                "plans": self.num_plans}


def _hash(manifest: dict) -> str:
    import hashlib
    import json

    return hashlib.sha256(json.dumps(manifest, sort_keys=True).encode()).hexdigest()
