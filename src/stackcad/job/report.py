"""The human-readable report of a job: operations, stages, joint strengths, warnings.

Stages are the operator's steps (``Stage.steps``, written by the planner from the
simulation of its plan: docs/process.md "Stages"), each stage's focus height, and after the last
stage what comes out. ``stage_steps`` and ``stage_focus`` also serve stages without steps
(made by hand, or read from an older job.json): the steps their sheets imply.

Joint strength follows the paper's measurements: a weld holds ``weld_strength_kpa`` over
a ``joint_width`` wide path, a heal ``heal_strength_kpa`` (docs/process.md). A joint is the
fused length between one body's material in two adjacent sheets, read along each path
from the design's labels either side of it, minus what releases take away.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass

from ..process.ops import KINDS, Stage, piece_text, stack_height, step_sentences, thickness_text
from ..process.ops import stage_steps as steps_of

MIN_JOINT_N = 10.0
"""Joints weaker than this (about 1 kg) are flagged."""


@dataclass(frozen=True)
class Joint:
    body: str
    kind: str  # "weld" (between sheets) or "heal" (inside a sheet)
    sheets: tuple[int, ...]
    length: float  # mm

    def strength_n(self, process) -> float:
        kpa = process.weld_strength_kpa if self.kind == "weld" else process.heal_strength_kpa
        return self.length * process.joint_width * kpa * 1e-3  # mm * mm * kPa = 1e-3 N

    def describe(self, process) -> str:
        where = f"sheets {self.sheets[0]}-{self.sheets[1]}" if self.kind == "weld" else f"sheet {self.sheets[0]}"
        n = self.strength_n(process)
        return f"{self.kind} {self.body!r} {where}: {self.length:.1f} mm, {n:.0f} N (~{n / 9.81:.1f} kg)"


def joints(job) -> list[Joint]:
    """Welded and healed lengths per body and sheet pair, from the ops and the design.

    A length is path length: a weld with the same body on both sides of its path (an
    interior weld) counts once, since the paper's strength is per mm of a 1 mm wide path."""
    acc: Counter = Counter()
    for op, seg, mid, welded in _fused(job):
        if op.kind == "heal":
            acc[(welded, "heal", (op.sheet,))] += seg
        else:
            for body, i in welded:
                acc[(body, "weld", (i, i + 1))] += seg
    return [Joint(b, k, s, length) for (b, k, s), length in sorted(acc.items())]


def visible_heals(job) -> dict[int, float]:
    """Per sheet, the mm of heal path that no body of the sheet above covers: a healed line
    shows there on the finished object's face."""
    from shapely.ops import unary_union

    out: dict[int, float] = {}
    for op in job.ops:
        if op.kind != "heal":
            continue
        above = job.sheet_maps[op.sheet + 1] if op.sheet + 1 < len(job.sheet_maps) else None
        cover = unary_union([r.polygon for r in above.regions if r.label is not None]) if above else None
        line = op.line
        shown = line.length - (line.intersection(cover).length if cover is not None and not cover.is_empty else 0.0)
        if shown > 1e-6:
            out[op.sheet] = out.get(op.sheet, 0.0) + shown
    return out


def weld_length_in(job, region, interface: int, fused: list | None = None) -> float:
    """mm of path that welds ``interface`` inside ``region`` (a shapely polygon): what a
    ``stack.weld(..., strength=)`` request gets. ``fused``: ``fused_edges(job)``, when the
    caller asks for several requests (it reads the design at every edge of every op)."""
    import shapely

    edges = [
        (seg, mid) for op, seg, mid, welded in (_fused(job) if fused is None else fused)
        if op.kind != "heal" and any(i == interface for _, i in welded)
    ]
    if not edges:
        return 0
    zone = region.buffer(job.process.kerf)
    inside = shapely.covers(zone, shapely.points([mid for _, mid in edges])).tolist()  # all at once
    return sum(seg for (seg, _), yes in zip(edges, inside) if yes)


