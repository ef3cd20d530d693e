"""One way for settings dataclasses to be built from plain dicts (JSON, YAML, CLI)."""

from __future__ import annotations

import dataclasses
import types
import typing

from .errors import ConfigError, InputError
from .validate import boolean, integer, number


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
        boolean(where, value, numpy=False)
    elif tp is int:
        integer(where, value, numpy=False)
    elif tp is float:
        number(where, value, numpy=False)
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


def _dataclass_in(tp):
    """``(cls, is_list)`` when the annotation ``tp`` is a dataclass, ``Optional[cls]`` or
    ``list[cls]`` / ``tuple[cls, ...]``; else ``(None, False)``."""
    if dataclasses.is_dataclass(tp):
        return tp, False
    origin = typing.get_origin(tp)
    args = [a for a in typing.get_args(tp) if a is not type(None) and a is not Ellipsis]
    if origin in (list, tuple) and len(args) == 1 and dataclasses.is_dataclass(args[0]):
        return args[0], True
    if origin in (typing.Union, types.UnionType) and len(args) == 1:
        return _dataclass_in(args[0])
    return None, False


def _optional(tp) -> bool:
    return typing.get_origin(tp) in (typing.Union, types.UnionType) and type(None) in typing.get_args(tp)


def _convert(value, tp, where: str, tuples: bool):
    """``value`` checked against ``tp``, with nested mappings built into their dataclasses."""
    sub, is_list = _dataclass_in(tp)
    if sub is not None and is_list and isinstance(value, (list, tuple)):
        items = [v if isinstance(v, sub) else dataclass_from_dict(sub, v, f"{where}[{i}]", tuples=tuples)
                 for i, v in enumerate(value)]
        return tuple(items) if typing.get_origin(tp) is tuple else items
    if sub is not None and isinstance(value, dict):
        return dataclass_from_dict(sub, value, where, tuples=tuples)
    if sub is not None and isinstance(value, sub):
        return value
    if sub is not None and not is_list and not (value is None and _optional(tp)):
        raise ConfigError(f"{where}: expected a mapping, got {value!r}")
    _check(value, tp, where)
    if isinstance(value, list) and (tuples or typing.get_origin(tp) is tuple):
        return tuple(value)
    return value


def dataclass_from_dict(cls, d, what: str, *, tuples: bool = False):
    """``cls(**d)`` after rejecting a non-mapping, unknown keys and values of the wrong type
    (checked against the field annotations) with a :class:`ConfigError` naming ``what``, the
    field and the value. Fields whose annotation is a dataclass (or a list of them) are built
    from nested mappings the same way, recursively, their errors named by the dotted path
    (``scenario.planner.numeric.time_budget``); an error raised by a dataclass's own validation
    is prefixed with where it happened. List values become tuples where the annotation is a
    tuple, and everywhere with ``tuples`` (for frozen dataclasses)."""
    if not isinstance(d, dict):
        raise ConfigError(f"{what}: expected a mapping, got {type(d).__name__}")
    known = {f.name for f in dataclasses.fields(cls) if f.init}
    unknown = set(d) - known
    if unknown:
        raise ConfigError(f"{what}: unknown key(s) {sorted(map(str, unknown))}; allowed {sorted(known)}")
    missing = [f.name for f in dataclasses.fields(cls) if f.init and f.name not in d
               and f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING]
    if missing:
        raise ConfigError(f"{what}.{missing[0]}: missing (a required field"
                          f"{'; also missing: ' + ', '.join(missing[1:]) if missing[1:] else ''})")
    try:
        hints = typing.get_type_hints(cls)
    except Exception:  # an annotation that does not resolve here: no type checks
        hints = {}
    values = {}
    for name, value in d.items():
        if name in hints:
            values[name] = _convert(value, hints[name], f"{what}.{name}", tuples)
        else:
            values[name] = tuple(value) if tuples and isinstance(value, list) else value
    try:
        return cls(**values)
    except InputError as exc:  # ConfigError included
        message = str(exc)
        if message.startswith(what):
            raise
        # "time_budget: ..." from the dataclass's own checks reads "what.time_budget: ..."
        head = message.split(":", 1)[0]
        joined = f"{what}.{message}" if head.split(".")[0].split("[")[0] in known else f"{what}: {message}"
        raise ConfigError(joined) from exc
