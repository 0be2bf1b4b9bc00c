"""Stair-stepping (``stack.add(..., fit=)``, stackcad.model.stairs): sections against
analytic ones, the order of the fits, prisms untouched, refusals that name ``fit=``, and
what the report says was lost."""

from __future__ import annotations

import math

import build123d as bd
import numpy as np
import pytest
import trimesh

from stackcad import Stack
from stackcad.errors import PartError, PlanError
from stackcad.model.stairs import TriMesh, footprints, sections


def _sphere(r: float = 10.0, at=(15.0, 15.0, 10.0)) -> trimesh.Trimesh:
    s = trimesh.creation.icosphere(subdivisions=4, radius=r)
    s.apply_translation(at)
    return s


def _rounded():
    """A 40 x 20 x 12 mm box on sheets 0-3 of 3 mm, its top edges filleted r = 4."""
    b = bd.Pos(30, 20, 6) * bd.Box(40, 20, 12)
    return bd.fillet(b.edges().group_by(bd.Axis.Z)[-1], 4)


def test_sphere_sheet_areas_match_its_sections():
    stack = Stack(sheets=10, thickness=2, size=(30, 30))
    stack.add(_sphere(), "ball", fit="mid")
    part = stack.part("ball")
    assert (part.lo, part.hi) == (0, 9)
    for k, fp in part.footprints.items():
        z = 2 * k + 1 - 10  # mid-height against the centre
        exact = math.pi * (100 - z * z)
        # the icosphere is inscribed: its sections are a little smaller, never larger
        assert 0.97 * exact < fp.area <= exact, (k, fp.area, exact)


def test_sections_nest_holes_and_islands():
    """A section of a thick-walled cup around a pin: outline, hole, island in the hole."""
    cup = trimesh.creation.annulus(r_min=6, r_max=10, height=4)
    pin = trimesh.creation.cylinder(radius=3, height=4)
    mesh = TriMesh.of(np.vstack([cup.vertices, pin.vertices]),
                      np.vstack([cup.faces, pin.faces + len(cup.vertices)]))
    (cut,) = sections(mesh, [0.5])
    geom = cut[0]
    ring, island = math.pi * (100 - 36), math.pi * 9
    assert geom.area == pytest.approx(ring + island, rel=0.02)
    assert len(geom.geoms) == 2 and len(geom.geoms[0].interiors) == 1


def test_inside_mid_outside_nest_in_every_sheet():
    m = _sphere()
    mesh = TriMesh.of(m.vertices, m.faces)
    boundaries = [2.0 * i for i in range(11)]
    got = {fit: footprints(mesh, boundaries, fit, 0.01)[0] for fit in ("inside", "mid", "outside")}
    assert set(got["inside"]) <= set(got["mid"]) <= set(got["outside"])
    for k in got["mid"]:
        if k in got["inside"]:
            assert got["inside"][k].difference(got["mid"][k]).area < 1e-6
        assert got["mid"][k].difference(got["outside"][k]).area < 1e-6
        assert got["outside"][k].area > got["mid"][k].area


def test_a_curved_solid_without_fit_is_refused_naming_fit():
    stack = Stack(sheets=4, thickness=3, size=(60, 40))
    with pytest.raises(PartError, match=r"filleted or curved side face in sheet 3 at .*fit='mid'"):
        stack.add(_rounded(), "rounded")


def test_a_filleted_box_is_stair_stepped_by_each_fit():
    areas = {}
    for fit in ("inside", "mid", "outside"):
        stack = Stack(sheets=4, thickness=3, size=(60, 40))
        stack.add(_rounded(), "rounded", fit=fit)
        part = stack.part("rounded")
        assert part.footprints[0].area == pytest.approx(800, abs=0.01)  # below the fillet: the box
        areas[fit] = part.footprints[3].area
    # sheet 3 (z 9-12) holds the fillet: at mid-height 10.5 the side is 4 - sqrt(16 - 2.5^2) in
    assert areas["mid"] == pytest.approx(_inset_area(4 - math.sqrt(16 - 2.5**2)), rel=0.01)
    assert areas["inside"] < areas["mid"] < areas["outside"]


def _inset_area(d: float) -> float:
    """The 40 x 20 rectangle inset by d: the section through four filleted top edges (the
    vertical edges are sharp, so the section's corners are too)."""
    return (40 - 2 * d) * (20 - 2 * d)


def test_a_prism_is_taken_exactly_whatever_fit_says():
    stack = Stack(sheets=4, thickness=3, size=(60, 40))
    stack.add(bd.Pos(30, 20, 6) * bd.Box(40, 20, 12), "box", fit="outside")
    part = stack.part("box")
    assert part.stairs is None and part.edges  # sliced from its faces, exact edges kept
    assert stack.fit_losses() == []