def fused_edges(job) -> list:
    """``_fused(job)`` as a list, to ask ``weld_length_in`` about several requests."""
    return list(_fused(job))


def _fused(job):
    """(op, edge length, edge midpoint, what it joins) for every edge of every cut, weld and
    heal: a heal's healed body; a cut's or weld's set of (body, interface) it welds, read a
    kerf off each side from the design's labels, less what releases take away. The labels
    of an op's edges are read at once per sheet (``SheetMap.labels_at``)."""
    import numpy as np
    import shapely

    def labels(sheet: int, xy: np.ndarray) -> list:
        return job.sheet_maps[sheet].labels_at(shapely.points(xy))

    stage_top = {s.index: s.top for s in job.stages}
    released: dict[int, list[tuple[str, int]]] = {}
    for op in job.ops:
        if op.kind == "release" and op.parent is not None:
            released.setdefault(op.parent, []).append((op.side, op.sheet - 1))
    probe = job.process.kerf
    for op in job.ops:
        if op.kind not in ("cut", "weld", "heal"):
            continue
        pts = np.asarray(list(op.points) + ([op.points[0]] if op.closed else []), dtype=float)
        a, b = pts[:-1], pts[1:]
        seg = np.hypot(*(b - a).T)
        keep = seg >= 1e-9
        a, b, seg = a[keep], b[keep], seg[keep]
        if not len(seg):
            continue
        normal = np.column_stack([-(b[:, 1] - a[:, 1]), b[:, 0] - a[:, 0]]) / seg[:, None]
        mid = (a + b) / 2
        mids = [tuple(m) for m in mid.tolist()]
        if op.kind == "heal":
            for length, m, lab in zip(seg.tolist(), mids, labels(op.sheet, mid + probe * normal)):
                if isinstance(lab, str):
                    yield op, length, m, lab
            continue
        top = stage_top[op.stage]
        lo = op.sheet - 1 if op.kind == "weld" else op.sheet
        welded = [set() for _ in mids]
        for side, sgn in (("left", 1), ("right", -1)):
            cut_off = min(min([i for s, i in released.get(op.id, []) if s == side], default=top), top)
            if cut_off <= lo:
                continue
            xy = mid + sgn * probe * normal
            below = labels(lo, xy)
            for i in range(lo, cut_off):
                above = labels(i + 1, xy)
                for k, (x, y) in enumerate(zip(below, above)):
                    if isinstance(x, str) and x == y:
                        welded[k].add((x, i))
                below = above
        for length, m, w in zip(seg.tolist(), mids, welded):
            if w:
                yield op, length, m, w


def report(job, outcome=None) -> str:
    """The job as text: what it does, how strong its joints are, what to watch."""
    p = job.process
    lines = [
        f"job '{job.name}': {len(job.sheet_maps)} sheet{'s' if len(job.sheet_maps) != 1 else ''} "
        f"({thickness_text(job.thicknesses)}), "
        f"{len(job.bodies)} bod{'ies' if len(job.bodies) != 1 else 'y'}, material {job.material}, machine {job.machine}"
    ]
    counts = Counter(op.kind for op in job.ops)
    lines.append("operations: " + ", ".join(f"{counts[k]} {k}" for k in KINDS) + f" ({len(job.ops)} in all)")
    for kind in KINDS:
        length = sum(op.length for op in job.ops if op.kind == kind)
        if length:
            lines.append(f"  {kind:8s} {length:9.1f} mm of path")
    lines += stage_lines(job, outcome)
    lines += time_lines(job)
    lines += _stage_option_lines(job)
    js = joints(job)
    if js:
        lines.append("joints (welded path length per body and sheet pair; heals in their sheet):")
        for j in js:
            flag = "  <- weak" if j.strength_n(p) < MIN_JOINT_N else ""
            lines.append(f"  {j.describe(p)}{flag}")
    scars = visible_heals(job)
    if scars:
        lines.append(
            "healed lines left on visible faces (a heal leaves a faint line where no sheet covers it): "
            + ", ".join(f"sheet {sheet}: {mm:.0f} mm" for sheet, mm in sorted(scars.items()))
        )
    asked = job.extras.get("weld_requests", [])
    if asked:
        lines.append("welds asked for (stack.weld(..., strength= or spiral=)), and by which call:")
        lines += [f"  {weld_request_text(r)}" for r in asked]
    lines += fit_lines(job)
    if outcome is not None and outcome.declared:
        lines.append("cut on purpose (the paper's spiral through an axle, an interior weld):")
        lines += [f"  {d.message}" for d in outcome.declared]
    warns = list(getattr(job, "warnings", []) or [])
    if outcome is not None:
        warns += [w.message for w in outcome.warnings]
    weak = [j for j in js if j.strength_n(p) < MIN_JOINT_N]
    warns += [f"weak joint: {j.describe(p)}" for j in weak]
    if warns:
        lines.append("warnings:")
        lines += [f"  - {w}" for w in dict.fromkeys(warns)]
    if outcome is not None and outcome.errors:
        lines.append("what differs from the design:")
        lines += [f"  - {e.kind}: {e.message}" for e in outcome.errors]
    if outcome is not None:
        lines.append("verify: " + ("ok" if outcome.ok else "FAILED"))
    return "\n".join(lines)


