"""Input limits: how large a drawing, CAD file or job file stackcad reads.

Each reader counts what a file holds before the work that grows with it starts (an SVG's
elements with every ``<use>`` expanded, a DXF's entities with every block insert and MINSERT
array expanded, a job's ops and points) and refuses a file over a limit with an error that
names the limit, the count and how to raise it. The defaults are five to ten times what a
large design needs (a 2,000-part campus compiles to a 19 MB job.json of 5,485 ops and 374,000
points), so they stop only files that would run for minutes or take gigabytes.

A limit is raised for one call with the readers' ``limits=`` keyword
(``import_svg(path, limits={"svg_elements": 50_000})``, ``Job.from_json(path, limits=...)``),
or for everything inside a ``with raised({...}):`` block, which is what the command line's
``--limit NAME=VALUE`` does (so a model script's own imports see it too).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from contextvars import ContextVar

from ..errors import StackError

DEFAULTS: dict[str, float] = {
    "file_mb": 100,
    "depth": 64,
    "svg_elements": 20_000,
    "dxf_entities": 50_000,
    "vertices": 2_000_000,
    "ops": 50_000,
    "coordinate_mm": 1e6,
}
"""Limit name -> its default."""

MEANING = {
    "file_mb": "MB of a drawing, STEP or job file",
    "depth": "levels of nesting: SVG groups and <use>, DXF blocks inserted in blocks, JSON arrays and objects",
    "svg_elements": "SVG elements, each <use> counted as the elements it copies",
    "dxf_entities": "DXF entities, each block insert counted as the entities it copies (MINSERT: times rows x columns)",
    "vertices": "points of a drawing's outlines (curves as drawn, before flattening) or of a job file",
    "ops": "operations in a job file",
    "coordinate_mm": "mm from the origin of any coordinate of a drawing or job file",
}
"""Limit name -> what it counts (the README's table)."""

MOST = {"depth": 200}
"""The furthest a limit can be raised: the readers (svgelements, ezdxf's blocks, the job's
checks) follow nesting by recursion, which Python stops at about 1,000 frames."""

_raised: ContextVar[Mapping[str, float]] = ContextVar("stackcad_limits", default={})


class LimitError(StackError):
    """A limit's name or value is not one stackcad knows (a typo in ``--limit`` or ``limits=``)."""


def check_given(given: Mapping | None) -> dict[str, float]:
    """``given`` as {name: value}, or LimitError for an unknown name or a value that is no positive number."""
    out: dict[str, float] = {}
    for name, value in dict(given or {}).items():
        if name not in DEFAULTS:
            from difflib import get_close_matches

            near = get_close_matches(str(name), DEFAULTS, n=1)
            hint = f"did you mean {near[0]!r}? " if near else ""
            raise LimitError(f"no input limit called {name!r}: {hint}the limits are {', '.join(DEFAULTS)}")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
            raise LimitError(f"the limit {name} must be a positive number, got {value!r}")
        if value > MOST.get(name, math.inf):
            raise LimitError(f"the limit {name} can be raised to {MOST[name]} at most (the readers recurse that deep), got {value!r}")
        out[name] = value
    return out


def parse(items: Iterator[str] | list[str] | tuple[str, ...]) -> dict[str, float]:
    """``["svg_elements=50000", "file_mb=500"]`` (the CLI's ``--limit``) as {name: value}."""
    out: dict[str, float] = {}
    for item in items:
        name, sep, text = str(item).partition("=")
        try:
            value = float(text.replace("_", "").replace(",", ""))
        except ValueError:
            value = None
        if not sep or value is None:
            raise LimitError(f"--limit {item!r}: give NAME=NUMBER, e.g. --limit svg_elements=50000")
        out[name.strip()] = int(value) if value.is_integer() else value
    return check_given(out)


@contextmanager
def raised(given: Mapping | None):
    """Within the block, the limits in ``given`` replace the defaults (for every reader called)."""
    token = _raised.set({**_raised.get(), **check_given(given)})
    try:
        yield
    finally:
        _raised.reset(token)


class Limits:
    """The limits in force for one read: the defaults, then ``raised``, then the call's ``limits=``."""

    def __init__(self, given: Mapping | None = None, how: str = "limits="):
        self.values = {**DEFAULTS, **_raised.get(), **check_given(given)}
        self.how = how

    def __getitem__(self, name: str) -> float:
        return self.values[name]

    def check(self, name: str, count: float, where: str, error: type[StackError], what: str | None = None) -> None:
        """``error`` naming ``where``, the limit, the count and how to raise it, if ``count`` is over the limit."""
        limit = self.values[name]
        if count > limit:
            raise error(over(name, count, limit, where, what))

    def file(self, path, error: type[StackError]) -> None:
        """The file's size against ``file_mb``, before it is read."""
        import os

        size = os.path.getsize(path) / 1e6
        self.check("file_mb", size, str(getattr(path, "name", path)), error, f"{size:.1f} MB")


def over(name: str, count: float, limit: float, where: str, what: str | None = None) -> str:
    """The message of a limit exceeded: where, what, the limit, and how to raise it."""
    shown = what or f"{fmt_count(count)} {MEANING[name].split(',')[0]}"
    return f"{where}: {shown} is over the input limit {name} = {fmt_count(limit)}: if the file is meant to be this large, " + how(name, count)


def how(name: str, count: float) -> str:
    """How to raise limit ``name`` to ``count``: the keyword and the command line's option."""
    need = str(math.ceil(count)) if abs(count) < 1e15 else f"{count:.3g}"
    return f"raise the limit with limits={{{name!r}: {need}}} (stackcad build/verify --limit {name}={need})"


def fmt_count(v: float) -> str:
    """A count or limit for messages: ``20,000``; a huge or fractional one rounded (``1.75e+300``)."""
    if not math.isfinite(v):
        return str(v)
    if abs(v) >= 1e15:
        return f"{v:.3g}"
    if float(v).is_integer():
        return f"{int(v):,}"
    return f"{v:.3g}"
