"""One exception family. Messages name the part, the sheet and the place, and say what to change."""

from __future__ import annotations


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
