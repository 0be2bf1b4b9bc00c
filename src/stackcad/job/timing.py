"""Job time: the estimate, and a lower bound that no order of the same paths can beat.

Manual steps (``JobTime.manual``): each of the operator's steps (``Stage.steps`` on the
machine: lay a sheet, take a piece out, focus, lower or raise the table) is allowed the
machine profile's ``manual_step_seconds``, reported apart from the laser time.

The time model (the only one: export and ``Job.estimate`` take ``run_time(...).seconds``). A pen set
runs its toolpaths in order (``PenSet.runs``), starting with the head at the origin:

- each travel move is a straight line at the machine's ``travel_speed``, from rest to
  rest: trapezoidal with its ``acceleration``, triangular when too short to reach full
  speed (``move_time``);
- each toolpath is one such move along its length at its pen's speed (corners ignored);
- each toolpath costs the machine's ``pierce_time`` once.

A closed path starts and ends at its first point, an open one runs first to last.

The lower bound. Cutting and pierce time do not depend on the order, so the bound is
their sum plus a bound on travel over every order that keeps the pen order: any
sequence of each pen's paths, each closed path entered at any vertex, each open path
run either way (what ``stackcad.job.order`` chooses from). A path's *points* are its vertices
(closed) or its two ends (open). The runs of a pen set come in *groups* (one pass of one
pen); within a set, four bounds hold, and the travel bound is the largest:

- nearest neighbour: the move into a path comes from the origin (first path of the set),
  another path of its own group, or a path of the group before; so it is at least the
  distance from the path's points to the nearest point of those. Summed over all paths.
- spanning tree: the moves link the origin and all paths into one chain, and each move
  is at least the distance between the point sets it joins (their closest points); so
  the travel is at least the minimum spanning tree of origin and paths.
- odd ends: where an odd number of open paths end, a travel move must arrive or leave
  (paths and moves form one trail from the origin); pairing those places up costs at
  least half the sum of their distances to the nearest other such place, less the largest
  (``odd_ends``).
- chain: the groups run one after another. A group of up to ``EXACT`` paths is run
  through exactly: every order, start vertex and direction (Held-Karp over its subsets).
  A larger group is entered anywhere, costs at least its own spanning tree or odd-ends
  bound inside, and is left anywhere. The shortest chain of such moves from the origin,
  by dynamic programming over the groups' points, is the optimum (precedence aside)
  where no group is larger, and never above the real travel.

For time, ``move_time(d) = d / v + g(d)`` with ``g`` non-decreasing, so travel time is at
least ``bound / v + sum g(nearest)``.

Closest pairs between point sets and spanning trees come from the Delaunay triangulation
of all points: the closest pair between two groups of points has a diametral disk holding
no other point (else a closer pair exists), so it is a Delaunay edge; likewise every edge
of a minimum spanning tree. That keeps the bounds O(n log n) in the number of points.
"""

from __future__ import annotations

import math
from dataclasses import astuple, dataclass
from typing import TYPE_CHECKING, Sequence

import numpy as np
import shapely

from ..process.ops import stage_steps

if TYPE_CHECKING:
    from ..machine.profiles import Machine
    from ..process.ops import Stage
    from .bound import DesignBound
    from .job import Job
    from .pens import PenSet, Toolpath

ORIGIN = (0.0, 0.0)
"""Where the head is when a pen set starts."""


def move_time(length: float, speed: float, acceleration: float) -> float:
    """Seconds for a straight move from rest to rest (trapezoidal, or triangular when short)."""
    if length <= 0:
        return 0.0
    ramp = speed * speed / acceleration  # distance to reach ``speed`` and stop again
    if length >= ramp:
        return length / speed + speed / acceleration
    return 2.0 * math.sqrt(length / acceleration)


def fmt_time(seconds: float) -> str:
    """``m:ss``, rounded to the second (minutes may exceed 59): ``91.4`` -> ``"1:31"``."""
    minutes, secs = divmod(round(seconds), 60)
    return f"{minutes}:{secs:02d}"


