"""Checkpoints as data: ``config.json`` + ``model.safetensors``, never pickles.

A checkpoint directory holds::

    config.json         {"format": "nicol_drake.keypoint_diffusion", "format_version": 1,
                         "model": ModelConfig.to_dict(), "schedule": {...}, "normalizer": {"kind", "dim"},
                         "weights": "ema" | "model", "extra": {...: dataset hash, command, ...},
                         "files": {name: sha256 of every other file},
                         "reference_sample": {fixed seed and query, the plans the model made},
                         "config_sha256": sha256 of all of the above but the seal}
    model.safetensors   the model's state dict: U-Net, encoder, normaliser lower/upper

A checkpoint proves it is intact on load: ``config.json`` must match its own SHA-256 (a setting
changed by hand), every file must match its SHA-256 (bit flips, a replaced file), and the model
must reproduce its reference sample (DDIM-2 from a fixed seed and
a fixed query, within :data:`REFERENCE_TOLERANCE` rad), so a config that does not describe the
weights -- a shifted normaliser, another prediction type or horizon, a changed schedule -- is
refused with a :class:`FormatError` before it plans anything. ``tools/seal_checkpoint.py`` adds
the hashes and the sample to a checkpoint written before they existed.

Files are written to a temporary name and moved into place with ``os.replace``; a new directory
is assembled beside the target and renamed, so a reader never sees half a checkpoint.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

import torch

from ..errors import ConfigError, FormatError, InputError
from ..io import atomic_path, atomic_write_text, loads_json, read_text
from ..resources import models_dir
from .config import ModelConfig
from .model import KeypointDiffusionModel
from .normalizer import NORMALIZER_KINDS, JointNormalizer

#: Largest difference (rad) between a reloaded model's reference sample and the stored one.
REFERENCE_TOLERANCE = 1e-3
FORMAT_NAME = "nicol_drake.keypoint_diffusion"
FORMAT_VERSION = 1
CONFIG_FILE = "config.json"
WEIGHTS_FILE = "model.safetensors"


# -- low-level file I/O (shared with train_checkpoint.py and pretrain.py) ------------------------------------------------------
def tensors_for_saving(state: dict) -> dict[str, torch.Tensor]:
    """CPU, contiguous, unshared copies of the tensors of a state dict (what safetensors needs)."""
    return {name: tensor.detach().to("cpu").clone().contiguous() for name, tensor in state.items()}


def write_tensors(path: Path, tensors: dict[str, torch.Tensor]) -> None:
    """Write ``tensors`` to ``path`` (safetensors) through a temporary file and ``os.replace``."""
    from safetensors.torch import save_file


    with atomic_path(path) as tmp:
        save_file(tensors_for_saving(tensors), str(tmp), metadata={"format": "pt"})


def write_json(path: Path, data: dict) -> None:
    """Write ``data`` to ``path`` as indented JSON, atomically."""

    atomic_write_text(path, json.dumps(data, indent=2, sort_keys=True, allow_nan=False) + "\n")


def read_tensors(path: Path) -> dict[str, torch.Tensor]:
    """Tensors of a safetensors file; missing or corrupt files raise :class:`FormatError`."""
    from safetensors.torch import load_file

    path = Path(path)
    if not path.is_file():
        raise FormatError(f"{path}: file missing")
    try:
        return load_file(str(path), device="cpu")
    except Exception as exc:  # safetensors raises its own error types for corrupt headers/data
        raise FormatError(f"{path}: not a valid safetensors file ({exc})") from exc


def read_json(path: Path) -> dict:
    """A JSON object from ``path``; missing files or bad JSON raise :class:`FormatError`."""
    path = Path(path)
    if not path.is_file():
        raise FormatError(f"{path}: file missing")
    data = loads_json(read_text(path, "checkpoint file"), f"{path}")
    if not isinstance(data, dict):
        raise FormatError(f"{path}: expected a JSON object, got {type(data).__name__}")
    return data


def write_directory(directory: Path, writer) -> Path:
    """Build a directory with ``writer(tmp_dir)`` and move it into place at ``directory``.

    A new directory is renamed in one step. An existing one has its files replaced one by one
    (each atomically), ``config.json`` last, so its presence marks a complete checkpoint.
    """
    directory = Path(directory)
    directory.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{directory.name}.", dir=directory.parent))
    mask = os.umask(0)
    os.umask(mask)
    os.chmod(tmp, 0o777 & ~mask)  # mkdtemp makes it owner-only; the umask decides
    try:
        writer(tmp)
        if not directory.exists():
            os.replace(tmp, directory)
            return directory
        names = sorted(p.name for p in tmp.iterdir())
        names.sort(key=lambda name: name == CONFIG_FILE)
        for name in names:
            os.replace(tmp / name, directory / name)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return directory


def file_sha256(path: Path) -> str:
    import hashlib

    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


#: The parts of ``config.json`` that are the seal itself; the seal's ``config_sha256`` covers all
#: the rest (the model, schedule, normaliser and sampling settings, and ``extra``).
SEAL_KEYS = ("files", "reference_sample", "config_sha256")


def config_sha256(config: dict) -> str:
    """SHA-256 of ``config`` without :data:`SEAL_KEYS`, as canonical JSON (sorted keys)."""
    import hashlib

    body = {k: v for k, v in config.items() if k not in SEAL_KEYS}
    return hashlib.sha256(json.dumps(body, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def seal(directory: Path, config: dict, model: KeypointDiffusionModel | None = None) -> dict:
    """``config`` with the SHA-256 of every file in ``directory`` (but ``config.json``), of its
    own content (``config_sha256``) and, with ``model``, its reference sample."""
    config = dict(config)
    config["files"] = {p.name: file_sha256(p) for p in sorted(Path(directory).iterdir())
                       if p.is_file() and p.name != CONFIG_FILE}
    if model is not None:
        config["reference_sample"] = reference_sample(model)
    config["config_sha256"] = config_sha256(config)
    return config


def verify_config(directory: Path, data: dict) -> None:
    """The config's content matches its ``config_sha256``; raise FormatError if not (a setting
    the reference sample does not exercise, such as the sampling steps or the line features'
    cap, changed by hand)."""
    where = Path(directory) / CONFIG_FILE
    stored = data.get("config_sha256")
    if not isinstance(stored, str):
        raise FormatError(f"{where}: no seal of its own content ('config_sha256'); seal it with "
                          f"tools/seal_checkpoint.py")
    if config_sha256(data) != stored:
        raise FormatError(f"{where}: its content differs from its seal ('config_sha256'): a setting was changed "
                          f"after the checkpoint was sealed; restore it, or reseal with tools/seal_checkpoint.py "
                          f"if the change is meant")


def verify_files(directory: Path, data: dict) -> None:
    """Every file named in ``data["files"]`` exists and has its SHA-256; raise FormatError if not."""
    files = data.get("files")
    where = Path(directory) / CONFIG_FILE
    if not isinstance(files, dict) or not files:
        raise FormatError(f"{where}: no file hashes ('files'); seal it with tools/seal_checkpoint.py")
    for name, digest in files.items():
        path = Path(directory) / str(name)
        if not path.is_file():
            raise FormatError(f"{path}: file missing")
        if file_sha256(path) != digest:
            raise FormatError(f"{path}: SHA-256 differs from the one in {where} (the file changed or is corrupt)")


def _reference_query(model: KeypointDiffusionModel):
    """A fixed query inside the normaliser's range and, for point-cloud models, a fixed cloud."""
    import numpy as np

    lower = model.normalizer.lower.detach().cpu().double()
    upper = model.normalizer.upper.detach().cpu().double()
    frac = torch.tensor([[0.3, 0.5, 0.6, 0.5, 0.5, 0.4, 0.5, 0.5], [0.7, 0.4, 0.35, 0.6, 0.45, 0.55, 0.5, 0.6]],
                        dtype=torch.float64)[:, : lower.numel()]
    start = lower + frac[0] * (upper - lower)
    goal = lower + frac[1] * (upper - lower)
    cloud = None
    if model.config.use_point_cloud:
        rng = np.random.default_rng(0)
        pts = rng.uniform([0.3, -0.6, 0.8], [0.8, 0.2, 1.1], size=(model.config.num_points, 3))
        cloud = torch.from_numpy(pts).float()[None]
    return torch.stack([start, goal]).float(), torch.stack([goal, start]).float(), cloud


