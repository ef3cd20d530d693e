"""Perception: depth cameras and point clouds turned into the planner's point obstacles.

:mod:`.camera` holds the cameras (NICOL's head camera on ``realsense_link``, external ones with a
pose), the back-projection of depth images and a depth-noise model; :mod:`.cloud` turns the
world-frame points of one or more cameras into a :class:`~nicol_drake.scene.PointSet`: cropped to
the workspace, the table top and NICOL's own body removed, downsampled into voxels, and (with
``unknown="occupied"``) the space the cameras cannot see behind what they saw added as obstacle.
Plain numpy; the Drake systems that wrap them are in :mod:`nicol_drake.systems.camera`.
"""

from .camera import HEAD_CAMERA, DepthCamera, DepthNoise, cameras_from_list, depth_to_points, head_camera_pose
from .cloud import UNKNOWN_POLICIES, Observation, Perceived, PerceptionSettings, perceive_depth, perceive_points

__all__ = ["HEAD_CAMERA", "DepthCamera", "DepthNoise", "cameras_from_list", "depth_to_points", "head_camera_pose", "UNKNOWN_POLICIES",
           "Observation", "PerceptionSettings", "Perceived", "perceive_depth", "perceive_points"]
