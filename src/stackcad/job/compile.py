"""Compile: a Stack becomes a Job. Profiles give the process numbers, the planner the ops
and stages, and the paths are ordered inside every pen."""

from __future__ import annotations

import dataclasses
import gc
from contextlib import contextmanager
from dataclasses import dataclass
from itertools import combinations
from pathlib import Path

from ..errors import PlanError, ProfileError
from ..machine.profiles import Material, as_machine, as_material, load_machine, load_material, material_for
from ..plan import check_connected, draft, plan
from ..plan.checks import check_subkerf
from ..process.progress import note, step
from ..process.ops import Stage
from .bound import design_bound
from .job import Job
from .order.ordering import TIMED, escalated, merged_time
from .provenance import provenance
from .report import fused_edges, weld_length_in


def compile_stack(stack, material=None, machine=None, stages="auto", order="auto", **options) -> Job:
    """Compile a Stack into a Job. See ``Stack.compile``.

    ``order``: the path order's search, "auto", "fast" or "thorough" (``stackcad.job.order``).

    ``stages="auto"``: the fewest stage breaks that pass, unless one break more saves more
    than ``BREAK_SAVES`` (15 %) of the job's time, laser and manual steps together (see
    ``_weighed``). ``stages="fastest"``: of the plans that pass, the one whose laser time and
    manual steps (the profile's allowance per step) take least, any number of stage breaks.
    Starting from the fewest breaks ("auto") and the plans with as many breaks put elsewhere,
    a break is added while one makes the job faster: the paper
    notes that feeding sheets in one by one is faster, as each cut goes through fewer
    sheets, but every break costs the operator steps. ``extras["stage_options"]`` lists
    every plan tried, with its times."""
    from .order.ordering import check_order

    check_order(order)  # before the work, not after it
    with _collecting_less():
        return _compile(stack, material, machine, stages, order, options)


YOUNG_GARBAGE = 50_000
"""Allocations between the cyclic collector's young collections while compiling (Python's
default is 700): a compile makes millions of short-lived tuples and lists and next to no
cycles, and each collection walks them again. 0.4 s of campus100's 3.5 s, 5-8 % of the
pinball's and the robot's (``benchmarks/bench_compile.py``); 10,000 gains nearly as much."""


@contextmanager
def _collecting_less():
    """Young collections ``YOUNG_GARBAGE`` allocations apart, the thresholds set back after
    (even where compile raises)."""
    old = gc.get_threshold()
    gc.set_threshold(max(old[0], YOUNG_GARBAGE), *old[1:])
    try:
        yield
    finally:
        gc.set_threshold(*old)


def _compile(stack, material, machine, stages, order, options) -> Job:
    maps = stack.sheet_maps()
    process, material_name, machine_name, allow_subkerf = _settings(material, machine, maps[-1].thickness)
    bodies = {b.name: list(b.parts) for b in stack.bodies}
    with step("checking the design"):
        check_connected(maps, bodies, process, stack.parts, stack.weld_sites())
        subkerf = check_subkerf(maps, bodies, process, stack.tolerance, allow=allow_subkerf)  # warnings if allowed
        requests = stack.weld_requests(process)
    context = (stack, maps, bodies, process, material_name, machine_name, subkerf, requests, order)
    if stages == "auto":
        job = _weighed(context, options)
    elif stages == "fewest":
        job = _compiled(context, "auto", options)
    elif stages != "fastest":
        job = _compiled(context, stages, options)
    else:
        job = _fastest(context, options)
    job.__dict__.pop(TIMED, None)  # the user's job is timed afresh: they may change it
    return job


BREAK_SAVES = 0.15
"""Share of a job's time (laser and manual steps) that one more stage break must save for
``stages="auto"`` to take it: a break is one more trip to the laser for the operator."""

SCREEN = 0.15
"""``stages="auto"`` tries one more break only where the releases and heals, the ops a break
can spare (the cuts below it then fuse nothing above), are at least this share of the laser
path: elsewhere no break could save ``BREAK_SAVES``, and each try is a whole plan."""


