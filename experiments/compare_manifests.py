"""Compare two generated datasets shard by shard: how many shards hold the same plans.

A shard's ``content_sha256`` (in the manifest) hashes its deterministic arrays, not the zip
file (whose bytes carry write times), so two runs of the same command match where they made
the same plans. Run: ``python experiments/compare_manifests.py A/manifest.json B/manifest.json``
(either may be a checkpoint's ``dataset_manifest.json``).
"""

from __future__ import annotations

import argparse
import json


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("a")
    ap.add_argument("b")
    args = ap.parse_args()
    a, b = (json.load(open(path)) for path in (args.a, args.b))
    from nicol_drake.data.config import DatasetConfig

    if DatasetConfig.from_dict(a["config"]) != DatasetConfig.from_dict(b["config"]):
        diff = sorted(k for k in a["config"] if a["config"][k] != b["config"].get(k))
        print(f"configs differ in {diff}")
    sa, sb = ({s["shard"]: s["content_sha256"] for s in m["shards"]} for m in (a, b))
    common = sorted(set(sa) & set(sb))
    differ = [k for k in common if sa[k] != sb[k]]
    print(f"{len(common) - len(differ)} of {len(common)} common shards hold the same plans"
          + (f"; differing: {differ}" if differ else ""))


if __name__ == "__main__":
    main()
