"""The diffusion planner: batched sampling, collision checking, continuation (the paper's
trajectory-generation loop), on top of a trained :class:`KeypointDiffusionModel`.

One query: sample ``batch_size`` 16-step sequences conditioned on (start, goal[, scene]); each
candidate is its start followed by the sequence, cut at the first point within
``goal_tolerance`` of the goal (which is then replaced by the goal itself). All candidates are
certified together (:meth:`CollisionChecker.certify_paths`: a coarse screen in the sphere tier
drops the ones it proves colliding, then conservative advancement proves the rest free or not).
Candidates that are not certified are dropped; those that do not reach the goal continue from
their last point in the next round (up to ``max_rounds``). The shortest certified candidate that
reaches the goal is returned.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, replace

import numpy as np

from ..collision.line_features import line_features
from ..collision.spheres import SphereTier
from ..configs import dataclass_from_dict
from ..errors import ConfigError
from ..learning.sphere_cost import SphereCost
from ..robot import validate_q
from ..validate import boolean, integer, number
from .repair import RepairSettings, repair
from .result import PlanResult, endpoint_reason
from .retreat import RETREAT_WHERE, hand_covered, retreat_configuration

#: How a round's certified candidate is chosen (``DiffusionSettings.selection``).
SELECTIONS = ("first", "shortest")
#: The documented upper bounds of :class:`DiffusionSettings` (plans per round, rounds, attempts).
MAX_SETTINGS = {"batch_size": 4096, "first_batch": 4096, "max_rounds": 100, "attempts": 100}


@dataclass(frozen=True)
class DiffusionSettings:
    """Settings of :class:`DiffusionPlanner`.

    The defaults are the diffusion planner alone's (:data:`ALONE`); the hybrid planner's are
    :data:`HYBRID`. A spec's ``diffusion`` mapping overrides the fields it names of its planner's.

    batch_size: plans sampled per round. sampler: ``ddim`` (``steps`` denoising steps; ``None``:
    the checkpoint's own ``sampling_steps``, 10 unless it is a distilled one-step student) or
    ``ddpm`` (the training schedule's 100 steps, the paper). max_rounds: continuation rounds.
    goal_tolerance: joint-space distance (rad) at which a plan has reached the goal.
    seed: sampling seed (None: a fresh generator per query). The noise of a query is drawn from
    the seed and the query's start and goal (:func:`query_seed`), so a query gets the same plan
    whatever was planned before it (two planners compared on the same queries see the same noise
    where their settings agree). Every candidate segment is
    certified by the checker (its ``clearance_floor``); the shortest certified candidate wins.
    threads: torch's intra-op threads while the network runs (``None``: torch's default, one per
    core). One thread keeps the planning time flat when other processes load the machine, where
    torch's default threads wait on each other (``experiments/bench_latency.py``); the previous
    setting is restored after each query.
    student: a one-step student of the model (a checkpoint made by ``nicol-drake distill`` from
    this model; ``None``: off; ``"auto"``, the default: the shipped student of a shipped
    checkpoint when :func:`~nicol_drake.planning.make_planner` builds the planner -- ``keypoints``
    has ``keypoints_1step`` -- and off otherwise). Each round then samples the student (one network evaluation) and
    finishes its plans with ``refine_steps`` DDIM steps of the model from step ``refine_from``
    of the schedule (:meth:`~nicol_drake.learning.model.KeypointDiffusionModel.refine`):
    ``1 + refine_steps`` evaluations instead of ``steps``.
    repair_steps: when no candidate is certified, the ``repair_candidates`` shortest plans that
    reached the goal get this many gradient steps on the sphere model's penetration cost
    (:mod:`nicol_drake.planning.repair`; 0: off) and are certified again (``times["repair"]``).
    check_student: with a student, ``refine_steps`` > 0 and ``selection="first"``, certify the
    student's own plans first and refine the round only when none of those reaching the goal is
    certified: one network evaluation instead of ``1 + refine_steps`` where the student is right.
    student_checks: with ``check_student``, how many of the student's plans that reach the goal
    are certified (shortest first) before the round is refined.
    retreat: when a query finds no plan, plan again between retreat configurations of its start
    and goal: the hand moved this far (m; 1.5x when that has no solution) towards the robot, its
    orientation kept (:func:`~nicol_drake.planning.retreat.retreat_configuration`, each retreat
    segment certified); the plan is start, retreat, the network's plan, retreat, goal (an end
    without a retreat solution is planned from as it is; when neither end has one, the query
    stays failed). 0: off.
    retreat_where: which failed queries retreat: ``always`` or ``covered`` (only a query with an
    end whose hand is under a cuboid, :func:`~nicol_drake.planning.retreat.hand_covered`: inside
    a shelf's compartment; the others fail at once).
    retreat_first: a query with a covered end is planned between the retreats first, and as it
    is only when that fails, with either ``retreat_where``: the network alone finds its way out
    of a shelf's compartment in few queries.
    time_budget: seconds a query may take (``None``: no limit). Past it the planner starts no
    new round, attempt, retreat or repair and returns ``no_plan_found`` saying so (a round under
    way finishes): failing costs little, and a hybrid's backup starts early.
    attempts: how many times at most a query is planned: while it finds no plan
    (``no_plan_found``), the whole query again (retreats and repair included) with noise of its
    own: attempt ``k`` draws from :func:`query_seed` (``seed``, start, goal, ``k``), so the first
    attempt is the planner's plan whatever ``attempts`` is, and a query solved by it costs no
    more (the retreats' IK is solved again in each attempt: about 0.04 s). The result
    carries every attempt's times and candidates, ``statistics["attempts"]`` the attempts made.
    first_batch: with ``selection="first"``, the first round samples only this many of the
    batch; when none of them survives it, the rest of the batch starts afresh from the start
    (once; it counts as a round). A cheap first try where most queries are easy. ``None``
    (default): the whole batch at once.
    Upper bounds (:data:`MAX_SETTINGS`): ``batch_size`` and ``first_batch`` at most 4096 plans,
    ``max_rounds`` and ``attempts`` at most 100 (more is a typo that would allocate or run
    without end, not a setting).
    traced: run the networks as TorchScript traces (``KeypointDiffusionModel.sample(traced=True)``:
    the same outputs to float rounding, 1.15-1.5x faster per network evaluation on a CPU, where
    Python's per-module overhead is a large share of a small U-Net's time); ``False``: eagerly.
    selection: ``first`` (default): each round, the candidates that reached the goal are
    certified shortest first (:meth:`~nicol_drake.collision.CollisionChecker.first_certified`)
    and the first certified one is returned at once; the others are certified only when none
    is, to continue from. ``shortest``: every candidate of every round is certified and the
    shortest certified plan over all rounds is returned (the paper's loop; it measures the
    in-batch success rate, which ``first`` leaves NaN). Either way the returned plan is
    certified; ``first`` returns the shortest certified candidate of the first round that has one.
    """

    batch_size: int = 32
    sampler: str = "ddim"
    steps: int | None = None
    max_rounds: int = 3
    goal_tolerance: float = 0.1
    seed: int | None = 0
    threads: int | None = 1
    repair_steps: int = 20
    repair_candidates: int = 4
    student: str | None = "auto"
    refine_from: int = 20
    refine_steps: int = 1
    selection: str = "first"
    traced: bool = True
    check_student: bool = False
    student_checks: int = 16
    retreat: float = 0.2
    retreat_where: str = "always"
    retreat_first: bool = True
    first_batch: int | None = None
    attempts: int = 3
    time_budget: float | None = None

    def __post_init__(self):
        number("time_budget", self.time_budget, low=0, low_open=True, high=3600.0, none_ok=True, numpy=False,
               unit="(s)")
        for name in ("traced", "check_student", "retreat_first"):
            boolean(name, getattr(self, name), numpy=False)
        if self.selection not in SELECTIONS:
            raise ConfigError(f"selection: expected one of {SELECTIONS}, got {self.selection!r}")
        if self.sampler not in ("ddim", "ddpm"):
            raise ConfigError(f"sampler: expected 'ddim' or 'ddpm', got {self.sampler!r}")
        for name in ("repair_steps", "repair_candidates"):
            integer(name, getattr(self, name), low=0, numpy=False)
        for name in ("batch_size", "steps", "max_rounds", "student_checks", "first_batch", "attempts"):
            integer(name, getattr(self, name), low=1, high=MAX_SETTINGS.get(name), none_ok=name in ("steps", "first_batch"),
                    numpy=False)
        if not self.goal_tolerance > 0:
            raise ConfigError(f"goal_tolerance: expected > 0, got {self.goal_tolerance!r}")
        if self.sampler == "ddpm" and self.steps is not None:
            raise ConfigError(f"steps: the ddpm sampler runs every step of the training schedule; steps = "
                              f"{self.steps!r} applies to ddim only (use sampler 'ddim' for fewer steps)")
        if self.student is not None and (not isinstance(self.student, str) or not self.student):
            raise ConfigError(f"student: expected a checkpoint name or directory, got {self.student!r}")
        for name in ("refine_from", "refine_steps"):
            integer(name, getattr(self, name), low=0, numpy=False)
        if self.refine_steps > self.refine_from + 1:
            raise ConfigError(f"refine_steps: {self.refine_steps} exceeds refine_from + 1 ({self.refine_from + 1})")
        number("retreat", self.retreat, low=0, numpy=False, what="a distance", unit="(m)")

        if self.retreat_where not in RETREAT_WHERE:
            raise ConfigError(f"retreat_where: expected one of {RETREAT_WHERE}, got {self.retreat_where!r}")
        integer("threads", self.threads, low=1, none_ok=True, numpy=False)

    @classmethod
    def from_dict(cls, d: dict) -> "DiffusionSettings":
        return dataclass_from_dict(cls, d, "diffusion settings")

    def to_dict(self) -> dict:
        return asdict(self)


#: The diffusion planner alone: the paper's batch, every round refined by the model, the retreat
#: (first from covered ends, after a failure from the others) and repair, three attempts: each
#: solves queries the others do not (docs/decisions.md).
ALONE = DiffusionSettings()
#: Inside the hybrid planner: the student's plans certified first, 8 of them in the first round
#: and 24 more from the start when none of those survives; the retreat only for covered ends
#: (a hand under a shelf's board), first; no repair and one attempt, since the numeric backup
#: answers a failed query sooner (docs/decisions.md; ``experiments/bench_hybrid.py``).
HYBRID = replace(ALONE, first_batch=8, check_student=True, retreat_where="covered", repair_steps=0, attempts=1)


def query_seed(seed: int, q_start, q_goal, attempt: int = 0) -> int:
    """The generator seed of one query: a hash of ``seed``, the start and goal's float64 bytes
    and (from the second on) the attempt's number (63 bits)."""
    import hashlib

    h = hashlib.blake2b(digest_size=8)
    h.update(int(seed).to_bytes(16, "little", signed=True))
    if attempt:
        h.update(int(attempt).to_bytes(8, "little"))
    h.update(np.ascontiguousarray(q_start, np.float64).tobytes())
    h.update(np.ascontiguousarray(q_goal, np.float64).tobytes())
    return int.from_bytes(h.digest(), "little") >> 1


def _charged(res: PlanResult, spent: float) -> PlanResult:
    """``res`` with ``spent`` seconds of the retreat stage added to its times."""
    if spent:
        res.times["retreat"] = res.times.get("retreat", 0.0) + spent
        res.times["total"] += spent
    return res


def _merged(before: PlanResult, after: PlanResult, planner) -> PlanResult:
    """``after`` (the later attempt of one query) with the times and candidates of ``before``
    added; statistics from whichever attempt found the plan (``before``'s when none did)."""
    times = {k: before.times.get(k, 0.0) + after.times.get(k, 0.0) for k in set(before.times) | set(after.times)}
    candidates = before.candidates + after.candidates
    if after.success:
        after.times, after.candidates = times, candidates
        return after
    return PlanResult(status=after.status, planner=planner.name, times=times, statistics=dict(before.statistics),
                      clearance_floor=planner.checker.clearance_floor, candidates=candidates,
                      reason=after.reason or before.reason)


def _dedupe(points: np.ndarray, tol: float = 1e-6) -> np.ndarray:
    keep = np.concatenate([[True], np.linalg.norm(np.diff(points, axis=0), axis=1) > tol])
    return points[keep]


class DiffusionPlanner:
    """Plans with a keypoint diffusion model in the scene of ``checker``.

    Args:
        model: a ``KeypointDiffusionModel`` (see :func:`nicol_drake.learning.checkpoint.load_checkpoint`).
        checker: a :class:`~nicol_drake.collision.CollisionChecker`; its scene is planned in.
        settings: :class:`DiffusionSettings`.
    """

    name = "diffusion"

    def __init__(self, model, checker, settings: DiffusionSettings | None = None):
        self.model = model
        self.checker = checker
        self.settings = ALONE if settings is None else settings
        self._cloud_scene = None
        self._cloud = None
        self._repair_cost = None
        self._repair_scene = None
        self._hand_context = None  # (plant, a context of it) for the retreat's hand_covered
        self._deadline = math.inf  # of the query being planned (time_budget)
        self._line_tier = None  # a sphere tier for line features where the checker's is absent or padded
        self.student = None
        if self.settings.student not in (None, "auto"):  # "auto" is resolved by make_planner
            from ..learning.checkpoint import load_checkpoint

            self.student = load_checkpoint(self.settings.student)
            c, t = self.student.config, model.config
            if t.use_point_cloud or c.use_point_cloud:
                raise ConfigError("student: students of point-cloud models are not supported")
            if (c.line_points, c.line_cap) != (t.line_points, t.line_cap):
                raise ConfigError(f"student: it reads line features of {c.line_points} points (cap {c.line_cap}), "
                                  f"the model {t.line_points} (cap {t.line_cap}): a student of another model")
            if (c.horizon, c.action_dim) != (t.horizon, t.action_dim):
                raise ConfigError(f"student: its plans are {c.horizon} x {c.action_dim}, the model's "
                                  f"{t.horizon} x {t.action_dim}")
            if self.settings.refine_from >= t.num_train_timesteps:
                raise ConfigError(f"refine_from: expected < {t.num_train_timesteps} (the model's schedule), "
                                  f"got {self.settings.refine_from}")
        self._warm_up()

    def _warm_up(self) -> None:
        """With ``traced`` (start/goal models): trace the networks and run each traced network
        twice now (TorchScript optimises a graph on its first calls: about 0.6 s a network on
        this CPU), so that the first query plans as fast as the rest."""
        import torch

        s = self.settings
        if not s.traced or getattr(self.model.config, "use_point_cloud", False):
            return
        previous = torch.get_num_threads()
        if s.threads is not None:
            torch.set_num_threads(s.threads)
        try:
            start = torch.zeros(s.batch_size, self.model.config.action_dim)
            goal = torch.full_like(start, 0.1)
            g = torch.Generator().manual_seed(0)
            width = self.model.config.line_feature_dim
            lines = torch.zeros(s.batch_size, width) if width else None
            with torch.no_grad():
                for _ in range(2):  # the networks _plan runs: the student (refined by the model), or the model
                    if self.student is None:
                        self.model.sample(start, goal, steps=1, generator=g, traced=True, line_features=lines)
                        continue
                    out = self.student.sample(start, goal, generator=g, traced=True, line_features=lines)
                    if s.refine_steps:
                        self.model.refine(out, start, goal, t_start=s.refine_from, steps=1, generator=g, traced=True,
                                          line_features=lines)
        finally:
            torch.set_num_threads(previous)

    def _scene_embedding(self):
        """(1, E) embedding of the checker's scene (cached per scene), or None for models
        without point clouds."""
        import torch

        if not getattr(self.model.config, "use_point_cloud", False):
            return None
        scene = self.checker.scene
        if scene is None or not (scene.cuboids or scene.points):
            raise ConfigError("scene: this checkpoint needs the scene's point cloud, but the checker's scene has "
                              "no cuboids or points")
        if self._cloud_scene is not scene:
            cloud = scene.point_cloud(self.model.config.num_points, np.random.default_rng(0))
            with torch.no_grad():
                self._cloud = self.model.embed_scene(torch.from_numpy(cloud)[None])
            self._cloud_scene = scene
        return self._cloud

    def _line_features(self, starts, q_goal):
        """(B, F) line features of the round's queries (:mod:`nicol_drake.collision.line_features`) in the
        checker's scene, or None for models without them; one computation per distinct start."""
        import torch

        config = self.model.config
        if not config.line_points:
            return None

        tier = self.checker.spheres
        if tier is None or tier.padding != 0.0:
            # a Drake-only checker, or one whose spheres are padded (the features of training are
            # the unpadded model's): a sphere tier of its own, on the checker's scene

            if self._line_tier is None:
                self._line_tier = SphereTier(threads=1)
            tier = self._line_tier
            if tier.scene is not self.checker.scene:
                tier.set_scene(self.checker.scene)
        starts = np.asarray(starts, float)
        unique, inverse = np.unique(starts, axis=0, return_inverse=True)
        feats = line_features(tier, unique, np.repeat(np.asarray(q_goal, float)[None], len(unique), axis=0),
                              config.line_points, config.line_cap)
        return torch.from_numpy(feats[np.asarray(inverse).reshape(-1)])

    def plan(self, q_start, q_goal) -> PlanResult:
        import torch

        if self.settings.threads is None:
            return self._attempts(q_start, q_goal)
        previous = torch.get_num_threads()
        torch.set_num_threads(self.settings.threads)
        try:
            return self._attempts(q_start, q_goal)
        finally:
            torch.set_num_threads(previous)

    def _expired(self) -> bool:
        return time.perf_counter() > self._deadline

    def _attempts(self, q_start, q_goal) -> PlanResult:
        """:meth:`_plan_or_retreat` until a plan is found, up to ``attempts`` times, each attempt
        with noise of its own, within ``time_budget``."""
        budget = self.settings.time_budget
        self._deadline = math.inf if budget is None else time.perf_counter() + budget
        res = None
        for attempt in range(self.settings.attempts):
            if res is not None and self._expired():
                break
            now = self._plan_or_retreat(q_start, q_goal, attempt)
            res = now if res is None else _merged(res, now, self)
            res.statistics["attempts"] = attempt + 1
            if res.status != "no_plan_found":
                break
        if res.status == "no_plan_found" and self._expired():
            res.reason = (f"stopped at its {budget:g} s time budget after {res.statistics['attempts']} attempt(s)"
                          + (f": {res.reason}" if res.reason else ""))
        return res

    def _plan_or_retreat(self, q_start, q_goal, attempt: int = 0) -> PlanResult:
        """:meth:`_plan`, then (``retreat`` > 0, no plan found) the same between retreats; with
        ``retreat_first``, a query with a covered end between the retreats first. The covered
        test and the retreats' IK count as ``times["retreat"]``."""
        s = self.settings
        d = s.retreat or 0.0
        if d <= 0:
            return self._plan(q_start, q_goal, attempt)
        q_start, q_goal = validate_q(q_start, "q_start"), validate_q(q_goal, "q_goal")
        covered, spent = None, 0.0  # whether an end is covered: tested once, when first needed
        if s.retreat_first:
            t = time.perf_counter()
            covered = self._covered(q_start, q_goal)
            if covered and self.checker.check_configs(np.array([q_start, q_goal])).all():
                a, b = self._retreats(q_start, q_goal, d)
                spent = time.perf_counter() - t
                if a is not q_start or b is not q_goal:
                    res = self._between(q_start, q_goal, a, b, d, spent, attempt)
                    if res.success or self._expired():
                        return res
                    return _merged(res, self._plan(q_start, q_goal, attempt), self)
            spent = time.perf_counter() - t
        first = _charged(self._plan(q_start, q_goal, attempt), spent)
        if first.status != "no_plan_found" or (covered and s.retreat_first) or self._expired():
            return first  # (with a covered end first, that retreat was tried)
        t = time.perf_counter()
        if s.retreat_where == "covered" and covered is None:
            covered = self._covered(q_start, q_goal)
        a, b = (q_start, q_goal) if s.retreat_where == "covered" and not covered else self._retreats(q_start, q_goal, d)
        spent = time.perf_counter() - t
        if a is q_start and b is q_goal:
            return _charged(first, spent)
        return _merged(first, self._between(q_start, q_goal, a, b, d, spent, attempt), self)

    def _covered(self, q_start, q_goal) -> bool:
        """Whether the hand is covered at either end (:func:`~nicol_drake.planning.retreat.hand_covered`,
        in one plant context kept for it)."""

        plant = self.checker.model.plant
        if self._hand_context is None or self._hand_context[0] is not plant:
            self._hand_context = (plant, plant.CreateDefaultContext())
        context = self._hand_context[1]
        return hand_covered(self.checker, q_start, context=context) or hand_covered(self.checker, q_goal,
                                                                                     context=context)

    def _retreats(self, q_start, q_goal, d):
        """The retreat configuration of each end (valid ends), or the end itself where it has none."""

        ends = []
        for q in (q_start, q_goal):
            r = retreat_configuration(self.checker, q, distances=(d, 1.5 * d))[0]
            ends.append(q if r is None else r)
        return ends

    def _between(self, q_start, q_goal, a, b, d, spent, attempt: int = 0) -> PlanResult:
        """The network's plan from ``a`` to ``b`` as the plan start, a, ..., b, goal (start -> a
        and b -> goal were certified by :func:`retreat_configuration`, a -> b by :meth:`_plan`)."""
        inner = _charged(self._plan(a, b, attempt), spent)
        if not inner.success:
            return inner
        keypoints = _dedupe(np.vstack([q_start[None], inner.keypoints, q_goal[None]]))
        return PlanResult(status="success", keypoints=keypoints, planner=self.name, times=inner.times,
                          statistics={**inner.statistics, "retreat": d}, certified=True,
                          clearance_floor=self.checker.clearance_floor, candidates=inner.candidates)

    def _plan(self, q_start, q_goal, attempt: int = 0) -> PlanResult:
        """One attempt (its noise: ``attempt``) of the query, without retreats."""
        import torch

        s = self.settings
        t0 = time.perf_counter()
        q_start = validate_q(q_start, "q_start")
        q_goal = validate_q(q_goal, "q_goal")
        times = {"inference": 0.0, "collision": 0.0}

        candidates: list = []

        def done(status, keypoints=None, rate=float("nan"), rounds=0, reason=""):
            times["total"] = time.perf_counter() - t0
            return PlanResult(status=status, keypoints=np.zeros((0, 8)) if keypoints is None else keypoints,
                              planner=self.name, times=dict(times),
                              statistics={"rounds": rounds, "in_batch_success_rate": rate},
                              certified=status == "success", clearance_floor=self.checker.clearance_floor,
                              candidates=candidates, reason=reason)

        valid = self.checker.check_configs(np.array([q_start, q_goal]))  # one batched call
        if not valid[0]:
            return done("start_invalid", reason=endpoint_reason(self.checker, q_start, "start"))
        if not valid[1]:
            return done("goal_invalid", reason=endpoint_reason(self.checker, q_goal, "goal"))
        generator = torch.Generator()
        if s.seed is not None:
            generator.manual_seed(query_seed(s.seed, q_start, q_goal, attempt))
        else:
            generator.seed()
        B = s.batch_size
        # with first_batch, the first round samples that many; when none of them survives, the
        # rest of the batch starts afresh from q_start (once)
        first = min(s.first_batch, B) if s.first_batch and s.selection == "first" else B
        prefixes = [q_start[None].copy() for _ in range(B)]
        alive = np.arange(B) < first
        reached = np.zeros(B, bool)
        goal = torch.from_numpy(np.repeat(q_goal[None], B, axis=0)).float()
        rounds = 0
        failed: list[np.ndarray] = []
        while rounds < s.max_rounds and not (rounds and self._expired()):
            active = np.flatnonzero(alive & ~reached)
            if not active.size and first < B and not (alive & reached).any():
                alive[first:], first = True, B
                active = np.flatnonzero(alive & ~reached)
            if not active.size:
                break
            rounds += 1  # rounds that sampled
            starts = torch.from_numpy(np.array([prefixes[b][-1] for b in active])).float()
            goal_b = goal[: len(active)]
            t = time.perf_counter()
            with torch.no_grad():
                emb = self._scene_embedding()
                lines = self._line_features(starts.numpy(), q_goal)
                if self.student is not None:
                    out = self.student.sample(starts, goal_b, generator=generator, traced=s.traced,
                                              line_features=lines)
                    if s.refine_steps and s.check_student and s.selection == "first":
                        times["inference"] += time.perf_counter() - t
                        won = self._accept_student(out, prefixes, active, q_goal, rounds, candidates, times)
                        if won >= 0:  # a certified plan from the student alone: no refinement
                            alive[:] = False
                            alive[won] = reached[won] = True
                            break
                        t = time.perf_counter()
                    if s.refine_steps:
                        out = self.model.refine(out, starts, goal_b, t_start=s.refine_from,
                                                steps=s.refine_steps, generator=generator, traced=s.traced,
                                                line_features=lines)
                else:
                    out = self.model.sample(starts, goal_b, sampler=s.sampler, scene_embedding=emb,
                                            steps=s.steps if s.sampler == "ddim" else None, generator=generator,
                                            traced=s.traced, line_features=lines)
            times["inference"] += time.perf_counter() - t
            segments, reach = self._cut(out, prefixes, active, q_goal)
            reached[active[reach]] = True
            t = time.perf_counter()
            if s.selection == "first":
                ok = self._certify_first(segments, prefixes, active, reached)
            else:
                ok = self.checker.check_paths(segments)
            times["collision"] += time.perf_counter() - t
            for k, b in enumerate(active):
                candidates.append((segments[k], rounds, bool(ok[k] == 1)))
                if ok[k] == 1:
                    prefixes[b] = np.vstack([prefixes[b], segments[k][1:]])
                else:
                    if reached[b] and ok[k] == 0:  # a whole plan to the goal, not certified: repairable
                        failed.append(_dedupe(np.vstack([prefixes[b], segments[k][1:]])))
                    alive[b] = False
                    reached[b] = False
            if s.selection == "first" and (alive & reached).any():
                break
        success = np.flatnonzero(alive & reached)
        # with selection "first" only a round's first certified plan is known: no in-batch rate
        rate = len(success) / B if s.selection == "shortest" else float("nan")
        if not success.size:
            repair_tried = self._can_repair(failed)
            repaired = self._repair(failed, q_start, q_goal, times)
            if repaired is not None:
                return done("success", repaired, rate=0.0, rounds=rounds)
            return done("no_plan_found", rate=0.0, rounds=rounds,
                        reason=f"no candidate of {rounds} round(s) of {B} reached the goal certified"
                               + (" (repair tried)" if repair_tried else ""))
        # every segment of a surviving candidate was certified, and it runs from q_start exactly
        # to q_goal exactly: the shortest is a certified plan as it stands
        lengths = [np.linalg.norm(np.diff(prefixes[b], axis=0), axis=1).sum() for b in success]
        return done("success", prefixes[success[int(np.argmin(lengths))]], rate=rate, rounds=rounds)

    def _cut(self, out, prefixes, active, q_goal):
        """The round's candidate segments from the network's plans ``out`` (len(active), H, 8):
        each from its candidate's last point through the plan, cut at the first point within
        ``goal_tolerance`` of the goal, which is replaced by the goal. Returns (segments, reach),
        ``reach[k]`` when segment ``k`` ends at the goal."""
        out = out.double().numpy()
        seqs = np.concatenate([np.array([prefixes[b][-1] for b in active])[:, None], out], axis=1)
        near = np.linalg.norm(seqs - q_goal, axis=2) <= self.settings.goal_tolerance
        reach = near.any(axis=1)
        first = np.where(reach, near.argmax(axis=1), seqs.shape[1])
        segments = []
        for k in range(len(active)):
            seq = seqs[k]
            if reach[k]:
                seq = np.vstack([seq[: max(first[k], 1)], q_goal[None]])
            segments.append(_dedupe(seq))
        return segments, reach

    def _accept_student(self, out, prefixes, active, q_goal, rounds, candidates, times) -> int:
        """``check_student``: the batch index of the shortest-first certified student plan that
        reaches the goal (its prefix extended to the goal), or -1 to refine the round's plans."""
        segments, reach = self._cut(out, prefixes, active, q_goal)
        goal_k = np.flatnonzero(reach)
        if not goal_k.size:
            return -1
        t = time.perf_counter()
        order, hit = self._shortest_certified(segments, prefixes, active, goal_k, self.settings.student_checks)
        times["collision"] += time.perf_counter() - t
        if hit < 0:
            return -1
        k = order[hit]
        b = int(active[k])
        candidates.append((segments[k], rounds, True))
        prefixes[b] = np.vstack([prefixes[b], segments[k][1:]])
        return b

    def _shortest_certified(self, segments, prefixes, active, ks, limit=None) -> tuple[list[int], int]:
        """Candidates ``ks`` in order of plan length (the ``limit`` shortest), and the position in
        that order of the one :meth:`CollisionChecker.first_certified` returns (-1: none)."""
        lengths = [float(np.linalg.norm(np.diff(np.vstack([prefixes[active[k]], segments[k][1:]]), axis=0),
                                        axis=1).sum()) for k in ks]
        order = [int(ks[i]) for i in np.argsort(lengths, kind="stable")][:limit]
        return order, self.checker.first_certified([segments[k] for k in order])

    def _certify_first(self, segments, prefixes, active, reached) -> np.ndarray:
        """Per segment of a round (``selection="first"``): 1 certified, 0 not, -1 not checked.
        The segments that reach the goal are tried shortest plan first; the first certified one
        ends the round (what comes after it in that order, and the segments that do not reach
        the goal, stay unchecked). When none is certified, the segments that do not reach the
        goal are certified together, to continue from."""
        ok = np.full(len(segments), -1)
        goal_k = [k for k, b in enumerate(active) if reached[b]]
        if goal_k:
            order, hit = self._shortest_certified(segments, prefixes, active, goal_k)
            if hit >= 0:
                ok[order[:hit]] = 0
                ok[order[hit]] = 1
                return ok
            ok[goal_k] = 0
        rest = [k for k, b in enumerate(active) if not reached[b]]
        if rest:
            ok[rest] = self.checker.check_paths([segments[k] for k in rest])
        return ok

    def _can_repair(self, failed) -> bool:
        """Whether :meth:`_repair` runs on these uncertified plans (repair on, a sphere tier,
        time left in the budget)."""
        return bool(self.settings.repair_steps and failed and self.checker.spheres is not None
                    and not self._expired())

    def _repair(self, failed, q_start, q_goal, times):
        """Repair the ``repair_candidates`` shortest uncertified plans (when repair is on); the
        first of them that is then certified, or None."""
        s = self.settings
        if not self._can_repair(failed):
            return None

        t = time.perf_counter()
        failed = sorted(failed, key=lambda c: float(np.linalg.norm(np.diff(c, axis=0), axis=1).sum()))
        if self._repair_cost is None or self._repair_scene is not self.checker.scene:
            self._repair_cost = SphereCost(self.checker.spheres)
            self._repair_scene = self.checker.scene
        proposals = repair(self.checker.spheres, failed[: s.repair_candidates], RepairSettings(steps=s.repair_steps),
                           self._repair_cost)
        times["repair"] = time.perf_counter() - t
        t = time.perf_counter()
        chosen = None
        for cand in proposals:
            cand = _dedupe(cand)
            cand[0], cand[-1] = q_start, q_goal
            if self.checker.check_path(cand):
                chosen = cand
                break
        times["collision"] += time.perf_counter() - t
        return chosen