ESTIMATE_MARGIN = 0.025
"""Share of the fewest stages' time by which a break plan may come out faster than its
estimate (``_estimated``): at most 0.017 over every single break of the examples and the
generated campuses (campus100's sheet 1), where the estimate was up to 0.14 too hopeful.
A break is planned only where its estimate saves more than ``BREAK_SAVES`` less this, and
could beat the best plan yet by ``WORTH_A_PLAN``. (0.05 while the estimate was calibrated on
the ordered time, up to 0.03 too gloomy: at 0.05 now, air_hockey plans a second break that
loses.)"""

WORTH_A_PLAN = 0.025
"""Share of the fewest stages' time that a further break plan must be able to save against
the best plan yet (its estimate less ``ESTIMATE_MARGIN``) to be planned: each plan is a
whole compile: a third of air_hockey's and a quarter of campus's, which each planned a
second break that came out 15 s and 143 s slower than the first. Estimates were at most
0.017 too gloomy (campus100's sheet 1), so no plan this skips would have come out faster."""


def _weighed(context, options) -> Job:
    """``stages="auto"``: the fewest stage breaks that pass, or one break more where that saves
    more than ``BREAK_SAVES`` of the job's time; ``extras["stage_options"]`` lists the plans
    weighed. Each break is estimated first (``_estimated``), and planned, most promising
    first, only while its estimate could pass the bar and beat the best plan yet: each plan
    is a whole compile. The fewest stages are weighed as drafted (``stackcad.plan.draft``:
    not simulated, their paths not ordered) where they can be: a break that saves
    ``BREAK_SAVES`` of the least time any order of them takes (``merged_time``'s bound) is
    taken without either; otherwise they are simulated and ordered, and weighed as delivered."""
    if context[-1] == "auto":  # the thorough search only for the plan chosen
        context = (*context[:-1], "fast")
        return _weigh(context, options, {}, "auto")
    return _weigh(context, options, {}, context[-1])


def _weigh(context, options, rounds: dict, order: str, fewest: Job | None = None) -> Job:
    """``_weighed`` from ``fewest`` (a plan that passed), or from the draft; ``rounds``: the
    stage plans made, for ``plan`` to reuse."""
    n = len(context[1])
    if fewest is None:
        fewest = _drafted(context, rounds) or _compiled(context, "auto", options, ordered=False, rounds=rounds)
    sheets = _break_candidates(fewest)
    if not sheets:
        fewest, failed = _as_delivered(context, options, rounds, fewest)
        if failed:  # the draft failed: weigh from the plan that passed
            return _weigh(context, options, rounds, order, fewest)
        return escalated(fewest) if order == "auto" else fewest
    t0 = merged_time(fewest)  # the estimates' measure: its paths as the planner left them
    tried, guessed = [(fewest, t0)], []
    margin = ESTIMATE_MARGIN * t0.all_seconds
    estimates = [(_estimated(fewest, t0, _breaks(fewest) | {s}), s) for s in sheets]
    for estimate, sheet in sorted(estimates, key=lambda es: es[0].all_seconds):
        groups = _groups(_breaks(fewest) | {sheet}, n)
        best_yet = min(t.all_seconds for _, t in tried)
        bar = (1 - BREAK_SAVES) * t0.all_seconds + margin  # the first break must pass it
        if len(tried) > 1:
            bar = min(bar, best_yet + margin - WORTH_A_PLAN * t0.all_seconds)
        if estimate.all_seconds >= min(bar, best_yet + margin):
            guessed.append(_guess(groups, estimate))
            continue
        try:
            job = _compiled(context, groups, options)
        except PlanError:
            continue
        tried.append((job, _timed(job)))
    best, t = min(tried[1:] or tried, key=lambda jt: jt[1].all_seconds)
    floor = t0.total.bound + t0.manual_seconds  # the fewest stages' time, however ordered and judged
    drafted = fewest.__dict__.get(DRAFT, False)
    delivered = not (best is not fewest and t.all_seconds < (1 - BREAK_SAVES) * floor)
    if delivered:  # the fewest stages could be chosen: weighed as they would be delivered
        fewest, failed = _as_delivered(context, options, rounds, fewest)
        if failed:  # the draft failed: weigh again from the plan that passed
            return _weigh(context, options, rounds, order, fewest)
        t0 = _timed(fewest)
        tried[0] = (fewest, t0)
        best, t = min(tried, key=lambda jt: jt[1].all_seconds)
        if t.all_seconds >= (1 - BREAK_SAVES) * t0.all_seconds:
            best, t = fewest, t0
    if order == "auto" and escalated(best, t).extras["order"]["search"] == "thorough":
        tried = [(job, _timed(best) if job is best else t) for job, t in tried]  # its time as ordered
    as_planned = {} if delivered else {"ordered": False, **({"simulated": False} if drafted else {})}
    weighed = [_option(job, t, job is best, {} if job is not fewest else as_planned) for job, t in tried] + guessed
    best.extras = {**best.extras, "stage_options": weighed}
    return best


