"""``stackcad build a.py b.py ... -o DIR``: each model as if built alone into DIR/<name>, the
reports in order, a summary, the worst exit status; and the progress bar of one build."""

from __future__ import annotations

import io
import json
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from stackcad.cli import EXIT_ERROR, EXIT_OK, main
from stackcad.process import progress

CASES = Path(__file__).parent / "cases"
OK, BROKEN = CASES / "ok_two_sheets.py", CASES / "syntax_error.py"
SCISSORS = Path(__file__).parents[1] / "examples" / "scissors.py"


def test_a_batch_builds_each_model_as_alone_and_exits_with_the_worst(tmp_path, monkeypatch):
    out = tmp_path / "out"
    # first the scissors alone, into the folder the batch gives them, by the same command
    command = ["build", str(SCISSORS), "-o", str(out / "scissors")]
    monkeypatch.setattr(sys, "argv", ["stackcad", *command])
    alone = CliRunner().invoke(main, command)
    assert alone.exit_code == EXIT_OK, alone.output
    files = {p.name: p.read_bytes() for p in (out / "scissors").iterdir()}
    result = CliRunner().invoke(main, ["build", str(OK), str(SCISSORS), str(BROKEN), "-o", str(out), "-j", "2"])
    assert result.exit_code == EXIT_ERROR, result.output
    text = result.output
    # reports in the order given, each under its model's line, then the summary
    assert text.index(f"== {OK}: ok") < text.index(f"== {SCISSORS}: ok") < text.index(f"== {BROKEN}: error")
    assert "syntax error" in text and "3 models in" in text and "2 ok, 1 error; exit 2" in text
    rows = {line.split()[0]: line.split() for line in text.splitlines() if line.startswith(str(SCISSORS.parents[1]))}
    saved = json.loads(files["job.json"])
    seconds = round(saved["extras"]["time"]["seconds"])
    laser = f"{seconds // 60}:{seconds % 60:02d}"
    assert rows[str(SCISSORS)][1:6] == ["stack", "ok", str(len(saved["ops"])), str(len(saved["stages"])), laser]
    assert rows[str(BROKEN)][-1] == "-"  # it wrote nothing
    assert sorted(p.name for p in out.iterdir()) == ["ok_two_sheets", "scissors"]
    # byte for byte what the build of the one model wrote, job.json's command line included
    assert {p.name: p.read_bytes() for p in (out / "scissors").iterdir()} == files
    job = json.loads(files["job.json"])
    assert job["provenance"]["command"] == "stackcad " + " ".join(command)


def test_two_models_of_one_name_are_refused(tmp_path):
    other = tmp_path / "ok_two_sheets.py"
    other.write_text(OK.read_text())
    result = CliRunner().invoke(main, ["build", str(OK), str(other), "-o", str(tmp_path / "out")])
    assert result.exit_code == EXIT_ERROR and "would share the folder ok_two_sheets" in result.output
    assert not (tmp_path / "out").exists()


def test_thickness_in_a_mixed_batch_is_for_the_drawings_only(tmp_path, monkeypatch):
    """``build a.py b.svg --thickness 2``: the drawing's command line has --thickness, the
    script's not (each is the command it would be alone); without a drawing it is refused.
    The builds themselves are stubbed: a drawing's --thickness is tested in test_importers."""
    from concurrent.futures import Future

    import importlib

    batch = importlib.import_module("stackcad.cli.batch")
    cli_main = importlib.import_module("stackcad.cli.main")  # the module, not the click group

    class InProcess:  # the pool, run in this process
        def __init__(self, *args, **kwargs):
            pass

        def submit(self, fn, args):
            done = Future()
            done.set_result(fn(args))
            return done

        def shutdown(self, **kwargs):
            pass

    commands = []
    monkeypatch.setattr(batch, "ProcessPoolExecutor", InProcess)
    monkeypatch.setattr(cli_main, "run_build", lambda args: (commands.append(args), (EXIT_OK, "", [], 0.0))[1])
    dial = Path(__file__).parents[1] / "examples" / "dial.svg"
    result = CliRunner().invoke(main, ["build", str(OK), str(dial), "--thickness", "2", "-o", str(tmp_path / "out")])
    assert result.exit_code == EXIT_OK, result.output
    assert commands == [
        ["build", str(OK), "-o", str(tmp_path / "out" / "ok_two_sheets")],
        ["build", str(dial), "--thickness", "2.0", "-o", str(tmp_path / "out" / "dial")],
    ]
    refused = CliRunner().invoke(main, ["build", str(OK), str(SCISSORS), "--thickness", "2", "-o", str(tmp_path / "x")])
    assert refused.exit_code == EXIT_ERROR and "--thickness" in refused.output and "is for drawings" in refused.output
    assert len(commands) == 2 and not (tmp_path / "x").exists()
    assert "drawings only" in " ".join(CliRunner().invoke(main, ["build", "--help"]).output.split())


