"""Text generated from the schema: the key reference (docs/scenario.md) and TOML files.

Both are generated rather than written by hand so they cannot drift from the loader; the
tests compare the committed files with these functions' output.
"""

from __future__ import annotations

import json
import textwrap
from typing import Any

from cffdi.scenario.schema import CROSS_CHECKS, Spec, iter_sections, iter_specs
from cffdi.scenario.sections import Scenario

_INTRO = """\
# Scenario files

<!-- Generated from python/cffdi/scenario/sections.py by
`python -m cffdi.scenario --write docs/scenario.md`; edit the schema, not this file. -->

A scenario is a [TOML](https://toml.io) file, read with Python's `tomllib`, that fixes
everything an episode needs: the body, the sun, the orbit, the camera, the spacecraft, the
controller and the noise. Every key is optional and takes the default below when absent, so
an empty file is the default scenario; `scenarios/default.toml` writes every key out with
a comment.

`cffdi validate FILE` (or `cffdi.scenario.validate_file`) reports every problem at once, one
line per problem, each naming its dotted key (`camera.width: ...`): unknown keys (with a
"did you mean" suggestion), wrong types, values out of range, arrays of the wrong length, the
cross-field checks listed at the end, and TOML syntax errors with their line and column.
An integer is accepted where a float is expected; a boolean is never a number; `nan` and
`inf` are rejected.

## Frames and units

Units are SI except where a key's name says otherwise (`_deg`, `_au`, `_px`, `_hz`).
Positions and directions are in the **asteroid frame**: fixed to the body, with its origin
at the body's centre of mass. The body's rotation is neglected over an episode (as in the
paper), so the sun is fixed in that frame: `sun.direction` points from the asteroid towards
the sun and is normalised on load. The spacecraft flies a circular **sun-terminator orbit**
of radius `orbit.radius_m`, whose plane is perpendicular to the sun direction, pointing its
camera at the body's centre. Body-frame vectors (`spacecraft.*`) use the spacecraft's
principal axes, which are aligned with the camera axes.

A relative `world.shape` path is resolved against the folder of the scenario file, so a
scenario and its shape model can move together.

## Mode

`mode` chooses how the truth simulation forms its measurements:

- `"geometric"`: the paper's image formation. The map's keypoints are projected through
  the pinhole camera and kept or dropped by illumination and the active fault; fast, for
  campaigns.
- `"image"`: rendered images, real feature detection on them, and faults applied to the
  image (motion blur, broken-lens pixels, saturation and darkness); association to map
  landmarks uses the predicted pose, never the ground truth.

The counterfactual predictions of the diagnosis always use the geometric model.
"""


def schema_markdown() -> str:
    """The key-by-key reference, as committed in ``docs/scenario.md``."""
    parts = [_INTRO]
    parts.append("## Top level\n\n" + _table(Scenario, ""))
    for name, cls, doc in iter_sections(Scenario):
        parts.append(f"## [{name}]\n\n{_escape(doc)}\n\n" + _table(cls, name + "."))
    checks = "\n".join(
        f"- {', '.join(f'`{key}`' for key in check.keys)}: {check.doc}" for check in CROSS_CHECKS
    )
    parts.append(
        "## Cross-field checks\n\nReported under the first key named, once every key "
        f"involved is valid on its own.\n\n{checks}\n"
    )
    return "\n".join(parts)


def _table(cls: type, prefix: str) -> str:
    rows = [
        "| key | type | default | range / choices | unit | meaning |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for name, spec in iter_specs(cls):
        cells = [
            f"`{prefix}{name}`",
            spec.type_text,
            f"`{toml_value(spec.default)}`",
            spec.range_text or "any",
            spec.unit or "-",
            spec.doc_text,
        ]
        rows.append("| " + " | ".join(_escape(c) for c in cells) + " |")
    return "\n".join(rows) + "\n"


def _escape(text: str) -> str:
    return text.replace("|", "\\|")


def toml_value(value: Any) -> str:
    """One value in TOML syntax; floats keep their decimal point or exponent."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {value!r}")


def to_toml(scenario: Scenario | None = None, *, comments: bool = True) -> str:
    """A scenario as a TOML file that loads back equal (the defaults when None).

    Campaigns write the exact scenario of each episode next to its results with this; with
    ``comments`` every key is preceded by its doc line, unit and range.
    """
    scenario = Scenario() if scenario is None else scenario
    lines: list[str] = []
    if comments:
        lines += [
            "# cffdi scenario: every key with its value; docs/scenario.md explains each.",
            "# scenarios/default.toml is generated by",
            "#   python -m cffdi.scenario --toml --write scenarios/default.toml",
            "",
        ]
    lines += _toml_table(scenario, comments)
    for name, _cls, doc in iter_sections(Scenario):
        lines.append("")
        if comments:
            lines += _comment(doc)
        lines.append(f"[{name}]")
        lines += _toml_table(getattr(scenario, name), comments)
    return "\n".join(lines) + "\n"


def _toml_table(obj: Any, comments: bool) -> list[str]:
    lines = []
    for name, spec in iter_specs(type(obj)):
        if comments:
            lines += _comment(spec.doc_text + _comment_suffix(spec))
        lines.append(f"{name} = {toml_value(getattr(obj, name))}")
    return lines


def _comment_suffix(spec: Spec) -> str:
    unit = f" Unit: {spec.unit}." if spec.unit else ""
    allowed = f" Allowed: {spec.range_text}." if spec.range_text else ""
    return unit + allowed


def _comment(text: str) -> list[str]:
    return ["# " + line for line in textwrap.wrap(text, width=_COMMENT_WIDTH)]


_COMMENT_WIDTH = 98


__all__ = ["schema_markdown", "to_toml", "toml_value"]
