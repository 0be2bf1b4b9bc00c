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
    """Format a place the way every message does: (x, y) in mm with one decimal."""
    return f"({x:.1f}, {y:.1f})"
