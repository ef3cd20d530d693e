"""The diffusion model's configuration: a dataclass that validates itself.

Plain Python (no torch import), so configs can be read, checked and written without loading the
network code. ``to_dict``/``from_dict`` give the JSON form stored in a checkpoint's ``config.json``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields

from ..collision.line_features import feature_dim
from ..errors import ConfigError
from ..validate import boolean, integer, number

BETA_SCHEDULES = ("squaredcos_cap_v2", "linear")
PREDICTION_TYPES = ("epsilon", "sample")
SCENE_ENCODERS = ("pointnet", "voxel")


def _positive_int(value, name: str) -> None:
    integer(name, value, low=1, numpy=False)


@dataclass
class ModelConfig:
    """Shapes and settings of :class:`~nicol_drake.learning.model.KeypointDiffusionModel`.

    The network denoises a plan of ``horizon`` joint configurations, ``(B, horizon, action_dim)``,
    conditioned on the normalised start and goal configurations and, optionally, a point-cloud
    embedding and the embedding of the query's line features:
    ``global_cond_dim = 2 * action_dim (+ point_cloud_embed_dim) (+ line_embed_dim)``.
    """

    # -- Plan shape -------------------------------------------------------------------------------
    #: Configurations per generated plan (the paper's 16 keypoints).
    horizon: int = 16
    #: Joints per configuration (NICOL's right arm: 8).
    action_dim: int = 8

    # -- Noise-prediction U-Net (Diffusion Policy's ConditionalUnet1D) ---------------------------
    #: Channels of each U-Net level; the plan is down-sampled ``len(down_dims) - 1`` times.
    down_dims: tuple[int, ...] = (64, 128, 256)
    #: Temporal kernel of the Conv1d blocks (odd, so that padding keeps the length).
    kernel_size: int = 5
    #: GroupNorm groups; must divide every entry of ``down_dims``.
    n_groups: int = 8
    #: Width of the sinusoidal diffusion-step embedding (even).
    step_embed_dim: int = 128

    # -- Point-cloud conditioning (PointNet encoder) ---------------------------------------------
    #: Condition on a PointNet embedding of the scene's point cloud (off in the paper's ablation).
    use_point_cloud: bool = False
    #: Width of the point-cloud embedding.
    point_cloud_embed_dim: int = 128
    #: Points per cloud the model expects, ``(B, num_points, 3)``.
    num_points: int = 4096
    #: Keep the (pre-trained) encoder's weights fixed while training the diffusion model.
    freeze_encoder: bool = True
    #: The encoder: ``"pointnet"`` (the paper's, pre-trained and usually frozen) or ``"voxel"``
    #: (:mod:`nicol_drake.learning.voxel`: an occupancy grid and a 3-D CNN trained end to end,
    #: so ``freeze_encoder`` must be false).
    scene_encoder: str = "pointnet"

    # -- The query's straight line (nicol_drake.collision.line_features) -------------------------------------
    #: Configurations on the straight line from start to goal whose per-body proximity to the
    #: scene (and its joint gradient) condition the model through a small MLP trained with it;
    #: 0 (the default): off.
    line_points: int = 0
    #: Distance (m) beyond which a body counts as clear (proximity 0).
    line_cap: float = 0.1
    #: Width of the line features' embedding (the MLP's output, appended to the global condition).
    line_embed_dim: int = 64

    # -- Diffusion process ------------------------------------------------------------------------
    #: Steps of the forward (noising) process; DDPM sampling runs all of them.
    num_train_timesteps: int = 100
    #: ``"squaredcos_cap_v2"`` (cosine alpha-bar, betas capped at 0.999) or ``"linear"``.
    beta_schedule: str = "squaredcos_cap_v2"
    #: What the network predicts: the noise (``"epsilon"``) or the clean plan (``"sample"``).
    prediction_type: str = "epsilon"
    #: Clip the predicted clean plan to the normalised range [-1, 1] at every sampling step.
    clip_sample: bool = True
    #: DDIM steps the planners sample this model with when they ask for none (``None``: 10). A
    #: one-step student of :mod:`nicol_drake.learning.distill` says 1.
    sampling_steps: int | None = None

    def __post_init__(self):
        _positive_int(self.horizon, "horizon")
        _positive_int(self.action_dim, "action_dim")
        if isinstance(self.down_dims, list):
            self.down_dims = tuple(self.down_dims)
        if not isinstance(self.down_dims, tuple) or not self.down_dims:
            raise ConfigError(f"down_dims: expected a non-empty tuple of ints, got {self.down_dims!r}")
        for dim in self.down_dims:
            _positive_int(dim, "down_dims")
        _positive_int(self.kernel_size, "kernel_size")
        if self.kernel_size % 2 == 0:
            raise ConfigError(f"kernel_size: expected an odd number, got {self.kernel_size}")
        _positive_int(self.n_groups, "n_groups")
        bad = [dim for dim in self.down_dims if dim % self.n_groups]
        if bad:
            raise ConfigError(f"n_groups: {self.n_groups} does not divide down_dims entries {bad}")
        factor = 2 ** (len(self.down_dims) - 1)
        if self.horizon % factor:
            raise ConfigError(f"horizon: {self.horizon} is not divisible by 2**(len(down_dims)-1) = "
                              f"{factor} (down_dims={self.down_dims})")
        _positive_int(self.step_embed_dim, "step_embed_dim")
        if self.step_embed_dim % 2:
            raise ConfigError(f"step_embed_dim: expected an even number, got {self.step_embed_dim}")
        for name in ("use_point_cloud", "freeze_encoder", "clip_sample"):
            boolean(name, getattr(self, name), numpy=False)
        if self.scene_encoder not in SCENE_ENCODERS:
            raise ConfigError(f"scene_encoder: expected one of {SCENE_ENCODERS}, got {self.scene_encoder!r}")
        if self.scene_encoder == "voxel" and self.freeze_encoder:
            raise ConfigError("freeze_encoder: the voxel scene encoder is trained end to end (nothing pre-trains "
                              "it); set freeze_encoder to false")
        expected = "0 (off) or an integer >= 2"
        line_points = integer("line_points", self.line_points, numpy=False, what=expected)
        if not (line_points == 0 or line_points >= 2):
            raise ConfigError(f"line_points: expected {expected}, got {self.line_points!r}")
        number("line_cap", self.line_cap, low=0, low_open=True, numpy=False, unit="(m)")
        _positive_int(self.line_embed_dim, "line_embed_dim")
        _positive_int(self.point_cloud_embed_dim, "point_cloud_embed_dim")
        _positive_int(self.num_points, "num_points")
        _positive_int(self.num_train_timesteps, "num_train_timesteps")
        if self.num_train_timesteps < 2:
            raise ConfigError(f"num_train_timesteps: expected at least 2, got {self.num_train_timesteps}")
        if self.beta_schedule not in BETA_SCHEDULES:
            raise ConfigError(f"beta_schedule: expected one of {BETA_SCHEDULES}, got {self.beta_schedule!r}")
        if self.prediction_type not in PREDICTION_TYPES:
            raise ConfigError(f"prediction_type: expected one of {PREDICTION_TYPES}, "
                              f"got {self.prediction_type!r}")
        if self.sampling_steps is not None:
            _positive_int(self.sampling_steps, "sampling_steps")
            if self.sampling_steps > self.num_train_timesteps:
                raise ConfigError(f"sampling_steps: {self.sampling_steps} exceeds num_train_timesteps "
                                  f"({self.num_train_timesteps})")

    @property
    def global_cond_dim(self) -> int:
        """Width of the U-Net's global condition: start + goal (+ point-cloud embedding) (+ the
        line features' embedding)."""
        return (2 * self.action_dim + (self.point_cloud_embed_dim if self.use_point_cloud else 0)
                + (self.line_embed_dim if self.line_points else 0))

    @property
    def line_feature_dim(self) -> int:
        """Width of one query's line features (0 when ``line_points`` is 0)."""

        return feature_dim(self.line_points) if self.line_points else 0

    def to_dict(self) -> dict:
        """JSON-ready dict (tuples become lists)."""
        d = asdict(self)
        d["down_dims"] = list(self.down_dims)
        if d["scene_encoder"] == "pointnet":
            del d["scene_encoder"]  # the default: configs (and checkpoints) stay as before it existed
        if not d["line_points"]:
            for key in ("line_points", "line_cap", "line_embed_dim"):
                del d[key]  # off: configs (and checkpoints) stay as before the line features existed
        return d

    @classmethod
    def from_dict(cls, d) -> "ModelConfig":
        """Build from a dict; unknown keys raise :class:`ConfigError`, missing keys take defaults."""
        if not isinstance(d, dict):
            raise ConfigError(f"model config: expected a mapping, got {type(d).__name__}")
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(d) - known)
        if unknown:
            raise ConfigError(f"model config: unknown keys {unknown}")
        return cls(**d)
