"""The output folder as one unit (issue 13): stackcad owns what it writes (its manifest,
``.stackcad.json``), a new build leaves nothing stale and touches nothing it did not write,
and a crash at any step of the commit leaves the complete old build or the complete new
one, which the next run tidies up."""

from __future__ import annotations

import json
import os
import shutil
import textwrap
from pathlib import Path

import pytest
from click.testing import CliRunner
from test_export_jobs import demo_job, many_settings_job

from stackcad.cli.main import EXIT_ERROR, EXIT_INTERRUPTED, EXIT_OK, main
from stackcad.errors import OutputError, StackError
from stackcad.export import files

CASE = Path(__file__).parent / "cases" / "ok_two_sheets.py"
TWO_STACKS = '''
from build123d import Pos, Rectangle
from stackcad import Stack

a = Stack(sheets=2, thickness=3, size=(100, 60), name="a")
a.extrude(Pos(50, 30) * Rectangle(60, 40), sheets=0, name="plate")
a.extrude(Pos(45, 30) * Rectangle(30, 20), sheets=1, name="block")
b = Stack(sheets=1, thickness=3, size=(100, 60), name="b")
b.extrude(Pos(50, 30) * Rectangle(20, 20), sheets=0, name="tile")
'''


def tree(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (relative path -> bytes); {} if there is no folder."""
    if not folder.exists():
        return {}
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def build(*args):
    return CliRunner().invoke(main, ["build", *map(str, args)])


def verify(*args):
    return CliRunner().invoke(main, ["verify", *map(str, args)])


@pytest.fixture(autouse=True)
def rendered_once(monkeypatch):
    """The hand-made jobs (``demo_job``, ``many_settings_job``) are the same at every call, so
    their files are rendered once: the tests here exercise the commit, which saves them dozens
    of times. Every other job renders as usual."""
    from stackcad import export

    real, cache = export.outputs, {}

    def outputs(job, machine, material, formats, name, *rest, **kw):
        if job.name not in ("demo", "many") or rest or kw:
            return real(job, machine, material, formats, name, *rest, **kw)
        key = (job.name, machine.name, material.name, tuple(formats or ()), name)
        if key not in cache:
            cache[key] = real(job, machine, material, formats, name)
        return dict(cache[key])

    monkeypatch.setattr(export, "outputs", outputs)


@pytest.fixture
def two_stacks(tmp_path) -> Path:
    path = tmp_path / "model.py"
    path.write_text(TWO_STACKS)
    return path


# -- the manifest ---------------------------------------------------------------------------
def test_a_build_writes_its_manifest_with_every_file_and_its_hash(tmp_path):
    written = demo_job().save(tmp_path / "out")
    doc = json.loads((tmp_path / "out" / files.MANIFEST).read_text())
    assert doc["format"] == "stackcad.output" and doc["stack"] == "demo" and doc["name"] == "demo"
    assert sorted(doc["files"]) == sorted(p.name for p in written)
    assert all(doc["files"][p.name] == files.sha256(p.read_bytes()) for p in written)


def test_the_cli_manifest_names_the_model_and_the_stack(tmp_path):
    result = build(CASE, "-o", tmp_path / "out")
    assert result.exit_code == EXIT_OK, result.output
    doc = json.loads((tmp_path / "out" / files.MANIFEST).read_text())
    assert doc["model"] == str(CASE) and doc["stack"] == "stack" and doc["name"] == "two_sheets"


# -- nothing stale --------------------------------------------------------------------------
def test_building_another_model_into_the_folder_leaves_none_of_the_old_files(tmp_path):
    out = tmp_path / "out"
    many_settings_job().save(out)  # many.stage1.set1..3
    demo_job().save(out)
    reference = tmp_path / "ref"
    demo_job().save(reference)
    assert tree(out) == tree(reference)
    assert not list(out.glob("many.*"))


def test_one_stack_into_a_folder_of_two_stacks_removes_both_subfolders(tmp_path, two_stacks):
    out = tmp_path / "out"
    assert build(two_stacks, "-o", out).exit_code == EXIT_OK
    assert (out / "a" / "job.json").exists() and (out / "b" / "job.json").exists()
    assert json.loads((out / "a" / files.MANIFEST).read_text())["stack"] == "a"
    result = build(two_stacks, "--stack", "a", "-o", out)
    assert result.exit_code == EXIT_OK, result.output
    assert not (out / "a").exists() and not (out / "b").exists()
    assert json.loads((out / "job.json").read_text())["name"] == "a"


def test_a_subfolder_rebuilt_on_its_own_is_still_stackcads(tmp_path, two_stacks):
    out = tmp_path / "out"
    assert build(two_stacks, "-o", out).exit_code == EXIT_OK
    assert build(two_stacks, "--stack", "b", "-o", out / "b").exit_code == EXIT_OK
    assert build(two_stacks, "-o", out).exit_code == EXIT_OK  # no file is foreign or changed


# -- nothing of yours lost --------------------------------------------------------------------
def test_a_folder_with_your_own_files_is_refused_and_force_goes_on(tmp_path):
    project = tmp_path / "project"
    project.mkdir()
    (project / "README.txt").write_text("my project")
    (project / "notes").mkdir()
    (project / "notes" / "todo.txt").write_text("buy acrylic")
    with pytest.raises(OutputError) as e:
        demo_job().save(project)
    assert "README.txt" in str(e.value) and "notes/" in str(e.value) and "todo" not in str(e.value)
    assert "force" in str(e.value)
    assert (project / "README.txt").read_text() == "my project" and not (project / "job.json").exists()
    demo_job().save(project, force=True)
    assert (project / "notes" / "todo.txt").read_text() == "buy acrylic"  # beside, untouched
    assert (project / "job.json").exists() and "stackcad" in (project / "README.txt").read_text()
    many_settings_job().save(project, force=True)  # a second forced build: the first one's files go
    assert not list(project.glob("demo.*")) and (project / "notes" / "todo.txt").exists()


def test_the_cli_refuses_before_it_compiles(tmp_path, monkeypatch):
    out = tmp_path / "out"
    out.mkdir()
    (out / "README.txt").write_text("mine")
    from stackcad.model.stack import Stack

    def never(*args, **kwargs):
        raise AssertionError("compiled a job for a folder it would refuse")

    monkeypatch.setattr(Stack, "compile", never)
    result = build(CASE, "-o", out)
    assert result.exit_code == EXIT_ERROR
    assert "README.txt" in result.output and "--force" in result.output and "internal" not in result.output
    assert (out / "README.txt").read_text() == "mine"


def test_a_file_you_changed_is_not_overwritten_and_one_not_rewritten_is_kept(tmp_path):
    out = tmp_path / "out"
    many_settings_job().save(out)
    (out / "README.txt").write_text("my notes on the run")
    with pytest.raises(OutputError, match=r"README.txt \(changed since stackcad wrote it\)"):
        many_settings_job().save(out)
    (out / "README.txt").unlink()
    (out / "many.stage1.set3.settings.csv").write_text("my settings")  # changed; demo writes no such file
    demo_job().save(out)
    assert (out / "many.stage1.set3.settings.csv").read_text() == "my settings"
    doc = json.loads((out / files.MANIFEST).read_text())
    assert "many.stage1.set3.settings.csv" in doc["kept"] and not (out / "many.stage1.set1.svg").exists()
    demo_job().save(out)  # still kept the next time, and still not in the way
    assert (out / "many.stage1.set3.settings.csv").read_text() == "my settings"


def test_a_file_where_the_folder_should_be_is_refused(tmp_path):
    (tmp_path / "out").write_text("a file")
    with pytest.raises(OutputError, match="it is a file, not a folder"):
        demo_job().save(tmp_path / "out")


def test_the_current_folder_is_committed_in_place(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    many_settings_job().save(".")
    demo_job().save(".")
    assert Path.cwd() == tmp_path and (tmp_path / "job.json").exists()
    assert sorted(tree(tmp_path)) == sorted(tree_of_save(demo_job(), tmp_path / ".." / f"{tmp_path.name}-ref"))
    shutil.rmtree(tmp_path / ".." / f"{tmp_path.name}-ref")


def tree_of_save(job, folder: Path) -> dict[str, bytes]:
    job.save(folder)
    return tree(folder)


# -- nothing half-written: a failure at every step of the commit ---------------------------------
class Killed(BaseException):
    """A kill: no ``except Exception`` clean-up runs."""


STEPS = [
    (Path, "write_bytes"),
    (Path, "mkdir"),
    (os, "rename"),
    (os, "replace"),
    (os, "link"),
    (shutil, "rmtree"),
    (files, "_exchange"),
]


def _count_steps(monkeypatch, fail_at: int | None, exc) -> list[int]:
    calls = [0]
    for owner, attr in STEPS:
        real = getattr(owner, attr)

        def wrapped(*args, _real=real, **kwargs):
            calls[0] += 1
            if calls[0] == fail_at:
                raise exc
            return _real(*args, **kwargs)

        monkeypatch.setattr(owner, attr, wrapped)
    return calls


@pytest.fixture
def references(tmp_path_factory):
    base = tmp_path_factory.mktemp("refs")
    (old := base / "old").mkdir()
    many_settings_job().save(old / "out")
    demo_job().save(base / "new")
    return tree(old / "out"), tree(base / "new")


def _leftovers(parent: Path) -> list[str]:
    return sorted(p.name for p in parent.iterdir() if p.name != "out")


@pytest.mark.parametrize("exchange", [True, False], ids=["exchange", "two-renames"])
@pytest.mark.parametrize("exc", [OSError(28, "No space left on device"), Killed()], ids=["error", "kill"])
def test_a_failure_at_any_step_leaves_the_old_build_or_the_new(tmp_path, monkeypatch, references, exchange, exc):
    old, new = references
    if not exchange:
        monkeypatch.setattr(files, "_exchange", lambda a, b: False)
    (probe := tmp_path / "probe").mkdir()
    many_settings_job().save(probe / "out")
    with monkeypatch.context() as m:
        calls = _count_steps(m, None, exc)
        demo_job().save(probe / "out")
    total = calls[0]
    assert total >= 10
    for k in range(1, total + 1):
        parent = tmp_path / f"run{k}"
        parent.mkdir()
        target = parent / "out"
        many_settings_job().save(target)
        with monkeypatch.context() as m:
            _count_steps(m, k, exc)
            try:
                demo_job().save(target)
            except (OutputError, Killed):
                pass
        now = tree(target)
        if isinstance(exc, Killed) and not exchange and not target.exists():
            pass  # killed between the two renames: the old build waits beside, for the next run
        else:
            assert now in (old, new), f"step {k} of {total}: the folder is neither build"
        if isinstance(exc, OSError):  # rolled back at once; only a failed clean-up after the swap is left
            assert now in (old, new) and (now == new or not _leftovers(parent)), f"step {k}: {_leftovers(parent)}"
        files.recover(target)  # what the next run does first
        assert tree(target) in (old, new), f"step {k}: not recovered"
        assert not _leftovers(parent), f"step {k}: left {_leftovers(parent)}"
        demo_job().save(target)
        assert tree(target) == new


@pytest.mark.parametrize("exc", [OSError(5, "Input/output error"), Killed()], ids=["error", "kill"])
def test_a_failure_in_place_is_rolled_forward_or_undone(tmp_path, monkeypatch, references, exc):
    old, new = references
    (probe := tmp_path / "probe").mkdir()
    many_settings_job().save(probe / "out")
    (probe / "out" / "mine.txt").write_text("mine")
    with monkeypatch.context() as m:
        calls = _count_steps(m, None, exc)
        demo_job().save(probe / "out", force=True)  # a file of yours: committed in place
    total = calls[0]
    for k in range(1, total + 1):
        target = tmp_path / f"run{k}" / "out"
        many_settings_job().save(target)
        (target / "mine.txt").write_text("mine")
        with monkeypatch.context() as m:
            _count_steps(m, k, exc)
            try:
                demo_job().save(target, force=True)
            except (OutputError, Killed):
                pass
        files.recover(target)
        now = tree(target)
        assert now.pop("mine.txt") == b"mine"
        assert now in (old, new), f"step {k} of {total}: not recovered"
        assert not (target / ".stackcad-new").exists()


def test_a_failed_build_of_two_stacks_writes_neither(tmp_path, two_stacks, monkeypatch):
    real, calls = Path.write_bytes, []

    def fails_late(self, data):
        calls.append(self)
        if len(calls) == 15:  # well into the second stack's files
            raise OSError(28, "No space left on device")
        return real(self, data)

    monkeypatch.setattr(Path, "write_bytes", fails_late)
    result = build(two_stacks, "-o", tmp_path / "out")
    monkeypatch.undo()
    assert result.exit_code == EXIT_ERROR, result.output
    assert "no space left on device" in result.output and f"{tmp_path / 'out'}/" in result.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model.py"]


# -- messages -----------------------------------------------------------------------------------
def test_an_os_error_names_your_folder_and_the_cause(tmp_path, monkeypatch):
    def denied(self, data):
        raise PermissionError(13, "Permission denied", str(self))

    monkeypatch.setattr(Path, "write_bytes", denied)
    result = build(CASE, "-o", tmp_path / "out")
    monkeypatch.undo()
    assert result.exit_code == EXIT_ERROR
    assert f"cannot write {tmp_path / 'out'}/: permission denied" in result.output
    assert "internal error" not in result.output and "stackcad-new" not in result.output
    (tmp_path / "file").write_text("")
    with pytest.raises(OutputError, match=r"cannot write .*file/out/: .*file is a file, not a folder"):
        demo_job().save(tmp_path / "file" / "out")


def test_a_picture_that_cannot_be_written_is_a_message(tmp_path):
    (tmp_path / "file").write_text("")
    result = build(CASE, "--preview", tmp_path / "file" / "p.png")
    assert result.exit_code == EXIT_ERROR and "cannot write" in result.output and "internal" not in result.output


def test_a_picture_inside_the_folder_is_one_of_its_files(tmp_path):
    out = tmp_path / "out"
    for _ in range(2):  # the second build finds nothing foreign
        result = build(CASE, "-o", out, "--preview", out / "preview.png")
        assert result.exit_code == EXIT_OK, result.output
    assert "preview.png" in json.loads((out / files.MANIFEST).read_text())["files"]


# -- formats and machines -------------------------------------------------------------------------
def test_format_all_writes_every_format_the_machine_takes(tmp_path):
    result = build(CASE, "-o", tmp_path / "out", "--format", "all", "--machine", "uls-vls3.50")
    assert result.exit_code == EXIT_OK, result.output
    suffixes = {p.suffix for p in (tmp_path / "out").iterdir()}
    assert {".svg", ".las", ".dxf"} <= suffixes and ".lbrn2" not in suffixes


def test_several_machines_write_a_subfolder_each(tmp_path):
    out = tmp_path / "out"
    result = build(CASE, "-o", out, "--machine", "uls-vls3.50,lightburn-co2", "--format", "all")
    assert result.exit_code == EXIT_OK, result.output
    assert sorted(p.name for p in out.iterdir()) == [files.MANIFEST, "lightburn-co2", "uls-vls3.50"]
    assert list((out / "lightburn-co2").glob("*.lbrn2")) and list((out / "uls-vls3.50").glob("*.las"))
    for machine in ("lightburn-co2", "uls-vls3.50"):
        assert json.loads((out / machine / "job.json").read_text())["machine"] == machine


def test_an_unknown_machine_in_the_list_is_refused_before_writing(tmp_path):
    result = build(CASE, "-o", tmp_path / "out", "--machine", "uls-vls3.50,nope")
    assert result.exit_code == EXIT_ERROR and "nope" in result.output
    assert not (tmp_path / "out").exists()


# -- what a model file may do, and a job file ------------------------------------------------
@pytest.mark.parametrize(("code", "shown"), [("0", "sys.exit(0)"), ("'bye'", "sys.exit('bye')"), ("", "sys.exit(None)")])
def test_a_model_that_exits_is_an_error(tmp_path, code, shown):
    model = tmp_path / "exits.py"
    model.write_text(f"import sys\n\nsys.exit({code})\n")
    for run in (build, verify):
        result = run(model, "-o", tmp_path / "out") if run is build else run(model)
        assert result.exit_code == EXIT_ERROR, result.output
        assert f"{model}:3: the model called {shown}" in result.output
    assert not (tmp_path / "out").exists()


def test_a_model_interrupted_exits_130(tmp_path):
    model = tmp_path / "stop.py"
    model.write_text("raise KeyboardInterrupt\n")
    result = build(model)
    assert result.exit_code == EXIT_INTERRUPTED and "interrupted" in result.output
    assert "does not verify" not in result.output


def test_a_job_file_is_read_back_verified_and_exported(tmp_path):
    assert build(CASE, "-o", tmp_path / "out").exit_code == EXIT_OK
    job_file = tmp_path / "out" / "job.json"
    result = verify(job_file)
    assert result.exit_code == EXIT_OK, result.output
    assert "NameError" not in result.output and "ok" in result.output.lower()
    result = build(job_file, "-o", tmp_path / "again")
    assert result.exit_code == EXIT_OK, result.output
    assert "read from" in result.output
    first, again = tree(tmp_path / "out"), tree(tmp_path / "again")
    for name in first:
        if name != files.MANIFEST:
            assert first[name] == again[name], name
    lb = build(job_file, "-o", tmp_path / "lb", "--machine", "lightburn-co2")
    assert lb.exit_code == EXIT_OK, lb.output and list((tmp_path / "lb").glob("*.lbrn2"))


def test_a_job_file_refuses_what_only_a_compile_can_change(tmp_path):
    assert build(CASE, "-o", tmp_path / "out").exit_code == EXIT_OK
    job_file = tmp_path / "out" / "job.json"
    for args in (["--material", "acrylic-2mm"], ["--stages", "incremental"], ["--stack", "other"]):
        result = verify(job_file, *args)
        assert result.exit_code == EXIT_ERROR and "job file" in result.output or "compiled job" in result.output
    bad = tmp_path / "bad.json"
    bad.write_text(job_file.read_text()[:500])
    result = verify(bad)
    assert result.exit_code == EXIT_ERROR and "internal" not in result.output and "bad.json" in result.output


def test_every_error_here_is_a_stack_error():
    assert issubclass(OutputError, StackError)
    text = textwrap.dedent(files.__doc__)
    assert "manifest" in text and "crash" in text
