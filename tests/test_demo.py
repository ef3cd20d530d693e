import json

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


def test_demo_end_to_end(tmp_path, tiny_checkpoint):
    from nicol_drake.cli import main

    out = tmp_path / "demo"
    code = main(["demo", "--seed", "1", "--out", str(out), "--checkpoint", str(tiny_checkpoint)])
    summary = json.loads((out / "summary.json").read_text())
    assert code == 0
    assert summary["plan_status"] == "success" and summary["closed_loop"]["goal_reached"]
    assert not summary["closed_loop"]["arm_contact"]
    assert (out / "demo.html").stat().st_size > 10_000 and (out / "joints.png").stat().st_size > 10_000


@pytest.mark.slow
def test_demo_with_shipped_checkpoint(tmp_path):
    from nicol_drake.systems.demo import run_demo

    summary = run_demo(0, tmp_path / "demo")
    assert summary["plan_status"] == "success" and summary["closed_loop"]["goal_reached"]
    assert not summary["closed_loop"]["arm_contact"]
