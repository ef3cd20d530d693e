"""Reading a dataset: its manifest and its shards, checksums verified."""

from __future__ import annotations

from pathlib import Path

from ..errors import FormatError
from ..io import read_json
from .config import DATASET_FORMAT_VERSION
from .storage import read_shard, sha256_file


def load_manifest(data_dir) -> dict:
    path = Path(data_dir) / "manifest.json"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no dataset manifest (run nicol-drake generate-data first)")

    manifest = read_json(path, "manifest")
    if manifest.get("format_version") != DATASET_FORMAT_VERSION:
        raise FormatError(f"{path}: format_version {manifest.get('format_version')!r}, expected "
                          f"{DATASET_FORMAT_VERSION}")
    return manifest


def iter_shards(data_dir, *, verify: bool = True, partial: bool = False, manifest: dict | None = None):
    """Yield (arrays, record) for each shard of a complete dataset, checksums verified.

    ``partial``: a dataset still being generated (or stopped) yields the shards its manifest
    lists so far (each shard is written whole before the manifest names it). ``manifest``: the
    manifest already read (the shards it lists are the ones read)."""
    data_dir = Path(data_dir)
    manifest = load_manifest(data_dir) if manifest is None else manifest
    if not manifest.get("complete") and not partial:
        raise FormatError(f"{data_dir}: the dataset is incomplete ({len(manifest.get('shards', []))} of "
                          f"{manifest.get('num_shards')} shards); run the same generate-data command again "
                          "(or read the shards written so far: partial=True, --partial)")
    for record in manifest["shards"]:
        path = data_dir / record["file"]
        if verify and sha256_file(path) != record["file_sha256"]:
            raise FormatError(f"{path}: checksum mismatch (truncated or corrupt shard); run generate-data "
                              "again to regenerate it")
        arrays, _ = read_shard(path)
        yield arrays, record


__all__ = ["load_manifest", "iter_shards"]
