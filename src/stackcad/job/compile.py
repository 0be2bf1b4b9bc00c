"""Compile: a Stack becomes a Job. Profiles give the process numbers, the planner the ops
and stages, and the paths are ordered inside every pen."""

from __future__ import annotations

from pathlib import Path

from ..machine.profiles import load_machine, load_material
from ..plan import check_connected, plan
from .job import Job
from .provenance import provenance


def compile_stack(stack, material=None, machine=None, stages="auto", **options) -> Job:
    """Compile a Stack into a Job. See ``Stack.compile``."""
    process, material_name, machine_name = _settings(material, machine)
    maps = stack.sheet_maps()
    bodies = {b.name: list(b.parts) for b in stack.bodies}
    check_connected(maps, bodies, process)
    ops, stage_list, warnings = plan(maps, process, stages=stages, requests=stack.weld_requests(process), **options)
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
    job.warnings = warnings
    job.optimise()  # paths ordered inside every pen, doubled cuts merged (stackcad.job.order)
    return job


def _settings(material, machine):
    """The material's process numbers and how to find both profiles again (name, or path)."""

    def ref(given, profile) -> str:
        # a user's own file is recorded by path, so job.save() and pens can reload it
        if given is not None and (isinstance(given, Path) or str(given).endswith(".toml")):
            return str(Path(given).resolve())
        return profile.name

    mat = load_material(material or "default")
    mach = load_machine(machine or "default")
    return mat.process, ref(material, mat), ref(machine, mach)
