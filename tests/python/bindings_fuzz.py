"""Random calls over every bound entry point of ``cffdi._core``, for the property-based tests
(tests/python/test_fuzz_bindings.py) and the long fuzz run (scripts/fuzz_bindings.py).

The entry points are enumerated from the module: its functions, each class's constructor,
methods and property setters, and ``__setstate__``. Their pybind11 signatures give each
argument's type, from which a `Source` of random choices (a seeded ``random.Random`` or a
Hypothesis draw) builds a value: a plausible one (the right shape and type, sometimes with a
NaN, an infinity or an extreme magnitude in it) or a hostile one (another shape, dtype or type,
an uninitialised object, None). A call passes when it returns or raises a clean exception: a
ValueError (cffdi.CffdiError among them), TypeError, IndexError or AttributeError with a message.
"""

from __future__ import annotations

import math
import pickle
import re
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cache
from typing import Any, Protocol

import numpy as np

from bindings_fuzz_objects import NAMED_VALUES, valid_instance
from bindings_fuzz_objects import classes as _classes
from cffdi import _core

# Exceptions that are a clean refusal of bad input (with a message).
CLEAN = (ValueError, TypeError, IndexError, AttributeError, KeyError)
# Entry points whose call is no part of the library's contract with its callers.
SKIPPED = {"_benchmark_reliability"}


class Source(Protocol):
    def choice(self, options: Sequence[Any]) -> Any: ...
    def integer(self, low: int, high: int) -> int: ...
    def real(self) -> float: ...


@dataclass(frozen=True)
class Param:
    name: str
    type: str
    optional: bool


@dataclass(frozen=True)
class Entry:
    """One bound entry point: kind is function, constructor, method, setter or setstate."""

    name: str
    kind: str
    owner: str | None
    overloads: tuple[tuple[Param, ...], ...]


def _split_params(text: str) -> list[str]:
    depth, start, parts = 0, 0, []
    for i, c in enumerate(text):
        if c in "([{":
            depth += 1
        elif c in ")]}":
            depth -= 1
        elif c == "," and depth == 0:
            parts.append(text[start:i])
            start = i + 1
    parts.append(text[start:])
    return [p.strip() for p in parts if p.strip() and p.strip() not in ("*", "/")]


def _signatures(func: Any, name: str) -> tuple[tuple[Param, ...], ...]:
    doc = getattr(func, "__doc__", None) or ""
    found = []
    for m in re.finditer(rf"(?m)^(?:\d+\. )?{re.escape(name)}\((.*)\) ->", doc):
        params = []
        for p in _split_params(m.group(1)):
            head, _, default = p.partition("=")
            pname, _, ptype = head.partition(":")
            if pname.strip() == "self":
                continue
            params.append(Param(pname.strip(), ptype.strip(), bool(default)))
        found.append(tuple(params))
    return tuple(found) or ((),)


@cache
def entry_points() -> tuple[Entry, ...]:
    """Every bound function, constructor, method, property setter and __setstate__."""
    out = []
    for name, value in sorted(vars(_core).items()):
        if callable(value) and not isinstance(value, type) and name not in SKIPPED:
            out.append(Entry(name, "function", None, _signatures(value, name)))
    for cname, cls in sorted(_classes().items()):
        is_enum = hasattr(cls, "__members__")
        out.append(Entry(cname, "constructor", cname, _signatures(cls.__init__, "__init__")))
        for name, member in sorted(vars(cls).items()):
            if isinstance(member, property):
                if member.fset is not None:
                    # (self, value): the value's parameter alone, given positionally.
                    sig = tuple(o[-1:] for o in _signatures(member.fset, ""))
                    out.append(Entry(name, "setter", cname, sig))
            elif name == "__setstate__":
                out.append(Entry(name, "setstate", cname, ((Param("state", "tuple", False),),)))
            elif isinstance(member, type) or name.startswith("_pybind11"):
                continue
            elif callable(member) and (not name.startswith("__") or name == "__call__"):
                if is_enum and name in ("name", "value"):
                    continue
                out.append(Entry(name, "method", cname, _signatures(member, name)))
    return tuple(out)


# ---- values -------------------------------------------------------------------------------

