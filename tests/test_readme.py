"""The README's code runs as it is."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def _snippet(name: str) -> str:
    text = README.read_text()
    match = re.search(rf"<!-- readme-snippet: {name} -->\s*```python\n(.*?)```", text, re.S)
    assert match, f"README: no snippet {name!r}"
    return match.group(1)


def test_the_diagram_snippet_runs_and_plans(capsys):
    namespace: dict = {}
    exec(compile(_snippet("diagram"), "README.md:diagram", "exec"), namespace)
    plan = namespace["plan"]
    assert plan.status == "success" and plan.certified
    assert "success certified: True" in capsys.readouterr().out


def test_the_registry_snippet_adds_a_planner(capsys):
    from nicol_drake.planning import registry

    before = dict(registry._BUILDERS)
    try:
        namespace: dict = {}
        exec(compile(_snippet("registry"), "README.md:registry", "exec"), namespace)
        assert "straight" in registry.planner_names()
        out = capsys.readouterr().out.strip()
        assert out in ("success", "no_plan_found")
        res = namespace["planner"].plan(namespace["np"].r_[1.57, [0.0] * 7], namespace["np"].r_[1.2, 0.3, [0.0] * 6])
        assert res.certified == res.success and set(res.times) >= {"total", "inference", "numeric"}
    finally:
        registry._BUILDERS.clear()
        registry._BUILDERS.update(before)


def test_the_scene_snippet_builds_a_scene_and_plans(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(_snippet("scene"), "README.md:scene", "exec"), namespace)
    result = namespace["result"]
    assert result.status == "success" and result.certified
    assert (tmp_path / "scene.json").is_file()
    from nicol_drake.scene import Scene

    assert Scene.load(tmp_path / "scene.json") == namespace["scene"]
    assert capsys.readouterr().out.startswith("success ")


def test_the_cloud_snippet_plans_around_points(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(_snippet("cloud"), "README.md:cloud", "exec"), {})
    out = capsys.readouterr().out
    assert "0 cuboids and" in out and "points (cuboid surfaces) success True" in out
