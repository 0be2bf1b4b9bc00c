"""The stack DSL: sheets, parts snapped to them, and the bodies they weld into.

A ``Stack`` is the model a user writes with build123d::

    stack = Stack(sheets=3, thickness=2.8, size=(200, 50))
    blade = stack.extrude(outline, sheets=0, name="blade")
    top = stack.extrude(outline, sheets=1, name="top_blade")
    stack.loosen(blade, top)

The work area spans x 0..width, y 0..height; sheet 0 lies on the table at z = 0.
Parts that touch weld into one body (the paper's editor default); ``loosen`` and ``weld``
change that. Part names, bodies and spans live here, never in ``Shape.label`` alone:
build123d drops labels through booleans.
"""

from __future__ import annotations

import numbers
import warnings
from functools import cached_property
from typing import Iterable, Sequence

from shapely.geometry import box

from ..errors import (
    BodyError,
    OverlapError,
    PartError,
    SketchError,
    StackDefinitionError,
    call_site,
    fmt_point,
    keyword_error,
    suggest_keywords,
)
from ..process.constants import DEFAULT_PROCESS, Process
from .bodies import named, touching, weld_groups
from .geometry import TOUCH, polygons
from .parts import (
    FootprintBoxes,
    MAX_STRENGTH,
    Body,
    Part,
    PartRef,
    Sheet,
    SheetsLike,
    StackWarning,
    as_build123d,
    colour_key,
    coloured_solids,
    number,
    place_of,
    shown,
    span,
    span_of,
    stack_numbers,
)
from .sheetmap import SheetMap, WeldRequest
from .slicing import build_sheet_maps, slice_fitted
from .stairs import is_mesh


