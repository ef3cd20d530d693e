"""One way for settings dataclasses to be built from plain dicts (JSON, YAML, CLI)."""

from __future__ import annotations

import math
import types
import typing
from dataclasses import fields

from .errors import ConfigError


def _type_name(tp) -> str:
    return getattr(tp, "__name__", None) or str(tp).replace("typing.", "")


def _check(value, tp, where: str) -> None:
    """Raise ConfigError when ``value`` (from JSON/YAML) cannot be a ``tp``; unknown types pass."""
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin in (typing.Union, types.UnionType):
        if value is None and type(None) in args:
            return
        errors = []
        for option in (a for a in args if a is not type(None)):
            try:
                _check(value, option, where)
                return
            except ConfigError as exc:
                errors.append(exc)
        raise errors[0] if len(errors) == 1 else ConfigError(f"{where}: expected {_type_name(tp)}, got {value!r}")
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: expected true or false, got {value!r}")
    elif tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{where}: expected an integer, got {value!r}")
    elif tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise ConfigError(f"{where}: expected a finite number, got {value!r}")
    elif tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where}: expected a string, got {value!r}")
    elif origin in (tuple, list):
        if not isinstance(value, (list, tuple)):
            raise ConfigError(f"{where}: expected a list, got {value!r}")
        if origin is tuple and args and args[-1] is not Ellipsis:
            if len(value) != len(args):
                raise ConfigError(f"{where}: expected {len(args)} values, got {len(value)}: {value!r}")
            for i, (v, a) in enumerate(zip(value, args)):
                _check(v, a, f"{where}[{i}]")
        elif args:
            for i, v in enumerate(value):
                _check(v, args[0], f"{where}[{i}]")
    elif origin is dict or tp is dict:
        if not isinstance(value, dict):
            raise ConfigError(f"{where}: expected a mapping, got {value!r}")


def dataclass_from_dict(cls, d, what: str, *, tuples: bool = False):
    """``cls(**d)`` after rejecting a non-mapping, unknown keys and values of the wrong type
    (checked against the field annotations) with a :class:`ConfigError` naming ``what``, the
    field and the value; with ``tuples``, list values become tuples (for frozen dataclasses)."""
    if not isinstance(d, dict):
        raise ConfigError(f"{what}: expected a mapping, got {type(d).__name__}")
    known = {f.name for f in fields(cls)}
    unknown = set(d) - known
    if unknown:
        raise ConfigError(f"{what}: unknown key(s) {sorted(map(str, unknown))}; allowed {sorted(known)}")
    try:
        hints = typing.get_type_hints(cls)
    except Exception:  # an annotation that does not resolve here: no type checks
        hints = {}
    for name, value in d.items():
        if name in hints:
            _check(value, hints[name], f"{what}.{name}")
    if tuples:
        d = {k: tuple(v) if isinstance(v, list) else v for k, v in d.items()}
    return cls(**d)
