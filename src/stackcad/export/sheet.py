"""The job sheet, ``index.html``: the operator's page at the laser, one self-contained file.

The person at the machine may not be the one who modelled the object, and the laser PC has
a browser, not Python. The page says, stage by stage and set by set in run order, what to
lay, which file to load (a link to it), the pen table (swatch with the colour's name,
operation, power, speed, passes, Z), the time, and shows the set's toolpaths in the pens'
colours; at each stage break, the pieces to take out hatched on a top view of the sheets;
then the joints (asked and delivered strength), the warnings, the profiles' uncalibrated
facts and the provenance. Each step has a checkbox whose state the page keeps in the
browser's local storage (per job: a rebuilt job starts with no ticks).

Everything is inline: CSS, SVG drawings, the preview picture (``stackcad.preview``, as an
SVG data URI with its alt text), a little vanilla JS (``sheet.js``); no network. It prints
one stage per page and reads on a phone (``sheet.css``). The words are README.txt's
(``stackcad.export.work``), so the two never disagree. The same bytes for the same job.
"""

from __future__ import annotations

import base64
import hashlib
from importlib import resources
from typing import TYPE_CHECKING
from xml.etree import ElementTree as ET

from ..errors import StackError
from ..job.report import MIN_JOINT_N, final_pieces, joints, visible_heals
from ..preview import body_colours, to_svg
from ..preview.job import removals
from ..process.ops import piece_text, sheets_text, thickness_text
from . import drawings, table
from .drawings import colour_name
from .files import set_files
from .work import DESCRIPTIONS, SetWork, StageWork, duration_text, folder_files, stage_work

if TYPE_CHECKING:
    from ..job.job import Job
    from ..job.pens import PenSet
    from ..machine.profiles import Machine, Material

INDEX = "index.html"
PEN_COLUMNS = ("pen", "colour", "operation", "power %", "speed mm/s", "machine speed", "passes", "machine Z",
               "focus mm", "air")
"""The settings table's columns the sheet shows (``table.COLUMNS``), in this order."""


def render(job: Job, sets: list[PenSet], machine: Machine, material: Material, name: str,
           formats: list[str]) -> bytes:
    """``index.html`` for the files of ``sets`` in ``formats`` under the stem ``name``."""
    works = _works(job, sets, machine, name, formats)
    frame = drawings.box(job)
    body = _h("body")
    header = _h("header", _h("h1", f"{job.name}: job sheet"), _h("p", _summary(job, works, machine, material)))
    header.append(_h("p", {"class": "progress", "aria-live": "polite"},
                     _h("span", {"id": "done"}, "0"), " of ", _h("span", {"id": "total"}, "0"), " steps ticked ",
                     _h("button", {"type": "button", "id": "clear"}, "Clear the ticks")))
    header.append(_contents(works))
    body.append(header)
    main = _h("main")
    body.append(main)
    lifted = removals(job) if any(w.removals for w in works) else {}
    sections = [
        _calibration(material, machine, job),
        _object(job),
        _section("overview", "At a glance", overview(works)),
        *(_stage(job, w, machine, frame, lifted.get(w.stage.index, []), (name, formats)) for w in works),
        _after(job, len(works)),
        _joints(job),
        _warnings(job, sets, machine),
        _files(folder_files(sets, name, formats)),
        _provenance(job),
    ]
    main.extend(s for s in sections if s is not None)
    body.append(_h("script", _resource("sheet.js")))
    key = _storage_key(job, body)
    body.set("data-storage", key)
    head = _h("head", _h("meta", {"charset": "utf-8"}),
              _h("meta", {"name": "viewport", "content": "width=device-width, initial-scale=1"}),
              _h("title", f"{job.name}: job sheet"), _h("style", _resource("sheet.css")))
    root = _h("html", {"lang": "en"}, head, body)
    return ("<!DOCTYPE html>\n" + ET.tostring(root, encoding="unicode", method="html") + "\n").encode("utf-8")


def summary(job: Job, sets: list[PenSet] | None, machine: Machine | None, picture: str | None) -> str:
    """The sheet's summary as an HTML fragment (for Jupyter): the job's picture (SVG text),
    and per stage its sheets, removals, sets, pens and time."""
    out = _h("div", {"class": "stackcad-job"})
    out.append(_h("style", ".stackcad-job img{max-width:100%;height:auto}"
                            ".stackcad-job table{border-collapse:collapse;margin:.5em 0}"
                            ".stackcad-job th,.stackcad-job td{border:1px solid #ccc;padding:2px 6px;text-align:left}"))
    if picture is not None:
        out.append(_picture(picture, f"{job.name}: assembled, exploded and the toolpaths of every stage"))
    if sets is not None and machine is not None:
        out.append(overview(_works(job, sets, machine, job.name, list(machine.formats))))
    out.append(_h("p", "job.save(folder) writes the whole job sheet as index.html beside the laser files."))
    return ET.tostring(out, encoding="unicode", method="html")


