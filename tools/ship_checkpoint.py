"""Copy a run's checkpoint into ``models/checkpoints/NAME`` with the manifest of the data it was
trained on, then seal it (file hashes, reference sample; ``tools/seal_checkpoint.py``).

The manifest is the run's own ``dataset_manifest.json`` when it wrote one (``train`` and
``distill`` do), else it is rebuilt from the datasets' current manifests and the shards the
run's ``config.json`` records (``extra.dataset_shards``, for runs on partial datasets); either way
its SHA-256 must equal the recorded ``extra.dataset_manifest_hash``.

    python tools/ship_checkpoint.py runs/families_mix/keypoints_ft2/final keypoints_families
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from nicol_drake.data.dataset import _hash


def rebuilt_manifest(extra: dict) -> dict:
    dirs = extra["dataset"] if isinstance(extra["dataset"], list) else [extra["dataset"]]
    manifests = []
    for d in dirs:
        m = json.loads((Path(d) / "manifest.json").read_text())
        read = extra.get("dataset_shards", {}).get(d)
        if read is not None and not read["complete"]:
            records = {r["shard"]: r for r in m["shards"]}
            m = {**m, "shards": [records[i] for i in read["shards"]], "complete": False}
            m["counts"] = {k: sum(r[k] for r in m["shards"]) for k in ("failures", "plans", "scenes")}
        manifests.append(m)
    return manifests[0] if len(manifests) == 1 else {"datasets": manifests}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("checkpoint", help="the run's checkpoint directory (e.g. RUN/final)")
    ap.add_argument("name", help="the shipped name (models/checkpoints/NAME is replaced)")
    args = ap.parse_args()
    from nicol_drake.learning.checkpoint import load_checkpoint, seal_checkpoint
    from nicol_drake.resources import models_dir

    src = Path(args.checkpoint)
    extra = json.loads((src / "config.json").read_text())["extra"]
    own = [p for p in (src / "dataset_manifest.json", src.parent / "dataset_manifest.json") if p.is_file()]
    manifest = json.loads(own[0].read_text()) if own else rebuilt_manifest(extra)
    if _hash(manifest) != extra["dataset_manifest_hash"]:
        raise SystemExit(f"{src}: the dataset manifest does not match the hash its config.json records")
    dst = models_dir() / "checkpoints" / args.name
    tmp = dst.with_name(args.name + ".tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    for f in ("config.json", "model.safetensors"):
        shutil.copy2(src / f, tmp / f)
    (tmp / "dataset_manifest.json").write_text(json.dumps(manifest, indent=1, sort_keys=True) + "\n")
    shutil.rmtree(dst, ignore_errors=True)
    tmp.rename(dst)
    seal_checkpoint(dst)
    load_checkpoint(dst)  # verifies
    print(f"shipped {src} as {dst}")


if __name__ == "__main__":
    main()
