"""Drake systems around the planners, one idea a module:

- :mod:`.planner_system`: :class:`PlannerSystem`, the planner as a ``LeafSystem``;
- :mod:`.goals`: :class:`GoalSequenceSource`, the piecewise-constant goal input;
- :mod:`.control_plant`: :func:`make_control_plant`, the controller's fully actuated NICOL;
- :mod:`.diagram`: :func:`build_closed_loop` and :class:`ClosedLoop` (the wiring is drawn there);
- :mod:`.contacts`: :class:`ContactRecord`, :data:`CONTACT_KINDS` and the contact monitor;
- :mod:`.loop_report`: :class:`ClosedLoopReport`, what one run did;
- :mod:`.simulate`: :func:`simulate_closed_loop`, a built loop under Drake's ``Simulator``;
- :mod:`.runner`: :func:`run_closed_loop`, a scenario end to end (optional Meshcat HTML);
- :mod:`.plots`: :func:`plot_joint_trajectories`, planned vs executed joints as a PNG;
- :mod:`.scenario`: the YAML scenarios (``systems/*.yaml``), typed;
- :mod:`.demo`: the end-to-end demo.
"""

from ..planning.result import Planner
from .contacts import CONTACT_KINDS, ContactRecord
from .control_plant import make_control_plant
from .diagram import ClosedLoop, build_closed_loop
from .goals import GoalSequenceSource
from .loop_report import ClosedLoopReport
from .planner_system import ExecutionPlan, PlannerState, PlannerSystem
from .plots import plot_joint_trajectories
from .runner import run_closed_loop
from .scenario import Scenario, load_scenario, scenario_from_yaml
from .simulate import simulate_closed_loop

__all__ = ["PlannerSystem", "ExecutionPlan", "PlannerState", "Planner", "GoalSequenceSource", "ClosedLoop",
           "ClosedLoopReport", "ContactRecord", "CONTACT_KINDS", "build_closed_loop", "simulate_closed_loop",
           "run_closed_loop", "plot_joint_trajectories", "make_control_plant", "Scenario", "load_scenario",
           "scenario_from_yaml"]
