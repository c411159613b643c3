"""The machinery of the scenario schema: one :class:`Spec` per key, kept in dataclass metadata.

The schema is written once, as frozen dataclasses whose fields are declared with
:func:`setting` (one key) or :func:`section` (one ``[table]``).  Every consumer reads the same
metadata: the loader validates against it and fills in defaults, the documentation generator
renders it as tables, and ``scenarios/default.toml`` is generated from it.  Nothing about a key
is therefore written twice, and a key cannot be documented but unchecked, or the reverse.

Checks that span several keys (a camera period that must be a whole number of dynamics steps,
an orbit that must clear the body) are registered with :func:`cross_check`; the loader runs a
check only when every key it reads passed its own validation, so one bad value yields one
message, not a cascade.

The concrete sections live in :mod:`cffdi.scenario.sections`.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any, Literal

Kind = Literal["str", "int", "float", "bool", "vector", "path"]

SPEC_KEY = "cffdi.spec"
SECTION_KEY = "cffdi.section"

# File suffixes a ``path`` setting accepts; trimesh reads all three.
SHAPE_SUFFIXES = (".obj", ".ply", ".stl")


@dataclass(frozen=True)
class Spec:
    """Everything the loader, the docs and the default file need to know about one key.

    Bounds apply to a number, or to every element of a vector.  ``gt``/``lt`` are exclusive
    and ``ge``/``le`` inclusive, because the contracts differ (a time step must be strictly
    positive, a noise level may be zero).
    """

    kind: Kind
    default: Any
    doc: str
    unit: str = ""
    ge: float | None = None
    gt: float | None = None
    le: float | None = None
    lt: float | None = None
    choices: tuple[str, ...] | None = None
    length: int | None = None
    nonempty: bool = False
    nonzero: bool = False
    normalise: bool = False
    sentinel: str | None = None
    limit: str = ""

    @property
    def doc_text(self) -> str:
        """The doc as the docs and the default file show it: with the upper bound's reason."""
        return f"{self.doc} Upper bound: {self.limit}" if self.limit else self.doc

    @property
    def type_text(self) -> str:
        """The type as the docs show it, in TOML's vocabulary."""
        if self.kind == "vector":
            return f"array of {self.length} floats"
        if self.kind == "path":
            return "string (path)"
        return {"str": "string", "int": "integer", "float": "float", "bool": "boolean"}[self.kind]

    @property
    def range_text(self) -> str:
        """The allowed values in one short phrase, e.g. ``(0, 1]`` or ``>= 0``."""
        parts: list[str] = []
        if self.choices is not None:
            parts.append(", ".join(f'"{c}"' for c in self.choices))
        if self.kind == "path":
            suffixes = ", ".join(SHAPE_SUFFIXES[:-1]) + " or " + SHAPE_SUFFIXES[-1]
            parts.append(f'"{self.sentinel}" or a path to a {suffixes} file')
        interval = self.interval_text
        if interval:
            parts.append(f"each {interval}" if self.kind == "vector" else interval)
        if self.nonempty:
            parts.append("non-empty")
        if self.nonzero:
            parts.append("non-zero")
        if self.normalise:
            parts.append("normalised on load")
        return "; ".join(parts)

    @property
    def interval_text(self) -> str:
        """The numeric bounds alone, in interval notation when both ends are bounded."""
        low = self.ge if self.ge is not None else self.gt
        high = self.le if self.le is not None else self.lt
        if low is not None and high is not None:
            left = "[" if self.ge is not None else "("
            right = "]" if self.le is not None else ")"
            return f"{left}{_num(low)}, {_num(high)}{right}"
        if low is not None:
            return f"{'>=' if self.ge is not None else '>'} {_num(low)}"
        if high is not None:
            return f"{'<=' if self.le is not None else '<'} {_num(high)}"
        return ""

    def out_of_range(self, value: float) -> bool:
        """Whether a number violates the bounds (choices are checked by the loader)."""
        return (
            (self.ge is not None and value < self.ge)
            or (self.gt is not None and value <= self.gt)
            or (self.le is not None and value > self.le)
            or (self.lt is not None and value >= self.lt)
        )


def _num(x: float) -> str:
    """Format a bound compactly: ``1`` rather than ``1.0``, ``1e-09`` rather than 0.000000001."""
    return f"{x:g}"


def setting(
    default: Any,
    doc: str,
    *,
    unit: str = "",
    kind: Kind | None = None,
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    choices: tuple[str, ...] | None = None,
    nonempty: bool = False,
    nonzero: bool = False,
    normalise: bool = False,
    limit: str = "",
) -> Any:
    """Declare one scenario key as a dataclass field carrying its :class:`Spec`.

    The kind is inferred from the default (``512`` is an integer, ``512.0`` a float, a tuple a
    vector of that length) so the common case reads like a table row; pass ``kind="path"`` for
    a file path whose relative form is resolved against the scenario file.  The return type is
    ``Any`` so the field's annotation, not this helper, gives the attribute its static type.
    ``limit`` says why an upper bound is there (what a larger value would cost), for keys
    bounded only to keep a run finite; the docs print it.
    """
    if kind is None:
        kind = _infer_kind(default)
    spec = Spec(
        kind=kind,
        default=default,
        doc=doc,
        unit=unit,
        ge=ge,
        gt=gt,
        le=le,
        lt=lt,
        choices=choices,
        length=len(default) if kind == "vector" else None,
        nonempty=nonempty,
        nonzero=nonzero,
        normalise=normalise,
        sentinel=default if kind == "path" else None,
        limit=limit,
    )
    return dataclasses.field(default=default, metadata={SPEC_KEY: spec})