@dataclass(frozen=True)
class RunTime:
    """Estimated time of a pen set, a stage or a job, and its lower bound.

    Attributes:
        cutting: seconds along the toolpaths at pen speed.
        travel: seconds of travel moves between toolpaths.
        pierce: seconds of pierce time.
        travel_mm: length of the travel moves.
        bound_travel: lower bound on ``travel`` over every order of the same paths.
        bound_travel_mm: lower bound on ``travel_mm``.
        paths: toolpaths run.
    """

    cutting: float = 0.0
    travel: float = 0.0
    pierce: float = 0.0
    travel_mm: float = 0.0
    bound_travel: float = 0.0
    bound_travel_mm: float = 0.0
    paths: int = 0

    @property
    def seconds(self) -> float:
        """The estimate: cutting, travel and pierce time."""
        return self.cutting + self.travel + self.pierce

    @property
    def bound(self) -> float:
        """No order of these paths runs in less time than this (seconds)."""
        return self.cutting + self.pierce + self.bound_travel

    def __add__(self, other: "RunTime") -> "RunTime":
        return RunTime(*(a + b for a, b in zip(astuple(self), astuple(other))))

    def to_dict(self) -> dict:
        """Seconds and millimetres, rounded to 0.1 (what job.json's ``extras["time"]`` holds)."""
        return {
            "seconds": round(self.seconds, 1),
            "cutting": round(self.cutting, 1),
            "travel": round(self.travel, 1),
            "pierce": round(self.pierce, 1),
            "travel_mm": round(self.travel_mm, 1),
            "bound_seconds": round(self.bound, 1),
            "bound_travel_mm": round(self.bound_travel_mm, 1),
            "paths": self.paths,
        }


@dataclass(frozen=True)
class JobTime:
    """A job's time on one machine: laser time per stage (in run order) and in total, and
    apart from it the allowance for the operator's manual steps (``Stage.steps``: laying
    sheets, taking pieces out, focusing, moving the table), ``step_seconds`` each (the
    machine profile's ``manual_step_seconds``)."""

    machine: str
    stages: tuple[tuple["Stage", RunTime], ...]
    manual: tuple[tuple[int, int], ...] = ()
    """(stage index, manual steps of that stage), every stage in run order."""
    step_seconds: float = 0.0
    design: DesignBound | None = None
    """The design's bound on laser time (``stackcad.job.bound``): what any plan of these stages must take."""

    @property
    def total(self) -> RunTime:
        """The laser time (manual steps not included)."""
        return sum((t for _, t in self.stages), RunTime())

    @property
    def manual_steps(self) -> int:
        return sum(n for _, n in self.manual)

    @property
    def manual_seconds(self) -> float:
        """The allowance for the manual steps."""
        return self.manual_steps * self.step_seconds

    @property
    def all_seconds(self) -> float:
        """Laser time and manual steps together."""
        return self.total.seconds + self.manual_seconds

    def to_dict(self) -> dict:
        """The ``extras["time"]`` entry of job.json: total and per-stage figures, seconds and
        mm (``seconds`` is laser time), then the manual steps' allowance and the sum of both."""
        steps = dict(self.manual)
        return {
            "machine": self.machine,
            **self.total.to_dict(),
            "stages": [
                {"stage": s.index, **t.to_dict(), "manual_steps": steps.get(s.index, 0)} for s, t in self.stages
            ],
            "manual_steps": self.manual_steps,
            "manual_step_seconds": round(self.step_seconds, 1),
            "manual_seconds": round(self.manual_seconds, 1),
            "total_seconds": round(self.all_seconds, 1),
            **(
                {"design_bound_s": round(self.design.seconds, 1), "design_bound": self.design.to_dict()}
                if self.design is not None
                else {}
            ),
        }

    def lines(self) -> list[str]:
        """The report's lines: laser time in total, then each stage when there are several;
        then the manual steps' allowance, and both together."""
        out = [f"time on {self.machine}: {describe(self.total)}"]
        if len(self.stages) > 1:
            out += [f"  stage {s.index + 1}: {describe(t)}" for s, t in self.stages]
        if self.design is not None and self.design.seconds > 0:
            d = self.design
            out.append(
                f"design's bound: {fmt_time(d.seconds)} (severs {fmt_time(d.severs)}, releases "
                f"{fmt_time(d.releases)}, welds asked {fmt_time(d.welds)}); laser time is "
                f"{self.total.seconds / d.seconds:.2f}x it"
            )
        if self.manual:
            per = ", ".join(f"stage {i + 1}: {n}" for i, n in self.manual) if len(self.manual) > 1 else ""
            out.append(
                f"manual steps: {self.manual_steps} at {fmt_time(self.step_seconds)} each, "
                f"{fmt_time(self.manual_seconds)} (not laser time{'; ' + per if per else ''})"
            )
            out.append(
                f"in all: {fmt_time(self.all_seconds)} (laser {fmt_time(self.total.seconds)} + manual "
                f"{fmt_time(self.manual_seconds)})"
            )
        return out


