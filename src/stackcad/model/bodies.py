"""Bodies: which parts weld into one rigid piece. Parts that touch (area across adjacent
sheets, or a shared edge in one sheet) weld unless loosened; forced welds join the rest."""

from __future__ import annotations

import numpy as np
from shapely import STRtree

from ..errors import BodyError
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


def named(bodies: list[Body], names: dict[str, str]) -> list[Body]:
    """``bodies`` with the names ``stack.name_body`` gave (part -> name, the latest last):
    a body takes the latest name given to one of its parts, else its first part's name.
    BodyError if two bodies end up with one name."""
    out = []
    for body in bodies:
        given = [names[p] for p in names if p in body.parts]
        out.append(Body(given[-1], body.parts) if given else body)
    seen: dict[str, Body] = {}
    for body in out:
        if body.name in seen:
            a, b = seen[body.name], body
            raise BodyError(
                f"two bodies are named '{body.name}': one holds {', '.join(a.parts)}, the other "
                f"{', '.join(b.parts)}: give one of them another name with stack.name_body(part, name)"
            )
        seen[body.name] = body
    return out
