"""Shared fixtures: the example models, the model-file cases, and an almost-equal helper."""

from __future__ import annotations

import functools
import runpy
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
CASES = Path(__file__).resolve().parent / "cases"


def run_model(path: Path | str) -> dict:
    """Run a model script the way the CLI does (``__name__`` is not ``"__main__"``); its namespace."""
    return runpy.run_path(str(path), run_name="__stackcad__")


@dataclass
class Built:
    """A model stack and its job, compiled once per test process: read them, never change them."""

    stack: object
    job: object
    placed: object = None  # a master example's placed master (its parts by role)

    @functools.cached_property
    def outcome(self):
        return self.job.verify()


@functools.cache
def example(name: str) -> Built:
    """examples/<name>.py, run and compiled once per test process (shared by every test file).

    A test that changes the stack or the job makes its own (``run_model``, ``scissors_ns``)."""
    stack = run_model(EXAMPLES / f"{name}.py")["stack"]
    return Built(stack, stack.compile())


@functools.cache
def master_example(name: str) -> Built:
    """The masters' example ``name`` (``stackcad.masters.examples``), compiled once per test process."""
    from stackcad.masters.examples import EXAMPLES as MASTER_EXAMPLES

    stack, placed = MASTER_EXAMPLES[name]()
    return Built(stack, stack.compile(), placed)


@pytest.fixture(scope="session")
def wide_heals(tmp_path_factory) -> Path:
    """acrylic-3mm as a heal calibration could find it: heals bridge a release's doubled gap
    (0.4 mm) and pass over loose parts below. The plans of the process where those hold."""
    shipped = ROOT / "src" / "stackcad" / "machine" / "profiles" / "materials" / "acrylic-3mm.toml"
    text = shipped.read_text().replace(
        "[heal]\n", '[heal]\nmax_gap = 0.4\nkeepout_below = 0.000001\ncalibrated = ["max_gap", "keepout_below"]\n', 1
    )
    path = tmp_path_factory.mktemp("profiles") / "wide-heals.toml"
    path.write_text(text)
    return path


@pytest.fixture
def scissors_ns() -> dict:
    """The namespace of examples/scissors.py, freshly run (tests may change the stack)."""
    return run_model(EXAMPLES / "scissors.py")


@pytest.fixture
def scissors(scissors_ns):
    """The scissors ``Stack`` of examples/scissors.py."""
    return scissors_ns["stack"]


@pytest.fixture(scope="session")
def demo_saved(tmp_path_factory) -> dict[str, Path]:
    """test_export_jobs.demo_job saved for every shipped machine, one folder each (read, never changed)."""
    from test_export_jobs import demo_job

    root = tmp_path_factory.mktemp("formats")
    folders = {}
    for machine in ("uls-vls3.50", "uls-vls4.60", "lightburn-co2", "grbl-z"):
        folders[machine] = root / machine
        demo_job().save(folders[machine], machine=machine)
    return folders


@pytest.fixture
def cases_dir() -> Path:
    """tests/cases: one small model file per failure mode, plus ok_two_sheets.py."""
    return CASES


@pytest.fixture
def approx():
    """``approx(expected, tol=1e-6)``: pytest.approx with an absolute tolerance (numbers or sequences)."""

    def _approx(expected, tol: float = 1e-6):
        return pytest.approx(expected, abs=tol)

    return _approx


def state(stack) -> tuple:
    """Everything a failed call must leave alone: parts, spans, bodies, and (if any) the region maps."""
    parts = tuple((p.name, p.lo, p.hi, tuple(sorted((s, round(fp.area, 9)) for s, fp in p.footprints.items()))) for p in stack.parts)
    bodies = tuple(stack.bodies)
    maps = ()
    if stack.parts:
        maps = tuple(
            tuple(sorted(((r.label or ""), round(r.polygon.area, 6)) for r in m.regions)) for m in stack.sheet_maps()
        )
    return parts, bodies, maps


@pytest.fixture
def stack_state():
    """``stack_state(stack)``: a comparable snapshot of a stack (see ``state``)."""
    return state
