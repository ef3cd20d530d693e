import numpy as np
import pytest


@pytest.fixture(scope="session")
def checker():
    from nicol_drake.collision import CollisionChecker

    return CollisionChecker()


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


def run_cli(capsys, argv) -> tuple[int, str, str]:
    """``nicol-drake ARGV`` in this process: (exit code, stdout, stderr); never a traceback or an
    "unexpected error" (argparse's usage errors and --help exit through SystemExit)."""
    from nicol_drake.cli import main

    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    assert "Traceback" not in err and "unexpected error" not in err, err
    return code, out, err