def describe(t: RunTime) -> str:
    """One line: the estimate split up, the best possible, and travel against its bound."""
    ratio = f", {t.travel_mm / t.bound_travel_mm:.2f}x the bound" if t.bound_travel_mm > 1e-9 else ""
    return (
        f"{fmt_time(t.seconds)} (cutting {fmt_time(t.cutting)}, travel {fmt_time(t.travel)}, "
        f"pierce {fmt_time(t.pierce)}); at best {fmt_time(t.bound)}; "
        f"travel {t.travel_mm:.0f} mm, at least {t.bound_travel_mm:.0f} mm{ratio}"
    )


def job_time(job: "Job", machine=None, material=None, travel_bound: bool = True) -> JobTime:
    """The time of ``job`` on ``machine`` (profile, name or path; default: the job's), by stage.
    ``travel_bound``: False to count the travel's lower bound as zero (``run_time``'s ``bound``:
    the bound is then cutting and pierces alone, and cheaper)."""
    from ..machine.profiles import as_machine, as_material
    from .bound import design_bound

    machine = as_machine(machine, job.machine)
    by_stage: dict[int, RunTime] = {}
    for pen_set in job.pen_plan(machine, material):
        i = pen_set.stage.index
        by_stage[i] = by_stage.get(i, RunTime()) + run_time(pen_set, machine, bound=travel_bound)
    defocus = job.process.heal_defocus
    manual = tuple(
        (s.index, len(stage_steps(job.stages, s, job.thicknesses, _heals(job, s), defocus, machine.per_pen_z)))
        for s in job.stages
    )
    return JobTime(
        machine.name,
        tuple((s, by_stage[s.index]) for s in job.stages if s.index in by_stage),
        manual,
        machine.manual_step_seconds,
        design_bound(job, machine, as_material(material, job.material)),
    )


def _heals(job: "Job", stage: "Stage") -> bool:
    return any(op.kind == "heal" for op in job.ops_in(stage.index))


def run_time(pen_set: "PenSet", machine: "Machine", bound: bool = True) -> RunTime:
    """The estimate of one pen set, with its lower bound unless ``bound`` is False (then 0)."""
    v, acc = machine.travel_speed, machine.acceleration
    cutting = travel = distance = 0.0
    runs = pen_set.runs
    for (pen, path), move in zip(runs, _moves(runs)):
        distance += move
        travel += move_time(move, v, acc)
        cutting += move_time(path.length, pen.speed, acc)
    bound_mm = extra = 0.0
    if bound:
        bound_mm, nearest = travel_bound([pen.paths for pen in pen_set.pens for _ in range(pen.passes)])
        extra = sum(move_time(d, v, acc) - d / v for d in nearest)  # g(d) of each path's shortest move in
    return RunTime(
        cutting=cutting,
        travel=travel,
        pierce=machine.pierce_time * len(runs),
        travel_mm=distance,
        bound_travel=float(bound_mm / v + extra),
        bound_travel_mm=float(bound_mm),
        paths=len(runs),
    )


def travel_mm(pen_set: "PenSet") -> float:
    """Length of the travel moves of a pen set (no bound: cheaper than ``run_time``)."""
    return sum(_moves(pen_set.runs))


def _moves(runs) -> list[float]:
    """Length of the move into each run: from the origin, then from where the last run ended."""
    out, here = [], ORIGIN
    for _, path in runs:
        out.append(math.dist(here, path.points[0]))
        here = path.points[0] if path.closed else path.points[-1]
    return out


# -- the bounds ---------------------------------------------------------------------------


