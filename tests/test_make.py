"""The two first commands: `make test` and `make demo` exist and run what the README says."""

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.skipif(shutil.which("make") is None, reason="make is not installed")
@pytest.mark.parametrize("target, command", [("test", "-m pytest -q"), ("demo", "nicol-drake demo --seed 0 --out demo")])
def test_make_targets_run_the_readmes_commands(tmp_path, target, command):
    out = subprocess.run(["make", "-n", target, f"VENV={tmp_path / 'venv'}"], cwd=ROOT, capture_output=True,
                         text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert command in out.stdout
    assert "venv" in out.stdout and "torch==2.13.0" in out.stdout  # a fresh environment is made first
    assert f"make {target}" in (ROOT / "README.md").read_text()
