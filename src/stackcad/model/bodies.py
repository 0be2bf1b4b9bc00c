"""Bodies: which parts weld into one rigid piece. Parts that touch (area across adjacent
sheets, or a shared edge in one sheet) weld unless loosened; forced welds join the rest."""

from __future__ import annotations

import numpy as np
from shapely import STRtree

from .geometry import TOUCH
from .parts import Body, Part


def touching(parts: list[Part]) -> list[tuple[str, str]]:
    """Pairs of parts that touch: area across adjacent sheets, or a shared edge in one sheet."""
    pairs: set[tuple[str, str]] = set()
    entries = [(p.name, s, fp) for p in parts for s, fp in p.footprints.items()]
    if not entries:
        return []
    tree = STRtree([fp for _, _, fp in entries])
    for i, (a, sa, fa) in enumerate(entries):
        for j in tree.query(fa, predicate="intersects"):
            b, sb, fb = entries[int(j)]
            if b == a or (min(a, b), max(a, b)) in pairs:
                continue
            if abs(sa - sb) == 1 and fa.intersection(fb).area > TOUCH:
                pairs.add((min(a, b), max(a, b)))
            elif sa == sb and fa.boundary.intersection(fb.boundary).length > TOUCH:
                pairs.add((min(a, b), max(a, b)))
    return sorted(pairs)


def weld_groups(names: list[str], links: list[tuple[str, str]]) -> list[Body]:
    """The connected groups of ``names`` under ``links``, in the order of their first part,
    each named after it (the earliest-added part names the body)."""
    # scipy.sparse takes a tenth of a second to import: only when bodies are first asked for
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    index = {n: i for i, n in enumerate(names)}
    a = np.array([index[x] for x, _ in links], dtype=int)
    b = np.array([index[y] for _, y in links], dtype=int)
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(len(names), len(names)))
    _, group = connected_components(graph, directed=False)
    members: dict[int, list[str]] = {}
    for name, g in zip(names, group):
        members.setdefault(int(g), []).append(name)
    return [Body(m[0], tuple(m)) for m in members.values()]
