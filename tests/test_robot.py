import json
from pathlib import Path

import numpy as np
import pytest

from nicol_drake import robot
from nicol_drake.errors import InputError
from nicol_drake.resources import models_dir

DATA = Path(__file__).parent / "data" / "reference_fk.json"


@pytest.fixture(scope="module")
def model():
    return robot.build_robot_diagram()


def test_joint_names_limits_match_plant(model):
    plant = model.plant
    assert plant.num_positions() == robot.NUM_JOINTS
    for i, name in enumerate(robot.ARM_JOINT_NAMES):
        joint = plant.GetJointByName(name)
        assert joint.position_start() == i
        assert joint.position_lower_limits()[0] == pytest.approx(robot.ARM_LOWER[i])
        assert joint.position_upper_limits()[0] == pytest.approx(robot.ARM_UPPER[i])


def test_fk_matches_reference_kinematics(model):
    ref = json.loads(DATA.read_text())
    assert ref["joint_names"] == list(robot.ARM_JOINT_NAMES)
    assert len(ref["samples"]) >= 50
    for sample in ref["samples"]:
        for frame in ("r_tool0", "r_laser", "r_palm"):
            X = model.forward_kinematics(sample["q"], frame)
            np.testing.assert_allclose(X.translation(), sample[frame]["p"], atol=1e-6)
            np.testing.assert_allclose(X.rotation().matrix(), sample[frame]["R"], atol=1e-6)


def test_frames_and_table_height(model):
    for frame in robot.FRAMES:
        assert model.plant.HasFrameNamed(frame)
    with pytest.raises(InputError, match="frame"):
        model.forward_kinematics(robot.HOME, "no_such_frame")
    # the shoulder sits 0.373 m above the table top
    X = model.forward_kinematics(robot.HOME, "r_link1")
    assert X.translation()[2] == pytest.approx(robot.TABLE_TOP_Z + 0.373)


def test_validate_q_errors_name_field_and_value():
    with pytest.raises(InputError, match=r"q_start: expected shape \(8,\)"):
        robot.validate_q(np.zeros(7), "q_start")
    with pytest.raises(InputError, match="NaN"):
        robot.validate_q([np.nan] + [0] * 7)
    with pytest.raises(InputError, match=r"r_joint1 = -0.5 outside"):
        robot.validate_q([-0.5] + [0] * 7, check_limits=True)
    with pytest.raises(InputError, match=r"expected shape \(N, 8\)"):
        robot.validate_configs(np.zeros((3, 7)))


def test_model_files_are_the_projects_own():
    urdf = (models_dir() / "nicol" / "nicol.urdf").read_text()
    assert "package://" not in urdf  # only primitives, no external meshes
    assert urdf.count('type="revolute"') == 8
