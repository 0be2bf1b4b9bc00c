"""STEP in: an assembly from any CAD tool as a Stack.

Each solid is a part named after its label in the file (the solid's own, else its nearest
labelled parent's; sanitised and made unique). Colours are the bodies: solids of one colour
weld into one body, different colours are loose (``stack.add(..., bodies_by="color")``);
a file without colours adds each solid on its own (touching solids weld). Without a stack,
the sheets are the solids' distinct heights (every flat face's z, bottom first), or equal
sheets of ``thickness``; the work area is the assembly's plan grown by ``margin``, its
lower-left corner the origin, and its bottom at z = 0. Solids that are not prisms on those
sheets are refused with the stack's own located errors.
"""

from __future__ import annotations

import hashlib
import re
import subprocess
import sys
from pathlib import Path

from ..errors import DrawingError, StackError
from ..process.limits import Limits
from .shapes import MARGIN, part_names, work_area


def import_step(path, stack=None, thickness: float | None = None, *, name: str | None = None, margin: float = MARGIN,
                fit: str | None = None, limits: dict | None = None):
    """Read a STEP assembly into a Stack (made, or ``stack`` added to), and return it.

    Args:
        path: the .step / .stp file.
        stack: a Stack to add the solids to, where the file puts them. Defaults to a new one.
        thickness: for a new Stack, equal sheets of this thickness (mm) from the bottom of
            the assembly to its top. Defaults to None: one sheet between each two distinct
            heights of the solids' flat faces.
        name: the new Stack's name (default: the file's stem); with ``stack``, a prefix for
            the part names.
        margin: mm of sheet round the assembly in a new Stack. Defaults to 5.
        fit: stair-step solids that are not prisms on the sheets (fillets, curves):
            "mid", "inside" or "outside", as ``Stack.add(fit=)``; with ``thickness``, the
            assembly's height need not be a whole number of sheets. Defaults to None:
            such solids are refused.
        limits: input limits raised for this file, e.g. ``{"file_mb": 500}``
            (``stackcad.process.limits``). Defaults to None: the limits in force.

    Raises:
        DrawingError: the file cannot be read or holds no solids; StackError subclasses
        from ``stack.add`` (a solid that is not a prism on the sheets), each naming the file.
    """
    import build123d as bd

    from ..model.stack import Stack

    path = Path(path)
    file = path.name
    if not path.is_file():
        raise DrawingError(f"{path}: no such file")
    shape = read_step(path, limits)
    leaves = _leaves(shape)
    if not leaves:
        raise DrawingError(f"{file}: no solids in the file: export the parts as solids, not surfaces or meshes")
    coloured = any(colour is not None for _, _, colour in leaves)
    if stack is None:
        bb = shape.bounding_box()
        (dx, dy), size = work_area((bb.min.X, bb.min.Y, bb.max.X, bb.max.Y), margin)
        move = bd.Location((dx, dy, -bb.min.Z))
        levels = _levels([solid.moved(move) for solid, _, _ in leaves], bb.max.Z - bb.min.Z, thickness, file, fit)
        stack = Stack(thickness=[b - a for a, b in zip(levels, levels[1:])], size=size, name=name or path.stem)
        prefix = ""
    else:
        move = None
        prefix = f"{name}." if name else ""
    names = part_names([prefix + label for _, label, _ in leaves], {p.name for p in stack.parts}, fallback="solid")
    try:
        if coloured:
            placed = shape.moved(move) if move is not None else shape
            stack.add(placed, name=names[0], bodies_by="color", names=names, fit=fit)
        else:
            for (solid, _, _), part in zip(leaves, names):
                stack.add(solid.moved(move) if move is not None else solid, name=part, fit=fit)
    except StackError as e:
        raise type(e)(f"{file}: {e}") from e
    return stack


_PROBE = """
import sys
from OCP.IFSelect import IFSelect_RetDone
from OCP.STEPCAFControl import STEPCAFControl_Reader
from OCP.TCollection import TCollection_ExtendedString
from OCP.TDocStd import TDocStd_Document
reader = STEPCAFControl_Reader()
reader.SetNameMode(True)
reader.SetColorMode(True)
reader.SetLayerMode(True)
if reader.ReadFile(sys.argv[1]) != IFSelect_RetDone or reader.Reader().NbRootsForTransfer() == 0:
    sys.exit(3)
reader.Transfer(TDocStd_Document(TCollection_ExtendedString("XCAF")))
"""
"""Run in a child process: exit 3 if OCCT cannot parse the file, else transfer it as
build123d's ``import_step`` does (where a broken file crashes), without loading build123d."""
NOT_STEP = 3
_READ: dict[str, subprocess.CompletedProcess] = {}
"""The files (by content) a child has read without trouble in this process: read once."""


