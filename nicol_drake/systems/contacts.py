"""Contacts of the moving arm during a closed-loop run: :class:`ContactRecord` (one body pair
over the sampled steps) and :class:`ContactMonitor`, which classifies the scene graph's
point-pair penetrations into them.

Collision-filtered pairs (NICOL's own filtered self pairs) never show up in the penetrations.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..robot import ARM_BODIES

#: Kinds of contact the report distinguishes: the arm against a scene cuboid, against NICOL's
#: fixed parts (table plate and frame, torso, head, the welded left arm), or arm link against
#: arm link (pairs that are not collision-filtered).
CONTACT_KINDS = ("obstacle", "fixed", "self")


@dataclass
class ContactRecord:
    """Contact of a moving arm link (``body_a``) with ``body_b`` over the sampled steps."""

    kind: str
    body_a: str
    body_b: str
    first_time: float
    last_time: float
    max_depth: float
    num_samples: int


class ContactMonitor:
    """Classifies the scene graph's point-pair penetrations by the bodies involved.

    Args:
        plant: the simulated ``MultibodyPlant`` (NICOL and the scene).

    Attributes:
        records: one :class:`ContactRecord` per ``(arm body, other body or obstacle)`` name pair.
    """

    def __init__(self, plant):
        self._plant = plant
        self._arm = {plant.GetBodyByName(name).index() for name in ARM_BODIES}
        self._world = plant.world_body().index()
        self.records: dict[tuple[str, str], ContactRecord] = {}

    def sample(self, t: float, query_object) -> None:
        inspector = query_object.inspector()
        for pair in query_object.ComputePointPairPenetration():
            body_a = self._plant.GetBodyFromFrameId(inspector.GetFrameId(pair.id_A))
            body_b = self._plant.GetBodyFromFrameId(inspector.GetFrameId(pair.id_B))
            if body_a.index() not in self._arm:
                body_a, body_b, id_b = body_b, body_a, pair.id_A
            else:
                id_b = pair.id_B
            if body_a.index() not in self._arm:
                continue  # two fixed bodies (filtered in practice)
            if body_b.index() in self._arm:
                kind, name_b = "self", body_b.name()
            elif body_b.index() == self._world:
                kind, name_b = "obstacle", inspector.GetName(id_b)
            else:
                kind, name_b = "fixed", body_b.name()
            key = (body_a.name(), name_b)
            record = self.records.get(key)
            if record is None:
                self.records[key] = ContactRecord(kind, body_a.name(), name_b, t, t, float(pair.depth), 1)
            else:
                record.last_time = t
                record.max_depth = max(record.max_depth, float(pair.depth))
                record.num_samples += 1
