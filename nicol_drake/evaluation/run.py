"""Running the evaluation: every variant and shoot-out planner on the same test queries, every
success re-checked independently."""

from __future__ import annotations

import json
import logging
import time
from dataclasses import asdict
from pathlib import Path

from ..collision import CheckerSettings
from ..errors import ConfigError
from ..io import atomic_write_text
from ..perception import PerceptionSettings
from ..planning.registry import PlannerSpec, make_planner
from ..robot.model import LOOK
from ..scene import Scene
from .config import SHOOTOUT, VARIANTS, EvalConfig, shootout_specs
from .metrics import (
    family_indices,
    shootout_metrics,
    shootout_metrics_by_family,
    variant_metrics,
    variant_metrics_by_family,
)
from .queries import select_queries
from .report import _plots, format_markdown

logger = logging.getLogger(__name__)


class _Recheck:
    """An independent check of every success: it must be certified, and Drake alone (no sphere
    tier) must find every sample of it free at ``step`` rad in the query's true scene (set by
    :func:`_run` before each query)."""

    def __init__(self, checker, step):
        self.checker, self.step, self.failed, self.uncertified = checker, step, 0, 0

    def ok(self, res) -> bool:
        if not res.success:
            return False
        if not res.certified:
            self.uncertified += 1
            return False
        if self.checker.check_paths_sampled([res.keypoints], self.step)[0]:
            return True
        self.failed += 1
        return False


def _run(planner, checker, queries, n, recheck: _Recheck, perceive=None):
    """Plan the first ``n`` queries; ``perceive(scene, q_start, q_goal) -> scene`` replaces each true
    scene by what the planner is given (a camera's view); the re-check always has the truth."""
    rows = []
    for i in range(n):
        scene = queries["scenes"][int(queries["scene_index"][i])]
        recheck.checker.set_scene(scene)
        checker.set_scene(scene if perceive is None else perceive(scene, queries["start"][i], queries["goal"][i]))
        res = planner.plan(queries["start"][i], queries["goal"][i])
        rows.append({"success": recheck.ok(res), "status": res.status, "length": res.length,
                     "rate": res.statistics.get("in_batch_success_rate", float("nan")),
                     "times": dict(res.times), "planner": res.planner, "candidates": res.candidates})
    return rows


def _shootout(shootout, config: EvalConfig, checkpoint) -> dict:
    """Labelled specs from ``shootout``: labels of :func:`shootout_specs` or a dict of specs."""
    if isinstance(shootout, dict):
        return dict(shootout)
    specs = shootout_specs(config, checkpoint)
    unknown = [name for name in shootout if name not in SHOOTOUT]
    if unknown:
        raise ConfigError(f"shootout: unknown planner(s) {unknown}; expected some of {list(SHOOTOUT)}")
    return {name: specs[name] for name in shootout}


def evaluate(data_dir, out_dir, *, variants: dict[str, str] | None = None, shootout=SHOOTOUT,
             shootout_checkpoint: str | None = None, extra_shootout: dict | None = None,
             config: EvalConfig | None = None, progress: bool = True) -> dict:
    """Run the evaluation; writes ``report.json``, ``report.md`` and PNG plots to ``out_dir``.

    Args:
        variants: label -> checkpoint of the diffusion variants (default :data:`VARIANTS`).
        shootout: labels of :func:`shootout_specs` (default :data:`SHOOTOUT`), or a dict of
            label -> :class:`~nicol_drake.planning.PlannerSpec` to compare any planners.
        shootout_checkpoint: checkpoint of the learned shoot-out rows (default: the planners'
            default, :data:`~nicol_drake.planning.DEFAULT_CHECKPOINT`).
        extra_shootout: label -> :class:`~nicol_drake.planning.PlannerSpec` rows added after
            those of ``shootout`` (e.g. a hybrid with another checkpoint).
    """

    config = config or EvalConfig()
    variants = VARIANTS if variants is None else variants
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    queries = select_queries(data_dir, config)
    n = len(queries["start"])
    # every edge and every returned plan is certified; successes are re-checked by Drake alone
    checker = config.collision.make_checker()
    # the independent re-check: Drake alone, the true geometry (no padding), sampled
    recheck = _Recheck(CheckerSettings(tier="drake").make_checker(threads=2), config.recheck_step)
    ddim = config.diffusion
    rnd = queries["random"]
    perceive = None
    if config.perceive is not None:
        from ..systems.camera import perceive_scene  # loads Drake's systems

        settings = PerceptionSettings(unknown=config.unknown)

        cameras = config.depth_cameras()

        earlier = (LOOK,) if config.look else ()

        def perceive(scene, q_start, q_goal):
            return Scene(points=perceive_scene(scene, q_start, settings, cameras=cameras, earlier=earlier,
                                               focus=(q_start, q_goal)).sets)

    report = {"config": asdict(config), "data": str(data_dir), "queries": int(rnd.sum()),
              "queries_by_family": {f: int(rnd[idx].sum()) for f, idx in family_indices(queries, n).items()},
              "queries_hard": int(queries["hard"].sum()), "queries_blocked": int((queries["blocked"] & rnd).sum()),
              "queries_direct": int((queries["direct"] & rnd).sum()), "variants": {}, "shootout": {}}
    example = None
    for name, ckpt in variants.items():
        t = time.perf_counter()
        planner = make_planner(PlannerSpec("diffusion", str(ckpt), diffusion=ddim), checker)
        rows = _run(planner, checker, queries, n, recheck, perceive)
        report["variants"][name] = {"checkpoint": str(ckpt), **variant_metrics(rows, queries),
                                    "by_family": variant_metrics_by_family(rows, queries),
                                    "seconds": time.perf_counter() - t}
        if example is None:
            pick = next((i for i in range(n) if queries["blocked"][i] and rows[i]["candidates"]), 0)
            example = (name, pick, rows[pick]["candidates"])
        logger.info("variant %s: %s", name, report["variants"][name]["success_all"])
        if progress:
            print(f"[evaluate] {name}: success {report['variants'][name]['success_all']['rate']:.3f} "
                  f"({time.perf_counter() - t:.0f} s)", flush=True)

    m = min(config.shootout_queries, int(rnd.sum()))
    ckpt = None if shootout_checkpoint is None else str(shootout_checkpoint)
    specs = {**_shootout(shootout, config, ckpt), **(extra_shootout or {})}
    shoot_rows = {}
    if specs and m:
        for name, spec in specs.items():
            planner = make_planner(spec, checker)
            t = time.perf_counter()
            shoot_rows[name] = _run(planner, checker, queries, m, recheck, perceive)
            if progress:
                print(f"[evaluate] shoot-out {name}: {time.perf_counter() - t:.0f} s", flush=True)
        label = None if ckpt is None else str(ckpt)
        report["shootout"] = shootout_metrics(shoot_rows, queries["blocked"][:m], label)
        report["shootout_by_family"] = shootout_metrics_by_family(shoot_rows, queries, label)
    report["dense_recheck_failures"] = recheck.failed
    report["uncertified_successes"] = recheck.uncertified

    atomic_write_text(out / "report.json", json.dumps(report, indent=1))
    atomic_write_text(out / "report.md", format_markdown(report))
    _plots(report, example, out)
    return report