def overview(works: list[StageWork]) -> ET.Element:
    """One row per stage: its sheets, what to take out first, its sets, pens and time."""
    rows = []
    for w in works:
        pens = sum(len(s.pen_set.pens) for s in w.sets)
        rows.append([f"{w.number}", sheets_text(w.stage.sheets), str(len(w.removals)), str(len(w.sets)), str(pens),
                     duration_text(sum(s.seconds for s in w.sets))])
    return _table(["stage", "sheets", "pieces to take out first", "sets", "pens", "laser time"], rows)


# -- the sections ---------------------------------------------------------------------------


def _works(job: Job, sets: list[PenSet], machine: Machine, name: str, formats: list[str]) -> list[StageWork]:
    return [stage_work(job, n, [s for s in sets if s.stage_number == n], machine, name, formats)
            for n in range(1, len(job.stages) + 1)]


def _summary(job: Job, works: list[StageWork], machine: Machine, material: Material) -> str:
    n = len(job.sheet_maps)
    sheets = f"{n} sheet{'s' if n != 1 else ''} ({thickness_text(job.thicknesses)})"
    n_sets = sum(len(w.sets) for w in works)
    laser = duration_text(sum(s.seconds for w in works for s in w.sets))
    return (f"{sheets}, {len(job.bodies)} bod{'ies' if len(job.bodies) != 1 else 'y'}; "
            f"{len(works)} stage{'s' if len(works) != 1 else ''}, {n_sets} set{'s' if n_sets != 1 else ''} of files; "
            f"about {laser} of laser time on {machine.name}, material {material.name}.")


def _contents(works: list[StageWork]) -> ET.Element:
    links = _h("ul")
    for w in works:
        links.append(_h("li", _h("a", {"href": f"#stage-{w.number}"}, w.title)))
    return _h("nav", {"aria-label": "stages"}, links)


def _calibration(material: Material, machine: Machine, job: Job) -> ET.Element | None:
    items = [_h("li", _h("strong", f"{kind} {p.name} is not calibrated: "), p.note)
             for kind, p in (("Material", material), ("Machine", machine)) if not p.calibrated]
    # the process figures that are assumptions (docs/process.md), whatever the profile says
    items += [_h("li", _h("strong", f"{name} = {value:g} mm is an assumption: "), f"measured by {how}.")
              for name, value, how in job.process.assumptions()]
    if not items:
        return None
    return _section("uncalibrated", "Before you start: uncalibrated settings", _h("ul", *items), cls="alert")


def _object(job: Job) -> ET.Element:
    colours = body_colours(list(job.bodies))
    where: dict[str, set[int]] = {}
    for m in job.sheet_maps:
        for r in m.regions:
            if r.label is not None:
                where.setdefault(r.label, set()).add(m.index)
    rows = [[_swatch(colours[b]), b, ", ".join(parts), sheets_text(sorted(where.get(b, ()))) if b in where else ""]
            for b, parts in job.bodies.items()]
    named = ", ".join(f"{b} ({colour_name(colours[b])})" for b in job.bodies)
    alt = f"{job.name} assembled (left) and exploded sheet by sheet, bottom first (right); bodies: {named}"
    try:
        picture = _picture(to_svg(job, toolpaths=False), alt)
    except StackError as e:
        picture = _h("p", f"No picture: {e}")
    intro = _h("p", "Each body comes out of the machine as one piece; the surplus around it is taken out.")
    return _section("object", "The object", picture, intro, _table(["colour", "body", "parts", "sheets"], rows))


