"""Ordering a job: every pen's paths merged, ordered and checked against the planner's
order; the result recorded in the job."""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ...process.ops import Op
from ...process.progress import advance, step
from .merges import MERGED_KINDS, Merge, doubled_cuts, merge_overlaps
from .precedence import TOL, Point, enclosures
from .routing import solved
from .tours import Tour, TourPath, earliest_first, greedy

if TYPE_CHECKING:
    from ..job import Job
    from ..pens import PenSet

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Ordering:
    """What ``order_ops`` did.

    Attributes:
        ops: the job's ops in their new order (new Op objects; the job is not changed).
        travel_before: mm of travel in the planner's order.
        travel_after: mm of travel in the new order (equal when the planner's order stayed).
        merged: doubled cuts given up.
        doubled: doubled cuts kept because both copies are needed: releases depend on
            them, they release different parents, or they heal a gap from either side.
    """

    ops: list[Op]
    travel_before: float
    travel_after: float
    merged: tuple[Merge, ...] = ()
    doubled: tuple[Merge, ...] = ()
    search: str = "fast"

    def to_dict(self) -> dict:
        """The ``extras["order"]`` entry of job.json."""
        return {
            "travel_before_mm": round(self.travel_before, 1),
            "travel_after_mm": round(self.travel_after, 1),
            "merged": [{"op": m.op, "kept": m.kept, "mm": round(m.length, 4)} for m in self.merged],
            "doubled": [{"op": m.op, "kept": m.kept, "mm": round(m.length, 4)} for m in self.doubled],
            "search": self.search,
        }


ORDERS = ("auto", "fast", "thorough")
"""``order=`` of ``optimise`` and ``Stack.compile``: the fast search alone, the thorough one
(PyVRP's tours too), or the fast one and then the thorough one where it may pay."""

AUTO_SHARE = 0.05
"""``order="auto"`` runs the thorough search when the travel still to save (the travel
time above its lower bound) is worth more than this share of the job's laser time. At 0.02
it ran on campus100 and tiles6 (benchmarks/common.py) and saved 0.07 % and 0.4 % of their
laser time (3 % and 18 % of the gap to the bound, which is loose) for 2.3 s and 0.8 s more
compile: the gap must be large before the search pays for the wait."""


def optimise(job: "Job", order: str = "auto") -> "Job":
    """Order ``job``'s paths and merge its doubled cuts in place (see the module docstring);
    record what was done in ``job.extras["order"]`` and the time estimate on the job's
    machine in ``job.extras["time"]``. A job the pens cannot express stays as it is.

    ``order``: "fast" (the greedy tour polished by the local search, and the planner's order
    too where the greedy one came out longer than it: a millisecond or so per path),
    "thorough" (PyVRP's tours too) or "auto" (fast, then thorough where the travel still to
    save is worth more than ``AUTO_SHARE`` of the laser time; the faster job is kept)."""
    from ...errors import StackError
    from ..timing import job_time

    check_order(order)
    try:
        result = order_ops(job, thorough=order == "thorough")
    except StackError as e:  # e.g. a pen faster than the machine: export will say so
        log.warning("paths not ordered: %s", e)
        return job
    job.ops = result.ops
    t = job_time(job)
    job.extras = {**job.extras, "order": result.to_dict(), "time": t.to_dict()}
    if order == "auto":
        return escalated(job, t)
    job.__dict__[TIMED] = t
    return job


TIMED = "_time_as_ordered"
"""Where ``optimise`` leaves the ``JobTime`` of the order it kept, for compile's weighing of
stage plans to read (``stackcad.job.compile``) instead of timing the job again."""


def escalated(job: "Job", t=None) -> "Job":
    """``order="auto"`` for a job ordered fast (by ``optimise``): the thorough search, from
    that order, where the travel still to save is worth more than ``AUTO_SHARE`` of the
    laser time; the faster job is kept. ``extras["order"]`` keeps the fast order's merges
    and its travel before (the planner's order). ``t``: the job's time as it is, if known."""
    from ..timing import job_time

    t = t or job_time(job)
    job.__dict__[TIMED] = t
    if t.total.travel - t.total.bound_travel <= AUTO_SHARE * t.total.seconds:
        return job
    ops = job.ops
    result = order_ops(job, thorough=True)
    job.ops = result.ops
    thorough = job_time(job)
    if thorough.total.seconds < t.total.seconds - 1e-9:
        order = {**job.extras["order"], "travel_after_mm": round(result.travel_after, 1), "search": "thorough"}
        job.extras = {**job.extras, "order": order, "time": thorough.to_dict()}
        job.__dict__[TIMED] = thorough
    else:  # the bound's slack, not the order, was most of what looked left to save
        log.info("path order: the thorough search found no faster job")
        job.ops = ops
    return job


