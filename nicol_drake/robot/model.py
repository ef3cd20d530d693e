"""NICOL in a Drake ``MultibodyPlant`` + ``SceneGraph``: the right arm, its limits and its FK.

The plant holds NICOL (``models/nicol/nicol.urdf``: only the right arm's 8 revolute joints move;
head, left arm and closed hands are welded) and optionally a scene's cuboids as fixed collision
and visual geometry of the world body. Plant positions are exactly the 8 arm joints, in the order
of :data:`ARM_JOINT_NAMES`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from ..resources import NICOL_URDF_URL, configure_parser

if TYPE_CHECKING:  # pragma: no cover
    from ..scene import Scene

NUM_JOINTS = 8
ARM_JOINT_NAMES = tuple(f"r_joint{i}" for i in range(1, NUM_JOINTS + 1))
#: Joint limits of the right arm (rad), NICOL's published values.
ARM_LOWER = np.array([0.0, -1.5, -2.25, -2.9, -np.pi / 2, -np.pi, -np.pi / 4, -np.pi / 4])
ARM_UPPER = np.array([2.5, 1.8, 1.5, 2.9, np.pi / 2, np.pi, np.pi / 4, np.pi / 4])
#: Home: the arm stretched forward at shoulder height, hand vertical (a side grasp).
HOME = np.array([1.57, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
#: Look: the arm swung back and out to the side at shoulder height (x <= 0.02 m, y <= -0.17 m),
#: outside the head camera's view, so a frame taken there sees the table without the arm.
LOOK = np.array([1.5, -0.6, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
#: Conservative limits for timing plans (rad/s, rad/s^2): about a sixth of the URDF's 6.5 rad/s
#: (10 rad/s for the wrist) and an acceleration that reaches that speed in 0.5 s.
VELOCITY_LIMITS = np.array([1.0, 1.0, 1.0, 1.0, 1.2, 1.2, 1.5, 1.5])
ACCELERATION_LIMITS = np.array([2.0, 2.0, 2.0, 2.0, 2.5, 2.5, 3.0, 3.0])
#: Frames kept from NICOL's description.
FRAMES = ("r_palm", "r_tool0", "r_laser")
TABLE_TOP_Z = 0.8
#: Right-arm Cartesian workspace (world frame, m), NICOL's published bounds.
WORKSPACE_LOWER = np.array([0.2, -0.9, 0.8])
WORKSPACE_UPPER = np.array([0.85, 0.48, 1.4])
#: Bodies of the right arm that move.
ARM_BODIES = ("r_link2", "r_link3", "r_link4", "r_link5", "r_link6", "r_forearm", "r_palm_axis", "r_palm")


def validate_q(q, name: str = "q", *, check_limits: bool = False) -> np.ndarray:
    """Return ``q`` as a float array of shape (8,), raising :class:`InputError` naming ``name``
    (numbers only: strings, bools and ``None`` are refused, not converted)."""
    try:
        raw = np.asarray(q)
    except (TypeError, ValueError) as exc:  # ragged nesting
        raise InputError(f"{name}: expected {NUM_JOINTS} numbers, got {q!r:.200}") from exc
    if raw.dtype.kind not in "iuf":
        raise InputError(f"{name}: expected {NUM_JOINTS} numbers, got {q!r:.200}")
    arr = raw.astype(float)
    if arr.shape != (NUM_JOINTS,):
        raise InputError(f"{name}: expected shape ({NUM_JOINTS},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name}: contains NaN or inf: {arr.tolist()}")
    if check_limits:
        bad = np.where((arr < ARM_LOWER - 1e-9) | (arr > ARM_UPPER + 1e-9))[0]
        if bad.size:
            i = int(bad[0])
            raise InputError(f"{name}: {ARM_JOINT_NAMES[i]} = {arr[i]:.6g} outside "
                             f"[{ARM_LOWER[i]:.4f}, {ARM_UPPER[i]:.4f}]")
    return arr


def validate_configs(Q, name: str = "Q") -> np.ndarray:
    """Return ``Q`` as a float array of shape (N, 8); errors name ``name`` (numbers only:
    strings and bools are refused, not converted)."""
    try:
        raw = np.asarray(Q)
    except (TypeError, ValueError) as exc:  # ragged nesting
        raise InputError(f"{name}: expected an (N, {NUM_JOINTS}) array of numbers, got {Q!r:.200}") from exc
    if raw.dtype.kind not in "iuf" and not (raw.dtype.kind == "O" and raw.size == 0):
        raise InputError(f"{name}: expected an (N, {NUM_JOINTS}) array of numbers, got dtype {raw.dtype} "
                         f"({Q!r:.120})")
    arr = raw.astype(float, copy=False)
    if arr.ndim != 2 or arr.shape[1] != NUM_JOINTS:
        raise InputError(f"{name}: expected shape (N, {NUM_JOINTS}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        row = int(np.where(~np.all(np.isfinite(arr), axis=1))[0][0])
        raise InputError(f"{name}: row {row} contains NaN or inf")
    return arr


def within_limits(Q, tol: float = 1e-9) -> np.ndarray:
    """bool (N,): rows of ``Q`` (N, 8) inside the joint limits."""
    Q = np.atleast_2d(Q)
    return np.all((Q >= ARM_LOWER - tol) & (Q <= ARM_UPPER + tol), axis=1)


@dataclass
class NicolModel:
    """A built NICOL diagram: the ``RobotDiagram``, its plant and scene graph, the arm instance."""

    diagram: object
    plant: object
    scene_graph: object
    instance: object
    scene: "Scene | None" = None

    def forward_kinematics(self, q, frame: str = "r_laser"):
        """Pose ``X_WF`` (a pydrake ``RigidTransform``) of the named frame at arm configuration ``q``."""
        q = validate_q(q)
        if not self.plant.HasFrameNamed(frame):
            raise InputError(f"frame: unknown frame {frame!r}")
        context = self.plant.CreateDefaultContext()
        self.plant.SetPositions(context, q)
        return self.plant.GetFrameByName(frame).CalcPoseInWorld(context)


def build_robot_diagram(scene: "Scene | None" = None, *, time_step: float = 0.0,
                        builder=None) -> NicolModel:
    """Build NICOL (plus the cuboids of ``scene``, if given) with ``RobotDiagramBuilder``.

    With ``builder`` given (a ``RobotDiagramBuilder``), the models are added to it and it is not
    built; ``diagram`` is then ``None`` and the caller finishes the diagram.
    """
    from pydrake.planning import RobotDiagramBuilder

    own = builder is None
    if own:
        builder = RobotDiagramBuilder(time_step=time_step)
    parser = builder.parser()
    configure_parser(parser)
    (instance,) = parser.AddModelsFromUrl(NICOL_URDF_URL)
    plant = builder.plant()
    scene_graph = builder.scene_graph()
    if scene is not None:
        add_scene_geometry(plant, scene)
    plant.Finalize()
    diagram = builder.Build() if own else None
    return NicolModel(diagram=diagram, plant=plant, scene_graph=scene_graph,
                      instance=instance, scene=scene)


def add_scene_geometry(plant, scene: "Scene") -> None:
    """Register the scene's cuboids on the plant's world body (collision and visual)."""
    from pydrake.geometry import Box
    from pydrake.multibody.plant import CoulombFriction

    world = plant.world_body()
    for cuboid in scene.cuboids:
        X_WB = cuboid.pose()
        shape = Box(*cuboid.size)
        plant.RegisterCollisionGeometry(world, X_WB, shape, f"scene/{cuboid.name}",
                                        CoulombFriction(0.5, 0.5))
        plant.RegisterVisualGeometry(world, X_WB, shape, f"scene/{cuboid.name}/visual",
                                     np.array([0.2, 0.45, 0.8, 1.0]))
