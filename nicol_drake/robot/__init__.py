"""NICOL's right arm: the model (joint names, limits, the Drake diagram), side-grasp IK, and the
mirror map to the left arm (:mod:`.mirror`).

:mod:`.model` builds NICOL into a ``RobotDiagramBuilder`` and holds the arm's joint limits and
workspace; :mod:`.ik` samples collision-free side-grasp configurations with Drake's
``InverseKinematics``. Neither imports pydrake at import time.
"""

from .ik import HAND_FRAME, IKSolution, SideGraspConfig, SideGraspSampler, TargetedGraspSampler
from .mirror import LEFT_LOWER, LEFT_REST, LEFT_UPPER, MIRROR_S, mirror_points, mirror_q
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
           "LEFT_LOWER", "LEFT_REST", "LEFT_UPPER", "MIRROR_S", "mirror_points", "mirror_q",
           "HAND_FRAME", "IKSolution", "SideGraspConfig", "SideGraspSampler", "TargetedGraspSampler"]