_EXTREME_FLOATS = (
    0.0, -0.0, 1.0, -1.0, 0.5, 1e-300, 5e-324, -1e-300, 1e300, -1e300, 1.7976931348623157e308,
    math.nan, math.inf, -math.inf, 2.5e9, 1e12, -1e12, 1e6, 3.0, 100.0,
)  # fmt: skip
_EXTREME_INTS = (0, 1, -1, 2, 3, 4, 6, 30, 100, 1000, 2**31, -(2**31), 2**63, -(2**63), 10**20)
_STRINGS = ("", "none", "sensor_damage", "dynamic_scene", "gaussian", "kde", "\x00", "x" * 1000)
_DTYPES = (np.float64, np.float32, np.int64, np.int32, np.uint8, np.bool_, np.complex128, object)
_SHAPES = (
    (), (0,), (1,), (2,), (3,), (4,), (6,), (12,), (13,), (0, 2), (7, 2), (0, 3), (7, 3),
    (40, 3), (3, 3), (6, 6), (12, 12), (1, 13), (16, 16), (48, 64), (2, 3, 4), (3, 1),
)  # fmt: skip
# Plausible shapes by argument name: what the entry point documents.
_NAMED_SHAPES = {
    **dict.fromkeys(("x", "x_previous", "prior", "predicted", "state", "estimate", "x_a", "x_b"),
                    "state"),
    **dict.fromkeys(("q", "a", "b", "attitude"), (4,)),
    **dict.fromkeys(("v", "rate", "rotation_vector", "wheel_torque", "position", "velocity",
                     "sun_direction", "inertia_kg_m2", "max_torque_nm", "torque", "u", "mean"),
                    (3,)),
    **dict.fromkeys(("points", "normals", "camera_points", "vertices", "admissible_torques"),
                    "rows3"),
    **dict.fromkeys(("pixels",), "rows2"),
    **dict.fromkeys(("image",), "image"),
    **dict.fromkeys(("faces",), "faces"),
    **dict.fromkeys(("covariance",), (12, 12)),
    **dict.fromkeys(("information",), (6, 6)),
    **dict.fromkeys(("dcm", "rotation", "inertia"), (3, 3)),
    **dict.fromkeys(("dx",), (12,)),
    **dict.fromkeys(("r", "scales", "test_noise"), (6,)),
    **dict.fromkeys(("process_noise_density",), (12,)),
    **dict.fromkeys(("samples",), "samples"),
}  # fmt: skip


def _plausible_array(src: Source, name: str, spoil: bool = True) -> Any:
    kind = _NAMED_SHAPES.get(name)
    n = src.choice((0, 1, 3, 6, 20))
    if kind == "state":
        x = np.zeros(13)
        x[0:3] = (0.0, 0.0, -1000.0)
        x[6] = 1.0
        shape: tuple[int, ...] = (13,)
        base = x
    elif kind == "image":
        h, w = src.choice(((0, 0), (1, 1), (8, 8), (32, 48), (64, 64)))
        return np.full((h, w), src.integer(0, 255), dtype=np.uint8) + np.eye(h, w, dtype=np.uint8)
    elif kind == "faces":
        return np.array([[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]][: max(n, 1)], dtype=np.int64)
    elif kind == "samples":
        return np.random.default_rng(n).normal(size=(max(n, 1) * 5, src.choice((1, 2, 6))))
    else:
        shape = {"rows3": (n, 3), "rows2": (n, 2)}.get(kind, kind) if kind else src.choice(_SHAPES)  # type: ignore[arg-type]
        base = np.random.default_rng(n).normal(size=shape)
        if shape == (4,):
            base[0] += 2.0
        if kind == "rows2":
            base = 256.0 + 100.0 * base
        elif kind == "rows3":
            base = 200.0 * base
    a = np.array(base, dtype=float)
    if spoil and a.size and src.choice((False, False, True)):
        a.flat[src.integer(0, a.size - 1)] = src.real()
    return a


def _hostile_array(src: Source) -> Any:
    shape = src.choice(_SHAPES)
    dtype = src.choice(_DTYPES)
    a = np.full(shape, src.real()).astype(dtype) if dtype is not object else np.empty(shape, object)
    form = src.choice(("array", "fortran", "strided", "list", "scalar", "readonly"))
    if form == "fortran":
        return np.asfortranarray(a)
    if form == "strided" and a.ndim:
        return np.repeat(a, 2, axis=0)[::2]
    if form == "list":
        return a.tolist()
    if form == "scalar":
        return src.real()
    if form == "readonly":
        a.setflags(write=False)
    return a


