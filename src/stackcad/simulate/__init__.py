"""The simulator: the process model, executed. Which pieces come out of the machine.

``simulate`` (``run.py``) runs a job's operations over the sheets' region maps under the rules of
docs/process.md and compares what comes out with the design. It shares no reasoning with the
planner, only the rules:

- A cut or weld leaves a *sever line* in every sheet it goes through. Lines have no width:
  the kerf is already accounted for by the cut path's offset into the surplus. A sheet's
  material falls into *cells*, the faces of its sever lines; a dangling open sever cuts
  nothing out.
- A fusion is a thin *strip* next to its path on one side at one interface. It joins the
  cells of the two sheets whose parts inside the strip overlap. A release takes its
  parent's strips away on its side, from interface ``m-1`` up.
- A heal erases the sever lines of its sheet (the top one) inside its zone, if it has its
  sliver: where a release evaporated the material on its side, it closes nothing and is
  refused as an invalid op.
- Pieces are the connected components of cells joined by strips. Between stages the user
  lifts out every surplus piece that nothing lies on; its material is void from then on.

Where docs/process.md leaves room, these are the readings:

- A release's ``side`` is the side of its *parent's* path (docs/process.md: "offset to side of
  the parent's path"); a release path that lies on the other side is an invalid op. A
  release without a path releases the whole parent on that side; one with a path only
  along that path, so partial releases work. In sheets the parent never went through
  (laid on in a later stage) a release is a real cut and severs.
- A heal erases a sever only where the sever, noded with all others, lies wholly inside
  the heal zone: parallel severs within the heal offset go, a crossing sever keeps all
  but its bit between the healed line and a parallel one.
- A cell evaporates when what lies more than half the release offset from its edges is
  mere specks (a 0.2 mm sliver ring keeps ~1e-3 mm² at its outer corners).
- An unwanted sever is an error, not a warning, where it cuts the body apart.
- A release whose evaporated sliver is a body's material trims that body (``size.py``): a
  warning with the depth and length, since the object still works.
"""

from __future__ import annotations

from .outcome import (
    DECLARED_SEVER,
    ENERGY,
    INVALID_OP,
    PROBLEM_KINDS,
    SPLIT_BODY,
    STUCK,
    TRAPPED,
    UNDERSIZE,
    UNWANTED_SEVER,
    WEAK,
    Outcome,
    Piece,
    Problem,
)
from .run import simulate

__all__ = [
    "simulate", "Outcome", "Piece", "Problem",
    "PROBLEM_KINDS", "SPLIT_BODY", "STUCK", "TRAPPED", "UNWANTED_SEVER", "INVALID_OP", "DECLARED_SEVER", "ENERGY", "WEAK",
    "UNDERSIZE",
]