def travel_bound(groups: Sequence[Sequence["Toolpath"]], exact: int | None = None) -> tuple[float, np.ndarray]:
    """A lower bound (mm) on the travel of a pen set whose runs come in ``groups``, in run
    order, starting at the origin; and per run, the shortest move into it. ``exact``: see
    ``chain_bound``. (The chain bound is never below the spanning tree of origin and
    paths: its moves into the groups and the groups' own trees connect them all.)"""
    prepared = [_Group(g) for g in groups]
    nearest = nearest_moves(prepared)
    paths = [p for g in groups for p in g]
    return max(float(nearest.sum()), chain_bound(prepared, exact), odd_ends(paths)), nearest


class _Group:
    """The paths of one group, and what the bounds ask of them, each worked out once."""

    def __init__(self, paths: Sequence["Toolpath"]):
        self.paths = list(paths)
        self.sets = [path_points(p.points, p.closed) for p in self.paths]
        self.points = np.concatenate(self.sets)
        self.starts = np.cumsum([0] + [len(s) for s in self.sets[:-1]])
        self._pairs = None

    @property
    def pairs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if self._pairs is None:
            self._pairs = closest_pairs(self.sets)
        return self._pairs

    def nearest_inside(self) -> np.ndarray:
        """Per path, the distance to the nearest other path of the group (inf if alone)."""
        best = np.full(len(self.sets), np.inf)
        if len(self.sets) > 1:
            a, _, w = self.pairs
            np.minimum.at(best, a, w)
        return best

    def inside(self) -> float:
        """A lower bound on the travel between the group's own paths, however they run."""
        if len(self.sets) < 2:
            return 0.0
        return max(_tree(len(self.sets), *self.pairs), odd_ends(self.paths, start=False))


def _as_groups(groups) -> list[_Group]:
    return [g if isinstance(g, _Group) else _Group(g) for g in groups]


def odd_ends(paths: Sequence["Toolpath"], start: bool = True) -> float:
    """Travel needed to pair up the places where an odd number of open paths end.

    Paths and travel moves together form one trail, so every place but its two ends is
    left as often as reached: where an odd number of open paths end, a move must arrive
    or leave. The moves pair up all those places but the trail's ends, each pair at least
    as far apart as either place is from its nearest odd neighbour: so at least half the
    sum of those distances, less the largest (``start``: the trail starts at the origin,
    which counts as a place) or the two largest (it starts and ends anywhere).
    """
    ends = [p.points[k] for p in paths if not p.closed for k in (0, -1)]
    if not ends:
        return 0.0
    places, count = _unique_points(np.array(ends, dtype=float))
    odd = places[count % 2 == 1]
    if start:
        at_origin = (odd == ORIGIN).all(axis=1)
        odd = odd[~at_origin] if at_origin.any() else np.vstack([odd, [ORIGIN]])
    free = 1 if start else 2
    if len(odd) <= free:
        return 0.0
    gaps = np.sort(_nearest_other(odd))
    return float(0.5 * gaps[:-free].sum())


