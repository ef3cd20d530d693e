"""NICOL's right arm: the model (joint names, limits, the Drake diagram) and side-grasp IK.

:mod:`.model` builds NICOL into a ``RobotDiagramBuilder`` and holds the arm's joint limits and
workspace; :mod:`.ik` samples collision-free side-grasp configurations with Drake's
``InverseKinematics``. Neither imports pydrake at import time.
"""

from .ik import HAND_FRAME, IKSolution, SideGraspConfig, SideGraspSampler, TargetedGraspSampler
from .model import (
                    ACCELERATION_LIMITS,
                    ARM_BODIES,
                    ARM_JOINT_NAMES,
                    ARM_LOWER,
                    ARM_UPPER,
                    FRAMES,
                    HOME,
                    LOOK,
                    NUM_JOINTS,
                    TABLE_TOP_Z,
                    VELOCITY_LIMITS,
                    WORKSPACE_LOWER,
                    WORKSPACE_UPPER,
                    NicolModel,
                    add_scene_geometry,
                    build_robot_diagram,
                    validate_configs,
                    validate_q,
                    within_limits,
)

__all__ = ["ACCELERATION_LIMITS", "ARM_BODIES", "ARM_JOINT_NAMES", "ARM_LOWER", "ARM_UPPER", "FRAMES", "HOME", "LOOK",
           "NUM_JOINTS", "TABLE_TOP_Z", "VELOCITY_LIMITS", "WORKSPACE_LOWER", "WORKSPACE_UPPER", "NicolModel",
           "add_scene_geometry", "build_robot_diagram", "validate_configs", "validate_q", "within_limits",
           "HAND_FRAME", "IKSolution", "SideGraspConfig", "SideGraspSampler", "TargetedGraspSampler"]
