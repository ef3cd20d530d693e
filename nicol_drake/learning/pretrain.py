"""Pre-training the PointNet encoder as an autoencoder on the Chamfer distance (the paper's
point-cloud encoder), and loading the pre-trained encoder."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import torch

from ..errors import FormatError, InputError
from ..io import loads_json, read_text
from ..validate import integer
from .checkpoint import read_tensors, write_directory, write_json, write_tensors
from .pointnet import PointCloudAutoencoder, PointNetEncoder, chamfer_distance

ENCODER_FILE = "encoder.safetensors"
ENCODER_CONFIG = "encoder.json"


def pretrain_encoder(clouds: np.ndarray, out_dir, *, embed_dim: int = 128, decoded_points: int = 1024,
                     steps: int = 600, batch_size: int = 16, lr: float = 1e-3, seed: int = 0,
                     val_clouds: np.ndarray | None = None, command: str = "", log=print) -> dict:
    """Train an autoencoder on ``clouds`` (S, N, 3) and save its encoder to ``out_dir``.

    The decoder emits ``decoded_points`` points; the loss is the Chamfer distance to the input
    cloud. Returns a summary with the train/validation Chamfer distances before and after.
    """
    integer("steps", steps, low=1)
    integer("batch_size", batch_size, low=1)
    integer("embed_dim", embed_dim, low=1)
    integer("decoded_points", decoded_points, low=1)
    clouds = np.asarray(clouds, np.float32)
    if clouds.ndim != 3 or clouds.shape[-1] != 3 or not len(clouds) or not clouds.shape[1]:
        raise InputError(f"clouds: expected an array (S >= 1, N >= 1, 3) of point clouds, got shape {clouds.shape} "
                         "(no training scenes?)")
    torch.manual_seed(seed)
    clouds_t = torch.from_numpy(np.asarray(clouds, np.float32))
    center = clouds_t.reshape(-1, 3).mean(0)
    ae = PointCloudAutoencoder(embed_dim, decoded_points)
    opt = torch.optim.AdamW(ae.parameters(), lr=lr)
    gen = torch.Generator().manual_seed(seed)

    def val_loss(data):
        if data is None or not len(data):
            return None
        with torch.no_grad():
            x = torch.from_numpy(np.asarray(data[:64], np.float32))
            return float(chamfer_distance(ae(x), x))

    before = val_loss(val_clouds)
    t0 = time.perf_counter()
    history = []
    for step in range(steps):
        idx = torch.randint(0, len(clouds_t), (batch_size,), generator=gen)
        x = clouds_t[idx]
        loss = chamfer_distance(ae(x), x)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        history.append(loss.item())
        if log and (step % 100 == 0 or step == steps - 1):
            log(f"[pretrain-encoder] step {step + 1}/{steps} chamfer {np.mean(history[-20:]):.5f} "
                f"({time.perf_counter() - t0:.0f} s)")
    summary = {"steps": steps, "batch_size": batch_size, "embed_dim": embed_dim, "decoded_points": decoded_points,
               "num_points": int(clouds_t.shape[1]), "train_clouds": int(len(clouds_t)), "seed": seed,
               "train_chamfer_first20": float(np.mean(history[:20])), "train_chamfer_last20": float(np.mean(history[-20:])),
               "val_chamfer_untrained": before, "val_chamfer": val_loss(val_clouds), "command": command,
               "mean_point": center.tolist()}

    def writer(tmp: Path) -> None:
        write_tensors(tmp / ENCODER_FILE, {k: v.detach().contiguous() for k, v in ae.encoder.state_dict().items()})
        write_json(tmp / ENCODER_CONFIG, summary)

    write_directory(Path(out_dir), writer)
    return summary


def load_encoder(directory) -> PointNetEncoder:
    """The pre-trained encoder saved by :func:`pretrain_encoder` (safetensors, never pickle)."""
    directory = Path(directory)
    try:
        meta = loads_json(read_text(directory / ENCODER_CONFIG, "encoder config"), str(directory / ENCODER_CONFIG))
    except FormatError as exc:
        if (directory / ENCODER_CONFIG).exists():
            raise
        raise FormatError(f"{directory}: no {ENCODER_CONFIG} (not a pre-trained encoder)") from exc
    except FileNotFoundError as exc:
        raise FormatError(f"{directory}: no {ENCODER_CONFIG} (not a pre-trained encoder)") from exc
    except json.JSONDecodeError as exc:
        raise FormatError(f"{directory / ENCODER_CONFIG}: not valid JSON ({exc})") from exc
    encoder = PointNetEncoder(int(meta["embed_dim"]))
    tensors = read_tensors(directory / ENCODER_FILE)
    missing = set(encoder.state_dict()) - set(tensors)
    if missing:
        raise FormatError(f"{directory / ENCODER_FILE}: missing tensors {sorted(missing)[:3]}")
    encoder.load_state_dict(tensors)
    return encoder.eval()