def _scalar(src: Source, kind: str) -> Any:
    if kind == "float":
        return src.choice((src.real(), src.choice(_EXTREME_FLOATS), np.float32(src.real())))
    if kind == "int":
        return src.choice((*_EXTREME_INTS, src.integer(-10, 10)))
    if kind == "bool":
        return src.choice((True, False))
    if kind == "str":
        return src.choice(_STRINGS)
    return None


def _classify(ptype: str) -> str:
    t = ptype.replace("cffdi._core.", "")
    if "ArrayLike" in t or "ndarray" in t or "NDArray" in t:
        return "array"
    for word in ("Float", "float"):
        if word in t:
            return "float"
    if "Int" in t or t == "int":
        return "int"
    if t == "bool":
        return "bool"
    if t == "str":
        return "str"
    if "Callable" in t or "function" in t:
        return "callable"
    if t.startswith("collections.abc.Sequence[") or t.startswith("list["):
        return "seq:" + t[t.index("[") + 1 : -1]
    name = t.split("|")[0].strip()
    return "class:" + name if name in _classes() else "any"


def value(src: Source, param: Param, depth: int = 0) -> Any:
    """A value for `param`: mostly of its type, sometimes anything at all."""
    kind = _classify(param.type)
    if src.choice((True, True, True, True, False)):  # of its type
        if kind == "array":
            return (
                _plausible_array(src, param.name)
                if src.choice((True, True, False))
                else (_hostile_array(src))
            )
        if kind.startswith("class:"):
            return instance(src, kind[6:], depth)
        if kind.startswith("seq:"):
            inner = Param(param.name, kind[4:], False)
            return [value(src, inner, depth + 1) for _ in range(src.integer(0, 3))]
        if kind == "callable":
            return _callback(src)
        if kind == "any" and param.name in NAMED_VALUES:
            return NAMED_VALUES[param.name]()
        if kind != "any":
            return _scalar(src, kind)
    return anything(src, depth)


def plausible_value(src: Source, param: Param) -> Any:
    """A value for `param` of its type and shape with ordinary numbers."""
    kind = _classify(param.type)
    if kind == "array":
        return _plausible_array(src, param.name, spoil=False)
    if kind.startswith("class:"):
        return valid_instance(kind[6:])
    if kind.startswith("seq:"):
        inner = Param(param.name, kind[4:], False)
        return [plausible_value(src, inner) for _ in range(src.integer(1, 3))]
    if kind == "callable":
        return lambda *_args: 0.5
    if kind == "any" and param.name in NAMED_VALUES:
        return NAMED_VALUES[param.name]()
    if kind == "float":
        return src.choice((0.0, 0.01, 0.1, 0.5, 1.0, 2.0, 10.0, 100.0))
    if kind == "int":
        return src.choice((0, 1, 2, 3, 5, 6, 10, 30))
    if kind == "bool":
        return src.choice((True, False))
    if kind == "str":
        return src.choice(_STRINGS[:5])
    return anything(src)


def anything(src: Source, depth: int = 0) -> Any:
    kind = src.choice(("float", "int", "bool", "str", "none", "array", "object", "list"))
    if kind == "array":
        return _hostile_array(src)
    if kind == "object":
        return instance(src, src.choice(sorted(_classes())), depth)
    if kind == "list":
        return [anything(src, depth + 1) for _ in range(src.integer(0, 3))] if depth < 2 else []
    return _scalar(src, kind)


def _callback(src: Source) -> Callable[..., Any]:
    result = src.choice((0.5, math.nan, math.inf, -1.0, "x", None, (1.0, 2.0), 1e300))
    raises = src.choice((False, False, True))

    def callback(*_args: Any) -> Any:
        if raises:
            raise ValueError("the callback refuses")
        return result

    return callback


def instance(src: Source, name: str, depth: int = 0) -> Any:
    """Mostly a valid instance of `name`; sometimes an uninitialised one, or another class's."""
    form = src.choice(("valid",) * 6 + ("uninitialised", "other", "none"))
    if form == "uninitialised":
        cls = _classes()[name]
        return cls.__new__(cls)
    if form == "other" and depth < 2:
        return valid_instance(src.choice(sorted(_classes())))
    if form == "none":
        return None
    return valid_instance(name)


# ---- calls --------------------------------------------------------------------------------


