"""Clutter: 6-8 smaller cuboids resting on the table where the side grasps reach."""

from __future__ import annotations

from ..format import Scene
from ..sampling import SceneSamplingConfig, draw_table_cuboids
from .common import FamilyScene


def draw(rng, config: SceneSamplingConfig) -> FamilyScene | None:
    cuboids = draw_table_cuboids(rng, config.clutter_cuboids, config.clutter_size_lower, config.clutter_size_upper,
                                 config.clutter_min_center_distance, config.clutter_x_range,
                                 config.clutter_y_range)
    return None if cuboids is None else FamilyScene(Scene(cuboids), "clutter")
