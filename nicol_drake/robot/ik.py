"""Side-grasp start and goal configurations with Drake's ``InverseKinematics``.

The paper draws starts and goals with CycleIK: random hand positions in the right arm's workspace
with one fixed side-grasp orientation. Here the hand point is the origin of ``r_laser`` (CycleIK's
end effector for NICOL, in the palm); the orientation is that of ``r_laser`` at :data:`HOME`: hand
vertical, fingers forward (+x), palm facing the robot's midline. Each solve starts from, and is
pulled towards, a nominal posture (default :data:`HOME`), so solutions are consistent rather than
scattered over joint space. A solution is kept when the position is within ``position_tolerance``
(1 mm), the orientation within ``orientation_tolerance`` (0.01 rad), every joint at least
``limit_margin`` from its limits, and the arm collision-free in the scene.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..configs import dataclass_from_dict
from ..errors import ConfigError, SamplingError
from .model import ARM_LOWER, ARM_UPPER, HOME, TABLE_TOP_Z, WORKSPACE_LOWER, WORKSPACE_UPPER, validate_q

HAND_FRAME = "r_laser"


@dataclass(frozen=True)
class SideGraspConfig:
    """Where hand targets are drawn and how solutions are accepted."""

    position_lower: tuple[float, float, float] = (float(WORKSPACE_LOWER[0]), float(WORKSPACE_LOWER[1]),
                                                  TABLE_TOP_Z + 0.05)
    position_upper: tuple[float, float, float] = tuple(float(v) for v in WORKSPACE_UPPER)
    position_tolerance: float = 1e-3
    orientation_tolerance: float = 0.01
    limit_margin: float = 0.01
    nominal: tuple[float, ...] = tuple(float(v) for v in HOME)
    nominal_weight: float = 1.0
    max_attempts: int = 200

    def __post_init__(self):
        if not (self.position_tolerance > 0 and self.orientation_tolerance > 0):
            raise ConfigError(f"position_tolerance/orientation_tolerance: must be > 0, got "
                              f"{self.position_tolerance}, {self.orientation_tolerance}")
        if any(lo > hi for lo, hi in zip(self.position_lower, self.position_upper)):
            raise ConfigError(f"position_lower: exceeds position_upper ({self.position_lower} > {self.position_upper})")
        validate_q(self.nominal, "nominal", check_limits=True)

    @classmethod
    def from_dict(cls, d: dict) -> "SideGraspConfig":
        return dataclass_from_dict(cls, d, "ik config", tuples=True)


@dataclass
class IKSolution:
    q: np.ndarray
    target: np.ndarray
    position_error: float
    orientation_error: float


class SideGraspSampler:
    """Draws collision-free side-grasp configurations in the scene of ``checker``."""

    def __init__(self, checker, config: SideGraspConfig | None = None, *, orientation=None):
        from pydrake.math import RotationMatrix
        from pydrake.multibody.inverse_kinematics import InverseKinematics
        from pydrake.solvers import Solve

        self.config = config or SideGraspConfig()
        self.checker = checker
        plant = checker.model.plant
        self._plant = plant
        self._frame = plant.GetFrameByName(HAND_FRAME)
        self._context = plant.CreateDefaultContext()
        plant.SetPositions(self._context, HOME)
        # the hand's orientation: the side grasp's (that of HOME) unless one is given (a RotationMatrix)
        self.R_WH = self._frame.CalcPoseInWorld(self._context).rotation() if orientation is None else orientation
        ik = InverseKinematics(plant, with_joint_limits=True)
        tol = self.config.position_tolerance / np.sqrt(3) * 0.5
        self._tol = tol
        self._position = ik.AddPositionConstraint(self._frame, np.zeros(3), plant.world_frame(),
                                                  -tol * np.ones(3), tol * np.ones(3))
        ik.AddOrientationConstraint(plant.world_frame(), self.R_WH, self._frame, RotationMatrix(),
                                    self.config.orientation_tolerance * 0.5)
        prog = ik.get_mutable_prog()
        nominal = np.asarray(self.config.nominal)
        prog.AddQuadraticErrorCost(self.config.nominal_weight * np.eye(8), nominal, ik.q())
        self._ik, self._prog, self._solve, self._nominal = ik, prog, Solve, nominal

    def solve(self, p_WH, q_guess=None) -> IKSolution | None:
        """IK for one hand position; the solution or ``None`` when rejected (internal helper)."""
        p_WH = np.asarray(p_WH, float)
        self._position.evaluator().set_bounds(p_WH - self._tol, p_WH + self._tol)
        guess = self._nominal if q_guess is None else np.asarray(q_guess, float)
        self._prog.SetInitialGuess(self._ik.q(), guess)
        result = self._solve(self._prog)
        if not result.is_success():
            return None
        q = result.GetSolution(self._ik.q())
        self._plant.SetPositions(self._context, q)
        X = self._frame.CalcPoseInWorld(self._context)
        pos_err = float(np.linalg.norm(X.translation() - p_WH))
        rot_err = float(X.rotation().multiply(self.R_WH.inverse()).ToAngleAxis().angle())
        cfg = self.config
        if pos_err > cfg.position_tolerance or rot_err > cfg.orientation_tolerance:
            return None
        if np.any(q < ARM_LOWER + cfg.limit_margin) or np.any(q > ARM_UPPER - cfg.limit_margin):
            return None
        if not self.checker.check_config(q):
            return None
        return IKSolution(q=q, target=p_WH, position_error=pos_err, orientation_error=rot_err)

    def sample(self, rng, n: int = 1, *, targets=None) -> list[IKSolution]:
        """``n`` accepted solutions for random hand positions: uniform in the config's box, or
        drawn by ``targets(rng) -> p_WH`` (3,) (e.g. a scene family's grasp regions,
        :class:`nicol_drake.scene.families.GraspTargets`); raises SamplingError when ``max_attempts``
        draws per solution are all rejected."""
        rng = np.random.default_rng(rng)
        out = []
        lo, hi = np.asarray(self.config.position_lower), np.asarray(self.config.position_upper)
        for _ in range(n):
            for _ in range(self.config.max_attempts):
                sol = self.solve(rng.uniform(lo, hi) if targets is None else targets(rng))
                if sol is not None:
                    out.append(sol)
                    break
            else:
                where = "" if targets is None else " for the scene's grasp targets"
                raise SamplingError(f"SideGraspSampler: no valid IK solution in {self.config.max_attempts} "
                                    f"draws{where}")
        return out

    def with_targets(self, targets) -> "TargetedGraspSampler":
        """This sampler with hand targets from ``targets(rng) -> p_WH`` (``None``: the box)."""
        return TargetedGraspSampler(self, targets)


@dataclass(frozen=True)
class TargetedGraspSampler:
    """A :class:`SideGraspSampler` whose ``sample(rng, n)`` draws hand targets from ``targets``."""

    sampler: SideGraspSampler
    targets: object = None

    def sample(self, rng, n: int = 1) -> list[IKSolution]:
        return self.sampler.sample(rng, n, targets=self.targets)
