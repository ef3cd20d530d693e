"""Forward kinematics of the project's model against the published kinematics: the largest position
(m) and rotation (Frobenius norm of the difference) error of ``r_tool0``, ``r_laser`` and ``r_palm``
over the configurations of ``tests/data/reference_fk.json`` (written from the published URDF by
``tools/reference_kinematics.py``; ``tests/test_robot.py`` asserts 1e-6). Prints a table.

    python experiments/fk_error.py [--reference tests/data/reference_fk.json]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
from common import md_header, md_row

ROOT = Path(__file__).resolve().parents[1]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reference", default=str(ROOT / "tests" / "data" / "reference_fk.json"))
    args = ap.parse_args(argv)
    from nicol_drake import robot

    ref = json.loads(Path(args.reference).read_text())
    model = robot.build_robot_diagram()
    frames = ("r_tool0", "r_laser", "r_palm")
    err = {f: [0.0, 0.0] for f in frames}
    for sample in ref["samples"]:
        for f in frames:
            X = model.forward_kinematics(sample["q"], f)
            err[f][0] = max(err[f][0], float(np.abs(X.translation() - np.asarray(sample[f]["p"])).max()))
            err[f][1] = max(err[f][1], float(np.linalg.norm(X.rotation().matrix() - np.asarray(sample[f]["R"]))))
    print(f"{len(ref['samples'])} configurations of {Path(args.reference).name} (from {ref.get('source', '?')})\n")
    print(md_header(["frame", "largest position error (m)", "largest rotation error"]))
    for f in frames:
        print(md_row([f, f"{err[f][0]:.1e}", f"{err[f][1]:.1e}"]))


if __name__ == "__main__":
    main()
