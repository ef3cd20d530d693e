"""One way for settings dataclasses to be built from plain dicts (JSON, YAML, CLI)."""

from __future__ import annotations

from dataclasses import fields

from .errors import ConfigError


def dataclass_from_dict(cls, d, what: str, *, tuples: bool = False):
    """``cls(**d)`` after rejecting a non-mapping and unknown keys with a :class:`ConfigError`
    naming ``what``; with ``tuples``, list values become tuples (for frozen dataclasses)."""
    if not isinstance(d, dict):
        raise ConfigError(f"{what}: expected a mapping, got {type(d).__name__}")
    known = {f.name for f in fields(cls)}
    unknown = set(d) - known
    if unknown:
        raise ConfigError(f"{what}: unknown key(s) {sorted(map(str, unknown))}; allowed {sorted(known)}")
    if tuples:
        d = {k: tuple(v) if isinstance(v, list) else v for k, v in d.items()}
    return cls(**d)