def _reference_lines(model: KeypointDiffusionModel):
    """Fixed line features (2, line_feature_dim) for models conditioned on them, else None."""
    import numpy as np

    if not model.config.line_points:
        return None
    rng = np.random.default_rng(1)
    return torch.from_numpy(rng.uniform(-0.5, 1.0, size=(2, model.config.line_feature_dim))).float()


def reference_sample(model: KeypointDiffusionModel) -> dict:
    """DDIM-2 plans (2, horizon, D) for a fixed query from seed 0: the model's fingerprint."""
    import copy

    model = copy.deepcopy(model).to("cpu").eval()  # the caller's model keeps its device and mode
    starts, goals, cloud = _reference_query(model)
    generator = torch.Generator().manual_seed(0)
    with torch.no_grad():
        out = model.sample(starts, goals, cloud, sampler="ddim", steps=2, generator=generator,
                           line_features=_reference_lines(model))
    return {"seed": 0, "sampler": "ddim", "steps": 2, "plans": [[[round(float(v), 6) for v in row] for row in plan]
                                                                for plan in out.tolist()]}


def verify_reference_sample(model: KeypointDiffusionModel, data: dict, where) -> None:
    """Recompute the reference sample and compare; raise FormatError when it differs."""
    ref = data.get("reference_sample")
    if not isinstance(ref, dict) or "plans" not in ref:
        raise FormatError(f"{where}: no reference sample; seal it with tools/seal_checkpoint.py")
    try:
        stored = torch.tensor(ref["plans"], dtype=torch.float64)
    except (TypeError, ValueError) as exc:
        raise FormatError(f"{where}: reference sample is not a numeric array ({exc})") from exc
    now = torch.tensor(reference_sample(model)["plans"], dtype=torch.float64)
    if stored.shape != now.shape:
        raise FormatError(f"{where}: reference sample has shape {tuple(stored.shape)}, the config makes "
                          f"{tuple(now.shape)} (horizon or joint count do not match the weights)")
    diff = float((stored - now).abs().max())
    if not diff <= REFERENCE_TOLERANCE:
        raise FormatError(f"{where}: the model's reference sample differs by {diff:.4g} rad from the stored one "
                          f"(tolerance {REFERENCE_TOLERANCE:g}): the config (normaliser, schedule, prediction "
                          f"type) does not describe these weights")