DRAFT = "_drafted"
"""Where ``_drafted`` marks a Job planned but not simulated (``stackcad.plan.draft``)."""


def _drafted(context, rounds: dict) -> Job | None:
    """The fewest stages' plan as drafted (``stackcad.plan.draft``), as a Job, or None where
    it must be simulated."""
    maps, process, requests = context[1], context[3], context[7]
    with step(f"planning stages of {len(maps)} sheets"):
        found = draft(maps, process, requests=requests, rounds=rounds)
    if found is None:
        return None
    job = _job(context, *found, [])
    job.__dict__[DRAFT] = True
    return job


def _as_delivered(context, options, rounds: dict, job: Job) -> tuple[Job, bool]:
    """(the fewest stages simulated, ordered and measured, False); or, where ``job`` is a
    draft (``_drafted``) whose plan failed, (the fewest stages' plan that passes, True),
    planned from the stage plans the draft made (``rounds``), to weigh again from."""
    passing = job
    if job.__dict__.get(DRAFT):
        passing = _compiled(context, "auto", options, ordered=False, rounds=rounds)
    if _breaks(passing) != _breaks(job):
        return passing, True
    return _finished(context, passing), False


@dataclass(frozen=True)
class _Estimate:
    """A break plan's time guessed from the design's bound, not planned (``_estimated``)."""

    laser_seconds: float
    manual_steps: int
    all_seconds: float


def _estimated(fewest: Job, t0, breaks: set[int]) -> _Estimate:
    """The time of a plan with stages ending at ``breaks``, guessed without planning it: its
    design's bound (``stackcad.job.bound``) at the fewest stages' laser time over their bound, and
    one operator step more than they take. That laser time is ``t0``'s cutting and pierces
    (``merged_time``), which their paths need not be ordered for, and no order beats.
    Measured against every single break's plan of the examples and the generated campuses:
    within 0.017 of the fewest stages' time where too gloomy (campus100's sheet 1), up to
    0.14 too hopeful (campus's sheet 0; ``ESTIMATE_MARGIN``)."""
    n = len(fewest.sheet_maps)
    stages = [Stage(i, list(range(top + 1))) for i, top in enumerate(sorted(breaks) + [n - 1])]
    probe = dataclasses.replace(fewest, stages=stages, ops=[])
    bound = design_bound(probe, as_machine(None, fewest.machine), as_material(None, fewest.material)).seconds
    laser = bound * t0.total.bound / t0.design.seconds if t0.design.seconds > 0 else t0.total.bound
    steps = t0.manual_steps + 1
    return _Estimate(laser, steps, laser + steps * t0.step_seconds)