def read_step(path: Path, limits: dict | None = None):
    """The shapes of a STEP file (build123d's ``import_step``: labels and colours kept), read
    here only after a child process of this interpreter has read it whole: OCCT's reader can
    crash the process on a broken file (an entity that refers to itself: SIGSEGV), and in the
    child that becomes a DrawingError naming the file. A file that is no STEP, or is cut
    short, is refused as "not readable STEP" with the reader's first complaint and its line.
    """
    import build123d as bd

    file = path.name
    Limits(limits).file(path, DrawingError)
    with path.open("rb") as f:
        head = f.read(64)
        f.seek(0, 2)
        f.seek(max(0, f.tell() - 256))
        tail = f.read()
    fix = "export it again as STEP (AP214)"
    if not head.lstrip().upper().startswith(b"ISO-10303-21"):
        raise DrawingError(f"{file}: not readable STEP: it does not begin with ISO-10303-21; (not a STEP file): {fix}")
    if b"END-ISO-10303-21" not in tail.upper():
        raise DrawingError(f"{file}: not readable STEP: it ends before END-ISO-10303-21; (cut short?): {fix}")
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    child = _READ.get(digest) or subprocess.run(
        [sys.executable, "-c", _PROBE, str(path)], capture_output=True, text=True, errors="replace"
    )
    if child.returncode == 0:
        _READ[digest] = child
    said = re.search(r"Line\s*(\d+)\s*:\s*([^*\n]+)", child.stdout + child.stderr)
    where = f" (line {said.group(1)}: {said.group(2).strip()})" if said else ""
    if child.returncode == NOT_STEP:
        raise DrawingError(f"{file}: not readable STEP{where}: {fix}")
    if child.returncode < 0:
        import signal

        try:
            sig = signal.Signals(-child.returncode).name
        except ValueError:
            sig = f"signal {-child.returncode}"
        raise DrawingError(
            f"{file}: OCCT's STEP reader crashed reading this file ({sig}): the file is damaged (an entity that "
            f"refers to itself?); {fix}"
        )
    if child.returncode != 0:
        last = (child.stderr.strip().splitlines() or ["no message"])[-1]
        raise DrawingError(f"{file}: not readable STEP ({last[:200]}){where}: {fix}")
    try:
        return bd.import_step(str(path))
    except Exception as e:  # OCP reports a bad file as a generic failure
        raise DrawingError(f"{file}: not readable STEP ({type(e).__name__}: {e}): {fix}") from e


UNNAMED = {"COMPOUND", "SOLID", "SHELL", "COMPSOLID"}
"""Labels build123d writes for shapes that have none (their kind): no name of the user's."""


def _leaves(shape) -> list[tuple[object, str, object]]:
    """(solid, label, colour) for every solid, depth first as ``shape.solids()`` gives them:
    the label is the solid's own, else its nearest labelled parent's (numbered when it holds
    several); the colour its nearest coloured ancestor's."""
    out: list[tuple[object, str, object]] = []

    def walk(node, label: str, colour) -> None:
        own = getattr(node, "label", "") or ""
        label = own if own and own.upper() not in UNNAMED else label
        colour = getattr(node, "color", None) or colour
        kids = list(getattr(node, "children", None) or ())
        if kids:
            for kid in kids:
                walk(kid, label, colour)
            return
        solids = list(node.solids())
        for i, _ in enumerate(solids):
            out.append((None, f"{label}.{i}" if len(solids) > 1 else label, colour))

    walk(shape, "", None)
    solids = list(shape.solids())
    if len(solids) != len(out):
        return [(s, getattr(s, "label", "") or "solid", None) for s in solids]
    return [(s, label or "solid", colour) for s, (_, label, colour) in zip(solids, out)]


def _levels(solids, height: float, thickness: float | None, file: str, fit: str | None = None) -> list[float]:
    """Sheet boundaries (from z = 0): the distinct heights of the flat faces, or equal sheets
    (with ``fit``, as many as the height holds, rounded)."""
    snap = 1e-3
    if thickness is not None:
        if not (isinstance(thickness, (int, float)) and thickness > 0):
            raise DrawingError(f"{file}: thickness must be a positive number of mm, got {thickness!r}")
        n = round(height / thickness)
        if fit is not None:
            return [i * thickness for i in range(max(1, n) + 1)]
        if n < 1 or abs(n * thickness - height) > snap:
            raise DrawingError(
                f"{file}: the assembly is {height:.3f} mm tall, not a whole number of {thickness:g} mm sheets: "
                f"give the thickness its sheets have, or leave it out to take the sheets from the solids' heights"
            )
        return [i * thickness for i in range(n + 1)]
    zs: list[float] = []
    for solid in solids:
        for face in solid.faces():
            if face.geom_type.name == "PLANE" and abs(abs(face.normal_at().Z) - 1) < 1e-6:
                z = face.center().Z
                if all(abs(z - other) > snap for other in zs):
                    zs.append(z)
    zs.sort()
    if zs and zs[0] > snap:
        zs.insert(0, 0.0)
    if zs and zs[-1] < height - snap:
        zs.append(height)
    if len(zs) < 2:
        raise DrawingError(
            f"{file}: the solids have no flat tops and bottoms to take sheets from: give thickness=, or model "
            f"them as prisms (extrusions between flat faces)"
        )
    return [max(0.0, round(z, 6)) for z in zs]
