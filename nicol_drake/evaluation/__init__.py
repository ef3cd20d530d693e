"""Offline evaluation on the held-out test scenes: the paper's tables for each model variant,
and the planners side by side on the same queries.

Every plan counted as a success must be certified (clearance >= the checker's floor along every
segment) and is then re-checked, independently, by Drake alone at ``recheck_step`` (0.0005 rad);
the report states how many successes were not certified or failed that check (both must be 0:
such a plan is counted as a failure).

Modules: :mod:`.config` (what runs), :mod:`.queries` (which test queries), :mod:`.metrics` (the
metrics registry: a new metric is one function), :mod:`.run` (running it), :mod:`.report`
(Markdown and plots).
"""

from .config import PAPER_NAMES, REPAIR_STEPS, SHOOTOUT, VARIANTS, EvalConfig, shootout_specs
from .metrics import VARIANT_METRICS, Rows, shootout_metrics, variant_metric, variant_metrics
from .queries import select_queries
from .report import format_markdown
from .run import evaluate

__all__ = ["EvalConfig", "evaluate", "select_queries", "shootout_specs", "shootout_metrics", "variant_metrics",
           "variant_metric", "VARIANT_METRICS", "Rows", "format_markdown", "VARIANTS", "PAPER_NAMES", "SHOOTOUT", "REPAIR_STEPS"]
