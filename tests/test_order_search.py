"""How hard path order searches (``order=``): the fast search never calls the solver, the
thorough one does and is never slower, "auto" runs the thorough one only where the travel
left to save is worth it, and an unknown order is refused before any work."""

from __future__ import annotations

import copy
import dataclasses
import functools
import json
from pathlib import Path

import pytest
from click.testing import CliRunner
from test_order_routing import grid

from stackcad import StackError
from stackcad.cli.exits import EXIT_OK
from stackcad.cli.main import main
from stackcad.job.order import ordering, routing, violations

SCISSORS = Path(__file__).resolve().parents[1] / "examples" / "scissors.py"


def _no_solver(*args, **kwargs):
    raise AssertionError("the fast search called PyVRP")


@functools.cache
def ordered(order: str):
    """The 5 x 5 grid of open cuts (where the solver beats the local search) ordered once per run."""
    return ordering.optimise(grid(5), order)


def test_fast_order_never_calls_the_solver_and_keeps_the_rules(monkeypatch):
    monkeypatch.setattr(routing, "_solve", _no_solver)
    fast = ordering.optimise(grid(5), "fast")
    assert fast.extras["order"]["search"] == "fast"
    assert violations(fast) == []
    assert fast.extras["order"]["travel_after_mm"] <= fast.extras["order"]["travel_before_mm"]


def test_thorough_order_is_never_slower_than_fast_and_is_repeatable():
    fast, thorough = ordered("fast"), ordered("thorough")
    again = ordering.optimise(grid(5), "thorough")
    assert thorough.extras["order"]["search"] == "thorough"
    assert thorough.extras["time"]["seconds"] <= fast.extras["time"]["seconds"] + 1e-9
    assert thorough.extras["order"]["travel_after_mm"] < fast.extras["order"]["travel_after_mm"]  # 5 x 5 grid: solver helps
    assert [op.to_dict() for op in thorough.ops] == [op.to_dict() for op in again.ops]


def test_auto_runs_the_thorough_search_only_where_travel_is_worth_it(monkeypatch):
    job = grid(5)
    calls = []
    real = routing._solve
    monkeypatch.setattr(routing, "_solve", lambda *a: calls.append(1) or real(*a))
    monkeypatch.setattr(ordering, "AUTO_SHARE", 1.0)  # travel is never all of a job
    assert ordering.optimise(copy.deepcopy(job)).extras["order"]["search"] == "fast" and not calls
    monkeypatch.setattr(ordering, "AUTO_SHARE", 0.0)  # any travel above the bound is worth it
    auto, fast = ordering.optimise(copy.deepcopy(job)), ordered("fast")
    # the thorough search, started from the fast order; the travel saved is the planner's
    thorough = ordering.order_ops(copy.deepcopy(fast), thorough=True)
    assert calls and auto.extras["order"]["search"] == "thorough"
    assert [op.to_dict() for op in auto.ops] == [op.to_dict() for op in thorough.ops]
    assert auto.extras["order"]["travel_after_mm"] == round(thorough.travel_after, 1)
    assert auto.extras["order"]["travel_before_mm"] == fast.extras["order"]["travel_before_mm"]
    assert auto.extras["time"]["seconds"] < fast.extras["time"]["seconds"]


def test_an_unknown_order_is_refused_before_compiling():
    from stackcad.job.compile import compile_stack

    # refused before the stack is even looked at (this one has nothing to look at)
    with pytest.raises(StackError, match=r"order='quick' is not a path order: choose one of 'auto', 'fast', 'thorough'"):
        compile_stack(object(), order="quick")
    with pytest.raises(StackError, match="not a path order"):
        ordering.optimise(dataclasses.replace(grid(2)), "best")


def test_order_thorough_from_the_command_line(tmp_path):
    result = CliRunner().invoke(main, ["build", str(SCISSORS), "--order", "thorough", "-o", str(tmp_path / "out")])
    assert result.exit_code == EXIT_OK, result.output
    job = json.loads((tmp_path / "out" / "job.json").read_text())
    assert job["extras"]["order"]["search"] == "thorough"
    refused = CliRunner().invoke(main, ["build", str(SCISSORS), "--order", "quick"])
    assert refused.exit_code != EXIT_OK and "quick" in refused.output


def test_auto_keeps_the_fast_order_where_the_thorough_one_is_no_faster(monkeypatch):
    monkeypatch.setattr(ordering, "AUTO_SHARE", 0.0)
    monkeypatch.setattr(ordering, "solved", lambda *a: [])  # the thorough search finds nothing more
    auto = ordering.optimise(grid(4))
    assert auto.extras["order"]["search"] == "fast"
    assert [op.to_dict() for op in auto.ops] == [op.to_dict() for op in ordering.optimise(grid(4), "fast").ops]
