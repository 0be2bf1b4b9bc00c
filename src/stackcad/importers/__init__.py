"""Designs from the tools people already draw in: SVG (``import_svg``), DXF (``import_dxf``),
STEP (``import_step``) and meshes (``import_mesh``: STL, 3MF, OBJ, PLY) into a ``Stack``.

Modules: ``svg`` (Inkscape layers, fills and colours), ``dxf`` (layers, closed contours,
entity colours), ``step`` (a coloured, labelled assembly), ``mesh`` (objects
stair-stepped onto sheets), ``shapes`` (what they share:
sheet names, contours into regions, part names, items into a Stack). Each reads its file
with a library loaded only when called.
"""

from __future__ import annotations

from ..errors import suggest_keywords
from .dxf import import_dxf
from .mesh import import_mesh
from .step import import_step
from .svg import import_svg

# a mistyped keyword says "did you mean" (the modules keep the plain functions)
import_svg, import_dxf, import_step, import_mesh = (
    suggest_keywords(f) for f in (import_svg, import_dxf, import_step, import_mesh)
)

__all__ = ["import_svg", "import_dxf", "import_step", "import_mesh"]
