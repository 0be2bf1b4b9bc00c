"""Stages: the fewest stage breaks whose plan passes verify, and the plan of each stage in turn."""

from __future__ import annotations

from itertools import combinations

import numpy as np
from shapely.ops import unary_union

from ..errors import PlanError, fmt_point
from ..model.sheetmap import SheetMap, WeldRequest, design_memo
from ..process.constants import Process
from ..process.ops import Op, Stage, fill_stage, operator_steps
from ..simulate import simulate
from ..simulate.outcome import INVALID_OP, TRAPPED, piece_dict, sheets_text
from .arrangement import MIN_WELD_AREA
from .paths import side_points
from .stage import Hint, StagePlanner


def plan(
    maps: list[SheetMap],
    process: Process,
    stages: str | list[list[int]] = "auto",
    requests: list[WeldRequest] = (),
    max_rounds: int | None = None,
    rounds: dict | None = None,
):
    """Ops, stages and warnings for the design ``maps``.

    Args:
        stages: ``"auto"`` (fewest stages that pass), ``"incremental"`` (one per sheet),
            or explicit stages as lists of the sheets each adds, bottom first.
        rounds: the stage plans of break sets planned before (``draft``), to reuse.
    """
    n = len(maps)
    if stages == "incremental":
        breaks = set(range(n - 1))
    elif stages == "auto":
        breaks = set()
    elif isinstance(stages, (list, tuple)):
        breaks = _breaks_from(stages, n)
    else:
        raise PlanError(f"stages must be 'auto', 'fewest', 'fastest', 'incremental' or a list of sheet groups, got {stages!r}")
    fixed = stages != "auto"
    reasons: dict[int, str] = {}
    deep: dict[int, str] = {}
    if fixed:
        _check_depth(maps, process, breaks)
    else:
        deep = _depth_breaks(maps, process)
        breaks |= set(deep)
        reasons.update(deep)
    failed: set[frozenset[int]] = set()  # break sets planned that did not pass
    for _ in range((max_rounds or n) + 1):
        stage_list = _stages(breaks, n, reasons)
        ops, hints = _round(maps, process, stage_list, requests, rounds)
        new = _new_breaks(hints, breaks, n)
        if new and not fixed:
            failed.add(frozenset(breaks))
            breaks |= set(new)
            reasons.update(new)
            continue
        ops, outcome = _judged(maps, ops, stage_list, process, whole_first=any(h.soft for h in hints), searching=not fixed)
        if outcome.ok:
            if not fixed and len(breaks) > len(deep):
                found = _fewer_breaks(maps, process, breaks, set(deep), reasons, requests, failed)
                if found is not None:
                    ops, stage_list, outcome = found
            _describe_removals(maps, stage_list, outcome, ops, process)
            return ops, stage_list, [p.message for p in outcome.warnings]
        trapped = {}
        for p in outcome.errors:
            if p.kind == "trapped surplus" and p.sheet is not None and p.sheet < n - 1 and p.sheet not in breaks:
                trapped[p.sheet] = f"surplus in sheet {p.sheet} at {fmt_point(*p.location)} would be trapped"
        # a heal the profile does not prove: the sheet goes on after the cut (docs/process.md)
        soft = {h.sheet: h.reason for h in hints if h.soft and h.sheet not in breaks and h.sheet < n - 1}
        found = {**soft, **trapped}
        failed.add(frozenset(breaks))
        if found and not fixed:
            breaks |= set(found)
            reasons.update(found)
            continue
        if not fixed and len(breaks) < n - 1:
            # no problem points at a sheet: try one more break anywhere, then one stage per sheet
            found = _one_more_break(maps, process, breaks, reasons, requests)
            extra = {found} if found is not None else set(range(n - 1)) - breaks
            breaks |= extra
            reasons.update({s: f"no plan passes with sheet {s + 1} on while sheet {s} is cut" for s in extra})
            continue
        lines = [p.message for p in outcome.errors] + [h.reason for h in hints]
        err = PlanError("no plan passes verify:\n  " + "\n  ".join(dict.fromkeys(lines)))
        err.attempt = (ops, stage_list, outcome)  # the last plan tried, for inspection
        raise err
    raise PlanError("planning did not converge")  # pragma: no cover


