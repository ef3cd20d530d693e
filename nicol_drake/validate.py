"""Checks of one setting or argument each: the value's type and range, or the project's error
(:class:`~nicol_drake.errors.ConfigError` unless ``error=`` says otherwise) naming the field and
the value, e.g. ``steps: expected an integer >= 1, got 0``.

``bool`` is never a number here (``True`` is an ``int`` to Python, not to a config), nor is
``numpy.bool_``. ``numpy=True`` (the default) accepts numpy scalars besides Python's ints and
floats; ``numpy=False`` accepts what ``isinstance(value, int)`` (:func:`integer`) or
``isinstance(value, (int, float))`` (:func:`number`) accepts, so ``numpy.float64``, a subclass
of ``float``, passes :func:`number` either way. Each returns the value as a plain Python
``int``, ``float`` or ``bool`` (``None`` where ``none_ok`` lets it through).
"""

from __future__ import annotations

import math

import numpy as np

from .errors import ConfigError


def _bounds(low, high, low_open: bool, high_open: bool) -> str:
    if low is not None and high is not None:
        return f"in {'(' if low_open else '['}{low}, {high}{')' if high_open else ']'}"
    if low is not None:
        return f"{'>' if low_open else '>='} {low}"
    if high is not None:
        return f"{'<' if high_open else '<='} {high}"
    return ""


def _fail(error, name: str, what: str, bounds: str, unit: str | None, none_ok: bool, value):
    expected = " ".join(part for part in (what, bounds, unit) if part)
    return error(f"{name}: expected {expected}{' or None' if none_ok else ''}, got {value!r}")


def _within(x, low, high, low_open: bool, high_open: bool) -> bool:
    if low is not None and not (x > low if low_open else x >= low):
        return False
    if high is not None and not (x < high if high_open else x <= high):
        return False
    return True


def integer(name: str, value, *, low: int | None = None, high: int | None = None, none_ok: bool = False,
            numpy: bool = True, what: str = "an integer", unit: str | None = None,
            error: type[Exception] = ConfigError) -> int | None:
    """``value`` as a plain ``int`` in ``[low, high]`` (either bound may be left out), or
    ``None`` where ``none_ok``; else ``error``: ``"{name}: expected an integer >= 1, got 0"``."""
    if value is None and none_ok:
        return None
    types = (int, np.integer) if numpy else int
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, types) \
            or not _within(value, low, high, False, False):
        raise _fail(error, name, what, _bounds(low, high, False, False), unit, none_ok, value)
    return int(value)


def number(name: str, value, *, low: float | None = None, high: float | None = None, low_open: bool = False,
           high_open: bool = False, finite: bool = True, none_ok: bool = False, numpy: bool = True,
           what: str | None = None, unit: str | None = None, error: type[Exception] = ConfigError) -> float | None:
    """``value`` as a plain ``float`` within the bounds (``low_open``/``high_open``: the bound
    itself is out), or ``None`` where ``none_ok``; NaN never passes, nor do +-inf unless
    ``finite=False`` (then the bounds alone decide). Else ``error``:
    ``"{name}: expected a finite number > 0 (m), got nan"`` (``what`` replaces "a finite number",
    which is "a number" where both bounds are given or ``finite=False``; ``unit`` follows)."""
    if value is None and none_ok:
        return None
    types = (int, float, np.integer, np.floating) if numpy else (int, float)
    x = None
    if not isinstance(value, (bool, np.bool_)) and isinstance(value, types):
        try:
            x = float(value)
        except OverflowError:  # an int beyond float's range
            pass
    if x is None or math.isnan(x) or (finite and math.isinf(x)) or not _within(x, low, high, low_open, high_open):
        if what is None:
            what = "a finite number" if finite and (low is None or high is None) else "a number"
        raise _fail(error, name, what, _bounds(low, high, low_open, high_open), unit, none_ok, value)
    return x


def boolean(name: str, value, *, none_ok: bool = False, numpy: bool = True,
            error: type[Exception] = ConfigError) -> bool | None:
    """``value`` (``bool``, or ``numpy.bool_`` where ``numpy``) as a plain ``bool``, or ``None``
    where ``none_ok``; else ``error``: ``"{name}: expected true or false, got 1"``."""
    if value is None and none_ok:
        return None
    if not isinstance(value, (bool, np.bool_) if numpy else bool):
        raise error(f"{name}: expected true or false{' or None' if none_ok else ''}, got {value!r}")
    return bool(value)


#: The project's seeds: integers in ``[0, MAX_SEED]`` (numpy's ``default_rng`` takes any
#: non-negative integer below 2**128; the project keeps them to 63 bits, so a seed fits an int64
#: in a manifest, a shard or a checkpoint). OMPL's own seed (``PlannerSettings.seed``) is narrower.
MAX_SEED = 2**63 - 1


def seed(name: str, value, *, none_ok: bool = False, error: type[Exception] = ConfigError) -> int | None:
    """``value`` as a seed (an integer in ``[0, MAX_SEED]``), else ``error`` naming ``name``:
    ``"--seed: expected a seed: an integer in [0, 9223372036854775807], got -1"``."""
    return integer(name, value, low=0, high=MAX_SEED, none_ok=none_ok, what="a seed: an integer", error=error)
