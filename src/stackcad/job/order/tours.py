"""Tours: the order of a pen's paths, greedy nearest neighbour then 2-opt and Or-opt under
the precedence (steps 3 and 4 of the order package docstring)."""

from __future__ import annotations

import heapq
import math
from typing import TYPE_CHECKING

import numpy as np

from ...process.ops import Op
from .precedence import TOL, Point

if TYPE_CHECKING:
    pass


class TourPath:
    """One op to place in a pen: its points, and its entry and exit for a choice.

    A closed path's choice is the vertex it starts (and ends) at; an open path's is 0
    (as given) or 1 (reversed).
    """

    def __init__(self, op: Op):
        self.op = op
        self.points = np.asarray(op.points, dtype=float).reshape(-1, 2)
        self.closed = op.closed and len(op.points) >= 3
        self.choices = len(self.points) if self.closed else 2
        self.centre = tuple(self.points.mean(axis=0))
        self.radius = float(np.hypot(*(self.points - self.centre).T).max())

    def enter(self, c: int) -> Point:
        p = self.points[c if self.closed else -c]
        return (float(p[0]), float(p[1]))

    def leave(self, c: int) -> Point:
        p = self.points[c if self.closed else c - 1]
        return (float(p[0]), float(p[1]))

    def entries(self) -> np.ndarray:
        return self.points if self.closed else self.points[[0, -1]]


def earliest_first(succ: list[list[int]], pred: list[list[int]]) -> list[int] | None:
    """A topological order that always takes the earliest ready index; None on a cycle."""
    waiting = [len(p) for p in pred]
    ready = [i for i, w in enumerate(waiting) if not w]
    heapq.heapify(ready)
    out = []
    while ready:
        i = heapq.heappop(ready)
        out.append(i)
        for s in succ[i]:
            waiting[s] -= 1
            if not waiting[s]:
                heapq.heappush(ready, s)
    return out if len(out) == len(succ) else None


def greedy(paths: list[TourPath], start: Point, succ, pred) -> tuple[list[int], list[int]]:
    """Nearest neighbour: from ``start``, always the nearest entry of a path whose
    predecessors have run. Returns the sequence and each path's choice."""
    entries = [p.entries() for p in paths]
    sizes = np.array([len(e) for e in entries])
    first = np.concatenate([[0], np.cumsum(sizes)])
    owner = np.repeat(np.arange(len(paths)), sizes)
    choice = np.concatenate([np.arange(len(e)) for e in entries])
    index = Nearest(np.concatenate(entries))
    waiting = [len(p) for p in pred]
    for i, w in enumerate(waiting):
        if not w:
            index.add(range(first[i], first[i + 1]))
    here, seq, chosen = start, [], [0] * len(paths)
    for _ in paths:
        j = index.nearest(here)
        i = int(owner[j])
        index.remove(range(first[i], first[i + 1]))
        seq.append(i)
        chosen[i] = int(choice[j])
        here = paths[i].leave(chosen[i])
        for s in succ[i]:
            waiting[s] -= 1
            if not waiting[s]:
                index.add(range(first[s], first[s + 1]))
    return seq, chosen


class Nearest:
    """The nearest of a changing set of points: a k-d tree over a snapshot, rebuilt when
    half of its points are gone, plus the points added since, searched directly."""

    def __init__(self, points: np.ndarray):
        self.points = points
        self.alive = np.zeros(len(points), bool)
        self.in_tree = np.zeros(len(points), bool)
        self.tree = None
        self.ids = np.zeros(0, int)
        self.live = 0  # alive points in the tree
        self.added: list[int] = []

    def add(self, ids) -> None:
        ids = list(ids)
        self.alive[ids] = True
        self.added += ids

    def remove(self, ids) -> None:
        ids = list(ids)
        self.live -= int(self.in_tree[ids].sum())
        self.alive[ids] = False
        self.in_tree[ids] = False

    def nearest(self, q: Point) -> int:
        """The alive point nearest ``q`` (there must be one)."""
        from scipy.spatial import cKDTree

        self.added = [i for i in self.added if self.alive[i] and not self.in_tree[i]]
        if self.tree is None or 2 * self.live < len(self.ids) or len(self.added) > max(32, self.live):
            self.ids = np.flatnonzero(self.alive)
            self.tree = cKDTree(self.points[self.ids])
            self.in_tree[:] = False
            self.in_tree[self.ids] = True
            self.live, self.added = len(self.ids), []
        best, found = math.inf, -1
        k = 8
        while self.live:
            d, idx = self.tree.query(q, k=min(k, len(self.ids)))
            hits = [(dd, self.ids[ii]) for dd, ii in zip(np.atleast_1d(d), np.atleast_1d(idx)) if self.in_tree[self.ids[ii]]]
            if hits:
                best, found = hits[0]
                break
            k *= 4
        if self.added:
            extra = np.array(self.added)
            d = np.hypot(*(self.points[extra] - q).T)
            if d.min() < best:
                found = int(extra[int(np.argmin(d))])
        return int(found)


