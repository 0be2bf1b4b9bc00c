"""The order of paths within pens: less travel and no doubled cuts, under the same process.

The pen order is the process's (``stackcad.job.pens``: cuts and welds deepest first, releases
after their parents, heal cuts after everything else, defocused passes last) and stays as
it is. ``order_ops`` chooses, inside every pen, which path runs when, where each closed
path starts and which way each open path runs:

1. Doubled cuts (``merge_overlaps``): where two paths of one pen (one kind, one depth) run
   along the same straight piece, or one path runs back over itself, one of them gives it
   up. The one that gives it up has no releases or heals of its own and the one that
   keeps it has no releases, so every sever and fusion stays where it was (a release
   takes away its parent's fusion only, so the kept fusion must not be released less).
   Releases merge only with releases of the same parent and side, heals only with heals
   that close the same side of the gap.
2. Precedence (``enclosures``): docs/process.md cuts inner contours before the contour that
   encloses them, within one setting. A contour is any ring of the pen's linework (a
   closed path, or open paths that meet): polygonising the pen's paths gives faces, and
   every ring bounding a face (outside or hole) or a group of faces encloses the paths
   inside it, which run before every path along the ring. The rings are nested or apart,
   never crossing, so this is acyclic.
3. Starting tours. Greedy nearest neighbour from where the previous pen of the set ended
   (the origin for the first), over a k-d tree of every entry (any vertex of a closed path,
   either end of an open one), taking only paths whose inner contours are done (vpype's
   ``linesort``); and the planner's own order, changed only where the precedence needs it.
   The thorough search (``order="thorough"``) adds PyVRP's iterated local search over every
   way into each path (``routing``: a generalised travelling salesman path), repaired to the
   precedence, and where there is precedence also solved level by level (innermost contours
   first). ``order="auto"`` (the default) runs the fast search, and the thorough one only
   when the travel time above its lower bound is more than ``AUTO_SHARE`` of the job's
   laser time, keeping whichever job is faster: travel is a few per cent of a job, and the
   solver costs seconds where the fast search costs milliseconds.
4. Local search from each start (the fast search: the greedy tour, and the planner's order
   only where the greedy tour came out longer than it as it stands): 2-opt (run a stretch
   of paths backwards) and Or-opt (move one to three paths elsewhere, either way round)
   under the precedence, over each path's nearest neighbours; then the best entries for
   the sequence by dynamic programming; repeated while it gains. The shortest tour wins.
   Then each pen set's entries are chosen again by the same dynamic programming over the
   whole set, its pens one after another (where one pen ends, the next starts), and kept
   where the job gets faster.
5. The job's time as ``stackcad.job.timing`` estimates it (every pen set from the origin) is
   compared with the planner's order (merged too): if it got worse, the planner's order
   stays. What was saved and merged, and which search ran (``extras["order"]["search"]``),
   is logged and returned. Neither search reads a clock: the same job gives the same order.

Sides. Reversing an open path swaps its left and right. A heal's side is its own (the side
of its offset cut), so a reversed heal swaps its side. A release's side is its parent's
(docs/process.md: "offset to side of the parent's path"), so a reversed cut or weld swaps the
side of its releases, while a release path itself may run either way. A closed path keeps
its direction and only starts at another vertex. A heal's two passes (offset cut, then
defocused pass) come from one op, so they share one order: the heal-cut pen decides it.
"""

from __future__ import annotations

from .merges import Merge, doubled_cuts, merge_overlaps
from .ordering import Ordering, optimise, order_ops
from .precedence import enclosures, violations
from .routing import solved

__all__ = ["optimise", "order_ops", "Ordering", "Merge", "merge_overlaps", "doubled_cuts", "enclosures", "violations", "solved"]
