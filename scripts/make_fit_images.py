"""Draw docs/fit.md's pictures and the mesh example's picture.

    python scripts/make_fit_images.py

- docs/images/fit-mid.png, fit-inside.png, fit-outside.png: a revolved chess pawn (29.5 mm
  tall) cut through its axis, its outline against the stair each fit makes on 3 mm sheets;
- docs/images/fit-adaptive.png: the same pawn on adaptive sheets (1.5, 3 and 5 mm stock);
- docs/images/captive_ring.png: examples/captive_ring.stl imported on 3 mm sheets, the
  stack's own preview (stackcad.preview).
"""

from __future__ import annotations

from pathlib import Path

import build123d as bd
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from shapely.geometry import LineString  # noqa: E402

import stackcad  # noqa: E402
from stackcad.preview.figure import save_preview  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
IMAGES = ROOT / "docs" / "images"
CENTRE = (15.0, 15.0)


def pawn() -> bd.Part:
    """A chess pawn revolved from its profile: base, tapered body, collar, round head."""
    with bd.BuildPart() as p:
        with bd.BuildSketch(bd.Plane.XZ):
            with bd.BuildLine():
                bd.Polyline((0, 0), (11, 0), (11, 2), (9, 4), (4.5, 16), (6.5, 17), (6.5, 18.5), (3.5, 19.5), (3.5, 20))
                bd.ThreePointArc((3.5, 20), (5.5, 29.5 - 4.75 - 0.1), (0, 29.5))
                bd.Line((0, 29.5), (0, 0))
            bd.make_face()
        bd.revolve(axis=bd.Axis.Z)
    return bd.Pos(*CENTRE, 0) * p.part


def _profile(ax, solid) -> None:
    """The solid's outline in the plane y = centre, as a line."""
    cut = solid.intersect(bd.Pos(CENTRE[0], CENTRE[1], 15) * bd.Box(40, 0.001, 40))
    for edge in cut.edges():
        pts = [edge.position_at(t) for t in [i / 24 for i in range(25)]]
        if all(abs(p.Y - CENTRE[1]) < 0.01 for p in pts):
            ax.plot([p.X for p in pts], [p.Z for p in pts], color="#222222", lw=0.8)


def _stair(ax, stack, name: str, colour: str) -> None:
    part = stack.part(name)
    for sheet, fp in part.footprints.items():
        s = stack.sheets[sheet]
        line = fp.intersection(LineString([(0, CENTRE[1]), (stack.width, CENTRE[1])]))
        for seg in getattr(line, "geoms", [line]):
            if seg.is_empty:
                continue
            xs = [c[0] for c in seg.coords]
            ax.add_patch(plt.Rectangle((min(xs), s.z), max(xs) - min(xs), s.thickness, color=colour, alpha=0.55, lw=0))


def fit_picture(fit: str, path: Path, thickness=3.0, stock=None) -> None:
    solid = pawn()
    if stock:
        from stackcad.model.slicing import tessellated
        from stackcad.model.stairs import adaptive_sheets

        stack = stackcad.Stack(thickness=adaptive_sheets(tessellated(solid, 0.01), stock, 10), size=(30, 30))
    else:
        stack = stackcad.Stack(sheets=10, thickness=thickness, size=(30, 30))
    stack.add(solid, "pawn", fit=fit)
    (lost,) = stack.fit_losses()
    fig, ax = plt.subplots(figsize=(3.2, 3.6), dpi=150)
    _stair(ax, stack, "pawn", {"mid": "#4878d0", "inside": "#6acc64", "outside": "#ee854a"}[fit])
    _profile(ax, solid)
    for z in stack.boundaries:
        ax.axhline(z, color="#bbbbbb", lw=0.4, zorder=0)
    ax.set_xlim(2, 28)
    ax.set_ylim(-0.5, 31)
    ax.set_aspect("equal")
    ax.set_xlabel("x, mm")
    ax.set_ylabel("z, mm")
    sheets = "adaptive sheets" if stock else f"{thickness:g} mm sheets"
    ax.set_title(f'fit="{fit}", {len(stack.sheets)} {sheets}\n{lost["change_percent"]:+.1f} % volume, '
                 f'sides within {lost["deviation_mm"]:.1f} mm', fontsize=8)
    fig.tight_layout()
    fig.savefig(path, metadata={"Software": None})
    plt.close(fig)
    print(f"wrote {path.relative_to(ROOT)}")


if __name__ == "__main__":
    IMAGES.mkdir(parents=True, exist_ok=True)
    for fit in ("mid", "inside", "outside"):
        fit_picture(fit, IMAGES / f"fit-{fit}.png")
    fit_picture("mid", IMAGES / "fit-adaptive.png", stock=(2.0, 3.0, 5.0))
    ring = stackcad.import_mesh(ROOT / "examples" / "captive_ring.stl", thickness=3)
    save_preview(ring, IMAGES / "captive_ring.png")
    print("wrote docs/images/captive_ring.png")
