"""Collision checking of right-arm configurations and motions: two tiers, certified motions.

* :mod:`.checker`: :class:`CollisionChecker`, the scene and its configurations (two tiers:
  the sphere tier where it can prove the answer, Drake's ``SceneGraphCollisionChecker`` for the
  rest, so :meth:`CollisionChecker.check_configs` equals Drake's own answer);
* :mod:`.certify`: certified paths and trajectories (:class:`PathCertificate`): at least
  ``clearance_floor`` everywhere, proven by conservative advancement;
* :mod:`.sampled`: the sampled checks, which prove nothing between samples;
* :mod:`.diagnostics`: exact clearance and colliding pairs;
* :mod:`.spheres` and :mod:`.kernels`: the sphere model and its compiled kernels;
* :mod:`.line_features`: the query's straight line as features for the learned planners.
"""

from .certify import CERT_STATUSES, SCREEN_STEP, PathCertificate
from .checker import DEFAULT_FLOOR, TIERS, CheckerSettings, CollisionChecker, default_threads, home_is_free
from .paths import DEFAULT_STEP, interpolate_path, path_length

__all__ = ["CollisionChecker", "CheckerSettings", "PathCertificate", "interpolate_path", "path_length",
           "home_is_free", "default_threads", "DEFAULT_STEP", "DEFAULT_FLOOR", "CERT_STATUSES", "SCREEN_STEP", "TIERS"]