def fit_lines(job) -> list[str]:
    """What stair-stepping lost, per body (``extras["fit"]``, from ``stack.add(..., fit=)``)."""
    lost = job.extras.get("fit", [])
    if not lost:
        return []
    out = ["stair-stepped onto the sheets (fit=; volume against the original, and the largest horizontal "
           "distance between the stair's sides and the surface):"]
    return out + [f"  {f['text']} (fit={f['fit']})" for f in lost]


def weld_request_text(r: dict) -> str:
    """One ``extras["weld_requests"]`` entry: the strength asked against delivered, or, for a
    weld asked only as a spiral (as masters weld their axles), that no strength was asked."""
    what = f"{r['asked_n']:g} N asked" if r["asked_n"] else ("a spiral weld, no strength asked" if r["spiral"] else
                                                              "no strength asked")
    by = f"; {r['by']}" if r.get("by") else ""
    return (f"'{r['parts'][0]}' to '{r['parts'][1]}', sheets {r['sheets'][0]}-{r['sheets'][1]}: "
            f"{what}, {r['delivered_n']:.0f} N delivered ({r['mm']:.1f} mm of weld{by})")


def stage_lines(job, outcome=None) -> list[str]:
    """Per stage: its sheets, focus and numbered steps (for the job's machine); then what to
    take out after the last stage."""
    per_pen_z = _per_pen_z(job)
    lines = [f"stages: {len(job.stages)}"]
    for s in job.stages:
        n = sum(1 for op in job.ops if op.stage == s.index)
        span = f"sheet {s.sheets[0]}" if len(s.sheets) == 1 else f"sheets {s.sheets[0]}-{s.sheets[-1]}"
        lines.append(f"  stage {s.index + 1}: {span}, {n} ops, focus {stage_focus(job, s):g} mm above the bed")
        if s.reason:
            lines.append(f"    why a stage: {s.reason}")
        steps = stage_steps(job, s, per_pen_z)
        if not s.steps:  # made by hand or read from an older file: its own words, then what its sheets imply
            if s.instructions:
                lines.append(f"    {s.instructions}")
            if outcome is not None and s is not job.stages[0]:
                previous = job.stages[job.stages.index(s) - 1]
                lines += [f"    the simulation lifts out {piece_text(lift.to_dict())}"
                          for lift in outcome.lifted_after(previous.index)]
            steps = [step for step in steps if step["do"] != "lay"]
        conditional = per_pen_z is None
        lines += [f"    {k}. {text}" for k, text in enumerate(step_sentences(steps, conditional), start=1)]
    out = final_pieces(job, outcome)
    if out:
        lines.append(f"after stage {job.stages[-1].index + 1}, take out:")
        lines += [f"  {piece_text(p)}" for p in out]
    return lines


