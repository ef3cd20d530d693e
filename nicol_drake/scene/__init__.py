"""Scenes: the format (cuboids, pure data), random sampling, and the scene families.

:mod:`.format` is the JSON format, :mod:`.sampling` the sampling settings and the table's
cuboids, :mod:`.families` one module per family (tabletop, clutter, shelf, bin). Nothing here
knows the collision checker: a sampled scene's validity test is the caller's argument
(``is_valid``, e.g. :func:`nicol_drake.collision.home_is_free`).
"""

from .families import (
                       DEFAULT_FAMILY_WEIGHTS,
                       FAMILY_BLOCKED_FRACTION,
                       FamilyScene,
                       GraspRegion,
                       GraspTargets,
                       family_code,
                       sample_family_scene,
                       sample_scene,
                       scene_family,
                       shard_families,
                       validate_family_weights,
)
from .format import SCENE_FAMILIES, SCENE_FORMAT_VERSION, Cuboid, Scene, rpy_to_matrix
from .points import PointSet, load_points
from .sampling import SceneSamplingConfig, draw_table_cuboids

__all__ = ["SCENE_FAMILIES", "SCENE_FORMAT_VERSION", "Cuboid", "Scene", "rpy_to_matrix", "SceneSamplingConfig",
           "draw_table_cuboids", "sample_scene", "sample_family_scene", "FamilyScene", "GraspRegion", "GraspTargets",
           "FAMILY_BLOCKED_FRACTION", "DEFAULT_FAMILY_WEIGHTS", "family_code", "scene_family", "shard_families",
           "validate_family_weights", "PointSet", "load_points"]