def _guess(groups: list[list[int]], e: _Estimate) -> dict:
    """An ``extras["stage_options"]`` entry for a plan estimated, not planned."""
    return {
        "stages": groups,
        "laser_seconds": round(e.laser_seconds, 1),
        "manual_steps": e.manual_steps,
        "total_seconds": round(e.all_seconds, 1),
        "chosen": False,
        "estimated": True,
    }


def _break_candidates(job: Job) -> list[int]:
    """Sheets after which one more stage break could spare enough releases and heals: the
    lowest sheets of the cuts that have releases, where releases and heals are ``SCREEN``
    of the laser path or more."""
    length = {kind: sum(op.line.length for op in job.ops if op.kind == kind) for kind in ("cut", "weld", "release", "heal")}
    if length["release"] + length["heal"] < SCREEN * sum(length.values()):
        return []
    by_id = {op.id: op for op in job.ops}
    breaks = _breaks(job)
    parents = {by_id[op.parent].sheet for op in job.ops if op.kind == "release" and op.parent in by_id}
    return sorted(s for s in parents if s < len(job.sheet_maps) - 1 and s not in breaks)


MOVES_TRIED = 16
"""Most break sets of the fewest stages' size that ``stages="fastest"`` tries besides it."""


def _fastest(context, options) -> Job:
    """The fastest plan (see compile_stack): the fewest breaks, and as many breaks put
    elsewhere (a two-sheet lid in one stage, say), then one break added at a time."""
    n = len(context[1])
    best = _compiled(context, "auto", options)
    tried = [(best, _timed(best))]  # every plan with its time, estimated once
    fastest = tried[0][1].all_seconds
    moves = [set(c) for c in combinations(range(n - 1), len(_breaks(best))) if set(c) != _breaks(best)]
    for breaks in moves[:MOVES_TRIED]:
        try:
            job = _compiled(context, _groups(breaks, n), options)
        except PlanError:
            continue
        tried.append((job, _timed(job)))
        if tried[-1][1].all_seconds < fastest - 1e-6:
            best, fastest = job, tried[-1][1].all_seconds
    while True:
        breaks = _breaks(best)
        better = None
        for sheet in sorted(set(range(n - 1)) - breaks):
            try:
                job = _compiled(context, _groups(breaks | {sheet}, n), options)
            except PlanError:
                continue
            tried.append((job, _timed(job)))
            if tried[-1][1].all_seconds < fastest - 1e-6:
                better, fastest = job, tried[-1][1].all_seconds
        if better is None:
            break
        best = better
    best.extras = {**best.extras, "stage_options": [_option(job, t, job is best) for job, t in tried]}
    return best


def _timed(job: Job):
    """The job's time (a JobTime) as compile ordered it: the one path order worked out, else
    timed now."""
    return job.__dict__.pop(TIMED, None) or job.timing()


def _breaks(job: Job) -> set[int]:
    """The sheets a stage of ``job`` ends with (all but the last stage)."""
    return {stage.top for stage in job.stages[:-1]}


def _groups(breaks: set[int], n: int) -> list[list[int]]:
    """Explicit stages, the sheets each adds, from the sheets stages end with."""
    groups, start = [], 0
    for top in sorted(breaks) + [n - 1]:
        groups.append(list(range(start, top + 1)))
        start = top + 1
    return groups


def _option(job: Job, t, chosen: bool, flags: dict | None = None) -> dict:
    """One ``extras["stage_options"]`` entry: a plan tried, with its time ``t`` (a JobTime);
    ``flags``: ``ordered``/``simulated`` False where it was weighed as planned."""
    return {
        "stages": _groups(_breaks(job), len(job.sheet_maps)),
        "laser_seconds": round(t.total.seconds, 1),
        "manual_steps": t.manual_steps,
        "total_seconds": round(t.all_seconds, 1),
        "chosen": chosen,
        **(flags or {}),
    }