def _stage(job: Job, work: StageWork, machine: Machine, frame: drawings.Box, lifted: list,
           files: tuple[str, list[str]]) -> ET.Element:
    n = work.number
    sec = _h("section", {"class": "stage", "id": f"stage-{n}", "aria-labelledby": f"stage-{n}-title"})
    sec.append(_h("h2", {"id": f"stage-{n}-title"}, work.title))
    sec.append(_h("p", f"Focus on the top of the stack, {work.focus:g} mm above the bed."))
    if work.stage.reason:
        sec.append(_h("p", {"class": "why"}, f"Why a stage: {work.stage.reason}"))
    if work.own_words:
        sec.append(_h("p", work.own_words))
    if lifted:
        previous = job.stages[work.number - 2]
        pieces = [_piece_polygon(piece) for piece, _ in lifted]
        title = (f"Top view of {sheets_text(previous.sheets)} after stage {n - 1}: the {len(pieces)} "
                 f"piece{'s' if len(pieces) != 1 else ''} to take out before stage {n}, hatched and numbered")
        view = drawings.removal_view(job, previous.sheets, pieces, frame, title, f"stage-{n}")
        sec.append(_h("figure", {"class": "removals"}, view, _h("figcaption", title + ".")))
    if work.before:
        lines, k = [], 0
        for text in work.before:
            if text.startswith("Remove "):
                k += 1
                text = f"Piece {k}: {text}"
            lines.append(text)
        sec.append(_h("h3", "Before it"))
        sec.append(_steps(f"s{n}", lines))
    if not work.sets:
        sec.append(_h("p", "Nothing to run in this stage."))
    for s in work.sets:
        sec.append(_set(job, work, s, machine, frame, files))
    return sec


def _set(job: Job, work: StageWork, s: SetWork, machine: Machine, frame: drawings.Box,
         files: tuple[str, list[str]]) -> ET.Element:
    n, k = work.number, s.pen_set.number
    sec = _h("section", {"class": "set", "id": f"stage-{n}-set-{k}"})
    sec.append(_h("h3", f"Stage {n}, set {k} of {len(work.sets)}: files {s.stem}.* ({s.time_text})"))
    links = _h("ul", {"class": "files"})
    name, formats = files
    for f, kind in set_files(name, s.pen_set, formats).items():
        links.append(_h("li", _h("a", {"href": f}, f), f": {DESCRIPTIONS[kind]}"))
    sec.append(links)
    pens = s.pen_set.pens
    which = f"pen P{pens[0].index}" if len(pens) == 1 else f"pens P{pens[0].index}-P{pens[-1].index} in order"
    run = f"Run set {k}: {which} ({s.time_text})."
    sec.append(_steps(f"s{n}-set{k}", [*s.before, run, *s.after]))
    columns = list(table.COLUMNS)
    rows = []
    for pen, row in zip(pens, table.rows(job, s.pen_set, machine), strict=True):
        cells: list = [row[columns.index(c)] for c in PEN_COLUMNS]
        cells[0] = f"P{pen.index}"
        cells[1] = _swatch(pen.color)
        rows.append(cells)
    sec.append(_table(list(PEN_COLUMNS), rows, cls="pens"))
    title = f"Toolpaths of stage {n}, set {k}, seen from above, in the pens' colours (see the table)"
    sec.append(_h("figure", drawings.set_toolpaths(job, s.pen_set, frame, title), _h("figcaption", title + ".")))
    return sec


def _after(job: Job, stages: int) -> ET.Element | None:
    pieces = final_pieces(job)
    if not pieces:
        return None
    return _section("out", f"After stage {stages}: take out", _steps("out", [piece_text(p) for p in pieces]))


def _joints(job: Job) -> ET.Element | None:
    p = job.process
    js = joints(job)
    rows = [[j.body, j.kind, sheets_text(j.sheets), f"{j.length:.1f}", f"{j.strength_n(p):.0f}",
             f"weak (under {MIN_JOINT_N:g} N)" if j.strength_n(p) < MIN_JOINT_N else ""] for j in js]
    parts: list = []
    if rows:
        parts.append(_table(["body", "joint", "sheets", "length mm", "strength N", "note"], rows))
    asked = job.extras.get("weld_requests", [])
    if asked:
        parts.append(_h("h3", "Welds asked for"))
        parts.append(_table(["parts", "sheets", "asked N", "delivered N", "weld mm", "asked by"], [
            [f"{r['parts'][0]} to {r['parts'][1]}", sheets_text(r["sheets"]),
             f"{r['asked_n']:g}" if r["asked_n"] else ("none (a spiral)" if r["spiral"] else "none"),
             f"{r['delivered_n']:.0f}", f"{r['mm']:.1f}", r.get("by", "")] for r in asked]))
    lost = job.extras.get("fit", [])
    if lost:
        parts.append(_h("h3", "Stair-stepped onto the sheets"))
        parts.append(_table(["body", "fit", "volume mm³", "original mm³", "change", "sides within mm"], [
            [f["body"], f["fit"], f"{f['volume_mm3']:,.0f}", f"{f['original_mm3']:,.0f}", f"{f['change_percent']:+.1f} %",
             f"{f['deviation_mm']:.2f}"] for f in lost]))
    scars = visible_heals(job)
    if scars:
        parts.append(_h("p", "Healed lines left on visible faces: "
                        + ", ".join(f"sheet {sheet}: {mm:.0f} mm" for sheet, mm in sorted(scars.items()))))
    if not parts:
        return None
    return _section("joints", "Joints", *parts)


