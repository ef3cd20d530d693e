"""``nicol-drake simulate``: a closed-loop scenario (plan, time, track) and its report."""

from __future__ import annotations

from .common import add_command


def add_parser(subparsers) -> None:
    p = add_command(subparsers, "simulate", help="run a closed-loop scenario (plan, time, track) and print a report")
    p.add_argument("--scenario", required=True, help="scenario YAML (or a name in systems/)")
    p.add_argument("--meshcat-html", help="write a Meshcat HTML animation of the run")
    p.add_argument("--plot", help="write a PNG of planned vs executed joint trajectories")
    p.add_argument("--duration", type=float, help="simulated seconds (default: the scenario's)")
    p.set_defaults(func=run)


def run(args) -> int:
    from ..systems import plot_joint_trajectories, run_closed_loop  # the systems layer loads Drake

    report = run_closed_loop(args.scenario, meshcat_html=args.meshcat_html, duration=args.duration)
    print(report.summary())
    if args.meshcat_html:
        print(f"wrote {args.meshcat_html}; open it in a browser")
    if args.plot:
        print(f"wrote {plot_joint_trajectories(report, args.plot)}")
    return 0 if report.goal_reached and not report.arm_contact else 1
