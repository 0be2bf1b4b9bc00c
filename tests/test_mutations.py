"""Every op is needed and verify sees every op: for the examples and the masters' example
stacks, deleting any op, or flipping the side of any release or heal, makes verify fail.

A mutant that still verifies means either verify is blind to what the op does, or the op
was not needed (laser time wasted). The one kind allowed to survive, with its reason:

- flipping a heal whose path runs inside one body of its sheet, a heal offset clear of
  the body's edges and of every release (an interior weld's heal, say): the sliver is
  intact on both sides, so either side bridges the gap.

The sweep mutates every heal, and of every other class of op (kind, stage, sheet, side,
open or closed, the parent's kind and sheet) the first and the last: ops of one class are
planned by one rule (the air hockey's 68 hole cuts and their releases), so the rest of the
class adds time, not cases. ``STACKCAD_FULL_SWEEP=1`` mutates every op.
"""

from __future__ import annotations

import dataclasses
import os

import pytest
from conftest import example, master_example
from shapely.geometry import LineString

from stackcad.masters.examples import EXAMPLES as MASTER_EXAMPLES
from stackcad.simulate import simulate

FULL = os.environ.get("STACKCAD_FULL_SWEEP") == "1"

EXAMPLES = ["scissors", "pinball", "campus", "robot", "horse", "air_hockey"]


def _flipped(op):
    return dataclasses.replace(op, side={"left": "right", "right": "left"}[op.side])


def _intact_both_sides(job, heal) -> bool:
    reach = LineString(heal.points).buffer(job.process.heal_offset)
    inside = any(r.label is not None and r.polygon.contains(reach) for r in job.sheet_maps[heal.sheet].regions)
    releases = [op.line for op in job.ops if op.kind == "release" and op.stage == heal.stage]
    return inside and not any(line.intersects(reach) for line in releases)


def _class(job, op) -> tuple:
    parent = job.op(op.parent) if op.parent is not None else None
    return op.kind, op.stage, op.sheet, op.side, op.closed, parent and (parent.kind, parent.sheet)


def swept(job) -> list:
    """The ops the sweep mutates: every heal, and the first and last op of every other class."""
    if FULL:
        return list(job.ops)
    classes: dict[tuple, list] = {}
    for op in job.ops:
        classes.setdefault(_class(job, op), []).append(op)
    keep = set()
    for ops in classes.values():
        keep.update(op.id for op in (ops if ops[0].kind == "heal" else (ops[0], ops[-1])))
    return [op for op in job.ops if op.id in keep]


def mutants(job):
    """(what, why it may survive or None, ops) for each single-op mutation of ``job``."""
    for op in swept(job):
        yield f"delete {op.kind} {op.id}", None, [o for o in job.ops if o.id != op.id]
        if op.kind in ("release", "heal"):
            harmless = op.kind == "heal" and _intact_both_sides(job, op)
            why = "the heal's sliver is intact on both sides" if harmless else None
            yield f"flip {op.kind} {op.id}", why, [_flipped(o) if o.id == op.id else o for o in job.ops]


def surviving(job) -> list[str]:
    return [
        what
        for what, why, ops in mutants(job)
        if why is None and simulate(job.sheet_maps, ops, job.stages, job.process).ok
    ]


@pytest.mark.slow
@pytest.mark.parametrize("name", EXAMPLES)
def test_every_op_of_the_examples_is_needed(name):
    job = example(name).job
    assert example(name).outcome.ok
    assert surviving(job) == [], f"{name}: these mutants still verify"


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(MASTER_EXAMPLES))
def test_every_op_of_the_master_examples_is_needed(name):
    job = master_example(name).job
    assert master_example(name).outcome.ok
    assert surviving(job) == [], f"{name}: these mutants still verify"


def test_a_mutant_that_still_verifies_is_found():
    """The check itself can fail: a doubled op (a copy of a release) is not needed."""
    job = example("scissors").job
    release = next(op for op in job.ops if op.kind == "release")
    doubled = dataclasses.replace(job, ops=job.ops + [dataclasses.replace(release, id=999)])
    assert "delete release 999" in surviving(doubled)


def test_the_sweep_keeps_every_heal_and_a_first_and_last_of_every_class():
    job = example("air_hockey").job
    kept = swept(job)
    classes = {_class(job, op) for op in job.ops}
    assert {_class(job, op) for op in kept} == classes
    assert [op for op in job.ops if op.kind == "heal"] == [op for op in kept if op.kind == "heal"]
    assert len(kept) <= 2 * len(classes) + sum(op.kind == "heal" for op in job.ops) < len(job.ops)
