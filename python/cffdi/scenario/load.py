"""Loading and validation of scenarios against the schema in :mod:`cffdi.scenario.sections`.

Validation never stops at the first problem: a user fixing a file by hand should see every
mistake at once, each line naming its dotted key (``camera.width: ...``), so one run of
``cffdi validate`` is enough.  Values are only turned into dataclasses once the whole file is
known to be valid, so a :class:`~cffdi.scenario.sections.Scenario` that exists is always
consistent, including its cross-field checks.
"""

from __future__ import annotations

import datetime as _dt
import difflib
import math
import numbers
import os
import tomllib
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from cffdi.errors import ScenarioError
from cffdi.scenario.schema import (
    CROSS_CHECKS,
    SHAPE_SUFFIXES,
    Spec,
    iter_sections,
    iter_specs,
)
from cffdi.scenario.sections import Scenario

PathLike = str | os.PathLike[str]

_MISSING = object()


def load_scenario(path: PathLike) -> Scenario:
    """Read and validate a scenario file; missing keys take their defaults.

    Raises :class:`~cffdi.errors.ScenarioError` naming the file when it is missing, unreadable
    or not TOML (with tomllib's line and column), and otherwise listing every problem found,
    one per line.
    """
    scenario, problems, source = _load(path)
    if scenario is None:
        raise ScenarioError(_message(problems, source))
    return scenario


def validate_file(path: PathLike) -> list[str]:
    """The problems of a scenario file, one line each; empty when the file is valid.

    This is what ``cffdi validate`` prints; it never raises for a bad file.
    """
    return _load(path)[1]


def scenario_from_dict(data: Mapping[str, Any], source: PathLike | None = None) -> Scenario:
    """Validate nested plain values (as tomllib returns them) into a scenario.

    ``source`` is the file the values stand for: relative shape paths are resolved against its
    folder (the working directory when None).  Tuples are accepted wherever an array is.
    """
    src = None if source is None else Path(source)
    scenario, problems = _validate(data, src)
    if scenario is None:
        raise ScenarioError(_message(problems, src))
    return scenario


def with_overrides(scenario: Scenario, overrides: Mapping[str, Any]) -> Scenario:
    """A re-validated copy of ``scenario`` with dotted keys replaced.

    Campaigns sweep parameters this way (``{"camera.fov_deg": 45.0, "seed": 3}``); unlike
    :func:`dataclasses.replace` it runs every check, including the cross-field ones, and
    reports unknown keys with suggestions.
    """
    data = scenario.to_dict()
    for dotted, value in overrides.items():
        *parents, leaf = dotted.split(".")
        table = data
        for part in parents:
            child = table.get(part)
            if not isinstance(child, dict):
                child = table[part] = {}
            table = child
        current = table.get(leaf)
        # A whole table ({"camera": {"width": 640}}) updates that section, not replaces it.
        if isinstance(value, Mapping) and isinstance(current, dict):
            table[leaf] = {**current, **value}
        else:
            table[leaf] = value
    return scenario_from_dict(data, source=scenario.source)


def with_named_overrides(scenario: Scenario, overrides: Mapping[str, Any]) -> Scenario:
    """:func:`with_overrides`, with the overrides joining the name as the command line wrote
    them (``fault_free[fault.onset_s=2.7]``), so that results say what was changed; no
    overrides, the scenario as it is."""
    if not overrides:
        return scenario
    settings = ",".join(f"{k}={_toml_text(v)}" for k, v in overrides.items())
    return with_overrides(scenario, {**overrides, "name": f"{scenario.name}[{settings}]"})


def _toml_text(value: Any) -> str:
    """An override's value as it is written on the command line (TOML: true, not True)."""
    return str(value).lower() if isinstance(value, bool) else str(value)


def parse_overrides(pairs: Sequence[str]) -> dict[str, Any]:
    """Command-line ``KEY=VALUE`` pairs as :func:`with_overrides` takes them: each VALUE read as
    a TOML value (``false``, ``2.7``, ``[1, 0, 0]``), a bare word as a string."""
    overrides: dict[str, Any] = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        if not sep or not key:
            raise ScenarioError(f"an override is KEY=VALUE, e.g. fdi.tau=1e4; got {pair!r}")
        try:
            overrides[key] = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            overrides[key] = text
    return overrides


def _load(path: PathLike) -> tuple[Scenario | None, list[str], Path]:
    """Read, parse and validate; file-level failures name the file, not a key."""
    source = Path(path).expanduser()
    try:
        text = source.read_bytes().decode("utf-8")
    except FileNotFoundError:
        return None, [f"{source}: no such scenario file"], source
    except IsADirectoryError:
        return None, [f"{source}: is a directory, not a scenario file"], source
    except OSError as exc:
        return None, [f"{source}: cannot read the scenario file: {exc.strerror}"], source
    except UnicodeDecodeError as exc:
        return None, [f"{source}: not UTF-8 text (bad byte at offset {exc.start})"], source
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        return None, [f"{source}: TOML syntax error: {exc}"], source
    source = source.resolve()
    scenario, problems = _validate(data, source)
    return scenario, problems, source


