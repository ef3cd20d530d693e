"""Shards on disk: one zarr ZipStore file per shard (blosc-zstd compressed arrays), written
atomically, with a sidecar JSON holding its checksums.

* ``file_sha256``: of the shard file's bytes; a truncated or corrupt shard fails it.
* ``content_sha256``: of the deterministic arrays only (not timings), the same for the same
  config and seed whatever the number of workers.
Ragged arrays (paths of different lengths) are stored flat with an ``*_offsets`` array (P+1).
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

import numpy as np

from ..errors import FormatError

SHARD_FORMAT_VERSION = 1


def sha256_bytes(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def sha256_file(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def content_sha256(arrays: dict[str, np.ndarray], exclude_prefix: str = "timing/") -> str:
    h = hashlib.sha256()
    for name in sorted(arrays):
        if name.startswith(exclude_prefix):
            continue
        a = np.ascontiguousarray(arrays[name])
        h.update(name.encode())
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def encode_shard(arrays: dict[str, np.ndarray], attrs: dict) -> bytes:
    """The bytes of a zarr ZipStore holding ``arrays`` (names may contain '/') and ``attrs``."""
    import zarr
    import zarr.storage

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "shard.zarr.zip")
        store = zarr.storage.ZipStore(path, mode="w")
        root = zarr.open_group(store=store, mode="w",
                               attributes={"shard_format_version": SHARD_FORMAT_VERSION, **attrs})
        codec = zarr.codecs.BloscCodec(cname="zstd", clevel=5, shuffle="shuffle")
        for name, a in sorted(arrays.items()):
            a = np.ascontiguousarray(a)
            arr = root.create_array(name, shape=a.shape, dtype=a.dtype,
                                    chunks=a.shape if a.size else None, compressors=codec)
            if a.size:
                arr[...] = a
        store.close()
        return Path(path).read_bytes()


def read_shard(path) -> tuple[dict[str, np.ndarray], dict]:
    """(arrays, attrs) of a shard file; :class:`FormatError` when it is unreadable."""
    import zarr
    import zarr.storage

    try:
        store = zarr.storage.ZipStore(str(path), mode="r")
        root = zarr.open_group(store=store, mode="r")
        attrs = dict(root.attrs)
        arrays = {}

        def visit(group, prefix):
            for name, member in group.members():
                if isinstance(member, zarr.Group):
                    visit(member, f"{prefix}{name}/")
                else:
                    arrays[f"{prefix}{name}"] = member[...]

        visit(root, "")
        store.close()
    except FormatError:
        raise
    except Exception as exc:  # zarr/zipfile raise many types for a damaged file
        raise FormatError(f"{path}: unreadable shard ({type(exc).__name__}: {exc})") from exc
    if attrs.get("shard_format_version") != SHARD_FORMAT_VERSION:
        raise FormatError(f"{path}: shard_format_version {attrs.get('shard_format_version')!r}, "
                          f"expected {SHARD_FORMAT_VERSION}")
    return arrays, attrs


def ragged(values: list[np.ndarray], width: int, dtype) -> tuple[np.ndarray, np.ndarray]:
    """Flatten a list of (n_i, width) arrays into (sum n_i, width) and offsets (len + 1,)."""
    offsets = np.zeros(len(values) + 1, np.int64)
    offsets[1:] = np.cumsum([len(v) for v in values])
    flat = np.vstack(values).astype(dtype) if values else np.zeros((0, width), dtype)
    return flat, offsets


def unragged(flat: np.ndarray, offsets: np.ndarray) -> list[np.ndarray]:
    return [flat[offsets[i]:offsets[i + 1]] for i in range(len(offsets) - 1)]
