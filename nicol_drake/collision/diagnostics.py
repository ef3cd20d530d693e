"""Diagnostics: exact clearances and the colliding pairs at a configuration (Drake, and the
exact point kernel for a scene's point balls)."""

from __future__ import annotations

import numpy as np

from ..robot.model import validate_q
from .spheres import CLEARANCE_CAP, SphereModel, SphereTier


class DiagnosticsMixin:
    """Drake's exact distances for :class:`~nicol_drake.collision.CollisionChecker`."""

    def _moving_index(self) -> np.ndarray:
        """(num_bodies,) the moving-body index (0..7) of each plant body, -1 for the others."""
        if not hasattr(self, "_moving_cache"):
            from pydrake.multibody.tree import BodyIndex


            names = {b: k for k, b in enumerate(SphereModel.load().bodies)}
            plant = self.model.plant
            self._moving_cache = np.array([names.get(plant.get_body(BodyIndex(i)).name(), -1)
                                           for i in range(plant.num_bodies())], int)
        return self._moving_cache

    def drake_body_clearance(self, q) -> tuple[np.ndarray, bool]:
        """Drake's exact clearance per moving body (8,) at ``q`` (capped at the sphere tier's cap;
        a pair of moving bodies counts for the later one, the one whose bound covers their
        relative motion), and whether ``q`` is collision-free by Drake."""

        self.num_drake_checks += 1
        clearance = self._checker.CalcRobotClearance(q, CLEARANCE_CAP)
        index = self._moving_index()
        out = np.full(8, CLEARANCE_CAP)
        d = np.asarray(clearance.distances())
        if d.size:
            r = np.asarray(clearance.robot_indices(), int)
            o = np.asarray(clearance.other_indices(), int)
            k = np.maximum(index[r], index[o])
            keep = k >= 0
            np.minimum.at(out, k[keep], d[keep])
        free = out.min() > 0 or bool(self._checker.CheckConfigCollisionFree(q))
        if self.has_points:
            points = self.point_clearance(q[None], CLEARANCE_CAP)[0]
            out = np.minimum(out, points)
            free = free and bool(points.min() > 0)
        return out, free


    def clearance(self, q, influence_distance: float = 1.0) -> float:
        """Smallest signed distance (m) between the arm and anything it may collide with
        (negative: penetration), capped at ``influence_distance``."""
        q = validate_q(q)
        clearance = self._checker.CalcRobotClearance(q, influence_distance)
        d = clearance.distances()
        out = float(d.min()) if len(d) else float(influence_distance)
        if self.has_points:
            out = min(out, float(self.point_clearance(q[None], influence_distance).min()))
        return out

    def collisions(self, q) -> list[dict]:
        """Every penetrating pair at ``q``, deepest first: ``{"a", "b", "depth"}`` (m), naming
        NICOL's bodies, the scene's cuboids (``cuboid 'box0'``) and its point sets (``points
        'cloud.ply'``). Drake's penetrations for the geometry, the exact point kernel for points."""
        q = validate_q(q)
        checker = self._checker
        checker.UpdatePositions(q)
        sg = self.model.scene_graph
        query = sg.get_query_output_port().Eval(checker.model_context().scene_graph_context())
        inspector = query.inspector()
        plant = self.model.plant
        slot_names = {}
        scene = self.scene
        if scene is not None and self._plant_scene is None:
            for k, g in enumerate(self._slots[: len(scene.cuboids)]):
                slot_names[g] = f"cuboid {scene.cuboids[k].name!r}"

        def name(g):
            if g in slot_names:
                return slot_names[g]
            body = plant.GetBodyFromFrameId(inspector.GetFrameId(g))
            if body.name() == "world":
                text = inspector.GetName(g)
                return f"cuboid {text.split('/')[-1]!r}" if text.startswith("scene/") or "scene/" in text else text
            return body.name()

        out = [{"a": name(p.id_A), "b": name(p.id_B), "depth": float(p.depth)}
               for p in query.ComputePointPairPenetration()]
        if self.has_points and scene is not None:
            bodies = SphereModel.load().bodies
            for ps, tier in zip(scene.points, self._point_set_tiers()):
                d = tier.point_clearance(q[None], 1e-3)[0]
                for k in np.flatnonzero(d < 0):
                    out.append({"a": bodies[k], "b": f"points {ps.label!r}", "depth": float(-d[k])})
        return sorted(out, key=lambda c: -c["depth"])

    def _point_set_tiers(self) -> list:
        """One sphere tier per point set of the scene (each set's penetrations named on their
        own), made once per scene."""
        cached = getattr(self, "_set_tiers", None)
        if cached is None or cached[0] is not self.scene:
            tiers = []
            for ps in self.scene.points:
                tier = SphereTier(padding=self.padding, threads=1)
                tier.set_scene(type(self.scene)(points=(ps,)))
                tiers.append(tier)
            self._set_tiers = cached = (self.scene, tiers)
        return cached[1]

    def colliding_pairs(self, q) -> list[tuple[str, str]]:
        """Names of the body pairs in contact at ``q`` (for diagnostics)."""
        q = validate_q(q)
        from pydrake.planning import RobotCollisionType

        clearance = self._checker.CalcRobotClearance(q, 0.0)
        plant = self.model.plant
        out = []
        for r, o, d, t in zip(clearance.robot_indices(), clearance.other_indices(),
                              clearance.distances(), clearance.collision_types()):
            if d <= 0:
                other = plant.get_body(o).name() if t == RobotCollisionType.kSelfCollision or \
                    plant.get_body(o).name() != "world" else "world/scene"
                out.append((plant.get_body(r).name(), other))
        if self.has_points:
            bodies = SphereModel.load().bodies
            for k in np.flatnonzero(self.point_clearance(q[None], 1e-3)[0] <= 0):
                out.append((bodies[k], "scene points"))
        return out
