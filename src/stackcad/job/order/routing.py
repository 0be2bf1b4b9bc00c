"""A pen's tour from a routing solver: PyVRP's iterated local search over every way into each
path, then repaired to the precedence (step 3 of the order package docstring; the thorough
search only).

The problem is a generalised travelling salesman path: from the start, visit each path once,
entering a closed path at one of its vertices (and leaving it there) or running an open path
one way or the other, and stop anywhere. Each way into a path is a client of PyVRP; a path
with several ways is a required, mutually exclusive client group, so exactly one of them is
run. The move from one way to another costs the distance from where the first leaves to
where the second enters (asymmetric); every way may end the route for nothing (the end
depot). A closed path of more than ``CANDIDATES`` vertices offers that many: its closest
vertex to each of its nearest neighbours (up to half), others evenly spaced, and the one
nearest the start; ``Tour.choose`` later picks the best vertex of each for the sequence
found, among all of them.

PyVRP knows no precedence. The solver's sequence is turned into one that keeps it by taking,
of the paths whose inner contours have run, always the one the solver ran first; the local
search of ``tours`` then polishes it under the precedence.

Determinism: the search stops after a number of iterations (never a wall-clock limit) with a
fixed seed, so the same pen gives the same tour on any machine and under any load. The
iterations grow with the number of paths (``ITERATIONS_PER_PATH``) up to ``MAX_ITERATIONS``,
which on a 2-core machine is about 5-10 ms per path; pens of more than ``MAX_WAYS`` ways are
left to the greedy tour and the local search (the solver's distance matrix is dense).
"""

from __future__ import annotations

import heapq

import numpy as np

from .precedence import Point
from .tours import TourPath, earliest_first

CANDIDATES = 8
"""Vertices of a closed path offered to the solver (all of them when it has no more)."""

ITERATIONS_PER_PATH = 10
MAX_ITERATIONS = 1000
MIN_PATHS = 4
"""Pens of fewer paths are left to the local search, which tries every move among them."""

MAX_WAYS = 2500
"""Ways into paths (solver clients) above which a pen is not given to the solver: the dense
matrix of 2,500 clients is 50 MB."""

SEED = 1
SCALE = 1000.0
"""Distances go to the solver in µm (it takes integers)."""


def solved(paths: list[TourPath], start: Point, succ: list[list[int]], pred: list[list[int]]) -> list:
    """Tours for ``paths`` from ``start`` that keep the precedence (``succ``: the paths each must
    run before), each as ``(sequence, choices)``: the solver's tour repaired and, where there
    is precedence, the paths run level by level (those with no inner contours first, then
    those whose inner contours are all done, ...), each level solved from where the last
    ended. None of them when the pen is too small or too large for the solver."""
    n = len(paths)
    if n < MIN_PATHS or len(_ways(paths, start, range(n))) > MAX_WAYS:
        return []
    found = _solve(paths, start, list(range(n)))
    if found is None:
        return []
    rank, choice = found
    out = [(_repaired(rank, succ, pred), choice)]
    if any(succ):
        level = [0] * n
        for i in earliest_first(succ, pred) or []:
            for s in succ[i]:
                level[s] = max(level[s], level[i] + 1)
        seq, choice, here = [], [0] * n, start
        for depth in range(max(level) + 1):
            members = [i for i in range(n) if level[i] == depth]
            found = _solve(paths, here, members) if len(members) > 1 else ({members[0]: 0}, [0] * n)
            if found is None:
                return out
            rank, chosen = found
            part = sorted(rank, key=rank.__getitem__)
            for i in part:
                choice[i] = chosen[i]
            seq += part
            here = paths[seq[-1]].leave(choice[seq[-1]])
        out.append((seq, choice))
    return out


