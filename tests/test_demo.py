import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch")


@pytest.fixture(scope="module")
def tiny_checkpoint(tmp_path_factory):
    from nicol_drake.learning.checkpoint import save_checkpoint
    from nicol_drake.learning.config import ModelConfig
    from nicol_drake.learning.model import KeypointDiffusionModel

    torch.manual_seed(0)
    path = tmp_path_factory.mktemp("ckpt") / "tiny"
    save_checkpoint(KeypointDiffusionModel(ModelConfig(down_dims=(16, 32), step_embed_dim=16)), path, {})
    return path


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory, tiny_checkpoint):
    """One run of ``nicol-drake demo`` shared by the tests below: (exit code, output folder)."""
    from nicol_drake.cli import main

    out = tmp_path_factory.mktemp("demo") / "demo"
    code = main(["demo", "--seed", "1", "--out", str(out), "--checkpoint", str(tiny_checkpoint)])
    return code, out


def _image(path):
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB"), dtype=float)


def _share_of_cuboid_blue(image) -> float:
    """Share of pixels in the blue of the scene's cuboids (any shade of it)."""
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    return float(np.mean((b > r + 60) & (b > g + 30)))


def test_demo_end_to_end(demo_run):
    code, out = demo_run
    summary = json.loads((out / "summary.json").read_text())
    assert code == 0
    assert summary["plan_status"] == "success" and summary["closed_loop"]["goal_reached"]
    assert not summary["closed_loop"]["arm_contact"]
    assert (out / "demo.html").stat().st_size > 10_000 and (out / "joints.png").stat().st_size > 10_000
    assert summary["files"]["render"] == str(out / "render.png")


def test_demo_writes_a_rendered_png(demo_run):
    _, out = demo_run
    image = _image(out / "render.png")
    assert image.shape == (600, 960, 3)
    assert image.std() > 20  # not a blank image
    assert _share_of_cuboid_blue(image) > 0.005  # the scene's cuboids are in view
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    assert np.mean((r > 180) & (r > b + 60) & (g > b + 20)) > 0.001  # the start arm (orange) is in view
    assert np.mean((g > r + 40) & (g > b + 40)) > 0.001  # the goal pose (green) is drawn


@pytest.mark.slow
def test_demo_replay_screenshot_in_headless_chromium(demo_run, tmp_path):
    tool = Path(__file__).resolve().parents[1] / "tools" / "screenshot_replay.py"
    import importlib.util

    spec = importlib.util.spec_from_file_location("screenshot_replay", tool)
    screenshot_replay = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(screenshot_replay)
    try:
        screenshot_replay.find_browser()
    except screenshot_replay.ScreenshotError as exc:
        pytest.skip(f"no headless Chromium to load the replay in: {exc}")
    _, out = demo_run
    png = tmp_path / "replay.png"
    run = subprocess.run([sys.executable, str(tool), str(out / "demo.html"), str(png), "--budget-ms", "5000"],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    image = _image(png)
    assert image.shape == (800, 1280, 3)
    assert image.std() > 20  # not a blank page
    assert _share_of_cuboid_blue(image) > 0.005  # Meshcat drew the scene's cuboids


@pytest.mark.slow
def test_demo_with_shipped_checkpoint(tmp_path):
    from nicol_drake.systems.demo import run_demo

    summary = run_demo(0, tmp_path / "demo")
    assert summary["plan_status"] == "success" and summary["closed_loop"]["goal_reached"]
    assert not summary["closed_loop"]["arm_contact"]


@pytest.mark.parametrize("kwargs, message", [
    ({"q_start": [0.0] * 3}, "q_start: expected shape (8,)"),
    ({"path": np.zeros((4, 7))}, "path: expected shape (N, 8)"),
    ({"q_goal": [9.0] + [0.0] * 7}, "q_goal: r_joint1"),
    ({"width": 0}, "width: expected an integer"),
    ({"ghosts": 2.5}, "ghosts: expected an integer"),
    ({"eye": (0.45, -0.3, 1.0)}, "eye: the camera"),
])
def test_render_rejects_bad_input(tmp_path, kwargs, message):
    from nicol_drake.errors import InputError
    from nicol_drake.render import render_plan
    from nicol_drake.robot import HOME

    args = {"q_start": HOME, **kwargs}
    with pytest.raises(InputError, match=re.escape(message)):
        render_plan(None, args.pop("q_start"), tmp_path / "render.png", **args)
    assert not (tmp_path / "render.png").exists()