def draft(maps: list[SheetMap], process: Process, requests: list[WeldRequest] = (), rounds: dict | None = None):
    """(ops, stages) of ``stages="auto"``'s plan before the simulation judges it, for weighing
    it against more stage breaks without simulating it (``stackcad.job.compile``): the first
    round of ``plan`` that no hint adds a break to, without the releases its judging tries
    dropping (``_idle_releases``: on the examples and campuses it drops them all; tiles6 keeps
    20). None where a heal the profile does not prove makes that plan likely to fail: it must
    be simulated. ``rounds`` keeps the stage plans for ``plan`` to reuse."""
    n = len(maps)
    deep = _depth_breaks(maps, process)
    breaks, reasons = set(deep), dict(deep)
    for _ in range(n):
        stage_list = _stages(breaks, n, reasons)
        ops, hints = _round(maps, process, stage_list, requests, rounds)
        new = _new_breaks(hints, breaks, n)
        if not new:
            if any(h.soft for h in hints):
                return None
            idle = {id(op) for op in _idle_releases(maps, ops, stage_list, process)}
            return [op for op in ops if id(op) not in idle], stage_list
        breaks |= set(new)
        reasons.update(new)
    return None


def _new_breaks(hints: list[Hint], breaks: set[int], n: int) -> dict[int, str]:
    """The stage breaks the hints that are not soft ask for beyond ``breaks``, with reasons."""
    return {h.sheet: h.reason for h in hints if not h.soft and h.sheet not in breaks and h.sheet < n - 1}


def _round(maps, process, stages: list[Stage], requests, rounds: dict | None):
    """``_plan_stages``, kept in ``rounds`` (if given) by the sheets the stages end with."""
    if rounds is None:
        return _plan_stages(maps, process, stages, requests)
    key = tuple(stage.top for stage in stages)
    if key not in rounds:
        rounds[key] = _plan_stages(maps, process, stages, requests)
    return rounds[key]


def _one_more_break(maps, process, breaks: set[int], reasons: dict, requests) -> int | None:
    """The lowest sheet after which one more stage break makes the job pass, if any does."""
    for candidate in sorted(set(range(len(maps) - 1)) - breaks):
        stage_list = _stages(breaks | {candidate}, len(maps), reasons)
        ops, hints = _plan_stages(maps, process, stage_list, requests)
        if not [h for h in hints if h.sheet not in breaks | {candidate}] and simulate(maps, ops, stage_list, process).ok:
            return candidate
    return None