class Recorder:
    def __init__(self):
        self.events = []

    def begin(self, name, total):
        self.events.append(("begin", name, total))

    def advance(self, units):
        self.events.append(("advance", units))

    def note(self, text):
        self.events.append(("note", text))

    def end(self):
        self.events.append(("end",))


def test_compile_and_save_tell_their_steps(tmp_path, scissors):
    recorder = Recorder()
    with progress.listening(recorder):
        job = scissors.compile()
        job.save(tmp_path / "out")
    begun = [e for e in recorder.events if e[0] == "begin"]
    names = [e[1] for e in begun]
    assert names[:2] == ["checking the design", "planning stages of 3 sheets"]
    assert ("note", f"{len(job.ops)} ops in {len(job.stages)} stages") in recorder.events
    # ordering: one unit per pen, as many as the pen plan has
    at = names.index("ordering paths")
    pens = sum(len(s.pens) for s in job.pen_plan())
    assert begun[at][2] == pens
    start = recorder.events.index(begun[at])
    stop = recorder.events.index(("end",), start)
    assert sum(e[1] for e in recorder.events[start:stop] if e[0] == "advance") == pens
    assert any(n.startswith("rendering ") for n in names)
    assert recorder.events.count(("end",)) == len(begun)
    assert progress._listener.get() is None  # nobody listens outside


@pytest.mark.parametrize("quiet", [False, True])
def test_the_bar_shows_on_a_terminal_unless_quiet(monkeypatch, quiet):
    from rich.console import Console

    from stackcad.cli import progress as bar

    screen = io.StringIO()
    monkeypatch.setattr(bar, "_console", lambda: Console(file=screen, force_terminal=True, width=100))
    monkeypatch.setattr(bar, "DELAY", 0.0)
    result = CliRunner().invoke(main, ["build", str(OK), *(["--quiet"] if quiet else [])])
    assert result.exit_code == EXIT_OK, result.output
    assert "two_sheets" in result.output  # the report as ever
    assert ("ordering paths" in screen.getvalue()) != quiet


def test_no_bar_when_not_on_a_terminal():
    result = CliRunner().invoke(main, ["build", str(OK)])  # CliRunner's streams are no terminal
    assert result.exit_code == EXIT_OK and "ordering paths" not in result.output


@pytest.mark.parametrize("backwards", [False, True])
def test_dxf_bytes_do_not_follow_the_hash_seed(monkeypatch, backwards, scissors):
    # ezdxf lists a CLASS per entity type in use from a set, whose order follows the
    # process's hash seed: the same job must give the same bytes in any order of that set
    from ezdxf.entitydb import EntityDB

    from stackcad.export import dxf

    job = scissors.compile()
    pen_set = job.pen_plan()[0]
    first = dxf.render(job, pen_set, None)
    real = EntityDB.dxf_types_in_use
    monkeypatch.setattr(EntityDB, "dxf_types_in_use", lambda self: sorted(real(self), reverse=backwards))
    assert dxf.render(job, pen_set, None) == first
