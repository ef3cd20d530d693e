"""Planning with the diffusion model: the batched sampling loop and the hybrid with a numeric
backup. Imports the numeric planners and the network; neither imports this package."""

from .result import STATUSES, PlanResult

__all__ = ["PlanResult", "STATUSES"]
