"""Which one-step student belongs to a teacher: a student names its teacher in its own
``config.json`` (``extra.teacher_sha256``, the sha256 of the teacher's ``model.safetensors`` as its
seal records it), so the planners find a shipped checkpoint's student without a table. No torch."""

from __future__ import annotations

from pathlib import Path

from ..errors import FormatError
from ..io import read_json
from ..resources import models_dir

#: The key of a student's ``config.json`` ``extra`` that names its teacher's weights.
TEACHER_KEY = "teacher_sha256"


def weights_sha256(directory) -> str | None:
    """The sha256 of a checkpoint's ``model.safetensors`` as its ``config.json`` seal records it,
    or ``None`` for a checkpoint without a seal."""
    path = Path(directory) / "config.json"
    if not path.is_file():
        return None
    files = read_json(path, "checkpoint config").get("files") or {}
    digest = files.get("model.safetensors")
    return digest if isinstance(digest, str) else None


def shipped_student(teacher_dir) -> Path | None:
    """The shipped checkpoint whose config names ``teacher_dir``'s weights as its teacher, or
    ``None``. A checkpoint directory that cannot be read is skipped (it is refused when loaded)."""
    digest = weights_sha256(teacher_dir)
    if digest is None:
        return None
    found = []
    for config in sorted((models_dir() / "checkpoints").glob("*/config.json")):
        try:
            extra = read_json(config, "checkpoint config").get("extra") or {}
        except FormatError:
            continue
        if extra.get(TEACHER_KEY) == digest:
            found.append(config.parent)
    if len(found) > 1:
        raise FormatError(f"checkpoints {[p.name for p in found]}: each names {Path(teacher_dir).name!r} as its "
                          f"teacher; keep one")
    return found[0] if found else None


__all__ = ["TEACHER_KEY", "shipped_student", "weights_sha256"]