def merged_time(job: "Job"):
    """The time (a ``JobTime``) of ``job`` with its doubled cuts merged as ``order_ops``
    merges them and its paths in the planner's order, not ordered: ``total.seconds`` is what
    the order starts from, and ``total.bound`` (cutting and pierces: the travel's own bound
    would cost a Delaunay triangulation of every path) what no order of those paths beats.
    For weighing a stage plan without ordering it (``stackcad.job.compile``)."""
    from ..timing import job_time

    merged_ops, merged, _ = merge_overlaps(job.ops, job.pen_plan())
    return job_time(dataclasses.replace(job, ops=merged_ops) if merged else job, travel_bound=False)


def check_order(order: str) -> None:
    """Raise a PlanError unless ``order`` is one of ``ORDERS``."""
    from ...errors import PlanError

    if order not in ORDERS:
        raise PlanError(f"order={order!r} is not a path order: choose one of {', '.join(map(repr, ORDERS))}")


def order_ops(job: "Job", machine=None, material=None, thorough: bool = False) -> Ordering:
    """The ops of ``job`` with doubled cuts merged and paths ordered inside every pen.

    ``machine`` and ``material`` (profiles, names or paths; default: the job's) decide the
    pens and where pen sets start; the order holds on any machine. ``thorough``: also
    start from PyVRP's tours (``routing``), not only the greedy tour and the planner's order.

    Raises:
        StackError: the pens cannot express the job (see ``stackcad.job.pens.pen_plan``).
    """
    from ...machine.profiles import as_machine
    from ..timing import run_time, travel_mm

    machine = as_machine(machine, job.machine)

    def plan(ops: list[Op]) -> list["PenSet"]:
        return dataclasses.replace(job, ops=ops).pen_plan(machine, material)

    def measure(ops: list[Op]) -> tuple[float, float]:
        times = [run_time(s, machine, bound=False) for s in plan(ops)]
        return sum(t.seconds for t in times), sum(t.travel_mm for t in times)

    sets = plan(job.ops)
    before = sum(travel_mm(s) for s in sets)
    merged_ops, merged, doubled = merge_overlaps(job.ops, sets)
    merged_sets = plan(merged_ops) if merged else sets
    if merged:  # what stays doubled, by the ids it now has
        doubled = doubled_cuts(merged_sets, MERGED_KINDS)
    ordered, joint, planned = _order(merged_ops, merged_sets, thorough)  # planned: the planner's order, grouped by pen
    (t_ordered, after), (t_planned, travel_planned) = measure(ordered), measure(planned)
    if joint != ordered:  # entries chosen over whole pen sets: kept where the job gets faster
        t_joint, travel_joint = measure(joint)
        if t_joint < t_ordered - 1e-9:
            ordered, t_ordered, after = joint, t_joint, travel_joint
    if t_ordered > t_planned + 1e-9:
        ordered, after = planned, travel_planned
        log.info("path order: kept the planner's order (%.0f mm of travel)", after)
    else:
        saved = 100 * (before - after) / before if before > 0 else 0.0
        log.info("path order: travel %.0f mm -> %.0f mm (%.0f %% less)", before, after, saved)
    if merged:
        log.info("merged %d doubled cuts (%.3f mm cut once instead of twice)", len(merged), sum(m.length for m in merged))
    return Ordering(ordered, before, after, tuple(merged), tuple(doubled), "thorough" if thorough else "fast")


# -- ordering --------------------------------------------------------------------------


