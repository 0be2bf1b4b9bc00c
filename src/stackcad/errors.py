"""One exception family. Messages name the part, the sheet and the place, and say what to change;
an error in the user's call names the line of the user's code that made it."""

from __future__ import annotations

import functools
import sys
from collections.abc import Sequence


class StackError(Exception):
    """Base of every error stackcad raises on bad input or an impossible job."""


class StackDefinitionError(StackError):
    """The stack itself is malformed: no sheets, a non-positive thickness, an empty stack."""


class PartError(StackError):
    """A part cannot be placed: not snapped, not prismatic, outside the work area, name clash."""


class OverlapError(PartError):
    """Two parts share volume."""


class SketchError(PartError):
    """A sketch is not planar or not horizontal."""


class BodyError(StackError):
    """A loosen/weld/bodies_by request does not fit the parts."""


class PlanError(StackError):
    """No plan exists: the message says which body, sheet and place, and why."""


class ProfileError(StackError):
    """A material or machine profile is unknown or malformed."""


class ModelFileError(StackError):
    """A model script cannot be run or defines no Stack."""


class JobFormatError(StackError):
    """A job.json file is not a valid stackcad job: the message gives the key path and what is wrong."""


class OutputError(StackError):
    """An output folder cannot be written: files stackcad did not write are in it, or the system refused."""


class DrawingError(StackError):
    """A drawing or CAD file (SVG, DXF, STEP) cannot be imported: names the file, layer, element and what to change."""


class KeywordError(StackError, TypeError):
    """A call with a keyword the function does not take (a TypeError too, as Python's own)."""


def fmt_point(x: float, y: float) -> str:
    """Format a place the way every message does: (x, y) in mm with one decimal (a huge or
    non-finite coordinate rounded: ``1.75e+300``, ``inf``)."""
    return f"({fmt_num(x, 1)}, {fmt_num(y, 1)})"


def fmt_num(v: float, decimals: int = 3) -> str:
    """A number for a message: ``decimals`` after the point up to a million, else three
    significant digits (``1.75e+300``), never hundreds of digits."""
    try:
        v = float(v)
    except (TypeError, ValueError, OverflowError):
        return repr(v)[:40]
    if v != v or abs(v) == float("inf") or abs(v) >= 1e6:
        return f"{v:.3g}"
    return f"{v:.{decimals}f}"


def call_site(skip: int = 1) -> str:
    """``file:line`` of the user's code that led to this call: the first frame, ``skip``
    frames up, outside stackcad (the masters count as stackcad, their examples as the
    user's); ``" via M"`` names the outermost master call M on the way (``axle.host``)."""
    frame = sys._getframe(skip + 1)
    via = ""
    while frame is not None:
        module = frame.f_globals.get("__name__", "")
        if module.startswith("stackcad.masters") and module != "stackcad.masters.examples":
            owner = frame.f_locals.get("self")
            name = frame.f_code.co_name
            via = f"{owner.name}.{name}" if isinstance(getattr(owner, "name", None), str) else name
        elif not (module == "stackcad" or module.startswith("stackcad.")) or module == "stackcad.masters.examples":
            return f"{frame.f_code.co_filename}:{frame.f_lineno}" + (f" via {via}()" if via else "")
        frame = frame.f_back
    return "unknown"


def suggest_keywords(func):
    """Decorate ``func`` so a call with a mistyped keyword raises ``KeywordError`` naming the
    caller's line and the closest keyword ``func`` takes ("did you mean 'radius'?"). Costs
    nothing on a good call: only a TypeError raised while binding the arguments is looked at."""

    @functools.wraps(func)
    def checked(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except TypeError as e:
            if e.__traceback__ is None or e.__traceback__.tb_next is not None:
                raise  # raised inside func, not by the call itself
            bad = [k for k in kwargs if k not in _keywords(func)]
            if not bad:
                raise
            raise keyword_error(func.__qualname__.removesuffix(".__init__"), bad[0], _keywords(func), 1) from None

    return checked


def keyword_error(name: str, bad: str, known: Sequence[str], skip: int = 1) -> KeywordError:
    """``file:line: name() takes no keyword 'radus': did you mean 'radius'?``, the line that
    of the frame ``skip`` frames above the caller of this function (1: the caller's caller)."""
    import difflib

    close = difflib.get_close_matches(bad, known, n=1, cutoff=0.6)
    hint = f"did you mean '{close[0]}'?" if close else f"it takes {', '.join(known)}"
    where = sys._getframe(skip + 1)
    return KeywordError(f"{where.f_code.co_filename}:{where.f_lineno}: {name}() takes no keyword '{bad}': {hint}")


@functools.cache
def _keywords(func) -> tuple[str, ...]:
    """The keywords ``func`` takes, in its signature's order."""
    import inspect

    kinds = (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY)
    return tuple(p.name for p in inspect.signature(func).parameters.values() if p.kind in kinds and p.name != "self")
