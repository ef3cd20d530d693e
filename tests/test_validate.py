"""nicol_drake.validate: each check returns a plain int, float or bool, or raises the error it is
given, naming the field and the value."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from nicol_drake.errors import ConfigError, InputError
from nicol_drake.validate import boolean, integer, number

FAST = settings(max_examples=200, deadline=None)

#: Values that are no number at all.
NOT_NUMBERS = st.one_of(st.text(max_size=5), st.none(), st.lists(st.integers(), max_size=2),
                        st.just(object()), st.just(1j), st.just(np.array([1.0])))
BOOLS = st.sampled_from([True, False, np.True_, np.False_])
NUMPY_INTS = st.sampled_from([np.int8, np.int16, np.int32, np.int64, np.uint8, np.uint32])
NUMPY_FLOATS = st.sampled_from([np.float16, np.float32, np.float64])


def raises(exc, name, fn, *args, **kwargs):
    with pytest.raises(exc) as info:
        fn(name, *args, **kwargs)
    assert type(info.value) is exc  # exactly the error asked for (ConfigError is an InputError)
    assert str(info.value).startswith(f"{name}: expected ")
    return str(info.value)


# -- integer ----------------------------------------------------------------------------------

@FAST
@given(st.integers(-10**30, 10**30), st.integers(-50, 50), st.integers(0, 100))
def test_integer_accepts_exactly_the_closed_range(value, low, span):
    high = low + span
    if low <= value <= high:
        out = integer("n", value, low=low, high=high)
        assert out == value and type(out) is int
    else:
        message = raises(ConfigError, "n", integer, value, low=low, high=high)
        assert message == f"n: expected an integer in [{low}, {high}], got {value!r}"


@FAST
@given(st.integers(-1000, 1000), st.integers(-5, 5))
def test_integer_low_alone(value, low):
    if value >= low:
        assert integer("n", value, low=low) == value
    else:
        assert raises(ConfigError, "n", integer, value, low=low) == f"n: expected an integer >= {low}, got {value!r}"


@FAST
@given(st.integers(-1000, 1000))
def test_integer_high_alone_and_no_bound(value):
    assert integer("n", value) == value
    if value <= 7:
        assert integer("n", value, high=7) == value
    else:
        assert raises(ConfigError, "n", integer, value, high=7) == f"n: expected an integer <= 7, got {value!r}"


@FAST
@given(st.one_of(BOOLS, NOT_NUMBERS, st.floats(allow_nan=True, allow_infinity=True),
                 NUMPY_FLOATS.map(lambda t: t(1.0))))
def test_integer_rejects_bools_floats_and_non_numbers(value):
    if value is None:
        assert integer("count", value, none_ok=True) is None
        message = raises(InputError, "count", integer, value, low=1, none_ok=False, error=InputError)
        assert message.endswith("got None")
        return
    message = raises(ConfigError, "count", integer, value, low=1)
    assert message.startswith("count: expected an integer >= 1, got ")
    assert message.endswith(repr(value))


@FAST
@given(NUMPY_INTS, st.integers(0, 100))
def test_integer_numpy_integers(dtype, value):
    v = dtype(value)
    out = integer("n", v, low=0)
    assert out == value and type(out) is int
    with pytest.raises(ConfigError, match="^n: expected an integer >= 0, got "):
        integer("n", v, low=0, numpy=False)


def test_integer_none_and_words():
    assert integer("threads", None, low=1, none_ok=True) is None
    assert raises(ConfigError, "threads", integer, 0, low=1, none_ok=True) \
        == "threads: expected an integer >= 1 or None, got 0"
    with pytest.raises(ConfigError, match="^steps: expected an integer >= 1, got None$"):
        integer("steps", None, low=1)
    assert raises(ConfigError, "line_points", integer, "x", what="0 (off) or an integer >= 2") \
        == "line_points: expected 0 (off) or an integer >= 2, got 'x'"
    assert raises(InputError, "ghosts", integer, 65, low=0, high=64, unit="copies", error=InputError) \
        == "ghosts: expected an integer in [0, 64] copies, got 65"
    # ConfigError is an InputError: a caller that catches InputError catches both
    with pytest.raises(InputError):
        integer("n", True)


# -- number -----------------------------------------------------------------------------------

@FAST
@given(st.floats(allow_nan=False, allow_infinity=False, width=64), st.booleans(), st.booleans())
def test_number_bounds_open_and_closed(value, low_open, high_open):
    inside = (value > 0 if low_open else value >= 0) and (value < 1 if high_open else value <= 1)
    if inside:
        out = number("share", value, low=0, high=1, low_open=low_open, high_open=high_open)
        assert out == value and type(out) is float
    else:
        message = raises(ConfigError, "share", number, value, low=0, high=1, low_open=low_open, high_open=high_open)
        brackets = f"{'(' if low_open else '['}0, 1{')' if high_open else ']'}"
        assert message == f"share: expected a number in {brackets}, got {value!r}"


@pytest.mark.parametrize("low_open, edge_ok", [(False, True), (True, False)])
def test_number_edges(low_open, edge_ok):
    for edge in (0, 0.0, -0.0, np.float32(0)):
        if edge_ok:
            assert number("x", edge, low=0, low_open=low_open) == 0.0
        else:
            assert raises(ConfigError, "x", number, edge, low=0, low_open=low_open) \
                == f"x: expected a finite number > 0, got {edge!r}"
    tiny = math.ulp(0.0)
    assert number("x", tiny, low=0, low_open=low_open) == tiny
    assert raises(ConfigError, "x", number, -tiny, low=0, low_open=low_open).endswith(repr(-tiny))
    # the high edge
    assert number("x", 1.0, high=1) == 1.0
    assert raises(ConfigError, "x", number, 1.0, high=1, high_open=True) == "x: expected a finite number < 1, got 1.0"
    assert number("x", math.nextafter(1.0, 0.0), high=1, high_open=True) < 1


@FAST
@given(st.sampled_from([math.nan, math.inf, -math.inf, np.float32("nan"), np.float64("inf"), np.float16("-inf")]))
def test_number_rejects_nan_and_inf(value):
    message = raises(ConfigError, "lr", number, value, low=0, low_open=True)
    assert message == f"lr: expected a finite number > 0, got {value!r}"
    message = raises(ConfigError, "lr", number, value)
    assert message == f"lr: expected a finite number, got {value!r}"


def test_number_finite_false_lets_inf_through_its_bounds():
    assert number("weight_decay", math.inf, low=0, finite=False) == math.inf
    assert raises(ConfigError, "weight_decay", number, -math.inf, low=0, finite=False) \
        == "weight_decay: expected a number >= 0, got -inf"
    assert raises(ConfigError, "weight_decay", number, math.nan, low=0, finite=False) \
        == "weight_decay: expected a number >= 0, got nan"


@FAST
@given(st.one_of(BOOLS, NOT_NUMBERS))
def test_number_rejects_bools_and_non_numbers(value):
    if value is None:
        assert number("time_budget", None, none_ok=True) is None
    message = raises(InputError, "time_budget", number, value, low=0, low_open=True, unit="(s)", error=InputError)
    assert message == f"time_budget: expected a finite number > 0 (s), got {value!r}"
    with pytest.raises(ConfigError):  # the default error
        number("time_budget", value)


@FAST
@given(st.integers(-10**6, 10**6))
def test_number_takes_ints_as_floats(value):
    out = number("x", value)
    assert out == value and type(out) is float


def test_number_an_int_beyond_floats_range():
    assert raises(ConfigError, "x", number, 10**400, low=0).endswith(f"got {10**400!r}")


@FAST
@given(NUMPY_FLOATS, st.floats(0.5, 1e4))
def test_number_numpy_floats(dtype, value):
    v = dtype(value)
    out = number("x", v, low=0, low_open=True)
    assert type(out) is float and out == float(v)
    # numpy=False takes what isinstance(v, (int, float)) takes: np.float64 is a float, the others are not
    if dtype is np.float64:
        assert number("x", v, numpy=False) == float(v)
    else:
        with pytest.raises(ConfigError, match="^x: expected a finite number, got "):
            number("x", v, numpy=False)


@FAST
@given(NUMPY_INTS, st.integers(0, 100))
def test_number_numpy_integers(dtype, value):
    out = number("x", dtype(value))
    assert out == value and type(out) is float
    with pytest.raises(ConfigError):
        number("x", dtype(value), numpy=False)


def test_number_words():
    assert raises(ConfigError, "retreat", number, -0.1, low=0, what="a distance", unit="(m)") \
        == "retreat: expected a distance >= 0 (m), got -0.1"
    assert raises(ConfigError, "recheck_step", number, 1, low=0, high=1, low_open=True, high_open=True, unit="rad") \
        == "recheck_step: expected a number in (0, 1) rad, got 1"
    assert raises(ConfigError, "backup_time_budget", number, 0, low=0, low_open=True, none_ok=True, unit="(s)") \
        == "backup_time_budget: expected a finite number > 0 (s) or None, got 0"
    assert raises(ConfigError, "families.shelf", number, -1, low=0, what="a finite weight") \
        == "families.shelf: expected a finite weight >= 0, got -1"


# -- boolean ----------------------------------------------------------------------------------

@FAST
@given(BOOLS)
def test_boolean_accepts_bools(value):
    out = boolean("smooth", value)
    assert out == bool(value) and type(out) is bool
    if isinstance(value, bool):
        assert boolean("smooth", value, numpy=False) is value
    else:
        with pytest.raises(ConfigError, match="^smooth: expected true or false, got "):
            boolean("smooth", value, numpy=False)


@FAST
@given(st.one_of(st.integers(), st.floats(), NOT_NUMBERS, NUMPY_INTS.map(lambda t: t(1))))
def test_boolean_rejects_the_rest(value):
    if value is None:
        assert boolean("smooth", None, none_ok=True) is None
        assert raises(InputError, "smooth", boolean, None, error=InputError) == "smooth: expected true or false, got None"
        return
    assert raises(ConfigError, "smooth", boolean, value) == f"smooth: expected true or false, got {value!r}"
    assert raises(ConfigError, "smooth", boolean, value, none_ok=True) \
        == f"smooth: expected true or false or None, got {value!r}"
