"""NICOL in closed loop: plant, inverse-dynamics controller, planner system, goal sources.

The names re-exported here live in modules of one idea each:

- :mod:`.goals`: :class:`GoalSequenceSource`, the piecewise-constant goal input;
- :mod:`.control_plant`: :func:`make_control_plant`, the controller's fully actuated NICOL;
- :mod:`.diagram`: :func:`build_closed_loop` and :class:`ClosedLoop` (the wiring is drawn there);
- :mod:`.contacts`: :class:`ContactRecord`, :data:`CONTACT_KINDS` and the contact monitor;
- :mod:`.loop_report`: :class:`ClosedLoopReport`, what one run did;
- :mod:`.simulate`: :func:`simulate_closed_loop`, a built loop under Drake's ``Simulator``;
- :mod:`.runner`: :func:`run_closed_loop`, a scenario end to end (optional Meshcat HTML);
- :mod:`.plots`: :func:`plot_joint_trajectories`, planned vs executed joints as a PNG.
"""

from __future__ import annotations

from .contacts import CONTACT_KINDS, ContactRecord
from .control_plant import make_control_plant
from .diagram import ClosedLoop, build_closed_loop
from .goals import GoalSequenceSource
from .loop_report import ClosedLoopReport
from .plots import plot_joint_trajectories
from .runner import run_closed_loop
from .simulate import simulate_closed_loop

__all__ = ["GoalSequenceSource", "ClosedLoop", "ClosedLoopReport", "ContactRecord", "build_closed_loop",
           "simulate_closed_loop", "run_closed_loop", "plot_joint_trajectories", "make_control_plant",
           "CONTACT_KINDS"]