def _message(problems: list[str], source: Path | None) -> str:
    if len(problems) == 1 and source is not None and problems[0].startswith(f"{source}:"):
        return problems[0]
    where = f" {source}" if source is not None else ""
    count = f"{len(problems)} problem{'s' if len(problems) != 1 else ''}"
    return f"invalid scenario{where} ({count}):\n" + "\n".join(problems)


def _validate(data: Any, source: Path | None) -> tuple[Scenario | None, list[str]]:
    """Check everything, then build the dataclasses only if no problem was found."""
    if not isinstance(data, Mapping):
        return None, [f"scenario: expected a table of keys, got {_describe(data)}"]
    base = source.parent if source is not None else Path.cwd()
    problems: list[str] = []
    values: dict[str, Any] = {}
    kwargs = _table(Scenario, data, "", base, problems, values)
    for check in CROSS_CHECKS:
        if all(key in values for key in check.keys):
            message = check.func(*(values[key] for key in check.keys))
            if message is not None:
                problems.append(f"{check.keys[0]}: {message}")
    if problems:
        return None, problems
    return Scenario(**kwargs, source=source), []


def _table(
    cls: type,
    table: Mapping[str, Any],
    prefix: str,
    base: Path,
    problems: list[str],
    values: dict[str, Any],
) -> dict[str, Any]:
    """Validate one table against a dataclass; returns its keyword arguments."""
    kwargs: dict[str, Any] = {}
    known: list[str] = []
    for name, spec in iter_specs(cls):
        known.append(name)
        key = prefix + name
        raw = table.get(name, _MISSING)
        value = spec.default if raw is _MISSING else _value(spec, key, raw, base, problems)
        if value is not _MISSING:
            kwargs[name] = values[key] = value
    for name, sub_cls, _doc in iter_sections(cls):
        known.append(name)
        key = prefix + name
        raw = table.get(name, {})
        if not isinstance(raw, Mapping):
            problems.append(f"{key}: expected a table [{key}], got {_describe(raw)}")
            continue
        before = len(problems)
        sub_kwargs = _table(sub_cls, raw, key + ".", base, problems, values)
        if len(problems) == before:
            kwargs[name] = sub_cls(**sub_kwargs)
    for name in table:
        if name not in known:
            problems.append(_unknown(str(name), prefix, known, cls))
    return kwargs


def _unknown(name: str, prefix: str, known: list[str], cls: type) -> str:
    """An unknown-key line with the nearest known key, or the section the key belongs in."""
    key = prefix + name
    sections = {n for n, _c, _d in iter_sections(cls)}

    def show(k: str) -> str:
        return f"[{prefix}{k}]" if k in sections else f"{prefix}{k}"

    close = difflib.get_close_matches(name, known, n=1, cutoff=0.6)
    if close:
        return f"{key}: unknown key; did you mean '{show(close[0])}'?"
    # Not a typo of a key here: perhaps a key of another section, exact or misspelt.
    others = {k.rsplit(".", 1)[-1]: k for k in reversed(_all_keys(Scenario)) if k != key}
    close = [name] if name in others else difflib.get_close_matches(name, others, n=1)
    if close:
        other = others[close[0]]
        home = f"[{other.rsplit('.', 1)[0]}]" if "." in other else "the top level"
        return f"{key}: unknown key; did you mean '{other}' (in {home})?"
    where = f"[{prefix[:-1]}]" if prefix else "the top level"
    return f"{key}: unknown key; known keys in {where}: {', '.join(known)}"


def _all_keys(cls: type, prefix: str = "") -> list[str]:
    keys = [prefix + name for name, _spec in iter_specs(cls)]
    for name, sub_cls, _doc in iter_sections(cls):
        keys.extend(_all_keys(sub_cls, prefix + name + "."))
    return keys


def _value(spec: Spec, key: str, raw: Any, base: Path, problems: list[str]) -> Any:
    """One key's checked value, or ``_MISSING`` after appending its problems."""
    if spec.kind == "bool":
        if isinstance(raw, bool):
            return raw
        return _bad(problems, key, f"expected true or false, got {_describe(raw)}")
    if spec.kind == "int":
        if isinstance(raw, bool) or not isinstance(raw, numbers.Integral):
            return _bad(problems, key, f"expected an integer, got {_describe(raw)}")
        return _in_range(spec, key, int(raw), problems)
    if spec.kind == "float":
        number = _number(key, raw, problems)
        return _MISSING if number is _MISSING else _in_range(spec, key, number, problems)
    if spec.kind == "vector":
        return _vector(spec, key, raw, problems)
    if spec.kind == "path":
        return _path(spec, key, raw, base, problems)
    return _string(spec, key, raw, problems)


