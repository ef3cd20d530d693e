"""Drake systems around the planners: the planner ``LeafSystem``, the closed-loop diagram and
its YAML scenarios (``systems/*.yaml``)."""

from .closed_loop import (ClosedLoop, ClosedLoopReport, ContactRecord, GoalSequenceSource, build_closed_loop,
                          plot_joint_trajectories, run_closed_loop, simulate_closed_loop)
from ..planning.result import Planner
from .planner_system import DiffusionPlannerSystem, ExecutionPlan, PlannerState, PlannerSystem
from .scenario import Scenario, load_scenario, scenario_from_yaml

__all__ = ["DiffusionPlannerSystem", "PlannerSystem", "ExecutionPlan", "PlannerState", "Planner",
           "GoalSequenceSource", "ClosedLoop", "ClosedLoopReport", "ContactRecord", "build_closed_loop",
           "simulate_closed_loop", "run_closed_loop", "plot_joint_trajectories", "Scenario", "load_scenario",
           "scenario_from_yaml"]
