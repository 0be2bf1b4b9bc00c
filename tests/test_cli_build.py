"""``stackcad build`` checks everything before it writes anything, and writes nothing for a
job that does not verify unless ``--force``."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from stackcad.cli import EXIT_ERROR, EXIT_FAILED_VERIFY, EXIT_OK, main

MODEL = Path(__file__).parent / "cases" / "ok_two_sheets.py"


def build(*args):
    return CliRunner().invoke(main, ["build", str(MODEL), *map(str, args)])


def test_a_good_build_writes_its_folder(tmp_path):
    result = build("-o", tmp_path / "out", "--preview", tmp_path / "out.png")
    assert result.exit_code == EXIT_OK, result.output
    assert (tmp_path / "out" / "job.json").exists() and (tmp_path / "out.png").exists()


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["--preview", "x.jpg"], "give a .png or .svg file name"),
        (["--format", "svg,pdf"], "unknown format 'pdf'"),
    ],
)
def test_bad_options_are_refused_before_anything_is_written(tmp_path, args, says):
    args = [a if not a.endswith(".jpg") else str(tmp_path / a) for a in args]
    result = build("-o", tmp_path / "out", *args)
    assert result.exit_code == EXIT_ERROR and says in result.output
    assert list(tmp_path.iterdir()) == []


def test_a_format_the_machine_cannot_take_writes_nothing(tmp_path):
    result = build("-o", tmp_path / "out", "--format", "lbrn2", "--machine", "uls-vls3.50")
    assert result.exit_code == EXIT_ERROR and "takes" in result.output
    assert list(tmp_path.iterdir()) == []


def test_a_job_that_does_not_verify_writes_nothing_unless_forced(tmp_path, monkeypatch):
    from stackcad.job.job import Job
    from stackcad.simulate import Outcome, Problem

    failing = Outcome([], [Problem("split body", "error", ("plate",), 0, (1.0, 1.0), "body 'plate' falls apart")])
    monkeypatch.setattr(Job, "verify", lambda self: failing)
    result = build("-o", tmp_path / "out", "--preview", tmp_path / "p.svg")
    assert result.exit_code == EXIT_FAILED_VERIFY and "not writing files" in result.output
    assert list(tmp_path.iterdir()) == []
    forced = build("-o", tmp_path / "out", "--force")
    assert forced.exit_code == EXIT_FAILED_VERIFY and (tmp_path / "out" / "job.json").exists()


def test_stages_fastest_from_the_command_line(tmp_path):
    """--stages fastest: the job written is the quickest plan tried, and job.json lists them all."""
    import json

    model = Path(__file__).resolve().parents[1] / "examples" / "scissors.py"
    result = CliRunner().invoke(main, ["build", str(model), "--stages", "fastest", "-o", str(tmp_path / "out")])
    assert result.exit_code == EXIT_OK, result.output
    assert "stage plans tried" in result.output and "<- chosen" in result.output
    job = json.loads((tmp_path / "out" / "job.json").read_text())
    options = job["extras"]["stage_options"]
    (chosen,) = [o for o in options if o["chosen"]]
    assert chosen["total_seconds"] == min(o["total_seconds"] for o in options)
    assert len(job["stages"]) == len(chosen["stages"]) and len(options) > 1


def test_build_with_stages_fewest_weighs_no_break(tmp_path):
    """--stages fewest: the air hockey table in one stage (auto cuts its sheet 0 first), no
    plans weighed."""
    import json

    model = Path(__file__).resolve().parents[1] / "examples" / "air_hockey.py"
    result = CliRunner().invoke(main, ["build", str(model), "--stages", "fewest", "-o", str(tmp_path / "out")])
    assert result.exit_code == EXIT_OK, result.output
    assert "stage plans tried" not in result.output and "verify: ok" in result.output
    job = json.loads((tmp_path / "out" / "job.json").read_text())
    assert len(job["stages"]) == 1 and "stage_options" not in job["extras"]