def _solve(paths: list[TourPath], start: Point, members: list[int]):
    """``({path: rank}, choices)``: PyVRP's tour through ``members`` from ``start``, with no
    precedence; None if PyVRP is missing or gives no complete tour."""
    try:
        import pyvrp
        from pyvrp.stop import MaxIterations
    except ImportError:  # a declared dependency; without it, the hand-written search alone
        return None
    n = len(paths)
    ways = _ways(paths, start, members)
    owner = np.array([i for i, _ in ways])
    enter = np.array([paths[i].enter(c) for i, c in ways])
    leave = np.array([paths[i].leave(c) for i, c in ways])
    m = len(ways)
    big = np.iinfo(np.int32).max  # never taken: back to the start, or out of the end
    # locations: 0 the start, 1 the end, 2.. the ways
    dist = np.full((m + 2, m + 2), big, dtype=np.int64)
    dist[2:, 2:] = np.rint(SCALE * np.hypot(leave[:, None, 0] - enter[None, :, 0], leave[:, None, 1] - enter[None, :, 1]))
    dist[0, 2:] = np.rint(SCALE * np.hypot(*(enter - np.asarray(start)).T))
    dist[2:, 1] = 0
    dist[0, 1] = 0
    np.fill_diagonal(dist, 0)
    counts = np.bincount(owner, minlength=n)
    groups: dict[int, int] = {}
    clients = []
    for k, i in enumerate(owner.tolist()):
        group = groups.setdefault(i, len(groups)) if counts[i] > 1 else None
        clients.append(pyvrp.Client(location=k + 2, required=group is None, group=group))
    group_list = [pyvrp.ClientGroup() for _ in groups]
    for k, i in enumerate(owner.tolist()):
        if counts[i] > 1:
            group_list[groups[i]].add_client(k)
    locations = [pyvrp.Location(*map(float, start))] * 2 + [pyvrp.Location(float(x), float(y)) for x, y in enter]
    data = pyvrp.ProblemData(
        locations, clients, [pyvrp.Depot(0), pyvrp.Depot(1)], [pyvrp.VehicleType(1, start_depot=0, end_depot=1)],
        [dist], [np.zeros_like(dist)], group_list,
    )
    iterations = min(MAX_ITERATIONS, ITERATIONS_PER_PATH * len(members))
    result = pyvrp.solve(data, stop=MaxIterations(iterations), seed=SEED, collect_stats=False, display=False)
    routes = result.best.routes()
    visits = [a.idx for a in routes[0] if a.is_client()] if routes else []
    choice = [0] * n
    rank: dict[int, int] = {}
    for k in visits:
        i, c = ways[k]
        rank.setdefault(i, len(rank))
        choice[i] = c
    if len(rank) != len(members):  # an incomplete answer (never seen): leave it to the other tours
        return None
    return rank, choice


def _ways(paths: list[TourPath], start: Point, members) -> list[tuple[int, int]]:
    """``(path, choice)`` of each way into each of the ``members``: both directions of an open
    path; of a closed one with many vertices, those closest to its nearest neighbours among
    the members (one each), others evenly spaced, and the one nearest the start."""
    from scipy.spatial import cKDTree

    members = list(members)
    entries = [paths[i].entries() for i in members]
    owner = np.repeat(np.array(members), [len(e) for e in entries])
    points = np.concatenate(entries)
    tree = cKDTree(points)
    out: list[tuple[int, int]] = []
    for i in members:
        p = paths[i]
        if not p.closed:
            out += [(i, 0), (i, 1)]
            continue
        if p.choices <= CANDIDATES:
            out += [(i, c) for c in range(p.choices)]
            continue
        k = min(len(points), p.choices + CANDIDATES)  # enough to reach past its own vertices
        d, idx = tree.query(p.points, k=k)
        d = np.where(owner[idx] != i, d, np.inf)
        col = d.argmin(axis=1)
        gap, near = d[np.arange(len(d)), col], owner[idx[np.arange(len(d)), col]]
        best: dict[int, int] = {}  # neighbour path -> this path's vertex closest to it
        for v in np.argsort(gap, kind="stable").tolist():
            if np.isfinite(gap[v]):
                best.setdefault(int(near[v]), v)
        chosen = list(best.values())[: CANDIDATES // 2]
        chosen += np.linspace(0, p.choices, CANDIDATES - len(chosen) - 1, endpoint=False).astype(int).tolist()
        chosen.append(int(np.argmin(np.hypot(*(p.points - np.asarray(start)).T))))
        best_set = sorted(set(chosen))
        out += [(i, c) for c in best_set]
    return out


def _repaired(rank: dict[int, int], succ: list[list[int]], pred: list[list[int]]) -> list[int]:
    """The paths in ``rank`` order wherever the precedence allows it: of the paths whose
    predecessors have run, always the one ranked first."""
    waiting = [len(p) for p in pred]
    ready = [(rank[i], i) for i, w in enumerate(waiting) if not w]
    heapq.heapify(ready)
    out = []
    while ready:
        _, i = heapq.heappop(ready)
        out.append(i)
        for s in succ[i]:
            waiting[s] -= 1
            if not waiting[s]:
                heapq.heappush(ready, (rank[s], s))
    return out
