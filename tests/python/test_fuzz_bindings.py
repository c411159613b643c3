"""Property-based tests over every bound entry point of cffdi._core: whatever the arguments
(shapes, dtypes, NaN and infinities, extreme magnitudes, uninitialised objects, tampered pickled
states), a call returns or raises a clean exception with a message; it never crashes or hangs.

Deterministic (derandomize): the profile "ci" is the default; CFFDI_HYPOTHESIS_PROFILE=long
runs ten times the examples. scripts/fuzz_bindings.py is the long run in subprocesses.
"""

from __future__ import annotations

import faulthandler
import math
import os
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from bindings_fuzz import (
    _EXTREME_FLOATS,
    Call,
    _classes,
    entry_points,
    make_call,
    pickling_round_trip,
    problem,
    valid_instance,
)
from cffdi import _core

_COMMON: dict[str, Any] = {
    "derandomize": True,
    "database": None,
    "deadline": None,
    "print_blob": True,
    "suppress_health_check": list(HealthCheck),
}
settings.register_profile("ci", max_examples=100, **_COMMON)
settings.register_profile("long", max_examples=1000, **_COMMON)
settings.load_profile(os.environ.get("CFFDI_HYPOTHESIS_PROFILE", "ci"))
_SCALE = 10 if os.environ.get("CFFDI_HYPOTHESIS_PROFILE") == "long" else 1

# A call that takes longer than this is a hang: faulthandler prints every thread's stack and
# ends the test run rather than let it block CI.
HANG_S = 60.0


@contextmanager
def watchdog() -> Iterator[None]:
    faulthandler.dump_traceback_later(HANG_S, exit=True)
    try:
        yield
    finally:
        faulthandler.cancel_dump_traceback_later()


class DrawSource:
    """The fuzzing's random choices, drawn by Hypothesis (so it shrinks a failure)."""

    def __init__(self, data: st.DataObject) -> None:
        self.data = data

    def choice(self, options: Any) -> Any:
        return self.data.draw(st.sampled_from(list(options)))

    def integer(self, low: int, high: int) -> int:
        return self.data.draw(st.integers(low, high))

    def real(self) -> float:
        return self.data.draw(st.one_of(st.sampled_from(_EXTREME_FLOATS), st.floats()))


ENTRIES = entry_points()
_BY_KIND = {k: [e for e in ENTRIES if e.kind == k] for k in {e.kind for e in ENTRIES}}


def _check(data: st.DataObject, kinds: tuple[str, ...]) -> None:
    src = DrawSource(data)
    entry = src.choice([e for k in kinds for e in _BY_KIND[k]])
    call: Call = make_call(src, entry)
    with watchdog():
        outcome = problem(call)
    assert outcome is None, f"{call!r}: {outcome}"


def test_every_bound_name_is_an_entry_point() -> None:
    names = {e.name for e in ENTRIES if e.kind in ("function", "constructor")}
    bound = {
        k
        for k, v in vars(_core).items()
        if (callable(v) and not k.startswith("_")) or k in _classes()
    }
    assert bound <= names
    assert len(ENTRIES) > 250
    assert {"function", "constructor", "method", "setter", "setstate"} == set(_BY_KIND)


@settings(max_examples=600 * _SCALE)
@given(st.data())
def test_functions(data: st.DataObject) -> None:
    _check(data, ("function",))


@settings(max_examples=500 * _SCALE)
@given(st.data())
def test_constructors(data: st.DataObject) -> None:
    _check(data, ("constructor",))


@settings(max_examples=800 * _SCALE)
@given(st.data())
def test_methods(data: st.DataObject) -> None:
    _check(data, ("method",))


@settings(max_examples=600 * _SCALE)
@given(st.data())
def test_property_setters(data: st.DataObject) -> None:
    _check(data, ("setter",))


@settings(max_examples=400 * _SCALE)
@given(st.data())
def test_setstate(data: st.DataObject) -> None:
    _check(data, ("setstate",))


_PICKLED = sorted(n for n, c in _classes().items() if "__getstate__" in vars(c))


@pytest.mark.parametrize("name", _PICKLED)
def test_pickling_round_trips(name: str) -> None:
    assert pickling_round_trip(valid_instance(name))


@settings(max_examples=300 * _SCALE)
@given(st.data())
def test_a_set_field_pickles_and_round_trips(data: st.DataObject) -> None:
    src = DrawSource(data)
    setters = [e for e in _BY_KIND["setter"] if e.owner in _PICKLED]
    entry = src.choice(setters)
    call = make_call(src, entry)
    call.target = valid_instance(entry.owner or "")
    with watchdog():
        if problem(call) is None:
            assert pickling_round_trip(call.target), repr(call)


_finite = hnp.arrays(
    np.float64, 3, elements=st.floats(-1e6, 1e6, allow_nan=False, allow_subnormal=True)
)
_quaternion = hnp.arrays(np.float64, 4, elements=st.floats(-1e6, 1e6)).filter(
    lambda q: 1e-3 < float(np.linalg.norm(q))
)


def _all_finite(value: Any) -> bool:
    return bool(np.all(np.isfinite(np.asarray(value, dtype=float))))


@settings(max_examples=300 * _SCALE)
@given(_quaternion, _quaternion, _finite)
def test_geometry_outputs_are_finite(a: np.ndarray, b: np.ndarray, v: np.ndarray) -> None:
    # geometry.h: finite inputs give finite outputs; each quaternion is normalised first.
    with watchdog():
        qa, qb = _core.quat_normalize(a), _core.quat_normalize(b)
        assert math.isclose(float(np.linalg.norm(qa)), 1.0, rel_tol=1e-12)
        for out in (
            _core.quat_multiply(qa, qb),
            _core.quat_rotate(qa, v),
            _core.quat_to_dcm(qa),
            _core.quat_log(qa),
            _core.quat_exp(v),
            _core.quat_angle_between(qa, qb),
            _core.skew(v),
        ):
            assert _all_finite(out)


@settings(max_examples=200 * _SCALE)
@given(
    _finite, _finite, _quaternion, _finite, hnp.arrays(np.float64, 12, elements=st.floats(-10, 10))
)
def test_state_outputs_are_finite(
    p: np.ndarray, v: np.ndarray, q: np.ndarray, w: np.ndarray, dx: np.ndarray
) -> None:
    with watchdog():
        x = _core.make_state(p, v, _core.quat_normalize(q), w)
        y = _core.state_plus(x, dx)
        assert _all_finite(x) and _all_finite(y)
        assert _all_finite(_core.state_difference(y, x))