class Stack:
    """A stack of acrylic sheets and the parts built in it.

    Args:
        sheets: number of sheets, 1 to 100. Defaults to the length of a ``thickness``
            list, else 3.
        thickness: one thickness for all sheets, or one per sheet (bottom first), in mm,
            each above 0 and at most 100. Defaults to 3.0.
        size: work area (width, height) in mm, each above 0 and at most 10000; it spans
            (0, 0)..(width, height). Defaults to (200, 50).
        name: used for output file names. Defaults to "stack".
        tolerance: chordal tolerance for discretising curves, mm, 0.0001 to 1. Defaults to 0.01.
        snap: how far a horizontal face may sit from a sheet boundary, mm, 0 to 0.1.
            Defaults to 1e-3.
        process: process constants for warnings about limits. Defaults to docs/process.md's.

    Every number is checked here, where it enters: a real number (not a string or a
    bool), finite and in range, or a StackDefinitionError saying which, the range and what
    to give.
    """

    @suggest_keywords
    def __init__(
        self,
        sheets: int | None = None,
        thickness: float | Sequence[float] = 3.0,
        size: tuple[float, float] = (200.0, 50.0),
        *,
        name: str = "stack",
        tolerance: float = 0.01,
        snap: float = 1e-3,
        process: Process = DEFAULT_PROCESS,
    ):
        thicknesses, width, height, tolerance, snap = stack_numbers(sheets, thickness, size, tolerance, snap)
        if not isinstance(name, str) or not name.strip():
            raise StackDefinitionError(f"Stack: name must be a non-empty string, got {shown(name)}: give e.g. name='scissors'")
        if not isinstance(process, Process):
            raise StackDefinitionError(
                f"Stack: process must be a stackcad.Process, got {type(process).__name__}: give e.g. Process(kerf=0.2)"
            )
        self.name = name
        self.width, self.height = width, height
        self.tolerance = tolerance
        self.snap = snap
        self.process = process
        z = 0.0
        self.sheets: list[Sheet] = []
        for i, t in enumerate(thicknesses):
            self.sheets.append(Sheet(i, z, t))
            z += t
        for s in self.sheets:
            if s.thickness < process.min_sheet_thickness:
                warnings.warn(
                    f"sheet {s.index} is {s.thickness} mm thick: sheets under "
                    f"{process.min_sheet_thickness} mm bend along welds (paper)",
                    StackWarning,
                    stacklevel=2,
                )
        self._parts: dict[str, Part] = {}
        self._boxes = FootprintBoxes()  # the parts' footprint boxes, so an overlap check meets only its neighbours
        self._by_id: dict[int, str] = {}
        self._loose: set[frozenset[str]] = set()
        self._welded: set[frozenset[str]] = set()
        self._weld_specs: dict[frozenset[str], tuple[float | None, bool]] = {}
        self._isolated: set[str] = set()  # loosen(a): a welds only by an explicit weld
        self._weld_sites: dict[frozenset[str], str] = {}  # the user's line of each weld(), for messages
        self._body_names: dict[str, str] = {}  # part -> the name its body was given (name_body)

    # -- sheets -------------------------------------------------------------------
    @property
    def boundaries(self) -> list[float]:
        """Heights of the sheet boundaries, z_0 = 0 .. top of the stack."""
        return [s.z for s in self.sheets] + [self.sheets[-1].top]

    @property
    def thicknesses(self) -> list[float]:
        return [s.thickness for s in self.sheets]

    @property
    def height_mm(self) -> float:
        return self.boundaries[-1]

    @property
    def center(self) -> tuple[float, float]:
        """Centre of the work area, handy for ``Pos(*stack.center)``."""
        return (self.width / 2, self.height / 2)

    # -- parts --------------------------------------------------------------------
    @suggest_keywords
    def extrude(self, sketch, sheets: SheetsLike = 0, name: str | None = None):
        """Extrude a horizontal build123d Sketch or Face onto sheets, snapped to their boundaries.

        Args:
            sketch: a planar, horizontal Sketch/Face (its height does not matter).
            sheets: ``1`` is sheet 1 alone; ``(0, 2)`` is sheets 0 to 2 inclusive.
            name: the part's name. Defaults to ``part<N>``.

        Returns:
            The build123d Part, labelled with its name.
        """
        import build123d as bd

        if name is not None and (not isinstance(name, str) or not name):
            raise PartError(f"stack.extrude: name must be a non-empty string, got {shown(name)}: give e.g. name='blade'")
        name = name or self._free_name()
        self._check_name(name)
        faces = list(getattr(sketch, "faces", lambda: [])())
        if not faces and hasattr(sketch, "faces"):
            raise SketchError(
                f"part '{name}': stack.extrude got an empty sketch (a {type(sketch).__name__} with no faces): check "
                f"the booleans that made it (a subtraction may have taken everything away) or draw it again"
            )
        if not faces:
            raise SketchError(f"part '{name}': stack.extrude needs a Sketch or Face, got {type(sketch).__name__}")
        c = faces[0].center()
        lo, hi = self._sheet_range(sheets, name, where=fmt_point(c.X, c.Y))
        on = f"on {span_of(lo, hi)}"
        z0 = None
        for f in faces:
            c = f.center()
            if f.geom_type.name != "PLANE":
                raise SketchError(
                    f"part '{name}' {on}: the sketch is not planar at {fmt_point(c.X, c.Y)}: draw it on Plane.XY"
                )
            if abs(abs(f.normal_at().Z) - 1) > 1e-6:
                raise SketchError(
                    f"part '{name}' {on}: the sketch is not horizontal at {fmt_point(c.X, c.Y)}: "
                    f"draw it on Plane.XY (or a plane parallel to it)"
                )
            bb = f.bounding_box()
            if bb.max.Z - bb.min.Z > 1e-6 or (z0 is not None and abs(bb.min.Z - z0) > 1e-6):
                raise SketchError(
                    f"part '{name}' {on}: the sketch's faces lie at different heights at {fmt_point(c.X, c.Y)}: "
                    f"keep them in one plane"
                )
            z0 = bb.min.Z
        bottom, top = self.sheets[lo].z, self.sheets[hi].top
        moved = [f.moved(bd.Location((0, 0, bottom - z0))) for f in faces]
        solid = bd.extrude(bd.Sketch(moved) if len(moved) > 1 else moved[0], amount=top - bottom, dir=(0, 0, 1))
        return self._register(solid, name)

    @suggest_keywords
    def add(self, shape, name: str | None = None, *, fit: str | None = None, bodies_by: str | None = None,
            names: Sequence[str] | None = None):
        """Add a build123d (or CadQuery) shape placed in the stack: a prism on sheet boundaries,
        or with ``fit``, any solid, stair-stepped onto the sheets.

        Args:
            shape: a build123d Part/Solid/Compound, or anything whose ``.wrapped`` is an OCP
                ``TopoDS_Shape`` (CadQuery shapes; a Workplane's solids), or a closed triangle
                mesh (a ``trimesh.Trimesh``, or anything with ``vertices`` and ``faces`` arrays;
                it needs ``fit``).
            name: the part's name; a compound's children get ``name.0``, ``name.1``...
                when added with ``bodies_by``. Defaults to ``part<N>``.
            fit: for a solid that is not a prism on the sheets (fillets, curves, slopes), each
                sheet's footprint: ``"mid"`` its section at mid-height, ``"inside"`` the common
                part of its sections in the sheet (a cavity, a bore), ``"outside"`` their union
                (a pin, a shaft); see docs/fit.md. A prism is taken exactly whatever ``fit``
                says. Defaults to None: a solid that is not a prism is refused.
            bodies_by: ``"color"`` adds each child solid as its own part; children of the
                same colour weld into one body, different colours stay loose (the paper's rule).
                A solid takes the ``color`` of its nearest coloured ancestor in the
                compound's ``children`` tree.
            names: with ``bodies_by``, the children's names in order (``shape.solids()``'s),
                instead of ``name.0``, ``name.1``... (importers give the file's labels).

        Returns:
            The build123d shape (or the list of child shapes with ``bodies_by``).
        """
        if bodies_by is not None and bodies_by != "color":
            raise BodyError(f"bodies_by must be 'color', got {bodies_by!r}")
        if names is not None and bodies_by is None:
            raise BodyError("names= names the children of bodies_by='color': give bodies_by='color' too")
        if is_mesh(shape):  # a trimesh.Trimesh or alike: stair-stepped, never through OCCT
            return self._register(shape, name, fit)
        shape = as_build123d(shape, name)
        if bodies_by is None:
            return self._register(shape, name, fit)
        base = name or self._free_name()
        # every child is checked before any is registered: a failed add leaves the stack unchanged
        pending: list[Part] = []
        colours: dict[str, tuple | None] = {}
        children = coloured_solids(shape, base)
        if names is not None and len(names) != len(children):
            raise BodyError(f"part '{base}': names= gives {len(names)} names for {len(children)} solids: give one per solid")
        for i, (child, colour) in enumerate(children):
            part = self._prepare(child, names[i] if names is not None else f"{base}.{i}", pending, fit)
            pending.append(part)
            colours[part.name] = colour_key(colour)
        if len(colours) > 1 and all(c is None for c in colours.values()):
            warnings.warn(
                f"part '{base}': none of its {len(colours)} solids has a colour, so all weld into one body; "
                f"Compound([...]) and '+' drop colours: build it with Compound(children=[...]) of coloured shapes",
                StackWarning,
                stacklevel=2,
            )
        for part in pending:
            self._commit(part)
        names = list(colours)
        for i, a in enumerate(names):
            for b in names[i + 1 :]:
                (self._welded if colours[a] == colours[b] else self._loose).add(frozenset((a, b)))
        self._invalidate()
        return [p.shape for p in pending]

    def _register(self, shape, name: str | None, fit: str | None = None):
        part = self._prepare(shape, name or self._free_name(), [], fit)
        self._commit(part)
        return shape

    def _prepare(self, shape, name: str, pending: list[Part], fit: str | None = None, slices=None) -> Part:
        """Slice and check a part against the stack (and ``pending`` parts) without registering
        it; ``slices``: its PartSlices if already taken (a mesh's stair)."""
        self._check_name(name, pending)
        sl = slices or slice_fitted(name, shape, self.boundaries, self.tolerance, self.snap, fit)
        part = Part(name, shape, sl.lo, sl.hi, sl.footprints, sl.edges, sl.stairs)
        self._check_inside(part)
        self._check_overlaps(part, pending)
        return part

    def _commit(self, part: Part) -> None:
        try:
            part.shape.label = part.name
        except AttributeError:
            pass
        self._parts[part.name] = part
        self._boxes.add(part)
        self._by_id[id(part.shape)] = part.name
        self._invalidate()

    def _free_name(self) -> str:
        i = len(self._parts) + 1
        while f"part{i}" in self._parts:
            i += 1
        return f"part{i}"

    def _check_name(self, name: str, pending: Iterable[Part] = ()) -> None:
        other = self._parts.get(name) or next((p for p in pending if p.name == name), None)
        if other is not None:
            fp = other.footprints[other.lo]
            p = place_of(fp)
            raise PartError(
                f"the name '{name}' is used twice: a part of that name is already on {span(other)} at "
                f"{fmt_point(p.x, p.y)}: give each part its own name"
            )

    def _check_inside(self, part: Part) -> None:
        area = box(0, 0, self.width, self.height).buffer(self.snap)
        for sheet, fp in part.footprints.items():
            outside = fp.difference(area)
            if outside.area > TOUCH:
                p = place_of(outside)
                raise PartError(
                    f"part '{part.name}' lies outside the {self.width:g} x {self.height:g} mm work area in "
                    f"sheet {sheet} at {fmt_point(p.x, p.y)}: move it inside (0, 0)..({self.width:g}, {self.height:g})"
                )

    def _check_overlaps(self, part: Part, pending: Iterable[Part] = ()) -> None:
        near = self._boxes.meeting(part)  # parts whose boxes miss share no area
        for other in [*(p for p in self._parts.values() if p.name in near), *pending]:
            for sheet in set(part.footprints) & set(other.footprints):
                shared = part.footprints[sheet].intersection(other.footprints[sheet])
                if shared.area > TOUCH:
                    p = place_of(shared)
                    raise OverlapError(
                        f"parts '{other.name}' and '{part.name}' overlap in sheet {sheet} at "
                        f"{fmt_point(p.x, p.y)} ({shared.area:.2f} mm^2): make them disjoint "
                        f"(subtract one from the other) or put them on different sheets"
                    )

    @property
    def parts(self) -> list[Part]:
        return list(self._parts.values())

    def part(self, ref: PartRef) -> Part:
        """The Part record for a name, a Part, or the shape ``extrude``/``add`` returned."""
        if isinstance(ref, Part):
            return ref
        if isinstance(ref, str):
            if ref not in self._parts:
                raise BodyError(f"no part named '{ref}' (parts: {', '.join(self._parts) or 'none'})")
            return self._parts[ref]
        name = self._by_id.get(id(ref))
        if name is None:
            label = getattr(ref, "label", None) or getattr(ref, "name", None)
            called = f" '{label}'" if isinstance(label, str) and label else ""
            theirs = " (a part of that name is on another Stack, or the shape was changed after it was added)" if called else ""
            raise BodyError(
                f"{type(ref).__name__}{called} is not a part of this stack{theirs}: add it first, or give the "
                f"shape stack.extrude/stack.add returned, or the part's name"
            )
        return self._parts[name]

    # -- bodies -------------------------------------------------------------------
    def loosen(self, *parts: PartRef) -> None:
        """Disconnect the given parts from each other (the paper's loosen tool).

        ``loosen(a, b, c)`` disconnects every pair among them; ``loosen(a)`` alone
        disconnects ``a`` from every part it touches, including parts added later, and
        drops earlier welds of ``a``; a later ``weld(a, ...)`` still welds it.
        """
        if len(parts) == 1:
            name = self.part(parts[0]).name
            self._isolated.add(name)
            pairs = [p for p in self._welded if name in p]
        else:
            names = self._names(parts, "loosen")
            pairs = [frozenset((a, b)) for i, a in enumerate(names) for b in names[i + 1 :]]
        for pair in pairs:
            self._welded.discard(pair)
            self._loose.add(pair)
        self._invalidate()

    @suggest_keywords
    def weld(self, *parts: PartRef, strength: float | None = None, spiral: bool | None = None) -> None:
        """Weld the given parts into one body, whether or not they touch directly.

        Args:
            strength: the least shear strength (N) the weld between each pair of these
                parts must have where one lies on the other; where the welds along their
                outlines are too short, the compiler adds an interior spiral weld (the
                paper's 1470 kPa over a 1 mm wide path: about 1.5 N per mm). Defaults to None.
            spiral: True: always weld a spiral inside their overlap, the paper's extra-strong
                axle weld. False: never; weld along the outline even where the release that
                frees a part around it (a bore's) trims that part. Defaults to None: the planner
                welds a *pin* (an overlap whose every edge borders a loose part) with a spiral,
                as the paper welds its axle, and every other overlap along its outline.
        """
        names = self._names(parts, "weld")
        site = call_site()
        if strength is not None:
            strength = number(
                strength, "strength", "stack.weld", high=MAX_STRENGTH, unit="N", error=BodyError,
                fix="give the least force (N) the joint must hold, or leave strength out",
            )
        if spiral is not None and not isinstance(spiral, bool):
            raise BodyError(f"stack.weld: spiral must be True, False or None, got {shown(spiral)}")
        for i, a in enumerate(names):
            for b in names[i + 1 :]:
                pair = frozenset((a, b))
                self._loose.discard(pair)
                self._welded.add(pair)
                self._weld_sites[pair] = site
                if strength is not None or spiral is not None:
                    self._weld_specs[pair] = (strength, spiral)
        self._invalidate()

    def weld_requests(self, process: Process | None = None) -> list[WeldRequest]:
        """The welds asked for with ``weld(..., strength=, spiral=)``, per interface where the parts overlap."""
        process = process or self.process
        n_per_mm = process.weld_strength_kpa * process.joint_width * 1e-3
        body_of = {p: b.name for b in self.bodies for p in b.parts}
        out = []
        for pair, (strength, spiral) in sorted(self._weld_specs.items(), key=lambda kv: sorted(kv[0])):
            a, b = (self._parts[n] for n in sorted(pair))
            for lower, upper in ((a, b), (b, a)):
                for sheet, fp in lower.footprints.items():
                    above = upper.footprints.get(sheet + 1)
                    if above is None:
                        continue
                    for region in polygons(fp.intersection(above)):
                        if region.area > TOUCH:
                            length = strength / n_per_mm if strength else 0.0
                            out.append(
                                WeldRequest(body_of[a.name], sheet, region, length, spiral, (lower.name, upper.name),
                                            self._weld_sites.get(pair, ""))
                            )
        return out

    def weld_sites(self) -> list[tuple[str, str, str]]:
        """(part, part, where) of every ``weld()`` still in force: the user's ``file:line``, and the master on the way."""
        sites = sorted((sorted(pair), site) for pair, site in self._weld_sites.items() if pair in self._welded)
        return [(a, b, site) for (a, b), site in sites]

    @suggest_keywords
    def name_body(self, part: PartRef, name: str) -> None:
        """Call the body that holds ``part`` ``name`` (by default a body takes its first part's
        name): ``stack.name_body(base, "frame")``. The latest name given to a body's parts wins."""
        if not isinstance(name, str) or not name.strip():
            raise BodyError(f"stack.name_body: name must be a non-empty string, got {shown(name)}: give e.g. 'frame'")
        key = self.part(part).name
        self._body_names.pop(key, None)  # re-inserted last: the latest name wins
        self._body_names[key] = name
        self._invalidate()

    def _names(self, parts: Iterable[PartRef], verb: str) -> list[str]:
        names = [self.part(p).name for p in parts]
        if len(names) < 2:
            raise BodyError(f"stack.{verb} needs at least two parts, got {len(names)}")
        return names

    def touching(self) -> list[tuple[str, str]]:
        """Pairs of parts that touch: area across adjacent sheets, or a shared edge in one sheet."""
        return touching(self.parts)

    @cached_property
    def bodies(self) -> list[Body]:
        """Weld groups: touching parts unless loosened, plus forced welds. Named after their
        first part, or as ``name_body`` says."""
        links = [p for p in self.touching() if frozenset(p) not in self._loose and not self._isolated.intersection(p)]
        links += [tuple(p) for p in self._welded]
        return named(weld_groups(list(self._parts), links), self._body_names)

    def body_of(self, ref: PartRef) -> Body:
        name = self.part(ref).name
        return next(b for b in self.bodies if name in b.parts)

    # -- sheet maps ---------------------------------------------------------------
    def sheet_map(self, index: int) -> SheetMap:
        """The regions of sheet ``index``: each body's material, and surplus (the rest)."""
        if not 0 <= index < len(self.sheets):
            raise StackDefinitionError(f"sheet {index} does not exist: the stack has sheets 0..{len(self.sheets) - 1}")
        return self._sheet_maps[index]

    def sheet_maps(self) -> list[SheetMap]:
        return list(self._sheet_maps)

    @cached_property
    def _sheet_maps(self) -> list[SheetMap]:
        if not self._parts:
            raise StackDefinitionError(
                f"stack '{self.name}' has no parts: add some with stack.extrude(...) or stack.add(...)"
            )
        return build_sheet_maps(self.sheets, self.parts, self.bodies, self.width, self.height, self.tolerance)

    def _invalidate(self) -> None:
        self.__dict__.pop("bodies", None)
        self.__dict__.pop("_sheet_maps", None)

    @staticmethod
    def sheet_span(sheets) -> tuple[int, int] | None:
        """``sheets`` as (first, last) if it is a sheet index or a pair of them (whole numbers,
        not bools), else None; whether the sheets exist is the caller's to check."""

        def index(v) -> bool:
            return isinstance(v, numbers.Integral) and not isinstance(v, bool)

        if index(sheets):
            return int(sheets), int(sheets)
        pair = None if isinstance(sheets, (str, bytes)) or not hasattr(sheets, "__iter__") else list(sheets)
        if pair is not None and len(pair) == 2 and all(index(v) for v in pair):
            return int(pair[0]), int(pair[1])
        return None

    def _sheet_range(self, sheets: SheetsLike, name: str, where: str = "") -> tuple[int, int]:
        at = f" at {where}" if where else ""
        n = len(self.sheets)
        span = self.sheet_span(sheets)
        if span is None:
            raise PartError(
                f"part '{name}'{at}: sheets must be a sheet index from 0 to {n - 1} or a (first, last) pair of them, "
                f"got {shown(sheets)}: give e.g. sheets=0 or sheets=(0, {n - 1})"
            )
        lo, hi = span
        if not (0 <= lo <= hi < n):
            raise PartError(
                f"part '{name}'{at}: sheets={sheets!r} is not in this stack, which has sheets 0..{n - 1}: "
                f"choose sheets between 0 and {n - 1}, first <= last"
            )
        return lo, hi

    # -- compile and display -----------------------------------------------------
    def compile(
        self, material: str | None = None, machine: str | None = None, stages: str = "auto", order: str = "auto",
        **options,
    ):
        """Plan the laser job for this stack; see ``stackcad.job.compile.compile_stack``.

        ``stages``: "auto" (fewest stage breaks that pass, or one more where it saves over 15 %
        of the job's time), "fewest" (the fewest breaks, unweighed), "fastest" (the least laser time
        and manual steps, any number of breaks), "incremental" (one sheet per stage), or
        the sheets each stage adds (``[[0, 1], [2]]``).
        ``order``: how hard the path order searches: "fast" (greedy tour and local search, a
        few milliseconds per path), "thorough" (PyVRP's tours too: seconds on a large job)
        or "auto" (fast, and thorough where the travel left to save is worth more than 2 % of
        the laser time). Defaults to "auto"."""
        # a facade: the one import from the model up the flow, lazy (the planner is heavy)
        from ..job.compile import compile_stack

        for key in set(options) - {"max_rounds"}:
            raise keyword_error("Stack.compile", key, ("material", "machine", "stages", "order", "max_rounds"))

        job = compile_stack(self, material=material, machine=machine, stages=stages, order=order, **options)
        lost = self.fit_losses()
        if lost:
            job.extras = {**job.extras, "fit": lost}
        return job

    def fit_losses(self) -> list[dict]:
        """What stair-stepping (``fit=``) lost, per body with such parts: volume against the
        original's and the largest horizontal deviation (job.json's ``extras["fit"]``)."""
        from .stairs import losses

        return losses(self.bodies, self._parts, self.boundaries)

    def summary(self) -> str:
        lines = [
            f"stack '{self.name}': {len(self.sheets)} sheets "
            f"({', '.join(f'{t:g}' for t in self.thicknesses)} mm), work area {self.width:g} x {self.height:g} mm"
        ]
        lines.append(f"parts ({len(self._parts)}): " + ", ".join(f"{p.name} [{span(p)}]" for p in self.parts))
        for b in self.bodies:
            lines.append(f"body '{b.name}': {', '.join(b.parts)}")
        for m in self.sheet_maps():
            counts = {lab: sum(1 for r in m.regions if r.label == lab) for lab in m.labels}
            desc = ", ".join(f"{'surplus' if k is None else k} x{v}" for k, v in counts.items())
            lines.append(f"sheet {m.index}: {len(m.regions)} regions ({desc})")
        return "\n".join(lines)

    def __repr__(self) -> str:
        return f"Stack(sheets={len(self.sheets)}, thickness={self.thicknesses}, size=({self.width:g}, {self.height:g}), parts={len(self._parts)})"

    def _repr_svg_(self) -> str | None:
        """Jupyter shows a stack as its picture: assembled and exploded, sheet by sheet."""
        from ..preview import repr_svg

        return repr_svg(self)

    def show(self, toolpaths: bool = False, **viewer) -> None:
        """Send the stack to OCP CAD Viewer (``pip install "stackcad[viewer]"``): a group per
        sheet, each body in its colour, the surplus faint; without a viewer, say how to get one.

        Args:
            toolpaths: compile the stack and send its toolpaths too. Defaults to False.
            **viewer: ``port=`` and the options of ``ocp_vscode.show`` (see ``stackcad.preview.viewer``).
        """
        from ..preview import show

        show(self, toolpaths=toolpaths, **viewer)
