"""Reading a dataset: its manifest and its shards, checksums verified."""

from __future__ import annotations

from pathlib import Path

from ..errors import FormatError
from .config import DATASET_FORMAT_VERSION
from .storage import read_shard, sha256_file


def load_manifest(data_dir) -> dict:
    path = Path(data_dir) / "manifest.json"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no dataset manifest (run nicol-drake generate-data first)")
    from ..io import read_json

    manifest = read_json(path, "manifest")
    if manifest.get("format_version") != DATASET_FORMAT_VERSION:
        raise FormatError(f"{path}: format_version {manifest.get('format_version')!r}, expected "
                          f"{DATASET_FORMAT_VERSION}")
    return manifest


def iter_shards(data_dir, *, verify: bool = True):
    """Yield (arrays, record) for each shard of a complete dataset, checksums verified."""
    data_dir = Path(data_dir)
    manifest = load_manifest(data_dir)
    if not manifest.get("complete"):
        raise FormatError(f"{data_dir}: the dataset is incomplete; run the same generate-data command again")
    for record in manifest["shards"]:
        path = data_dir / record["file"]
        if verify and sha256_file(path) != record["file_sha256"]:
            raise FormatError(f"{path}: checksum mismatch (truncated or corrupt shard); run generate-data "
                              "again to regenerate it")
        arrays, _ = read_shard(path)
        yield arrays, record


__all__ = ["load_manifest", "iter_shards"]
