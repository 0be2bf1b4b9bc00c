"""Compile: a Stack becomes a Job. Profiles give the process numbers, the planner the ops
and stages, and the paths are ordered inside every pen."""

from __future__ import annotations

from pathlib import Path

from ..errors import PlanError, ProfileError
from ..machine.profiles import Material, load_machine, load_material, material_for
from ..plan import check_connected, plan
from ..plan.checks import check_subkerf
from ..process.progress import note, step
from .job import Job
from .provenance import provenance
from .report import fused_edges, weld_length_in


def compile_stack(stack, material=None, machine=None, stages="auto", order="auto", **options) -> Job:
    """Compile a Stack into a Job. See ``Stack.compile``.

    ``order``: the path order's search, "auto", "fast" or "thorough" (``stackcad.job.order``).

    ``stages="fastest"``: of the plans that pass, the one whose laser time and manual steps
    (the profile's allowance per step) take least, any number of stage breaks. Starting from
    the fewest breaks ("auto"), a break is added while one makes the job faster: the paper
    notes that feeding sheets in one by one is faster, as each cut goes through fewer
    sheets, but every break costs the operator steps. ``extras["stage_options"]`` lists
    every plan tried, with its times."""
    from .order.ordering import check_order

    check_order(order)  # before the work, not after it
    maps = stack.sheet_maps()
    process, material_name, machine_name, allow_subkerf = _settings(material, machine, maps[-1].thickness)
    bodies = {b.name: list(b.parts) for b in stack.bodies}
    with step("checking the design"):
        check_connected(maps, bodies, process)
        subkerf = check_subkerf(maps, bodies, process, stack.tolerance, allow=allow_subkerf)  # warnings if allowed
        requests = stack.weld_requests(process)
    context = (stack, maps, bodies, process, material_name, machine_name, subkerf, requests)
    if stages != "fastest":
        return _compiled(context, stages, options, order)
    return _fastest(context, options, order)


def _fastest(context, options, order: str) -> Job:
    """The fastest plan (see compile_stack), found by adding one stage break at a time."""
    n = len(context[1])
    best = _compiled(context, "auto", options, order)
    tried = [(best, best.timing())]  # every plan with its time, estimated once
    fastest = tried[0][1].all_seconds
    while True:
        breaks = _breaks(best)
        better = None
        for sheet in sorted(set(range(n - 1)) - breaks):
            try:
                job = _compiled(context, _groups(breaks | {sheet}, n), options, order)
            except PlanError:
                continue
            tried.append((job, job.timing()))
            if tried[-1][1].all_seconds < fastest - 1e-6:
                better, fastest = job, tried[-1][1].all_seconds
        if better is None:
            break
        best = better
    best.extras = {**best.extras, "stage_options": [_option(job, t, job is best) for job, t in tried]}
    return best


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


def _option(job: Job, t, chosen: bool) -> dict:
    """One ``extras["stage_options"]`` entry: a plan tried, with its time ``t`` (a JobTime)."""
    return {
        "stages": _groups(_breaks(job), len(job.sheet_maps)),
        "laser_seconds": round(t.total.seconds, 1),
        "manual_steps": t.manual_steps,
        "total_seconds": round(t.all_seconds, 1),
        "chosen": chosen,
    }


def _compiled(context, stages, options, order: str = "auto") -> Job:
    """The rest of compile_stack for one choice of stages."""
    stack, maps, bodies, process, material_name, machine_name, subkerf, requests = context
    with step(f"planning stages of {len(maps)} sheets"):
        ops, stage_list, warnings = plan(maps, process, stages=stages, requests=requests, **options)
        note(f"{len(ops)} ops in {len(stage_list)} stage{'s' if len(stage_list) != 1 else ''}")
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
    job.optimise(order)  # paths ordered inside every pen, doubled cuts merged (stackcad.job.order)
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
        "mm": round(mm, 3),
        "delivered_n": round(mm * per_mm, 3),
        "region": [[round(x, 6), round(y, 6)] for x, y in request.region.exterior.coords[:-1]],
    }


def _settings(material, machine, top: float):
    """The material's process numbers, how to find both profiles again (name, or path), and
    whether the material accepts features narrower than the kerf (``allow_subkerf``).

    The material follows the sheets: its single-sheet speed ``S_1`` is for the sheet a cut
    enters first, the top one; lower sheets enter through the speed model's recursion with
    their own thickness (PROCESS.md, Settings). With no material given, the shipped profile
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
