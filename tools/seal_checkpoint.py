"""Add the SHA-256 of every file and a reference sample to checkpoints written before
``config.json`` carried them (see :mod:`nicol_drake.learning.checkpoint`); the weights are not
changed. Run: ``python tools/seal_checkpoint.py DIR_OR_NAME [...]``."""

from __future__ import annotations

import argparse

from nicol_drake.learning.checkpoint import load_checkpoint, seal_checkpoint


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("checkpoints", nargs="+", help="checkpoint directories or shipped names")
    args = ap.parse_args()
    for name in args.checkpoints:
        directory = seal_checkpoint(name)
        load_checkpoint(directory)  # the sealed checkpoint verifies
        print(f"sealed {directory}")


if __name__ == "__main__":
    main()
