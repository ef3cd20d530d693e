"""Atomic file writes: a file is either its old content or its whole new content, never a part.

Each write goes to a temporary file in the target's folder, is flushed and fsynced, then moved
over the target with ``os.replace``. The file gets the permissions the process umask allows
(``mkstemp`` alone would leave it owner-only).
"""

from __future__ import annotations

import json
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path

from .errors import ConfigError, FormatError


def _umask_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def atomic_write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (the folder must exist)."""
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        f.write(data)


@contextmanager
def atomic_path(path, suffix: str = ""):
    """A temporary path beside ``path`` for a writer that wants a file name (matplotlib,
    safetensors, csv); on a clean exit the file is fsynced and moved over ``path``, on an error
    removed. ``suffix`` keeps an extension some writers look at (``".png"``)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp" + suffix)
    os.close(fd)
    try:
        yield Path(tmp)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.chmod(tmp, _umask_mode())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def atomic_write_text(path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path, obj, *, sort_keys: bool = True) -> None:
    """Write ``obj`` as indented JSON to ``path`` atomically."""
    atomic_write_text(path, json.dumps(obj, indent=1, sort_keys=sort_keys) + "\n")


def read_text(path, what: str = "file") -> str:
    """The UTF-8 text of ``path``; a missing file, a directory or bytes that are not UTF-8 raise
    :class:`~nicol_drake.errors.FormatError` naming ``what`` and the path."""

    path = Path(path)
    if path.is_dir():
        raise FormatError(f"{what}: {path} is a directory, expected a file")
    if not path.is_file():
        raise FormatError(f"{what}: {path}: no such file")
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise FormatError(f"{what}: {path} is not UTF-8 text ({exc.reason} at byte {exc.start})") from exc
    except OSError as exc:
        raise FormatError(f"{what}: {path}: {exc.strerror}") from exc


def read_json(path, what: str = "file", *, expect=dict):
    """JSON from ``path`` (see :func:`read_text`), of type ``expect`` (``None``: any)."""

    try:
        data = json.loads(read_text(path, what))
    except json.JSONDecodeError as exc:
        raise FormatError(f"{what}: {path} is not valid JSON ({exc})") from exc
    if expect is not None and not isinstance(data, expect):
        raise FormatError(f"{what}: {path}: expected a JSON {expect.__name__ if expect is not dict else 'object'}, "
                          f"got {type(data).__name__}")
    return data


def parse_json_option(text: str, option: str) -> dict:
    """A JSON object given on the command line (``--config '{...}'``); errors name the option."""

    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(f"{option}: not valid JSON ({exc}): {text!r}") from exc
    if not isinstance(data, dict):
        raise ConfigError(f"{option}: expected a JSON object, got {type(data).__name__}: {text!r}")
    return data


__all__ = ["atomic_write_bytes", "atomic_write_text", "atomic_write_json", "atomic_path", "read_text", "read_json",
           "parse_json_option"]
