"""The training log: ``log.csv``, one row per logged step (step, epoch, lr, train_loss and
val_loss, blank between evaluations), cut back to the resumed step on resume, read back by
:func:`read_log` and drawn by :func:`plot_losses` (no torch; matplotlib loads only there)."""

from __future__ import annotations

import csv
from pathlib import Path

from ..io import atomic_path

LOG_FIELDS = ("step", "epoch", "lr", "train_loss", "val_loss")


def prepare_log(path: Path, start_step: int) -> None:
    """Start ``log.csv``, or keep its rows up to ``start_step`` when resuming."""
    rows = []
    if start_step > 0 and path.is_file():
        with path.open(newline="") as handle:
            rows = [row for row in csv.DictReader(handle) if row.get("step", "").isdigit()
                    and int(row["step"]) <= start_step]

    with atomic_path(path) as tmp, tmp.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=LOG_FIELDS)
        writer.writeheader()
        writer.writerows({k: row.get(k, "") for k in LOG_FIELDS} for row in rows)


def append_log(path: Path, row: dict) -> None:
    """Append one row (a dict keyed by :data:`LOG_FIELDS`) to ``log.csv``."""
    with path.open("a", newline="") as handle:
        csv.DictWriter(handle, fieldnames=LOG_FIELDS).writerow(row)


def read_log(path) -> list[dict]:
    """Rows of a ``log.csv`` as dicts of numbers (``val_loss`` None where blank)."""
    out = []
    with Path(path).open(newline="") as handle:
        for row in csv.DictReader(handle):
            out.append({"step": int(row["step"]), "epoch": int(row["epoch"]), "lr": float(row["lr"]),
                        "train_loss": float(row["train_loss"]) if row["train_loss"] else None,
                        "val_loss": float(row["val_loss"]) if row["val_loss"] else None})
    return out


def plot_losses(log_path, png_path) -> None:
    """Draw the train and validation loss of ``log_path`` into ``png_path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = read_log(log_path)
    fig, ax = plt.subplots(figsize=(7, 4))
    train = [(r["step"], r["train_loss"]) for r in rows if r["train_loss"] is not None]
    val = [(r["step"], r["val_loss"]) for r in rows if r["val_loss"] is not None]
    if train:
        ax.plot(*zip(*train), label="train")
    if val:
        ax.plot(*zip(*val), marker="o", label="validation (EMA)")
    ax.set_xlabel("step")
    ax.set_ylabel("denoising MSE")
    if train or val:
        ax.set_yscale("log")
        ax.legend()
    ax.grid(True, alpha=0.3)
    fig.tight_layout()

    with atomic_path(Path(png_path), ".png") as tmp:
        fig.savefig(tmp, format="png", dpi=100)
    plt.close(fig)