def _compiled(context, stages, options, ordered: bool = True, rounds: dict | None = None) -> Job:
    """The rest of compile_stack for one choice of stages; ``ordered``: False to leave the
    paths in the planner's order and the weld requests unmeasured (``_finished`` does both);
    ``rounds``: stage plans made before, to reuse (``stackcad.plan.draft``)."""
    maps, process, requests = context[1], context[3], context[7]
    with step(f"planning stages of {len(maps)} sheets"):
        ops, stage_list, warnings = plan(maps, process, stages=stages, requests=requests, rounds=rounds, **options)
        note(f"{len(ops)} ops in {len(stage_list)} stage{'s' if len(stage_list) != 1 else ''}")
    job = _job(context, ops, stage_list, warnings)
    return _finished(context, job) if ordered else job


def _job(context, ops, stage_list, warnings) -> Job:
    stack, maps, bodies, process, material_name, machine_name, subkerf, _, _ = context
    job = Job(
        name=stack.name,
        sheet_maps=maps,
        bodies=bodies,
        stages=stage_list,
        ops=ops,
        process=process,
        material=material_name,
        machine=machine_name,
        provenance=provenance(),
    )
    job.warnings = subkerf + warnings
    return job


def _finished(context, job: Job) -> Job:
    """``job`` with its paths ordered inside every pen and doubled cuts merged
    (``stackcad.job.order``), and the weld requests it delivers in ``extras``."""
    requests, order = context[-2], context[-1]
    job.optimise(order)
    if requests:
        fused = fused_edges(job)  # once for every request
        job.extras = {**job.extras, "weld_requests": [_delivered(job, r, fused) for r in requests]}
    return job


def _delivered(job: Job, request, fused: list) -> dict:
    """A ``stack.weld(..., strength=)`` request, asked against delivered (``extras``)."""
    p = job.process
    per_mm = p.weld_strength_kpa * p.joint_width * 1e-3
    mm = weld_length_in(job, request.region, request.interface, fused)
    return {
        "parts": list(request.parts),
        "sheets": [request.interface, request.interface + 1],
        "asked_n": round(request.min_length * per_mm, 3),
        "spiral": bool(request.spiral),
        "by": _made_by(request.site),
        "mm": round(mm, 3),
        "delivered_n": round(mm * per_mm, 3),
        "region": [[round(x, 6), round(y, 6)] for x, y in request.region.exterior.coords[:-1]],
    }


def _made_by(site: str) -> str:
    """``"axle.host() at ratchet.py:12"``: the call that made a weld request, the file by
    name alone (job.json stays the same wherever the model lies)."""
    where, _, via = site.partition(" via ")
    file, _, line = where.rpartition(":")
    return f"{via or 'stack.weld()'} at {Path(file).name}:{line}" if file else ""


def _settings(material, machine, top: float):
    """The material's process numbers, how to find both profiles again (name, or path), and
    whether the material accepts features narrower than the kerf (``allow_subkerf``).

    The material follows the sheets: its single-sheet speed ``S_1`` is for the sheet a cut
    enters first, the top one; lower sheets enter through the speed model's recursion with
    their own thickness (docs/process.md, Settings). With no material given, the shipped profile
    of the top sheet's thickness is taken.
    """

    def ref(given, profile) -> str:
        # a user's own file is recorded by path, so job.save() and pens can reload it
        if given is not None and (isinstance(given, Path) or str(given).endswith(".toml")):
            return str(Path(given).resolve())
        return profile.name

    mat = material_for(top) if material is None else load_material(material)
    _check_thickness(mat, top)
    mach = load_machine(machine or "default")
    return mat.process, ref(material, mat), ref(machine, mach), mat.allow_subkerf


def _check_thickness(material: Material, top: float) -> None:
    if not material.fits(top):
        raise ProfileError(
            f"material {material.name} is for {material.thickness:g} mm sheets (+- "
            f"{material.thickness_tolerance:g} mm) but the top sheet is {top:g} mm thick: its speeds "
            f"would cut {'too deep' if top < material.thickness else 'too shallow'}; give material= a "
            f"profile for {top:g} mm sheets, or leave it out to take the shipped one"
        )
