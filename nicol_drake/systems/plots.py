"""Plots of a closed-loop run: :func:`plot_joint_trajectories` draws planned vs executed joint
positions into a PNG (matplotlib loads only when it is called)."""

from __future__ import annotations

from pathlib import Path

from ..io import atomic_path
from ..robot import ARM_JOINT_NAMES
from .loop_report import ClosedLoopReport


def plot_joint_trajectories(report: ClosedLoopReport, out) -> Path:
    """Write a PNG of the planned (desired) and executed joint positions, one panel per joint,
    with the planning times marked."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 9), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(4, 2, sharex=True).reshape(-1)
    for j, ax in enumerate(axes):
        ax.plot(report.times, report.q_desired[:, j], "--", color="tab:blue", label="planned")
        ax.plot(report.times, report.q[:, j], "-", color="tab:orange", alpha=0.8, label="executed")
        ax.axhline(report.final_goal[j], color="tab:green", lw=0.8, ls=":", label="goal")
        for t in report.plan_times:
            ax.axvline(t, color="grey", lw=0.6, ls=":")
        ax.set_ylabel(f"{ARM_JOINT_NAMES[j]} (rad)")
    for ax in axes[-2:]:
        ax.set_xlabel("time (s)")
    axes[0].legend(loc="best", fontsize="small")
    fig.suptitle(f"final error {report.final_error:.4f} rad, max tracking error {report.max_tracking_error:.4f} rad, "
                 f"{report.num_replans} re-plans")

    out = Path(out)
    with atomic_path(out, ".png") as tmp:
        fig.savefig(tmp, dpi=100)
    return out
