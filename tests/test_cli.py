import json

import pytest

from nicol_drake.cli import main
from nicol_drake.scene import Scene


def test_scene_and_show(tmp_path, capsys):
    scene_path = tmp_path / "scene.json"
    assert main(["scene", "--seed", "3", "--out", str(scene_path)]) == 0
    scene = Scene.load(scene_path)
    assert 3 <= len(scene.cuboids) <= 4
    html = tmp_path / "scene.html"
    assert main(["show", "--scene", str(scene_path), "--out", str(html)]) == 0
    text = html.read_text()
    assert "<html" in text.lower() and len(text) > 10_000


def test_show_rejects_bad_q(tmp_path):
    with pytest.raises(SystemExit):
        main(["show", "--q", "1 2 3", "--out", str(tmp_path / "x.html")])
    # a joint outside its limits is a clear error naming the joint
    code = main(["show", "--q", "9 0 0 0 0 0 0 0", "--out", str(tmp_path / "x.html")])
    assert code == 2


def test_scene_rejects_unknown_config_key(tmp_path, capsys):
    code = main(["scene", "--config", json.dumps({"boxes": 3}), "--out", str(tmp_path / "s.json")])
    assert code == 2
    assert "unknown key" in capsys.readouterr().err
