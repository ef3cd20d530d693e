"""``nicol-drake demo``: plan with the shipped checkpoint, run the closed loop, write a replay."""

from __future__ import annotations

from pathlib import Path

from ..planning import DEFAULT_CHECKPOINT
from .common import DEFAULT_PLANNER, add_command, check_out_directory, check_planner_options, seed_type


def add_parser(subparsers) -> None:
    p = add_command(subparsers, "demo", help="plan with the shipped checkpoint, run the closed loop, write a replay")
    p.add_argument("--seed", type=seed_type, default=0, help="seed of the scene and the query")
    p.add_argument("--out", default="demo", help="folder for demo.html, demo_camera.html, joints.png, summary.json")
    p.add_argument("--planner", default=DEFAULT_PLANNER, help="planner name")
    p.add_argument("--checkpoint", default=None, help=f"checkpoint name or directory (default: the planners' "
                                                      f"default, {DEFAULT_CHECKPOINT})")
    p.set_defaults(func=run)


def run(args) -> int:
    check_out_directory(args.out)  # before any work: the command writes a directory there
    check_planner_options(args.planner, args.checkpoint)  # before Drake loads
    from ..systems.demo import run_demo  # the systems layer loads Drake

    s = run_demo(args.seed, args.out, planner=args.planner, checkpoint=args.checkpoint)
    t = s["planning_times"]
    print(f"scene: {len(s['scene']['cuboids'])} cuboids (seed {s['seed']}); straight line start->goal "
          f"{'blocked' if s['straight_line_blocked'] else 'free'}")
    print(f"plan: {s['plan_status']} by {s['answered_by']} ({s['planner']}, checkpoint {s['checkpoint']}); "
          f"{s['keypoints']} keypoints, path length {s['path_length']:.3f} rad")
    if t:
        print(f"planning time: total {1e3 * t.get('total', 0):.1f} ms = inference {1e3 * t.get('inference', 0):.1f} ms"
              f" + collision {1e3 * t.get('collision', 0):.1f} ms + numeric {1e3 * t.get('numeric', 0):.1f} ms"
              f" + smoothing {1e3 * t.get('smoothing', 0):.1f} ms")
    print(s["text"])
    c = s["camera"]
    why = f" ({c['reason']})" if c["reason"] else ""
    print(f"from the head camera ({c['obstacles']}): plan {c['plan_status']}{why}, certified against what was "
          f"seen: {c['certified_against_what_was_seen']}, goal reached: {c['goal_reached']}, arm contact with the "
          f"true scene: {c['arm_contact_with_the_true_scene']} ({c['replay']})")
    print(f"wrote {s['files']['replay']} (Meshcat replay), {s['files']['render']} (rendered plan), "
          f"{s['files']['plot']} (planned vs executed), {Path(args.out) / 'summary.json'}")
    return 0 if s["closed_loop"]["goal_reached"] and not s["closed_loop"]["arm_contact"] else 1