@dataclass
class Call:
    entry: Entry
    target: Any
    args: list[Any]
    kwargs: dict[str, Any]

    def __repr__(self) -> str:
        def short(v: Any) -> str:
            if isinstance(v, np.ndarray):
                return f"array(shape={v.shape}, dtype={v.dtype}, values={np.ravel(v)[:6]!r})"
            try:
                text = repr(v)
            except TypeError:  # an uninitialised instance refuses its __repr__ too
                text = f"{type(v).__name__}.__new__({type(v).__name__})"
            return text if len(text) < 120 else text[:117] + "..."

        where = f"{self.entry.owner}." if self.entry.owner else ""
        args = ", ".join(
            [short(a) for a in self.args] + [f"{k}={short(v)}" for k, v in self.kwargs.items()]
        )
        return f"{where}{self.entry.name} [{self.entry.kind}] ({args})"


def make_call(src: Source, entry: Entry) -> Call:
    """A call of `entry` with arguments drawn from `src`."""
    # Casting an extreme value to float32 or an integer dtype warns; the cast is what is wanted.
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return _make_call(src, entry)


def _make_call(src: Source, entry: Entry) -> Call:
    params = src.choice(entry.overloads)
    args: list[Any] = []
    kwargs: dict[str, Any] = {}
    # Half the calls are ordinary but for at most one argument, so that they get past the
    # argument checks into the library; the others may spoil every argument.
    if entry.kind != "setstate" and src.choice((True, False)):
        spoiled = src.integer(-1, len(params) - 1)  # -1: none
        for i, p in enumerate(params):
            if i == spoiled:
                kwargs[p.name] = value(src, p)
            elif not p.optional or src.choice((True, False)):
                kwargs[p.name] = plausible_value(src, p)
        target = valid_instance(entry.owner) if entry.kind in ("method", "setter") else None
        return Call(entry, target, args, kwargs)
    for p in params:
        if p.optional and src.choice((True, False, False)):
            continue
        if p.optional or src.choice((True,) * 9 + (False,)):
            kwargs[p.name] = value(src, p)
        # else: the argument is missing, an arity error pybind11 reports
    if src.choice((False,) * 19 + (True,)):
        args.append(anything(src))  # one argument too many
    target: Any = None
    if entry.kind in ("method", "setter", "setstate"):
        target = instance(src, entry.owner or "", 0)
        if target is None or src.choice((False,) * 9 + (True,)):
            cls = _classes()[entry.owner or ""]
            target = cls.__new__(cls)
    if entry.kind == "setstate":
        target = _classes()[entry.owner or ""].__new__(_classes()[entry.owner or ""])
        kwargs = {"state": _pickled_state(src, entry.owner or "")}
    return Call(entry, target, args, kwargs)


def _pickled_state(src: Source, owner: str) -> Any:
    """A state for __setstate__: a real one, a tampered one, or anything."""
    try:
        state = valid_instance(owner).__getstate__()
    except Exception:
        return anything(src)
    form = src.choice(("real", "tampered", "tampered", "short", "anything"))
    if form == "real":
        return state
    if form == "anything":
        return anything(src)
    items = list(state) if isinstance(state, tuple) else [state]
    if form == "short":
        return tuple(items[: src.integer(0, max(len(items) - 1, 0))])
    if items:
        items[src.integer(0, len(items) - 1)] = anything(src)
    return tuple(items) if isinstance(state, tuple) else items[0]


def run(call: Call) -> Any:
    """Carries out the call; exceptions propagate."""
    e = call.entry
    if e.kind == "function":
        return getattr(_core, e.name)(*call.args, **call.kwargs)
    if e.kind == "constructor":
        return getattr(_core, e.name)(*call.args, **call.kwargs)
    if e.kind == "setter":
        values = [*call.args, *call.kwargs.values()]
        setattr(call.target, e.name, values[0] if values else None)
        return getattr(call.target, e.name)
    if e.kind == "setstate":
        call.target.__setstate__(call.kwargs["state"])
        return call.target
    return getattr(call.target, e.name)(*call.args, **call.kwargs)


def problem(call: Call) -> str | None:
    """None when the call returned or raised a clean exception; else what went wrong."""
    try:
        with warnings.catch_warnings():
            # A warning (e.g. numpy's on a cast of an extreme value) is no failure of the call.
            warnings.simplefilter("ignore")
            run(call)
    except CLEAN as exc:
        return None if str(exc).strip() else f"{type(exc).__name__} without a message"
    except Exception as exc:
        return f"{type(exc).__name__}: {exc}"
    return None


def pickling_round_trip(obj: Any) -> bool:
    """Whether obj pickles to an object that pickles to the same bytes."""
    data = pickle.dumps(obj)
    return pickle.dumps(pickle.loads(data)) == data