def _bad(problems: list[str], key: str, message: str) -> Any:
    problems.append(f"{key}: {message}")
    return _MISSING


def _number(key: str, raw: Any, problems: list[str]) -> Any:
    """A finite float; integers are accepted, booleans are not (TOML keeps them apart)."""
    if isinstance(raw, bool) or not isinstance(raw, numbers.Real):
        return _bad(problems, key, f"expected a number, got {_describe(raw)}")
    try:
        number = float(raw)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        return _bad(problems, key, f"must be a finite number, got {raw!r}")
    return number


def _in_range(spec: Spec, key: str, number: Any, problems: list[str]) -> Any:
    if spec.out_of_range(number):
        both = (spec.ge, spec.gt) != (None, None) and (spec.le, spec.lt) != (None, None)
        return _bad(
            problems, key, f"must be {'in ' if both else ''}{spec.interval_text}, got {number!r}"
        )
    return number


def _vector(spec: Spec, key: str, raw: Any, problems: list[str]) -> Any:
    if hasattr(raw, "tolist") and not isinstance(raw, str):
        raw = raw.tolist()  # a numpy array from a campaign script, without importing numpy
    if not isinstance(raw, list | tuple):
        return _bad(
            problems, key, f"expected an array of {spec.length} numbers, got {_describe(raw)}"
        )
    if len(raw) != spec.length:
        return _bad(
            problems,
            key,
            f"expected an array of {spec.length} numbers, "
            f"got {len(raw)} item{'s' if len(raw) != 1 else ''}",
        )
    before = len(problems)
    items = []
    for i, item in enumerate(raw):
        number = _number(f"{key}[{i}]", item, problems)
        if number is not _MISSING:
            number = _in_range(spec, f"{key}[{i}]", number, problems)
        items.append(number)
    if len(problems) > before:
        return _MISSING
    norm = math.hypot(*items)
    if spec.nonzero and norm <= 1e-12:
        return _bad(problems, key, f"must be non-zero, got {items}")
    # A vector already of unit length is kept as given, so to_dict() round-trips exactly.
    if spec.normalise and abs(norm - 1.0) > 4e-16:
        items = [x / norm for x in items]
    return tuple(items)


def _string(spec: Spec, key: str, raw: Any, problems: list[str]) -> Any:
    if not isinstance(raw, str):
        return _bad(problems, key, f"expected a string, got {_describe(raw)}")
    if spec.nonempty and not raw.strip():
        return _bad(problems, key, "must not be empty")
    if spec.choices is not None and raw not in spec.choices:
        options = ", ".join(f'"{c}"' for c in spec.choices)
        close = difflib.get_close_matches(raw, spec.choices, n=1, cutoff=0.5)
        hint = f' (did you mean "{close[0]}"?)' if close else ""
        return _bad(problems, key, f'must be one of {options}; got "{raw}"{hint}')
    return raw


def _path(spec: Spec, key: str, raw: Any, base: Path, problems: list[str]) -> Any:
    """The sentinel, or an existing file's absolute path (relative to the scenario's folder)."""
    if raw == spec.sentinel:
        return raw
    suffixes = ", ".join(SHAPE_SUFFIXES)
    if not isinstance(raw, str | os.PathLike) or not str(raw).strip():
        return _bad(
            problems,
            key,
            f'expected "{spec.sentinel}" or a path to a {suffixes} file, got {_describe(raw)}',
        )
    given = Path(raw).expanduser()
    if given.suffix.lower() not in SHAPE_SUFFIXES:
        return _bad(
            problems,
            key,
            f'a shape file must end in one of {suffixes}, got "{raw}" (or write "{spec.sentinel}")',
        )
    resolved = given if given.is_absolute() else base / given
    if not resolved.is_file():
        what = "is not a file" if resolved.exists() else "not found"
        relative = "" if given.is_absolute() else f' ("{raw}" relative to {base})'
        return _bad(problems, key, f"shape file {what}: {resolved}{relative}")
    return str(resolved.resolve())


def _describe(raw: Any) -> str:
    """A value as a TOML user would call it: ``an integer (5)``, ``a string ("x")``."""
    if isinstance(raw, bool):
        return f"a boolean ({str(raw).lower()})"
    if isinstance(raw, numbers.Integral):
        return f"an integer ({raw})"
    if isinstance(raw, numbers.Real):
        return f"a float ({raw!r})"
    if isinstance(raw, str):
        shown = raw if len(raw) <= 40 else raw[:37] + "..."
        return f'a string ("{shown}")'
    if isinstance(raw, list | tuple):
        return f"an array of {len(raw)} item{'s' if len(raw) != 1 else ''}"
    if isinstance(raw, Mapping):
        return "a table"
    if isinstance(raw, _dt.date | _dt.time):
        return f"a date/time ({raw.isoformat()})"
    return f"a {type(raw).__name__}"


__all__ = ["load_scenario", "scenario_from_dict", "validate_file", "with_overrides"]
