"""Planning: the one planner contract (:class:`Planner`, :class:`PlanResult`), the registry that
builds every planner from a :class:`PlannerSpec` (:func:`make_planner`), the numeric (OMPL)
planners, the diffusion planner and the hybrid with a numeric backup.

Importing this package is light: OMPL and torch load when a planner that needs them is built.
"""

from .registry import DEFAULT_CHECKPOINT, PlannerSpec, make_planner, planner_names, register_planner
from .result import STATUSES, TIME_KEYS, Planner, PlanResult

__all__ = ["Planner", "PlanResult", "PlannerSpec", "make_planner", "planner_names", "register_planner",
           "STATUSES", "TIME_KEYS", "DEFAULT_CHECKPOINT"]