def _json_safe(value, where: str):
    """Check that ``value`` survives JSON (finite numbers, string keys); raise InputError if not."""
    try:
        json.dumps(value, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{where}: not JSON-serialisable ({exc})") from exc
    return value


# -- model checkpoints ------------------------------------------------------------------------------
def checkpoint_config(model: KeypointDiffusionModel, extra_config: dict | None = None, *,
                      weights: str = "model") -> dict:
    """The ``config.json`` content for ``model``."""
    return {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "model": model.config.to_dict(),
        "schedule": model.scheduler.to_dict(),
        "normalizer": model.normalizer.to_dict(),
        "weights": weights,
        "extra": _json_safe(dict(extra_config or {}), "extra_config"),
    }


def save_checkpoint(model: KeypointDiffusionModel, directory, extra_config: dict | None = None, *,
                    ema=None) -> Path:
    """Write ``config.json`` and ``model.safetensors`` for ``model`` to ``directory``; return it.

    With ``ema`` (an :class:`~nicol_drake.learning.ema.EMAModel` of ``model``) its averaged
    weights are saved as the model weights. ``extra_config`` (JSON-ready) is stored under
    ``"extra"``: for example the dataset manifest hash and the training command.
    """
    source = ema.averaged if ema is not None else model
    config = checkpoint_config(model, extra_config, weights="ema" if ema is not None else "model")
    state = source.state_dict()

    def writer(tmp: Path) -> None:
        write_tensors(tmp / WEIGHTS_FILE, state)
        write_json(tmp / CONFIG_FILE, seal(tmp, config, source))

    return write_directory(Path(directory), writer)


def resolve_checkpoint(path_or_name) -> Path:
    """A directory for ``path_or_name``: an existing path, else ``<models_dir>/checkpoints/<name>``."""
    if isinstance(path_or_name, Path):
        return path_or_name
    text = str(path_or_name)
    if not text:
        raise InputError("checkpoint: expected a path or a name, got ''")
    if os.sep in text or (os.altsep and os.altsep in text) or Path(text).exists():
        return Path(text)

    try:
        return models_dir() / "checkpoints" / text
    except FileNotFoundError as exc:
        raise FormatError(f"checkpoint {text!r}: {exc}") from exc


def read_checkpoint_config(directory) -> tuple[ModelConfig, dict]:
    """``(ModelConfig, config.json dict)`` of a checkpoint directory, validated."""
    directory = Path(directory)
    if not directory.is_dir():
        raise FormatError(f"{directory}: checkpoint directory missing")
    path = directory / CONFIG_FILE
    data = read_json(path)
    if data.get("format") != FORMAT_NAME:
        raise FormatError(f"{path}: format is {data.get('format')!r}, expected {FORMAT_NAME!r}")
    if data.get("format_version") != FORMAT_VERSION:
        raise FormatError(f"{path}: format_version {data.get('format_version')!r} unsupported "
                          f"(this version reads {FORMAT_VERSION})")
    for key in ("model", "normalizer"):
        if not isinstance(data.get(key), dict):
            raise FormatError(f"{path}: {key!r} missing or not an object")
    try:
        config = ModelConfig.from_dict(data["model"])
    except (ConfigError, TypeError) as exc:
        raise FormatError(f"{path}: invalid model config: {exc}") from exc
    kind = data["normalizer"].get("kind")
    if kind not in NORMALIZER_KINDS:
        raise FormatError(f"{path}: normalizer kind {kind!r} unknown (expected one of {NORMALIZER_KINDS})")
    return config, data


def load_state_strict(module: torch.nn.Module, tensors: dict[str, torch.Tensor], where: str) -> None:
    """Load ``tensors`` into ``module``; missing/unexpected keys or shape mismatches raise FormatError."""
    expected = module.state_dict()
    missing = sorted(set(expected) - set(tensors))
    unexpected = sorted(set(tensors) - set(expected))
    if missing or unexpected:
        parts = []
        if missing:
            parts.append(f"missing keys {missing[:5]}{' ...' if len(missing) > 5 else ''}")
        if unexpected:
            parts.append(f"unexpected keys {unexpected[:5]}{' ...' if len(unexpected) > 5 else ''}")
        raise FormatError(f"{where}: {'; '.join(parts)}")
    for name, tensor in tensors.items():
        if tuple(tensor.shape) != tuple(expected[name].shape):
            raise FormatError(f"{where}: {name} has shape {tuple(tensor.shape)}, the config implies "
                              f"{tuple(expected[name].shape)}")
        if tensor.is_floating_point() and not torch.isfinite(tensor).all():
            raise FormatError(f"{where}: {name} contains NaN or inf")
    module.load_state_dict({name: t.to(expected[name].dtype) for name, t in tensors.items()})


def _model_from_files(directory: Path, config: ModelConfig, data: dict) -> KeypointDiffusionModel:
    """The model of ``config`` with the weights of ``directory`` (keys, shapes, finiteness and
    the normaliser's bounds checked)."""
    model = KeypointDiffusionModel(config, normalizer=JointNormalizer.empty(config.action_dim, data["normalizer"]["kind"]))
    load_state_strict(model, read_tensors(directory / WEIGHTS_FILE), str(directory / WEIGHTS_FILE))
    if not (model.normalizer.upper > model.normalizer.lower).all():
        raise FormatError(f"{directory / WEIGHTS_FILE}: normalizer upper must exceed lower")
    return model


def seal_checkpoint(path_or_name) -> Path:
    """Add (or renew) the file hashes and the reference sample of a checkpoint written without
    them; the weights are read as they are (shapes and finiteness checked) and not changed."""
    directory = resolve_checkpoint(path_or_name)
    config, data = read_checkpoint_config(directory)
    write_json(directory / CONFIG_FILE, seal(directory, data, _model_from_files(directory, config, data)))
    return directory


def load_checkpoint(path_or_name, device="cpu") -> KeypointDiffusionModel:
    """The model saved in a checkpoint directory (or shipped checkpoint ``name``), in eval mode.

    Raises :class:`FormatError` for a missing directory or file, bad JSON, an unknown format,
    an invalid config, a file whose SHA-256 differs from the config's, a corrupt safetensors
    file, missing/unexpected keys or mismatched shapes, or a reference sample the model no longer
    reproduces.
    """
    directory = resolve_checkpoint(path_or_name)
    config, data = read_checkpoint_config(directory)
    verify_config(directory, data)
    verify_files(directory, data)
    model = _model_from_files(directory, config, data)
    verify_reference_sample(model, data, directory / CONFIG_FILE)
    return model.to(device).eval()
