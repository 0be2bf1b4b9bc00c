"""Meshes in (stackcad.import_mesh, ``stackcad build model.stl``): bodies per object or
connected piece, loose from each other; each file format; bad meshes refused by name; the
example STL built by the CLI with its ring loose; a torus through a bar."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import trimesh

from stackcad import import_mesh
from stackcad.errors import DrawingError
from stackcad.importers import mesh as mesh_module
from stackcad.model.parts import StackWarning

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "captive_ring.stl"


def _cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "stackcad.cli", *args], capture_output=True, text=True, cwd=cwd)


@pytest.fixture(scope="module")
def ring_build(tmp_path_factory):
    """The example STL built once by the CLI: (completed process, output folder)."""
    out = tmp_path_factory.mktemp("ring") / "out"
    return _cli("build", str(EXAMPLE), "--thickness", "3", "-o", str(out)), out


def _two_boxes(path: Path, gap: float = 2.0) -> Path:
    a = trimesh.creation.box((10, 10, 6))
    b = trimesh.creation.box((10, 10, 6))
    b.apply_translation((10 + gap, 0, 0))
    trimesh.util.concatenate([a, b]).export(path)
    return path


def test_each_connected_piece_of_an_stl_is_a_body(tmp_path):
    stack = import_mesh(_two_boxes(tmp_path / "pair.stl"), thickness=3)
    assert [p.name for p in stack.parts] == ["pair.0", "pair.1"]
    assert len(stack.bodies) == 2
    assert len(stack.sheets) == 2 and stack.width == pytest.approx(32)
    for part in stack.parts:
        assert all(fp.area == pytest.approx(100) for fp in part.footprints.values())


def test_objects_that_touch_stay_loose_unless_welded(tmp_path):
    a, b = trimesh.creation.box((10, 10, 6)), trimesh.creation.box((10, 10, 6))
    b.apply_translation((10, 0, 0))
    trimesh.Scene({"left": a, "right": b}).export(tmp_path / "pair.3mf")
    stack = import_mesh(tmp_path / "pair.3mf", thickness=3)
    assert stack.touching() and len(stack.bodies) == 2  # they touch, yet stay loose: the colour rule
    stack.weld("left", "right")
    assert len(stack.bodies) == 1


def test_a_shell_inside_another_is_its_cavity_not_a_body(tmp_path):
    outer = trimesh.creation.box((20, 20, 12))
    inner = trimesh.creation.box((10, 10, 6))
    inner.invert()  # facing inwards: a void
    trimesh.util.concatenate([outer, inner]).export(tmp_path / "hollow.stl")
    stack = import_mesh(tmp_path / "hollow.stl", thickness=3)
    (part,) = stack.parts
    assert part.footprints[0].area == pytest.approx(400)  # z 0-3: solid
    assert part.footprints[1].area == pytest.approx(300)  # z 3-6, mid 4.5: round the void
    assert len(part.footprints[1].interiors) == 1


@pytest.mark.parametrize("kind", ["3mf", "obj", "ply", "ascii.stl"])
def test_every_format_reads(tmp_path, kind):
    a = trimesh.creation.box((10, 10, 6))
    b = trimesh.creation.cylinder(radius=4, height=6)
    b.apply_translation((15, 0, 0))
    path = tmp_path / f"m.{kind}"
    if kind == "ascii.stl":
        path.write_text(trimesh.exchange.stl.export_stl_ascii(trimesh.util.concatenate([a, b])))
    elif kind == "ply":
        trimesh.util.concatenate([a, b]).export(path)
    else:
        trimesh.Scene({"block": a, "drum": b}).export(path)
    stack = import_mesh(path, thickness=2)
    names = sorted(p.name for p in stack.parts)
    assert len(names) == 2 and len(stack.bodies) == 2
    if kind in ("3mf", "obj"):
        assert names == ["block", "drum"]  # objects keep their names
    areas = sorted(round(p.footprints[1].area) for p in stack.parts)
    assert areas[1] == 100 and areas[0] == pytest.approx(math.pi * 16, rel=0.03)


def test_scale_and_a_stack_to_add_to(tmp_path):
    path = _two_boxes(tmp_path / "pair.stl")
    stack = import_mesh(path, thickness=3, scale=0.5)
    assert len(stack.sheets) == 1 and stack.parts[0].footprints[0].area == pytest.approx(25)
    from stackcad import Stack

    box = trimesh.creation.box((10, 10, 6))
    box.apply_translation((20, 20, 3))  # where the stack has room: a stack given keeps the file's place
    box.export(tmp_path / "box.stl")
    stack = Stack(sheets=2, thickness=3, size=(40, 40))
    assert import_mesh(tmp_path / "box.stl", stack, name="lid") is stack
    assert [p.name for p in stack.parts] == ["lid.box"]
    assert stack.parts[0].footprints[1].bounds == pytest.approx((15, 15, 25, 25))


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def _box_with(vertices_fix=None, faces=None) -> trimesh.Trimesh:
    b = trimesh.creation.box((10, 10, 10))
    v = b.vertices.copy()
    if vertices_fix:
        vertices_fix(v)
    return trimesh.Trimesh(v, b.faces if faces is None else faces, process=False)


def _nan(v):
    v[0, 0] = np.nan


def _inf(v):
    v[3, 2] = np.inf


BAD = {
    "empty.stl": (lambda p: _write(p, b""), "the file is empty"),
    "garbage.stl": (lambda p: _write(p, bytes(range(256)) * 40), "triangles, more than|not readable"),
    "cut.stl": (lambda p: _write(p, _box_with().export(file_type="stl")[:300]), "cut short"),
    "garbage.obj": (lambda p: _write(p, b"\x00\xff" * 500), "no triangles"),
    "garbage.3mf": (lambda p: _write(p, b"PK\x03\x04" + b"\x00" * 300), "not readable as 3MF"),
    "nan.stl": (lambda p: _box_with(_nan).export(p), "not finite numbers"),
    "inf.obj": (lambda p: _box_with(_inf).export(p), r"not finite numbers \(the first, vertex \d+, is \(.*inf"),
    "flat.stl": (lambda p: trimesh.Trimesh([[0, 0, 0], [9, 0, 0], [0, 9, 0]], [[0, 1, 2], [0, 2, 1]], process=False).export(p),
                 "encloses no volume"),
}


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_meshes_are_refused_by_name(tmp_path, name):
    make, message = BAD[name]
    path = tmp_path / name
    make(path)
    with pytest.raises(DrawingError, match=message) as err:
        import_mesh(path)
    assert str(err.value).startswith(name)


def test_an_open_mesh_trimesh_can_close_is_taken_with_a_warning(tmp_path):
    b = trimesh.creation.box((10, 10, 10))
    trimesh.Trimesh(b.vertices, b.faces[:-1], process=False).export(tmp_path / "open.stl")
    with pytest.warns(StackWarning, match=r"open.stl: object 'open' was open .* its holes were filled"):
        stack = import_mesh(tmp_path / "open.stl", thickness=5)
    assert stack.parts[0].footprints[1].area == pytest.approx(100)


def test_an_open_mesh_it_cannot_close_is_refused_with_a_place(tmp_path):
    s = trimesh.creation.icosphere(subdivisions=3, radius=10)
    keep = s.triangles_center[:, 2] < 5  # the cap cut off: a bowl
    trimesh.Trimesh(s.vertices, s.faces[keep], process=False).export(tmp_path / "bowl.stl")
    with pytest.raises(DrawingError, match=r"object 'bowl' is open and trimesh cannot close it \(\d+ edges .* at \("):
        import_mesh(tmp_path / "bowl.stl")


def test_too_many_triangles_are_refused_before_sectioning(tmp_path, monkeypatch):
    monkeypatch.setattr(mesh_module, "MAX_FACES", 20)
    _two_boxes(tmp_path / "pair.stl")  # 24 triangles
    with pytest.raises(DrawingError, match="24 triangles, more than 20: decimate"):
        import_mesh(tmp_path / "pair.stl")
    trimesh.Scene({"a": trimesh.creation.box((1, 1, 1)), "b": trimesh.creation.box((1, 1, 1))}).export(tmp_path / "p.obj")
    with pytest.raises(DrawingError, match="24 triangles, more than 20"):
        import_mesh(tmp_path / "p.obj")


def test_a_mesh_too_large_for_any_bed_or_stack_is_refused(tmp_path):
    path = _two_boxes(tmp_path / "pair.stl")
    with pytest.raises(DrawingError, match="larger than any laser bed .* give --scale"):
        import_mesh(path, scale=1000)
    with pytest.raises(DrawingError, match="sheets of 0.05 mm, more than 100"):
        import_mesh(path, thickness=0.05)
    with pytest.raises(DrawingError, match="scale must be a finite positive number"):
        import_mesh(path, scale=float("nan"))


def test_the_cli_gives_a_bad_mesh_one_line_and_exit_2(tmp_path):
    from click.testing import CliRunner

    from stackcad.cli import main

    (tmp_path / "empty.stl").write_bytes(b"")
    got = CliRunner().invoke(main, ["build", str(tmp_path / "empty.stl"), "-o", str(tmp_path / "out")])
    assert got.exit_code == 2
    assert got.output.strip().splitlines()[-1] == "stackcad: error: empty.stl: the file is empty: export the mesh again"
    assert not (tmp_path / "out").exists()


def test_the_example_stl_builds_and_its_ring_comes_out_loose(ring_build):
    got, out = ring_build
    assert got.returncode == 0, got.stderr
    assert "verify: ok" in got.stdout and "stair-stepped onto the sheets" in got.stdout
    job = json.loads((out / "job.json").read_text())
    fit = {f["body"]: f for f in job["extras"]["fit"]}
    assert set(fit) == {"captive_ring.0", "captive_ring.1"}
    ring = fit["captive_ring.1"]
    assert ring["original_mm3"] == pytest.approx(2 * math.pi**2 * 6 * 2.25**2, rel=0.02)  # the torus
    from stackcad import Job

    outcome = Job.from_json(out / "job.json").verify()
    assert outcome.ok
    pieces = [p for p in outcome.pieces if p.bodies]
    assert sorted(p.bodies for p in pieces) == [("captive_ring.0",), ("captive_ring.1",)]  # the ring is its own piece
    assert "Stair-stepped onto the sheets" in (out / "index.html").read_text()


@pytest.mark.slow
def test_a_torus_through_a_bar_comes_out_loose(tmp_path):
    """A ring hanging on a bar, from one STL: the bar through the ring's hole, 2.5 mm clear."""
    import build123d as bd

    bar = bd.Pos(0, 0, 7.5) * bd.Box(30, 4, 3)
    ring = bd.Pos(0, 0, 7.5) * bd.Rot(0, 90, 0) * bd.Torus(6, 1.5)
    bd.export_stl(bd.Compound([bar, ring]), str(tmp_path / "hook.stl"), tolerance=0.05, angular_tolerance=0.3)
    stack = import_mesh(tmp_path / "hook.stl", thickness=3)
    assert len(stack.bodies) == 2
    outcome = stack.compile().verify()
    assert outcome.ok, outcome
    assert sorted(len(p.bodies) for p in outcome.pieces if p.bodies) == [1, 1]


def test_mesh_options_are_refused_where_they_mean_nothing(tmp_path):
    from stackcad.cli.modelfile import load_stacks
    from stackcad.errors import ModelFileError

    script = tmp_path / "m.py"
    script.write_text("from stackcad import Stack\nstack = Stack()\n")
    with pytest.raises(ModelFileError, match="--fit is for drawings and meshes"):
        load_stacks(script, fit="mid")
    svg = ROOT / "examples" / "dial.svg"
    with pytest.raises(ModelFileError, match="--scale is for meshes"):
        load_stacks(svg, scale=2.0)
    with pytest.raises(ModelFileError, match="--thickness adaptive is for meshes"):
        load_stacks(svg, thickness="adaptive")
    stl = _two_boxes(tmp_path / "pair.stl")
    (stack,) = load_stacks(stl, thickness=2.0, fit="outside", scale=2.0).values()
    assert len(stack.sheets) == 6 and stack.parts[0].footprints[0].area == pytest.approx(400)
