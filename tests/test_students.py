"""A student names its teacher in its own config.json; the planners find it from there."""

import json
import shutil

import pytest

from nicol_drake.errors import FormatError
from nicol_drake.learning import students
from nicol_drake.planning.diffusion import DiffusionSettings
from nicol_drake.planning.registry import resolve_student
from nicol_drake.resources import models_dir

CHECKPOINTS = models_dir() / "checkpoints"


@pytest.mark.parametrize("teacher, student", [("keypoints", "keypoints_1step"),
                                              ("keypoints_families", "keypoints_families_1step"),
                                              ("keypoints_line", "keypoints_line_1step")])
def test_each_shipped_teacher_finds_its_student(teacher, student):
    assert students.shipped_student(CHECKPOINTS / teacher) == CHECKPOINTS / student
    assert resolve_student(teacher, DiffusionSettings()).student == student


def test_models_without_a_student_and_students_themselves_get_none():
    for name in ("keypoints_pc", "keypoints_line_1step"):
        assert students.shipped_student(CHECKPOINTS / name) is None
        assert resolve_student(name, DiffusionSettings()).student is None
    assert resolve_student("keypoints_line", DiffusionSettings(student=None)).student is None


def test_a_copy_of_a_teacher_finds_the_shipped_student_and_an_unsealed_one_none(tmp_path):
    copy = tmp_path / "teacher"
    copy.mkdir()
    shutil.copy(CHECKPOINTS / "keypoints_line" / "config.json", copy / "config.json")
    assert students.shipped_student(copy) == CHECKPOINTS / "keypoints_line_1step"
    config = json.loads((copy / "config.json").read_text())
    config["files"] = {}
    (copy / "config.json").write_text(json.dumps(config))
    assert students.shipped_student(copy) is None
    assert students.shipped_student(tmp_path / "missing") is None


def test_two_students_of_one_teacher_are_refused(tmp_path, monkeypatch):
    for name in ("keypoints_line", "keypoints_line_1step", "other_1step"):
        (tmp_path / "checkpoints" / name).mkdir(parents=True)
    shutil.copy(CHECKPOINTS / "keypoints_line" / "config.json", tmp_path / "checkpoints" / "keypoints_line")
    for name in ("keypoints_line_1step", "other_1step"):
        shutil.copy(CHECKPOINTS / "keypoints_line_1step" / "config.json", tmp_path / "checkpoints" / name)
    monkeypatch.setattr(students, "models_dir", lambda: tmp_path)
    with pytest.raises(FormatError, match="teacher"):
        students.shipped_student(tmp_path / "checkpoints" / "keypoints_line")

