"""Make examples/captive_ring.stl: a dumbbell (an axle with a disc at each end) and a ring
round its axle, captive between the discs, as one STL of two closed shells.

    python scripts/make_captive_ring.py

The ring clears the axle by over a millimetre and the discs by a sheet, in every sheet of
3 mm, so it comes out loose and turns and slides on the axle (docs/fit.md, clearances).
"""

from pathlib import Path

import build123d as bd

OUT = Path(__file__).resolve().parent.parent / "examples" / "captive_ring.stl"


def model() -> bd.Compound:
    """The dumbbell (z 0-18) and the ring round it (z 6.75-11.25), in mm."""
    axle = bd.Pos(0, 0, 9) * bd.Cylinder(3, 18)
    discs = [bd.Pos(0, 0, z) * bd.Cylinder(8, 3) for z in (1.5, 16.5)]
    dumbbell = axle + discs[0] + discs[1]
    ring = bd.Pos(0, 0, 9) * bd.Torus(6, 2.25)
    return bd.Compound([dumbbell, ring])


if __name__ == "__main__":
    bd.export_stl(model(), str(OUT), tolerance=0.05, angular_tolerance=0.3)
    print(f"wrote {OUT.name}: {OUT.stat().st_size:,} bytes")