def path_points(points: Sequence, closed: bool) -> np.ndarray:
    """Where a path can start or end: every vertex if closed, the two ends if open."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    return pts if closed else pts[[0, -1]]


def nearest_moves(groups: Sequence[Sequence["Toolpath"]]) -> np.ndarray:
    """Per run (groups in run order, paths within each): the shortest move into it.

    The move into a path of group ``k`` comes from another path of group ``k`` or from a
    path of group ``k - 1`` (the origin for ``k = 0``).
    """
    out = []
    previous = np.array([ORIGIN])
    for group in _as_groups(groups):
        across = np.minimum.reduceat(_nearest(previous, group.points), group.starts)
        out.append(np.minimum(group.nearest_inside(), across))
        previous = group.points
    return np.concatenate(out) if out else np.zeros(0)


def spanning_tree(sets: Sequence[np.ndarray]) -> float:
    """Weight of the minimum spanning tree over point sets, two sets being as far apart as
    their closest points: no chain through all the sets is shorter."""
    return _tree(len(sets), *closest_pairs(sets)) if len(sets) > 1 else 0.0


def _tree(n: int, a: np.ndarray, b: np.ndarray, w: np.ndarray) -> float:
    """Minimum spanning tree weight of ``n`` nodes joined by the pairs ``(a, b, w)``."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import minimum_spanning_tree

    lo, hi = np.minimum(a, b), np.maximum(a, b)
    key, inverse = np.unique(lo * n + hi, return_inverse=True)
    weight = np.full(len(key), np.inf)
    np.minimum.at(weight, inverse, w)
    # csgraph drops zero entries: shift every weight by 1 (a tree has n - 1 edges either way)
    graph = coo_matrix((weight + 1.0, (key // n, key % n)), shape=(n, n)).tocsr()
    return float((minimum_spanning_tree(graph).data - 1.0).sum())


def chain_bound(groups: Sequence[Sequence["Toolpath"]], exact: int | None = None) -> float:
    """The least travel from the origin through the groups in turn (see the module
    docstring): exact through groups of up to ``exact`` (default ``EXACT``) paths whose
    points are few enough, relaxed through larger ones. Exact costs ``m^2 2^m`` steps for
    ``m`` paths: 8 to 10 suits a benchmark, not a build."""
    here, cost = np.array([ORIGIN]), np.zeros(1)
    for group in _as_groups(groups):
        here, cost = _through(here, cost, group, EXACT if exact is None else exact)
    return float(cost.min())


EXACT = 6
"""Groups of up to this many paths are run through exactly (Held-Karp over their orders)."""
_PAIRS = 20_000_000
"""Point pairs a group of ``EXACT`` paths may compare to be run through exactly (more paths
allowed, proportionally more); beyond that it is relaxed."""


def _steps(m: int) -> int:
    """Transitions of the subset dynamic programme over ``m`` paths."""
    return m * (m - 1) * 2 ** max(m - 2, 0)


def _through(here: np.ndarray, cost: np.ndarray, group: _Group, exact: int = EXACT) -> tuple[np.ndarray, np.ndarray]:
    """Where the head may be after running ``group`` and the least travel to get there,
    given where it may be before (``here``) and at what travel (``cost``).

    Exact: every order of the group's paths (dynamic programming over subsets), every
    start vertex and direction. Relaxed: enter at the nearest point, pay the group's own
    spanning tree or odd-ends bound, leave from any point.
    """
    ends = [_ends(p) for p in group.paths]  # (enter, leave), row i of one is row i of the other
    m = len(ends)
    size = max(len(e) for e, _ in ends)
    if m > exact or _steps(m) * size * size > _PAIRS * _steps(exact) / _steps(EXACT):
        enter = (cost + _nearest(group.points, here)).min()
        return group.points, np.full(len(group.points), enter + group.inside())
    best: dict[tuple[int, int], np.ndarray] = {(1 << j, j): _reach(here, cost, ends[j][0]) for j in range(m)}
    moves: dict = {}  # each move from one path to another is asked for by 2^(m-2) subsets: measured once
    for subset in range(1, 1 << m):  # every subset after all of its own subsets
        for j in range(m):
            if (subset, j) not in best:
                continue
            for k in range(m):
                if not subset >> k & 1:
                    reached = _reach(ends[j][1], best[subset, j], ends[k][0], moves, (j, k))
                    key = (subset | 1 << k, k)
                    best[key] = reached if key not in best else np.minimum(best[key], reached)
    full = (1 << m) - 1
    return np.concatenate([ends[j][1] for j in range(m)]), np.concatenate([best[full, j] for j in range(m)])


def _ends(path: "Toolpath") -> tuple[np.ndarray, np.ndarray]:
    """Where a path may be entered and, row by row, where it is then left."""
    pts = np.asarray(path.points, dtype=float).reshape(-1, 2)
    return (pts, pts) if path.closed else (pts[[0, -1]], pts[[-1, 0]])


def _reach(here: np.ndarray, cost: np.ndarray, targets: np.ndarray, moves: dict | None = None, key=None) -> np.ndarray:
    """Per target: ``min over i of cost[i] + |here[i] - target|``.

    Exact by brute force up to a few million pairs; beyond that ``min(cost)`` plus the
    nearest distance, which is never more. ``moves``: the distances (or nearest distances)
    worked out before, by ``key`` (the same ``here`` and ``targets`` each time).
    """
    nearest = cost.min() == cost.max() or len(here) * len(targets) > 4_000_000
    memo = {} if moves is None else moves
    if (key, nearest) not in memo:
        memo[key, nearest] = _nearest(here, targets) if nearest else np.hypot(
            here[:, None, 0] - targets[None, :, 0], here[:, None, 1] - targets[None, :, 1]
        )
    if nearest:
        return cost.min() + memo[key, nearest]
    return np.min(cost[:, None] + memo[key, nearest], axis=0)


def _nearest(points: np.ndarray, queries: np.ndarray) -> np.ndarray:
    """Distance from each query to the nearest of ``points``."""
    from scipy.spatial import cKDTree

    return cKDTree(points).query(queries)[0]


def _nearest_other(points: np.ndarray) -> np.ndarray:
    """Distance from each of ``points`` (distinct) to the nearest other one."""
    from scipy.spatial import cKDTree

    return cKDTree(points).query(points, k=2)[0][:, 1]


def closest_pairs(sets: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Candidate pairs ``(a, b, distance)`` of point sets (indices into ``sets``), ``a != b``.

    They include, for every set, the closest pair between it and all the other sets, and
    every edge of the minimum spanning tree over the sets (set distance = closest points):
    such pairs are Delaunay edges of all points, or points that coincide. Listed both ways.
    """
    n = len(sets)
    owner = np.repeat(np.arange(n), [len(s) for s in sets])
    where, loc = _unique_points(np.concatenate(sets), inverse=True)
    members = np.unique(loc * n + owner)  # (location, set), by location
    at, who = members // n, members % n
    first = np.searchsorted(at, np.arange(len(where)))
    count = np.bincount(at, minlength=len(where))

    def expand(u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every (set at u, set at v) of each location pair, and the pair it came from."""
        cu, cv = count[u], count[v]
        reps = cu * cv
        e = np.repeat(np.arange(len(u)), reps)
        k = np.arange(reps.sum()) - np.repeat(np.cumsum(reps) - reps, reps)
        return who[first[u][e] + k // cv[e]], who[first[v][e] + k % cv[e]], e

    u, v = _delaunay_edges(where)
    a1, b1, e = expand(u, v)
    w1 = np.hypot(*(where[u] - where[v]).T)[e] if len(u) else np.zeros(0)
    shared = np.flatnonzero(count > 1)  # sets meeting at one location are 0 apart
    a0, b0, _ = expand(shared, shared)
    a = np.concatenate([a1, b1, a0])
    b = np.concatenate([b1, a1, b0])
    w = np.concatenate([w1, w1, np.zeros(len(a0))])
    keep = a != b
    return a[keep], b[keep], w[keep]


def _unique_points(points: np.ndarray, inverse: bool = False):
    """The distinct rows of an (n, 2) array, sorted, with their counts (or, ``inverse``,
    where each row went)."""
    as_complex = np.ascontiguousarray(points, dtype=float).view(np.complex128).ravel()
    found, extra = np.unique(as_complex, return_inverse=inverse, return_counts=not inverse)
    return np.column_stack([found.real, found.imag]), extra


def _delaunay_edges(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Edges (u < v) of a Delaunay triangulation of distinct points (every pair if few).

    GEOS's triangulation, twice as fast as Qhull's on these point sets (the paths' vertices:
    many cocircular points of discretised arcs), its edges' ends found again among the
    points; Qhull's, joggled (``QJ``: always a triangulation), where GEOS gives up. Edges the
    bounds need have an empty diametral disk, so they are in every triangulation; where
    points tie, the next best edge is no longer (the benchmarks' 22 pen sets give the same
    bounds either way).
    """
    n = len(points)
    if n <= 8:
        u, v = np.triu_indices(n, 1)
        return u, v
    try:
        ends = shapely.get_coordinates(shapely.delaunay_triangles(shapely.multipoints(points), only_edges=True))
        ends = ends.view(np.complex128).ravel()
        where = np.ascontiguousarray(points, dtype=float).view(np.complex128).ravel()
        rank = np.argsort(where, kind="stable")
        found = np.minimum(np.searchsorted(where[rank], ends), n - 1)
        if not len(ends) or (where[rank][found] != ends).any():
            raise shapely.errors.GEOSException("a triangle corner that is none of the points")
        at = rank[found].reshape(-1, 2)
        u, v = at.min(axis=1), at.max(axis=1)
    except shapely.errors.GEOSException:
        from scipy.spatial import Delaunay

        simplices = Delaunay(points, qhull_options="QJ").simplices.astype(np.int64)
        u, v = simplices.ravel(), simplices[:, [1, 2, 0]].ravel()
        u, v = np.minimum(u, v), np.maximum(u, v)
    key = np.unique(u * n + v)
    return key // n, key % n