def stage_focus(job, stage: Stage) -> float:
    """Height (mm above the bed) of the top of the stack in ``stage``: its own ``focus``, or
    the thicknesses of its sheets summed."""
    return stage.focus if stage.focus is not None else stack_height(job.thicknesses, stage.sheets)


def stage_steps(job, stage: Stage, per_pen_z: bool | None = None) -> list[dict]:
    """The manual steps of ``stage`` on a machine with (``per_pen_z``) or without per-pen Z
    (None: all); for a stage without steps, the ones its sheets and heals imply
    (``process.ops.stage_steps``)."""
    heals = any(op.kind == "heal" for op in job.ops_in(stage.index))
    return steps_of(job.stages, stage, job.thicknesses, heals, job.process.heal_defocus, per_pen_z)


def final_pieces(job, outcome=None) -> list[dict]:
    """What comes out after the last stage, bodies first: from ``outcome`` when given, else
    as the last stage records it (``Stage.out``)."""
    if outcome is not None:
        from ..simulate.outcome import piece_dict

        return [piece_dict(p, bodies=True) for p in outcome.pieces]
    return list(job.stages[-1].out) if job.stages else []


def _per_pen_z(job) -> bool | None:
    """Whether the job's machine sets Z per pen; None if its profile cannot be read."""
    from ..errors import StackError
    from ..machine.profiles import as_machine

    try:
        return as_machine(None, job.machine).per_pen_z
    except StackError:
        return None


def time_lines(job) -> list[str]:
    """The time estimate on the job's machine (stackcad.job.timing) and what path ordering
    did (``extras["order"]``, see stackcad.job.order)."""
    from ..errors import StackError
    from .timing import job_time

    try:
        lines = job_time(job).lines()
    except StackError as e:  # e.g. a pen faster than the machine: the report stands without it
        lines = [f"time: not estimated ({e})"]
    order = job.extras.get("order")
    if order:
        before, after = order["travel_before_mm"], order["travel_after_mm"]
        saved = f" ({100 * (before - after) / before:.0f} % less)" if before > 0 else ""
        lines.append(f"path order: travel {before:.0f} mm in the planner's order, {after:.0f} mm ordered{saved}")
        merged = order.get("merged", [])
        if merged:
            mm = sum(m["mm"] for m in merged)
            pairs = ", ".join(f"op {m['op']} along op {m['kept']}" for m in merged)
            lines.append(f"  doubled cuts merged: {mm:.2f} mm now cut once instead of twice ({pairs})")
        doubled = order.get("doubled", [])
        if doubled:
            mm = sum(m["mm"] for m in doubled)
            ops = ", ".join(sorted({str(m["op"]) for m in doubled}, key=int)[:8]) + (", ..." if len(doubled) > 8 else "")
            lines.append(
                f"  still run twice: {mm:.2f} mm in {len(doubled)} places (ops {ops}): both copies are "
                f"needed, for releases or for heals from either side"
            )
    return lines


def _stage_option_lines(job) -> list[str]:
    """``compile(stages="fastest")`` and ``"auto"``: what each plan weighed costs (``extras["stage_options"]``)."""
    options = job.extras.get("stage_options")
    if not options:
        return []
    lines = ["stage plans tried (laser time + manual steps; \"auto\" takes a break that saves over 15 %):"]
    for o in options:
        groups = " | ".join(",".join(str(s) for s in g) for g in o["stages"])
        mark = (
            "  <- chosen" if o["chosen"]
            else "  (estimated, not planned)" if o.get("estimated")
            else "  (drafted: not simulated nor ordered, as it could not be chosen)"
            if o.get("simulated") is False
            else "  (paths in the planner's order: not ordered, as it could not be chosen)"
            if o.get("ordered") is False else ""
        )
        lines.append(
            f"  sheets {groups}: {o['laser_seconds']:.0f} s laser + {o['manual_steps']} steps = "
            f"{o['total_seconds']:.0f} s{mark}"
        )
    return lines