def _infer_kind(default: Any) -> Kind:
    # bool first: it is a subclass of int, and True must not become an integer key.
    if isinstance(default, bool):
        return "bool"
    if isinstance(default, int):
        return "int"
    if isinstance(default, float):
        return "float"
    if isinstance(default, str):
        return "str"
    if isinstance(default, tuple) and all(isinstance(x, float) for x in default):
        return "vector"
    raise TypeError(f"cannot infer a scenario kind from default {default!r}")


def section(cls: type, doc: str) -> Any:
    """Declare a ``[table]`` of the scenario: a field holding a section dataclass."""
    return dataclasses.field(default_factory=cls, metadata={SECTION_KEY: doc})


_EXPECTED_TYPES: dict[Kind, tuple[type, ...]] = {
    "str": (str,),
    "int": (int,),
    "float": (float,),
    "bool": (bool,),
    "vector": (tuple,),
    "path": (str,),
}


def config_section(cls: type) -> type:
    """Class decorator for a section: make it a frozen dataclass and check its schema.

    The check runs at import and raises :class:`TypeError` when a field's annotation
    disagrees with its spec (``x: float = setting(1, ...)``, a float key with an integer
    default), so a mistake in a new section fails immediately rather than as a confusing
    validation message later.
    """
    dc = dataclass(frozen=True)(cls)
    hints = typing.get_type_hints(dc)
    for f in dataclasses.fields(dc):
        spec = f.metadata.get(SPEC_KEY)
        if spec is None:
            continue
        hint = hints[f.name]
        origin = typing.get_origin(hint) or hint
        if origin is Literal:
            if spec.choices != typing.get_args(hint):
                raise TypeError(f"{cls.__name__}.{f.name}: Literal does not match choices")
            origin = str
        if origin not in _EXPECTED_TYPES[spec.kind]:
            raise TypeError(
                f"{cls.__name__}.{f.name}: annotation {hint!r} does not match kind {spec.kind}"
            )
        if spec.limit and spec.le is None and spec.lt is None:
            raise TypeError(f"{cls.__name__}.{f.name}: a limit's reason needs an upper bound")
        if spec.kind == "vector" and spec.nonzero and math.hypot(*spec.default) == 0.0:
            raise TypeError(f"{cls.__name__}.{f.name}: the default must be non-zero")
    return dc


def iter_specs(cls: type) -> Iterator[tuple[str, Spec]]:
    """The (name, spec) pairs of a section or of the top level, in declaration order."""
    for f in dataclasses.fields(cls):
        spec = f.metadata.get(SPEC_KEY)
        if spec is not None:
            yield f.name, spec


def iter_sections(cls: type) -> Iterator[tuple[str, type, str]]:
    """The (name, dataclass, doc) of every ``[table]`` of the scenario, in declaration order."""
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        doc = f.metadata.get(SECTION_KEY)
        if doc is not None:
            yield f.name, hints[f.name], doc


def section_to_dict(obj: Any) -> dict[str, Any]:
    """A section or the top level as plain TOML-compatible values (tuples become lists)."""
    out: dict[str, Any] = {}
    for name, spec in iter_specs(type(obj)):
        value = getattr(obj, name)
        out[name] = list(value) if spec.kind == "vector" else value
    for name, _cls, _doc in iter_sections(type(obj)):
        out[name] = section_to_dict(getattr(obj, name))
    return out


@dataclass(frozen=True)
class CrossCheck:
    """A rule over several keys; ``func`` gets their values and returns a problem or None.

    The problem is reported under the first key, the one a user most likely has to change.
    """

    keys: tuple[str, ...]
    doc: str
    func: Callable[..., str | None]


CROSS_CHECKS: list[CrossCheck] = []


def cross_check(
    *keys: str, doc: str
) -> Callable[[Callable[..., str | None]], Callable[..., str | None]]:
    """Register a cross-field check on the dotted ``keys``; ``doc`` goes into the docs."""

    def register(func: Callable[..., str | None]) -> Callable[..., str | None]:
        CROSS_CHECKS.append(CrossCheck(keys=keys, doc=doc, func=func))
        return func

    return register


__all__ = [
    "CROSS_CHECKS",
    "SHAPE_SUFFIXES",
    "CrossCheck",
    "Spec",
    "config_section",
    "cross_check",
    "iter_sections",
    "iter_specs",
    "section",
    "section_to_dict",
    "setting",
]
