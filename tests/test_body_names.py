"""Bodies can be named: ``stack.name_body(part, "frame")``; masters name the bodies their
hosts join; the report says which call asked for a weld made without a strength."""

from __future__ import annotations

import inspect
from pathlib import Path

import pytest
from build123d import Pos, Rectangle
from stackcad.masters.examples import EXAMPLES

from stackcad import Stack
from stackcad.errors import BodyError
from stackcad.job.report import weld_request_text


def plate_and_blocks() -> tuple[Stack, object, object, object]:
    """A plate (sheet 0), a block welded on it and a loose tile (sheet 1)."""
    stack = Stack(sheets=2, thickness=3, size=(100, 60), name="named")
    plate = stack.extrude(Pos(50, 30) * Rectangle(60, 40), sheets=0, name="plate")
    block = stack.extrude(Pos(40, 30) * Rectangle(20, 20), sheets=1, name="block")
    tile = stack.extrude(Pos(70, 30) * Rectangle(10, 10), sheets=1, name="tile")
    stack.loosen(tile)
    return stack, plate, block, tile


def test_name_body_names_the_body_that_holds_the_part():
    stack, plate, block, tile = plate_and_blocks()
    assert [b.name for b in stack.bodies] == ["plate", "tile"]  # by default: the first part's name
    stack.name_body(block, "frame")
    assert [(b.name, b.parts) for b in stack.bodies] == [("frame", ("plate", "block")), ("tile", ("tile",))]
    assert stack.body_of(plate).name == "frame"
    assert set(stack.sheet_map(0).labels) == {"frame", None}  # the regions carry it
    stack.name_body("plate", "base")  # the latest name given to one of its parts wins
    assert stack.body_of(block).name == "base"


def test_two_bodies_of_one_name_are_refused():
    stack, plate, block, tile = plate_and_blocks()
    stack.name_body(tile, "plate")
    with pytest.raises(BodyError, match="two bodies are named 'plate': one holds plate, block, the other tile"):
        stack.bodies
    with pytest.raises(BodyError, match="name must be a non-empty string"):
        stack.name_body(tile, "")


def test_the_job_and_its_texts_use_the_name():
    stack, plate, block, tile = plate_and_blocks()
    stack.name_body(plate, "frame")
    job = stack.compile()
    assert list(job.bodies) == ["frame", "tile"]
    assert "weld 'frame' sheets 0-1" in job.report()


def test_a_master_names_the_body_its_host_joins():
    """The ratchet's axle is fixed to the base below it: the fixed assembly is 'base', not
    'axle' (the part placed first); a turning host keeps its own name."""
    stack, ratchet = EXAMPLES["ratchet_and_pawl"]()
    fixed = stack.body_of("base")
    assert fixed.name == "base" and {"axle", "axle.cover", "base"} <= set(fixed.parts)
    assert stack.body_of(ratchet.parts["wheel"]).name == "ratchet"
    # a name the user gave is kept
    stack = Stack(sheets=3, thickness=3, size=(80, 50), name="kept")
    from stackcad.masters import axle_with_cover

    axle = axle_with_cover(stack, (40, 25), radius=3.0, below=())
    stack.name_body(axle.parts["axle"], "hub")
    axle.host(Pos(40, 25) * Rectangle(30, 20), sheets=0, name="base")
    assert stack.body_of("base").name == "hub"


def test_the_report_says_which_call_asked_for_a_weld():
    stack, plate, block, tile = plate_and_blocks()
    line = inspect.currentframe().f_lineno + 1
    stack.weld(plate, block, spiral=True)
    (request,) = stack.weld_requests()
    assert request.site == f"{__file__}:{line}"
    job = stack.compile()
    (entry,) = job.extras["weld_requests"]
    assert entry["by"] == f"stack.weld() at {Path(__file__).name}:{line}"  # the file's name alone: job.json stays reproducible
    text = job.report()
    assert (f"'plate' to 'block', sheets 0-1: a spiral weld, no strength asked, {entry['delivered_n']:.0f} N delivered "
            f"({entry['mm']:.1f} mm of weld; stack.weld() at {Path(__file__).name}:{line})") in text
    assert "0 N asked" not in text
    # a master's weld names the master's call on the way
    ratchet_stack, _ = EXAMPLES["ratchet_and_pawl"]()
    sites = {r.parts: r.site for r in ratchet_stack.weld_requests()}
    assert sites[("base", "axle")].endswith(" via axle.host()")
    made = {"parts": ["base", "axle"], "sheets": [0, 1], "asked_n": 0, "spiral": True, "mm": 18.7,
            "delivered_n": 27.5, "by": "axle.host() at examples.py:111"}
    assert weld_request_text(made) == ("'base' to 'axle', sheets 0-1: a spiral weld, no strength asked, 28 N delivered "
                                       "(18.7 mm of weld; axle.host() at examples.py:111)")