def _warnings(job: Job, sets: list[PenSet], machine: Machine) -> ET.Element | None:
    notes = [w for s in sets for w in table.warnings(s, machine)] + list(job.warnings)
    notes += [f"weak joint: {j.describe(job.process)}" for j in joints(job) if j.strength_n(job.process) < MIN_JOINT_N]
    if not notes:
        return None
    return _section("warnings", "Warnings", _h("ul", *(_h("li", n) for n in dict.fromkeys(notes))), cls="alert")


def _files(entries: list[tuple[str, str]]) -> ET.Element:
    items = [_h("li", _h("a", {"href": f}, f), f": {'this page' if f == INDEX else what}") for f, what in entries]
    return _section("files", "The files", _h("ul", {"class": "files"}, *items))


def _provenance(job: Job) -> ET.Element | None:
    if not job.provenance:
        return None
    dl = _h("dl")
    for key in sorted(job.provenance):
        dl.append(_h("dt", key))
        dl.append(_h("dd", str(job.provenance[key])))
    return _section("provenance", "Provenance", dl)


# -- building blocks -----------------------------------------------------------------------


def _h(tag: str, *children) -> ET.Element:
    """An element: a dict child gives its attributes, strings its text, elements its children."""
    el = ET.Element(tag)
    for child in children:
        if isinstance(child, dict):
            el.attrib.update(child)
        elif isinstance(child, str):
            if len(el):
                el[-1].tail = (el[-1].tail or "") + child
            else:
                el.text = (el.text or "") + child
        elif child is not None:
            el.append(child)
    return el


def _section(ident: str, title: str, *children, cls: str | None = None) -> ET.Element:
    attrs = {"id": ident, "aria-labelledby": f"{ident}-title"}
    if cls:
        attrs["class"] = cls
    return _h("section", attrs, _h("h2", {"id": f"{ident}-title"}, title), *children)


def _steps(prefix: str, lines: list[str]) -> ET.Element:
    """Numbered steps, each with a checkbox (``data-step``: its key in local storage)."""
    ol = _h("ol", {"class": "steps"})
    for k, text in enumerate(lines, start=1):
        box = _h("input", {"type": "checkbox", "data-step": f"{prefix}-{k}"})
        ol.append(_h("li", _h("label", box, " " + text)))
    return ol


def _table(head: list[str], rows: list[list], cls: str | None = None) -> ET.Element:
    t = _h("table", {"class": cls} if cls else {})
    t.append(_h("thead", _h("tr", *(_h("th", {"scope": "col"}, c) for c in head))))
    tbody = _h("tbody")
    for row in rows:
        tbody.append(_h("tr", *(_h("td", c) for c in row)))
    t.append(tbody)
    return _h("div", {"class": "scroll"}, t)


def _swatch(colour: str) -> ET.Element:
    """A colour's swatch with its name and code beside it (never the colour alone)."""
    return _h("span", {"class": "colour"},
              _h("span", {"class": "swatch", "style": f"background:{colour}", "aria-hidden": "true"}),
              f" {colour_name(colour)} {colour.upper()}")


def _picture(svg: str, alt: str) -> ET.Element:
    data = base64.b64encode(svg.encode("utf-8")).decode("ascii")
    return _h("img", {"class": "preview", "alt": alt, "src": f"data:image/svg+xml;base64,{data}"})


def _piece_polygon(piece):
    from shapely.ops import unary_union

    return unary_union([poly for _, poly in piece.cells])


def _storage_key(job: Job, body: ET.Element) -> str:
    """The key of this job's ticks: its name and a digest of its steps and files."""
    text = "\n".join(el.tail or "" for el in body.iter("input")) + "".join(a.get("href", "") for a in body.iter("a"))
    return f"stackcad-sheet:{job.name}:{hashlib.sha256(text.encode('utf-8')).hexdigest()[:16]}"


def _resource(name: str) -> str:
    return resources.files(__package__).joinpath(name).read_text(encoding="utf-8")