def _order(ops: list[Op], sets: list["PenSet"], thorough: bool = False) -> tuple[list[Op], list[Op], list[Op]]:
    """``ops`` stage by stage, pen by pen: each pen's paths in the best order found; the same
    with every pen set's entries chosen again over the whole set (the end of one pen is the
    start of the next); and the ops in their order in ``ops`` wherever the precedence allows it."""
    by_id = {op.id: op for op in ops}
    chosen: dict[int, int] = {}  # op id -> its choice (see TourPath)
    order: list[int] = []
    runs: list[list[int]] = []  # per pen set, the ops it places, in order
    planned: list[int] = []
    with step("ordering paths", total=sum(len(s.pens) for s in sets)):
        for pen_set in sets:
            here: Point = (0.0, 0.0)
            runs.append([])
            for pen in pen_set.pens:
                ids = list(dict.fromkeys(t.op for t in pen.paths))
                best, given = _order_pen([by_id[k] for k in ids if k not in chosen], here, thorough)
                for op, choice in best:
                    chosen[op.id] = choice
                    order.append(op.id)
                    runs[-1].append(op.id)
                planned += [op.id for op in given]
                position = {k: n for n, k in enumerate(order)}
                k = max(ids, key=position.__getitem__)  # a pen of placed ops runs them as placed
                last = _run_as(by_id[k], chosen[k])
                here = last.points[0] if last.closed else last.points[-1]
                advance()
    unplaced = [op for op in ops if op.id not in chosen]  # ops no pen runs (none, normally)
    joint = dict(chosen)
    for ids in runs:  # the order stays, so the precedence holds
        tour = Tour([TourPath(by_id[k]) for k in ids], (0.0, 0.0), list(range(len(ids))), [chosen[k] for k in ids], [], [])
        tour.choose()
        joint.update(zip(ids, tour.choice))
    planned_ops = [by_id[k] for k in planned] + unplaced
    return _placed(by_id, order, chosen) + unplaced, _placed(by_id, order, joint) + unplaced, planned_ops


def _placed(by_id: dict[int, Op], order: list[int], chosen: dict[int, int]) -> list[Op]:
    """The ops of ``order`` as they will run (rotated, reversed), with the sides that follow."""
    reversed_ids = {k for k in order if not by_id[k].closed and chosen[k]}
    placed = [_run_as(by_id[k], chosen[k]) for k in order]
    return [
        dataclasses.replace(op, side=_other(op.side)) if op.kind == "release" and op.parent in reversed_ids else op
        for op in placed
    ]


def _run_as(op: Op, choice: int) -> Op:
    """``op`` started at vertex ``choice`` (closed), or reversed if ``choice`` is 1 (open)."""
    if op.closed:
        return dataclasses.replace(op, points=op.points[choice:] + op.points[:choice]) if choice else op
    if not choice:
        return op
    side = _other(op.side) if op.kind == "heal" else op.side
    return dataclasses.replace(op, points=op.points[::-1], side=side)


def _other(side: str | None) -> str | None:
    return {"left": "right", "right": "left"}.get(side, side)


def _order_pen(ops: list[Op], start: Point, thorough: bool = False) -> tuple[list[tuple[Op, int]], list[Op]]:
    """The ops of one pen in the best run order found from ``start``, each with its choice
    (see ``TourPath``); and the given order, changed only where the precedence needs it.
    The greedy tour and the given order are polished; ``thorough``: PyVRP's tours too."""
    if not ops:
        return [], []
    n = len(ops)
    pairs = enclosures([(op.points, op.closed) for op in ops])
    succ: list[list[int]] = [[] for _ in range(n)]
    pred: list[list[int]] = [[] for _ in range(n)]
    for i, o in pairs:
        succ[i].append(o)
        pred[o].append(i)
    given = earliest_first(succ, pred)
    if given is None:  # rounding can make rings cross; keep the given order then
        log.warning("path order: contours of op %d cross; its pen keeps the planner's order", ops[0].id)
        return [(op, 0) for op in ops], list(ops)
    paths = [TourPath(op) for op in ops]
    starts = [greedy(paths, start, succ, pred)]
    if thorough:
        starts += [(given, [0] * n), *solved(paths, start, succ, pred)]
    best = min((Tour(paths, start, seq, c, succ, pred).improved() for seq, c in starts), key=lambda t: t[0])
    as_given = Tour(paths, start, given, [0] * n, succ, pred)
    if not thorough and as_given.cost() < best[0] - TOL:
        # never worse than the given order; polishing it on every pen cost 4 % of air_hockey's
        # compile for 26 mm of travel
        best = min(best, as_given.improved(), key=lambda t: t[0])
    _, seq, choice = best
    return [(ops[i], choice[i]) for i in seq], [ops[i] for i in given]