def _judged(maps, ops: list[Op], stages: list[Stage], process: Process, whole_first: bool = False, searching: bool = False):
    """(ops, outcome): the plan without the releases it does not need, and its simulation.

    The rules release a side wherever a fusion's melt may reach another label, which at a
    path's junction ends is more than it is: a release whose side joins only surplus, or
    only one body, along its parent (read a kerf off it, at every interface it releases) is
    dropped if the job still passes without it (one body's sheets fused together is a weld,
    and the release would trim them; laser time, and a 0.2 mm trim, saved). The candidates
    are dropped together first: on every example the job passes without them all, and one
    simulation judges the plan. Where it fails, the plan is judged whole; if that passes,
    the candidates on the sides whose fusions the failure names stay and the rest are tried
    again, and where it names none, each half in turn, down to single ones.
    ``whole_first``: the plan is likely to fail (a heal the profile does not prove), so it is
    judged whole first, and the candidates are tried only if it passes; ``searching``: ``plan``
    looks for more breaks, and from a failed plan reads only its trapped surplus (then, where
    the machine refuses an op, the plan fails whatever else the judge finds, and nothing else
    is judged: a quarter to a half of that simulation, its severs and trims)."""
    idle = _idle_releases(maps, ops, stages, process)

    def without(group: list[Op]):
        ids = {id(op) for op in group}
        trial = [op for op in ops if id(op) not in ids]
        return trial, simulate(maps, trial, stages, process)

    def drop(group: list[Op], result) -> None:
        """``result``: the simulation of the plan without ``group``, which failed."""
        nonlocal ops, outcome
        blamed = {id(op) for op in _blamed(group, result.errors)}
        if blamed and len(blamed) < len(group):
            rest = [op for op in group if id(op) not in blamed]
            trial, result = without(rest)
            if result.ok:
                ops, outcome = trial, result
            else:
                drop(rest, result)
        elif len(group) > 1 and not blamed:
            for half in (group[: len(group) // 2], group[len(group) // 2 :]):
                trial, result = without(half)
                if result.ok:
                    ops, outcome = trial, result
                elif len(half) > 1:
                    drop(half, result)

    if whole_first or not idle:
        outcome = simulate(maps, ops, stages, process, only=frozenset({TRAPPED})) if whole_first and searching else None
        if outcome is None or not any(p.kind == INVALID_OP for p in outcome.problems):
            outcome = simulate(maps, ops, stages, process)
        if not idle or not outcome.ok:
            return ops, outcome
    trial, result = without(idle)
    if result.ok:
        return trial, result
    if not whole_first:
        outcome = simulate(maps, ops, stages, process)
    if outcome.ok:
        drop(idle, result)
    return ops, outcome


def _idle_releases(maps, ops: list[Op], stages: list[Stage], process: Process) -> list[Op]:
    """The releases ``_judged`` tries dropping: those whose side joins only surplus, or only
    one body, along their parent."""
    by_id = {op.id: op for op in ops}
    top = {s.index: s.top for s in stages}
    # the plans a compile weighs release most parents alike, from other stages: the labels
    # beside each parent are kept per design and sheet
    kept = design_memo(maps, ("labels beside", process.kerf))

    def idle(op: Op) -> bool:
        parent = by_id[op.parent]
        key = (tuple(parent.points), parent.closed, op.side)
        if key not in kept:  # seven stations along the parent, a kerf off it on the release's side
            left, right = side_points(parent.line, process.kerf, stations=7)
            kept[key] = np.array(left if op.side == "left" else right, dtype=object)
        labels = set()
        for sheet in range(op.sheet - 1, top[op.stage] + 1):  # the sheets the release frees
            if (key, sheet) not in kept:
                kept[key, sheet] = frozenset(maps[sheet].labels_at(kept[key]))
            labels |= kept[key, sheet]
        bodies = {lab for lab in labels if isinstance(lab, str)}
        return not bodies or (len(bodies) == 1 and bodies == labels)

    return [op for op in ops if op.kind == "release" and op.parent in by_id and op.stage in top and idle(op)]


def _blamed(group: list[Op], errors) -> list[Op]:
    """The releases of ``group`` on the side of a parent whose fusion a failure names."""
    fusions = {f for p in errors for f in p.fusions}
    return [op for op in group if (op.parent, op.side) in fusions]


FEWER_TRIES = 24
"""Break sets tried when looking for a plan with fewer stages than the search found."""


def _fewer_breaks(maps, process, breaks: set[int], required: set[int], reasons: dict, requests, failed=frozenset()):
    """(ops, stages, outcome) of a passing plan with fewer stage breaks than ``breaks``, the
    fewest first, or None. The search adds breaks where hints point and never takes one back,
    so a break it added early can turn out unneeded once a later one exists. The break sets
    in ``failed`` were planned already and did not pass."""
    free = sorted(set(range(len(maps) - 1)) - required)
    tries = 0
    for size in range(len(required), len(breaks)):
        for extra in combinations(free, size - len(required)):
            tries += 1
            if tries > FEWER_TRIES:
                return None
            trial = required | set(extra)
            if frozenset(trial) in failed:
                continue
            stage_list = _stages(trial, len(maps), {**{b: _NO_FEWER for b in trial}, **reasons})
            ops, hints = _plan_stages(maps, process, stage_list, requests)
            if any(h.sheet not in trial and h.sheet < len(maps) - 1 for h in hints):
                continue
            ops, outcome = _judged(maps, ops, stage_list, process)
            if outcome.ok:
                return ops, stage_list, outcome
    return None


_NO_FEWER = "no plan with fewer stages passes verify"


def _deepest(maps: list[SheetMap], process: Process, lo: int, top: int) -> float:
    """The most material one op of a stage adding sheets ``lo..top`` goes through (mm): a cut
    through them all, or a weld that also melts ``weld_depth`` into the sheet below."""
    below = process.weld_depth * maps[lo - 1].thickness if lo > 0 else 0.0
    return sum(m.thickness for m in maps[lo : top + 1]) + below


def _depth_breaks(maps: list[SheetMap], process: Process) -> dict[int, str]:
    """Stage breaks that keep every op within the deepest cut (docs/process.md: bubbles beyond;
    the paper feeds taller objects in increments), each with its reason."""
    limit, out, lo = process.max_stack_height, {}, 0
    for top in range(len(maps)):
        if _deepest(maps, process, top, top) > limit + 1e-9:
            raise PlanError(
                f"sheet {top} is {maps[top].thickness:g} mm thick: one op cannot go deeper than "
                f"{limit:g} mm (welds bubble beyond); use thinner sheets"
            )
        if top > lo and _deepest(maps, process, lo, top) > limit + 1e-9:
            out[top - 1] = (
                f"a cut through sheets {lo}-{top} would go {_deepest(maps, process, lo, top):.1f} mm deep, more "
                f"than the {limit:g} mm one op can cut"
            )
            lo = top
    return out


def _check_depth(maps: list[SheetMap], process: Process, breaks: set[int]) -> None:
    """Refuse explicit stages whose ops would cut deeper than the process allows."""
    lo = 0
    for top in sorted(breaks) + [len(maps) - 1]:
        depth = _deepest(maps, process, lo, top)
        if depth > process.max_stack_height + 1e-9:
            raise PlanError(
                f"the stage adding sheets {lo}-{top} would cut {depth:.1f} mm deep, more than the "
                f"{process.max_stack_height:g} mm one op can cut (welds bubble beyond): add a stage break "
                f"inside it, or use stages='auto'"
            )
        lo = top + 1


def _breaks_from(groups, n: int) -> set[int]:
    flat = [s for g in groups for s in g]
    if sorted(flat) != list(range(n)) or flat != sorted(flat):
        raise PlanError(f"explicit stages must list sheets 0..{n - 1} once each, bottom first: got {groups!r}")
    out, top = set(), -1
    for g in groups[:-1]:
        top += len(g)
        out.add(top)
    return out


def _stages(breaks: set[int], n: int, reasons: dict[int, str]) -> list[Stage]:
    """Stages that end after each sheet in ``breaks`` (and after the top sheet)."""
    out, lo = [], 0
    for idx, top in enumerate(sorted(breaks) + [n - 1]):
        what = f"sheet {lo}" if lo == top else f"sheets {lo}-{top}"
        if idx == 0:
            instr = f"Lay {what} on the bed, bottom first, aligned to the origin corner."
        else:
            instr = f"Lay {what} on top, aligned with the sheets below."
        out.append(Stage(idx, list(range(0, top + 1)), instr, reasons.get(lo - 1, "") if idx else ""))
        lo = top + 1
    return out


def _describe_removals(maps: list[SheetMap], stages: list[Stage], outcome, ops: list[Op], process: Process) -> None:
    """Each stage's operator steps from the simulation of the final plan (``outcome``): the
    pieces it lifts out at the break before the stage (each once; ``forces_break`` on those
    that must come out there: trapped under a later sheet's body, or in the way of what
    follows, the job failing with them left in), the sheets to lay, the focus, and the table
    moves around the heals' defocused pass; the last stage also lists what comes out."""
    healed = {op.stage for op in ops if op.kind == "heal"}
    removals = []
    previous = None
    for stage in stages:
        remove = []
        for lift in outcome.lifted_after(previous.index) if previous is not None else ():
            entry = _removal(maps, lift, previous.top, process.kerf)
            if not entry["forces_break"]:  # in the way of what follows? leave it in and see
                left_in = simulate(maps, ops, stages, process, keep=[(previous.index, lift.point)])
                if not left_in.ok:
                    entry["forces_break"] = True
                    entry["why"] = f"left in, {left_in.errors[0].message}"
            remove.append(entry)
        removals.append(remove)
        previous = stage
    # ask only for what must come out, if the job passes that way; else for all the simulation lifted
    needed = [[r for r in remove if r["forces_break"]] for remove in removals]
    _fill(stages, maps, needed, healed, process)
    # nothing lifted: the instructions ask for nothing, so the run is the one just judged
    final = outcome if not any(removals) else simulate(maps, ops, stages, process)
    if not final.ok or len(final.lifted) != sum(map(len, needed)):
        _fill(stages, maps, removals, healed, process)
        final = simulate(maps, ops, stages, process)
    stages[-1].out = [piece_dict(p, bodies=True) for p in final.pieces]


def _fill(stages: list[Stage], maps: list[SheetMap], removals: list[list[dict]], healed: set[int], process) -> None:
    thickness = [m.thickness for m in maps]
    top = -1
    for stage, remove in zip(stages, removals):
        steps = operator_steps(stage, top, thickness, remove, stage.index in healed, process.heal_defocus)
        fill_stage(stage, steps, remove)
        top = stage.top


def _removal(maps: list[SheetMap], lift, top: int, kerf: float) -> dict:
    """A lifted piece as ``Stage.remove`` holds it; ``forces_break`` where it would be trapped
    had it stayed in (body material of a later sheet over it, body material under it)."""
    entry = lift.to_dict()
    footprint = unary_union([poly for _, poly in lift.piece.cells]).buffer(-kerf)
    over: dict[str, list[int]] = {}
    for j in range(top + 1, len(maps)):
        for r in maps[j].regions:
            if r.label is not None and r.polygon.intersection(footprint).area > MIN_WELD_AREA:
                over.setdefault(r.label, []).append(j)
    entry["forces_break"] = bool(over and lift.under)
    if entry["forces_break"]:
        above = " and ".join(f"body '{b}' in {sheets_text(s)}" for b, s in sorted(over.items()))
        below = " and ".join(f"body '{b}'" for b in lift.under)
        entry["why"] = f"it would be trapped under {above}, with {below} below"
    return entry


# ----------------------------------------------------------------------------------------
# one pass over all stages


def _plan_stages(maps: list[SheetMap], process: Process, stages: list[Stage], requests=()):
    """Ops for every stage in turn, and the hints of sheets that should end a stage."""
    ops: list[Op] = []
    hints: list[Hint] = []
    lo = 0
    for stage in stages:
        sp = StagePlanner(maps, process, stage, first_new=lo, next_id=len(ops), requests=requests).run()
        ops += sp.ops
        hints += sp.hints
        lo = stage.top + 1
    return ops, hints


# ----------------------------------------------------------------------------------------
# geometry helpers