def test_bad_fit_is_refused():
    stack = Stack(sheets=4, thickness=3, size=(60, 40))
    with pytest.raises(PartError, match="fit must be one of 'mid', 'inside', 'outside'"):
        stack.add(_rounded(), "rounded", fit="middle")
    with pytest.raises(PartError, match="triangle mesh: give fit="):
        stack.add(_sphere(), "ball")


def test_what_was_lost_is_measured_against_the_solid():
    stack = Stack(sheets=10, thickness=2, size=(30, 30))
    stack.add(_sphere(), "ball", fit="mid")
    (lost,) = stack.fit_losses()
    sphere = 4 / 3 * math.pi * 1000
    assert lost["body"] == "ball" and lost["fit"] == "mid"
    assert lost["original_mm3"] == pytest.approx(sphere, rel=0.02)
    # the stair's volume: each sheet's mid section times its 2 mm
    exact = sum(math.pi * (100 - (2 * k + 1 - 10) ** 2) * 2 for k in range(10))
    assert lost["volume_mm3"] == pytest.approx(exact, rel=0.02)
    # the widest miss: the top sheet's mid section (z = 9: r 4.36) against the highest of the
    # 9 sampled sections that has area (z = 9.75: r 2.22)
    assert lost["deviation_mm"] == pytest.approx(math.sqrt(19) - math.sqrt(100 - 9.75**2), abs=0.1)
    assert lost["text"].startswith("ball: ") and "mm³" in lost["text"]


def test_a_stair_that_falls_apart_gets_the_located_error():
    """A rod tilted 60 degrees from upright: its sections in two 3 mm sheets lie 5.2 mm apart
    and are 4 mm long, so the stair falls into pieces, as a hand-drawn part would."""
    rod = bd.Pos(30, 20, 6) * bd.Rot(0, 60, 0) * bd.Cylinder(1, 12)
    stack = Stack(sheets=4, thickness=3, size=(60, 40))
    stack.add(rod, "rod", fit="mid")
    assert sorted(stack.part("rod").footprints) == [1, 2]
    with pytest.raises(PlanError, match=r"body 'rod' .*cannot come out as one piece: its material in sheet \d at \("):
        stack.compile()


def _pawn() -> bd.Part:
    """A chess pawn revolved from its profile, 29.5 mm tall (as scripts/make_fit_images.py draws it)."""
    with bd.BuildPart() as p:
        with bd.BuildSketch(bd.Plane.XZ):
            with bd.BuildLine():
                bd.Polyline((0, 0), (11, 0), (11, 2), (9, 4), (4.5, 16), (6.5, 17), (6.5, 18.5), (3.5, 19.5), (3.5, 20))
                bd.ThreePointArc((3.5, 20), (5.5, 24.65), (0, 29.5))
                bd.Line((0, 29.5), (0, 0))
            bd.make_face()
        bd.revolve(axis=bd.Axis.Z)
    return p.part


def test_adaptive_sheets_stray_less_than_uniform_ones_with_no_more_sheets(tmp_path):
    from stackcad import import_mesh

    bd.export_stl(_pawn(), str(tmp_path / "pawn.stl"), tolerance=0.05, angular_tolerance=0.3)
    uniform = import_mesh(tmp_path / "pawn.stl", thickness=3)
    adaptive = import_mesh(tmp_path / "pawn.stl", thickness="adaptive", stock=(2, 3, 5))
    assert set(adaptive.thicknesses) <= {2, 3, 5} and len(set(adaptive.thicknesses)) > 1
    assert len(adaptive.sheets) <= len(uniform.sheets) == 10
    assert sum(adaptive.thicknesses) >= 29.5 - 1.5  # the top sheet may stop short of the head's tip
    (u,), (a,) = uniform.fit_losses(), adaptive.fit_losses()
    assert a["deviation_mm"] < u["deviation_mm"] - 0.5
    assert abs(a["change_percent"]) < abs(u["change_percent"])


def test_adaptive_stock_without_a_profile_is_refused_by_name(tmp_path):
    from stackcad import import_mesh
    from stackcad.errors import DrawingError

    trimesh.creation.box((10, 10, 10)).export(tmp_path / "box.stl")
    with pytest.raises(DrawingError, match=r"no material profile for stock 1.5 mm, 4 mm: adaptive sheets need one"):
        import_mesh(tmp_path / "box.stl", thickness="adaptive", stock=(1.5, 3, 4))
