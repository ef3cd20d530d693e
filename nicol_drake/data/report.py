"""Dataset statistics: the paper's Table 1 (aggregated angular distance per split), the
keypoint-count histogram, the share of hard and of direct plans, planner timings."""

from __future__ import annotations

import numpy as np

from .config import SPLITS
from .reader import iter_shards, load_manifest
from .representations import HARD_MIN_KEYPOINTS


def _stats(x: np.ndarray) -> dict:
    if not len(x):
        return {"mean": None, "variance": None, "max": None, "min": None}
    return {"mean": float(x.mean()), "variance": float(x.var()), "max": float(x.max()), "min": float(x.min())}


def dataset_report(data_dir) -> dict:
    cols = {k: [] for k in ("split", "angular", "length", "nkp", "blocked", "direct", "ptime", "ttime", "nfix")}
    for arrays, _ in iter_shards(data_dir):
        split = arrays["scenes/split"][arrays["plans/scene"]]
        off = arrays["plans/path_offsets"]
        foff = arrays["plans/fixed_step_offsets"]
        cols["split"].append(split)
        cols["angular"].append(arrays["plans/angular_distance"])
        cols["length"].append(arrays["plans/length"])
        cols["nkp"].append(arrays["plans/num_keypoints"])
        cols["blocked"].append(arrays["plans/blocked"])
        cols["direct"].append(np.diff(off) == 2)
        cols["ptime"].append(arrays["timing/planning_time"] + arrays["timing/simplification_time"])
        cols["ttime"].append(arrays["timing/total_time"])
        cols["nfix"].append(np.diff(foff))
    c = {k: np.concatenate(v) if v else np.zeros(0) for k, v in cols.items()}
    manifest = load_manifest(data_dir)
    out = {"counts": manifest["counts"], "blocked_fraction_config": manifest["blocked_fraction"], "splits": {}}
    for s, name in enumerate(SPLITS):
        m = c["split"] == s
        nkp = c["nkp"][m].astype(int)
        hist = np.bincount(nkp, minlength=HARD_MIN_KEYPOINTS + 1) if len(nkp) else np.zeros(0, int)
        out["splits"][name] = {
            "plans": int(m.sum()),
            "angular_distance": _stats(c["angular"][m]),
            "path_length": _stats(c["length"][m]),
            "keypoint_histogram": {str(k): int(v) for k, v in enumerate(hist) if v},
            "fraction_hard": float((nkp >= HARD_MIN_KEYPOINTS).mean()) if len(nkp) else None,
            "fraction_direct": float(c["direct"][m].mean()) if m.any() else None,
            "non_direct_queries": int((~c["direct"][m]).sum()),
            "fraction_blocked": float(c["blocked"][m].mean()) if m.any() else None,
            "fixed_step_points": _stats(c["nfix"][m].astype(float)),
            "planning_seconds_per_plan": _stats(c["ttime"][m]),
        }
    return out


def format_report(report: dict) -> str:
    """Markdown tables of a :func:`dataset_report`."""
    lines = ["| split | plans | angular distance mean | var | max | min | hard (>4 keypoints) | direct | blocked |",
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    for name, s in report["splits"].items():
        a = s["angular_distance"]
        if not s["plans"]:
            lines.append(f"| {name} | 0 | | | | | | | |")
            continue
        lines.append(f"| {name} | {s['plans']} | {a['mean']:.2f} | {a['variance']:.2f} | {a['max']:.2f} | "
                     f"{a['min']:.2f} | {100 * s['fraction_hard']:.1f}% | {100 * s['fraction_direct']:.1f}% | "
                     f"{100 * s['fraction_blocked']:.1f}% |")
    lines += ["", "| split | keypoint-count histogram (count: plans) |", "| --- | --- |"]
    for name, s in report["splits"].items():
        lines.append(f"| {name} | " + ", ".join(f"{k}: {v}" for k, v in s["keypoint_histogram"].items()) + " |")
    return "\n".join(lines)
