"""The optimisation settings of training: :class:`TrainConfig`, a dataclass that validates its
fields and rejects unknown keys (no torch: the CLI and configs load it without the networks)."""

from __future__ import annotations

import re
from dataclasses import asdict, dataclass, fields

from ..errors import ConfigError
from ..validate import integer, number, seed


@dataclass
class TrainConfig:
    """Optimisation settings of :func:`~nicol_drake.learning.train.train`; unknown keys are errors."""

    # -- optimiser and schedule ---------------------------------------------------------------------
    #: Peak learning rate of AdamW.
    lr: float = 1e-4
    #: AdamW weight decay.
    weight_decay: float = 1e-6
    #: AdamW betas (Diffusion Policy's values).
    betas: tuple[float, float] = (0.95, 0.999)
    #: Samples per optimisation step, over all processes.
    batch_size: int = 256
    #: Total optimisation steps.
    steps: int = 20000
    #: Linear warm-up steps before the cosine decay.
    warmup_steps: int = 500

    # -- EMA ----------------------------------------------------------------------------------------
    #: Upper bound of the EMA decay.
    ema_max_decay: float = 0.9999
    #: Exponent of the EMA warm-up ``1 - (1 + k) ** -power``.
    ema_power: float = 0.75

    # -- bookkeeping --------------------------------------------------------------------------------
    #: Write a training checkpoint every this many steps (and at the last step).
    checkpoint_every: int = 1000
    #: Training checkpoints kept (the newest ones).
    keep_checkpoints: int = 2
    #: Validation loss (of the EMA weights) every this many steps; 0 = only at the end.
    eval_every: int = 500
    #: Rows of ``log.csv`` every this many steps (train loss averaged over them).
    log_every: int = 10
    #: Seeds the initial weights, the data order and the diffusion noise.
    seed: int = 0
    #: DataLoader worker processes.
    num_workers: int = 0
    #: ``"auto"`` (CUDA when present, else CPU), ``"cpu"``, ``"cuda"`` or ``"cuda:N"``.
    device: str = "auto"
    #: torch's intra-op threads for the run (``None``: torch's default, one per core). Two runs
    #: side by side on a 2-core CPU with the default trained ~8x slower than with 1 each.
    threads: int | None = None

    # -- the collision term (nicol_drake.learning.collision_loss) -----------------------------------
    #: Weight of the predicted clean plan's penetration into its scene (m^2, weighted by
    #: ``abar_t``) added to the denoising loss; 0 (default): the denoising loss alone.
    collision_weight: float = 0.0
    #: Clearance (m) the term asks for beyond contact.
    collision_margin: float = 0.02
    #: Samples of each batch the term is computed on (the first ones of the shuffled batch).
    collision_samples: int = 32

    def __post_init__(self):
        for name in ("lr", "ema_max_decay", "ema_power"):
            number(name, getattr(self, name), low=0, low_open=True, numpy=False)
        number("weight_decay", self.weight_decay, low=0, finite=False, numpy=False)
        if not self.ema_max_decay < 1:
            raise ConfigError(f"ema_max_decay: expected a value below 1, got {self.ema_max_decay!r}")
        if isinstance(self.betas, list):
            self.betas = tuple(self.betas)
        if (not isinstance(self.betas, tuple) or len(self.betas) != 2
                or not all(isinstance(b, (int, float)) and 0 <= b < 1 for b in self.betas)):
            raise ConfigError(f"betas: expected two numbers in [0, 1), got {self.betas!r}")
        for name in ("collision_weight", "collision_margin"):
            number(name, getattr(self, name), low=0, numpy=False)
        for name in ("batch_size", "steps", "checkpoint_every", "keep_checkpoints", "log_every", "collision_samples"):
            integer(name, getattr(self, name), low=1, numpy=False)
        for name in ("warmup_steps", "eval_every", "num_workers"):
            integer(name, getattr(self, name), low=0, numpy=False)
        seed("seed", self.seed)
        integer("threads", self.threads, low=1, none_ok=True, numpy=False)
        if not isinstance(self.device, str) or not re.fullmatch(r"auto|cpu|cuda(:\d+)?", self.device):
            raise ConfigError(f"device: expected 'auto', 'cpu', 'cuda' or 'cuda:N', got {self.device!r}")

    def to_dict(self) -> dict:
        d = asdict(self)
        d["betas"] = list(self.betas)
        return d

    @classmethod
    def from_dict(cls, d) -> "TrainConfig":
        """Build from a dict; unknown keys raise :class:`ConfigError`, missing keys take defaults."""
        if not isinstance(d, dict):
            raise ConfigError(f"train config: expected a mapping, got {type(d).__name__}")
        unknown = sorted(set(d) - {f.name for f in fields(cls)})
        if unknown:
            raise ConfigError(f"train config: unknown keys {unknown}")
        return cls(**d)
