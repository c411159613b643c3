"""The exception family of cffdi.

The C++ core throws ``cffdi::InvalidArgument`` and ``cffdi::Error``; the bindings translate both
into :class:`CffdiError`, so one ``except CffdiError`` catches every failure the library reports.
It derives from :class:`ValueError` because nearly all of them are a caller's bad input.
"""

from __future__ import annotations


class CffdiError(ValueError):
    """Raised by cffdi for bad input or a computation it cannot carry out."""


class ScenarioError(CffdiError):
    """A scenario file is unreadable or has bad keys; the message names every one."""


class ShapeModelError(CffdiError):
    """A shape model file is unreadable, empty or not watertight."""


__all__ = ["CffdiError", "ScenarioError", "ShapeModelError"]
