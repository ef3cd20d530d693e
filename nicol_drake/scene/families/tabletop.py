"""The paper's tabletop: 3-4 cuboids, centres >= 30 cm apart, some lifted."""

from __future__ import annotations

from ..format import Scene
from ..sampling import SceneSamplingConfig, draw_table_cuboids
from .common import FamilyScene


def draw(rng, config: SceneSamplingConfig) -> FamilyScene | None:
    cuboids = draw_table_cuboids(rng, (config.min_cuboids, config.max_cuboids), config.size_lower, config.size_upper,
                                 config.min_center_distance, config.x_range, config.y_range,
                                 config.float_probability, config.max_lift)
    return None if cuboids is None else FamilyScene(Scene(cuboids), "tabletop")