class Tour:
    """A pen's paths in sequence, with a choice per path, and the moves that shorten it."""

    def __init__(self, paths: list[TourPath], start: Point, seq: list[int], choice: list[int], succ, pred):
        self.paths, self.start = paths, start
        self.seq, self.choice = list(seq), list(choice)
        self.succ, self.pred = succ, pred
        self.constrained = any(succ)
        self.pos = [0] * len(seq)
        self._reindex(0, len(seq))
        self.ent = [p.enter(c) for p, c in zip(paths, self.choice)]
        self.ext = [p.leave(c) for p, c in zip(paths, self.choice)]

    # -- the tour ---------------------------------------------------------------------
    def cost(self) -> float:
        here, total = self.start, 0.0
        for i in self.seq:
            total += math.dist(here, self.ent[i])
            here = self.ext[i]
        return total

    def improved(self) -> tuple[float, list[int], list[int]]:
        """Local search and entry choice, alternated while they gain: (travel, seq, choice)."""
        cost = self.cost()
        for _ in range(ROUNDS):
            self.local_search()
            self.choose()
            new = self.cost()
            if new > cost - TOL:
                break
            cost = new
        return self.cost(), self.seq, self.choice

    def _set(self, i: int, c: int) -> None:
        self.choice[i] = c
        self.ent[i], self.ext[i] = self.paths[i].enter(c), self.paths[i].leave(c)

    def _flip(self, i: int) -> None:
        if not self.paths[i].closed:
            self._set(i, 1 - self.choice[i])

    def _reindex(self, lo: int, hi: int) -> None:
        for n in range(lo, hi):
            self.pos[self.seq[n]] = n

    def _before(self, n: int) -> Point:
        return self.ext[self.seq[n - 1]] if n > 0 else self.start

    def _after(self, n: int) -> Point | None:
        return self.ent[self.seq[n]] if n < len(self.seq) else None

    # -- moves ------------------------------------------------------------------------
    def local_search(self, passes: int = 20) -> None:
        """2-opt and Or-opt over nearest neighbours until no move gains (or ``passes`` sweeps)."""
        from scipy.spatial import cKDTree

        n = len(self.seq)
        if n < 2:
            return
        ends = [(i, p) for i in range(n) for p in dict.fromkeys((self.ent[i], self.ext[i]))]
        owner = np.array([i for i, _ in ends])
        tree = cKDTree(np.array([p for _, p in ends]))
        k = min(len(ends), 2 * NEIGHBOURS + 2)

        def near(points) -> list[int]:
            _, idx = tree.query(points, k=k)
            found = dict.fromkeys(int(owner[j]) for j in np.atleast_2d(idx).ravel())
            return list(found)

        if n <= SMALL:  # every path is a neighbour
            self.near = [[j for j in range(n) if j != i] for i in range(n)]
            self.near_start = list(range(n))
        else:  # one query for every path's entry and exit: per path, its nearest owners in order
            _, idx = tree.query(np.array([p for i in range(n) for p in (self.ent[i], self.ext[i])]), k=k)
            rows = owner[np.asarray(idx).reshape(n, -1)].tolist()
            self.near = [[j for j in dict.fromkeys(row) if j != i][:NEIGHBOURS] for i, row in enumerate(rows)]
            self.near_start = near([self.start])[:NEIGHBOURS]
        # don't-look bits: a path is tried again only once a move has changed its neighbours
        self.active = [True] * n
        for _ in range(passes):
            gained = False
            for position in range(n):
                path = self.seq[position]
                if not self.active[path]:
                    continue
                if self._two_opt(position) or self._or_opt(position):
                    gained = True
                else:
                    self.active[path] = False
            if not gained:
                break

    def _wake(self, *positions: int) -> None:
        """Mark the paths at ``positions`` (and their neighbours in the sequence) to be tried again."""
        for p in positions:
            for q in (p - 1, p, p + 1):
                if 0 <= q < len(self.seq):
                    self.active[self.seq[q]] = True

    def _two_opt(self, i: int) -> bool:
        """Run positions ``i..j`` backwards, for ``j`` whose path ends near where ``i`` starts from."""
        P = self._before(i)
        first = self.seq[i]
        candidates = self.near[self.seq[i - 1]] if i > 0 else self.near_start
        for c in [first, *candidates]:
            j = self.pos[c]
            if j < i:
                continue
            N = self._after(j + 1)
            old = math.dist(P, self.ent[first]) + (math.dist(self.ext[c], N) if N else 0.0)
            new = math.dist(P, self.ext[c]) + (math.dist(self.ent[first], N) if N else 0.0)
            if new < old - TOL and self._can_reverse(i, j):
                self.seq[i : j + 1] = self.seq[i : j + 1][::-1]
                for m in self.seq[i : j + 1]:
                    self._flip(m)
                self._reindex(i, j + 1)
                self._wake(i, j)
                return True
        return False

    def _can_reverse(self, i: int, j: int) -> bool:
        """No precedence between two paths of positions ``i..j``."""
        if not self.constrained:
            return True
        return not any(i <= self.pos[s] <= j for m in self.seq[i : j + 1] for s in self.succ[m])

    def _or_opt(self, i: int) -> bool:
        """Move the one to three paths at position ``i`` next to a neighbour, either way
        round; a single closed path moves with the vertex best between its new neighbours."""
        seq, ent, ext, pos, near, dist = self.seq, self.ent, self.ext, self.pos, self.near, math.dist
        n = len(seq)
        for length in (1, 2, 3):  # the sweep's inner loop: positions read in place, not by method
            if i + length > n:
                break
            f, l = seq[i], seq[i + length - 1]
            P = ext[seq[i - 1]] if i > 0 else self.start
            N = ent[seq[i + length]] if i + length < n else None
            gain = dist(P, ent[f]) + (dist(ext[l], N) - dist(P, N) if N else 0.0)
            ring = self.paths[f].points if length == 1 and self.paths[f].closed else None
            spots = set()
            for m in (*near[f], *near[l]):
                spots.update((pos[m], pos[m] - 1))  # after m, before m
            for q in sorted(spots):
                if i - 1 <= q <= i + length - 1:
                    continue
                A = ext[seq[q]] if q >= 0 else self.start
                B = ent[seq[q + 1]] if q + 1 < n else None
                base = dist(A, B) if B else 0.0
                if ring is not None:
                    path = self.paths[f]
                    near_a = dist(A, path.centre) - path.radius
                    near_b = dist(B, path.centre) - path.radius if B else 0.0
                    if near_a + near_b - base - gain > -TOL:
                        continue  # no vertex can gain here
                    via = np.hypot(*(ring - A).T) + (np.hypot(*(ring - B).T) if B else 0.0)
                    v = int(np.argmin(via))
                    if via[v] - base - gain < -TOL and self._can_move(i, 1, q, False):
                        self._set(f, v)
                        self._move(i, 1, q, False)
                        return True
                    continue
                for rev in (False, True):
                    head, tail = (ext[l], ent[f]) if rev else (ent[f], ext[l])
                    add = dist(A, head) + (dist(tail, B) if B else 0.0) - base
                    if add - gain < -TOL and self._can_move(i, length, q, rev):
                        self._move(i, length, q, rev)
                        return True
        return False

    def _can_move(self, i: int, length: int, q: int, rev: bool) -> bool:
        """Moving positions ``i..i+length-1`` after position ``q`` keeps the precedence."""
        if not self.constrained:
            return True
        chain = self.seq[i : i + length]
        if rev and any(s in chain for m in chain for s in self.succ[m]):
            return False
        if q > i:  # forward: nothing passed over may have to come after the chain
            return not any(i + length <= self.pos[s] <= q for m in chain for s in self.succ[m])
        return not any(q < self.pos[p] < i for m in chain for p in self.pred[m])

    def _move(self, i: int, length: int, q: int, rev: bool) -> None:
        chain = self.seq[i : i + length]
        if rev:
            chain = chain[::-1]
            for m in chain:
                self._flip(m)
        rest = self.seq[:i] + self.seq[i + length :]
        at = q + 1 if q < i else q + 1 - length
        self.seq = rest[:at] + chain + rest[at:]
        self._reindex(min(i, at), max(i + length, q + 1))
        gap = i if at > i else i + length  # where the chain was, in the new sequence
        self._wake(gap - 1, gap, *range(at, at + length))

    # -- entries --------------------------------------------------------------------------
    def choose(self, candidates: int = 64) -> None:
        """The best start vertex of each closed path and direction of each open one for the
        sequence as it stands: dynamic programming over the choices, exact among the
        ``candidates`` vertices per path nearest its neighbours (and its current one)."""
        here, cost = np.array([self.start]), np.zeros(1)
        steps = []
        for n, i in enumerate(self.seq):
            path = self.paths[i]
            if path.closed and path.choices > candidates:
                prev = np.array(self._before(n))
                nxt = self._after(n + 1)
                d = np.hypot(*(path.points - prev).T) + (np.hypot(*(path.points - np.array(nxt)).T) if nxt else 0.0)
                options = np.union1d(np.argpartition(d, candidates)[:candidates], [self.choice[i]])
            else:
                options = np.arange(path.choices)
            if path.closed:
                enter = leave = path.points[options]
            else:
                enter, leave = path.points[[0, -1]], path.points[[-1, 0]]
            total = cost[:, None] + np.hypot(here[:, None, 0] - enter[None, :, 0], here[:, None, 1] - enter[None, :, 1])
            back = np.argmin(total, axis=0)
            cost = total[back, np.arange(len(options))]
            here = leave
            steps.append((options, back))
        best = int(np.argmin(cost))
        for n in range(len(self.seq) - 1, -1, -1):
            options, back = steps[n]
            self._set(self.seq[n], int(options[best]))
            best = int(back[best])


NEIGHBOURS = 8
"""Paths each path considers as new neighbours in the local search."""


SMALL = 12
"""Pens of up to this many paths consider every path a neighbour."""


ROUNDS = 4
"""Local search and entry choice alternate at most this many times per pen."""
