"""Atomic file writes: a file is either its old content or its whole new content, never a part.

Each write goes to a temporary file in the target's folder, is flushed and fsynced, then moved
over the target with ``os.replace``. The file gets the permissions the process umask allows
(``mkstemp`` alone would leave it owner-only).
"""

from __future__ import annotations

import json
import os
import stat
import tempfile
from contextlib import contextmanager
from pathlib import Path

from .errors import ConfigError, FormatError

#: The largest file :func:`read_text` / :func:`read_json` read (bytes): 64 MiB. A scene, a query
#: list, a scenario or a settings file is far smaller; a bigger one (or a device, a FIFO) is an error.
MAX_TEXT_BYTES = 64 * 2**20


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
    check_writable(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp" + suffix)
    os.close(fd)
    try:
        yield Path(tmp)
        with open(tmp, "rb") as f:
            os.fsync(f.fileno())
        os.chmod(tmp, _umask_mode())
        check_writable(path)  # again: nothing replaced a regular file with a device meanwhile
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _path(path, what: str) -> Path:
    """``path`` as a ``Path``; a NUL byte in it (no file system takes one) is a
    :class:`~nicol_drake.errors.FormatError` naming ``what``."""
    if "\x00" in str(path):
        raise FormatError(f"{what}: the path {str(path)!r} contains a NUL byte")
    return Path(path)


def check_writable(path, what: str = "output") -> None:
    """Refuse a target that an atomic write must not replace: an existing directory, symlink,
    device node, FIFO or socket (only a regular file or a new path is written), or a path whose
    folder does not exist; :class:`~nicol_drake.errors.FormatError` naming ``what`` and the path."""
    path = _path(path, what)
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        st = None
    except OSError as exc:
        raise FormatError(f"{what}: {path}: {exc.strerror}") from exc
    if st is not None and not stat.S_ISREG(st.st_mode):
        kind = ("a directory" if stat.S_ISDIR(st.st_mode) else "a symlink" if stat.S_ISLNK(st.st_mode)
                else "a FIFO" if stat.S_ISFIFO(st.st_mode) else "a device" if stat.S_ISCHR(st.st_mode)
                or stat.S_ISBLK(st.st_mode) else "not a regular file")
        raise FormatError(f"{what}: {path} is {kind}; only a regular file or a new path is written")
    parent = path.parent
    if not parent.is_dir():
        raise FormatError(f"{what}: {path}: the directory {parent} does not exist")


def atomic_write_text(path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_json(path, obj, *, sort_keys: bool = True) -> None:
    """Write ``obj`` as indented JSON to ``path`` atomically."""
    atomic_write_text(path, json.dumps(obj, indent=1, sort_keys=sort_keys) + "\n")


def read_text(path, what: str = "file", *, max_bytes: int = MAX_TEXT_BYTES) -> str:
    """The UTF-8 text of ``path``; a missing file, a directory, anything that is not a regular
    file (a device, a FIFO, a symlink to one), a file over ``max_bytes`` (64 MiB) or bytes that
    are not UTF-8 raise :class:`~nicol_drake.errors.FormatError` naming ``what`` and the path."""

    return _decode(read_bytes(path, what, max_bytes=max_bytes), path, what)


def _decode(data: bytes, path, what: str) -> str:
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise FormatError(f"{what}: {path} is not UTF-8 text ({exc.reason} at byte {exc.start})") from exc


def read_bytes(path, what: str = "file", *, max_bytes: int = MAX_TEXT_BYTES) -> bytes:
    """The bytes of the regular file ``path`` (symlinks followed), at most ``max_bytes``; else
    :class:`~nicol_drake.errors.FormatError` naming ``what`` and the path. The file is opened
    without blocking (a FIFO never hangs) and checked after opening, and no more than
    ``max_bytes + 1`` bytes are read (a file that grows is still bounded)."""

    path = _path(path, what)
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
    except FileNotFoundError as exc:
        if os.path.lexists(path):
            raise FormatError(f"{what}: {path} is a broken symlink") from exc
        raise FormatError(f"{what}: {path}: no such file") from exc
    except IsADirectoryError as exc:
        raise FormatError(f"{what}: {path} is a directory, expected a file") from exc
    except OSError as exc:
        raise FormatError(f"{what}: {path}: {exc.strerror}") from exc
    try:
        st = os.fstat(fd)
        if stat.S_ISDIR(st.st_mode):
            raise FormatError(f"{what}: {path} is a directory, expected a file")
        if not stat.S_ISREG(st.st_mode):
            kind = ("a FIFO" if stat.S_ISFIFO(st.st_mode) else "a device" if stat.S_ISCHR(st.st_mode)
                    or stat.S_ISBLK(st.st_mode) else "a socket" if stat.S_ISSOCK(st.st_mode) else "not a regular file")
            raise FormatError(f"{what}: {path} is {kind}, expected a regular file")
        too_big = FormatError(f"{what}: {path} is larger than the limit of {max_bytes} bytes "
                              f"({max_bytes / 2**20:g} MiB)")
        if st.st_size > max_bytes:
            raise too_big
        os.set_blocking(fd, True)
        chunks, total = [], 0
        while True:
            chunk = os.read(fd, min(1 << 20, max_bytes + 1 - total))
            if not chunk:
                break
            chunks.append(chunk)
            total += len(chunk)
            if total > max_bytes:
                raise too_big
        return b"".join(chunks)
    except OSError as exc:
        raise FormatError(f"{what}: {path}: {exc.strerror}") from exc
    finally:
        os.close(fd)


def loads_json(text: str, what: str):
    """``json.loads``; invalid JSON and JSON nested too deeply for Python's parser (a
    ``RecursionError``) raise :class:`~nicol_drake.errors.FormatError` naming ``what``."""
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise FormatError(f"{what} is not valid JSON ({exc})") from exc
    except RecursionError as exc:
        raise FormatError(f"{what}: JSON nested too deeply to read") from exc


def read_json(path, what: str = "file", *, expect=dict):
    """JSON from ``path`` (see :func:`read_text`), of type ``expect`` (``None``: any)."""

    data = loads_json(read_text(path, what), f"{what}: {path}")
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
    except RecursionError as exc:
        raise ConfigError(f"{option}: JSON nested too deeply to read") from exc
    if not isinstance(data, dict):
        raise ConfigError(f"{option}: expected a JSON object, got {type(data).__name__}: {text!r}")
    return data


__all__ = ["MAX_TEXT_BYTES", "atomic_write_bytes", "atomic_write_text", "atomic_write_json", "atomic_path",
           "check_writable", "loads_json", "read_bytes", "read_text", "read_json", "parse_json_option"]
