"""The output folder against what it may find on disk (issues 26 and 27): scratch state
planted or left by a crash is never trusted, nothing is written through a link, one build
at a time writes a folder, an in-place commit killed at any step is finished by the next
build, and the folder keeps its mode. Every case checks that nothing outside OUT changed."""

from __future__ import annotations

import json
import os
import shutil
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest
from test_export_jobs import demo_job
from test_output_safety import CASE, build, tree

from stackcad.cli.main import EXIT_ERROR, EXIT_OK
from stackcad.errors import OutputError
from stackcad.export import files
from stackcad.export.folderlock import locked, lock_path

OLD = {"job.json": b"old job", "a.svg": b"old a", "old.svg": b"only old", "sub/x.txt": b"old x"}
NEW = {"job.json": b"new job", "a.svg": b"new a", "b.svg": b"only new", "sub/y.txt": b"new y"}


@pytest.fixture
def place(tmp_path):
    """``tmp/out`` holding the old build, beside ``tmp/victim.txt`` and ``tmp/elsewhere/``."""
    (tmp_path / "victim.txt").write_text("keep me")
    (elsewhere := tmp_path / "elsewhere").mkdir()
    (elsewhere / "victim.txt").write_text("keep me too")
    (elsewhere / "sub").mkdir()
    files.commit(tmp_path / "out", OLD)
    return tmp_path


def outside(tmp: Path) -> dict:
    """Every file beside OUT that is not stackcad's scratch: bytes, mtime and mode."""
    paths = [tmp / "victim.txt", *sorted((tmp / "elsewhere").rglob("*"))]
    return {str(p): (p.read_bytes() if p.is_file() else None, p.lstat().st_mtime_ns, p.lstat().st_mode) for p in paths}


def references(tmp: Path) -> tuple[dict, dict]:
    files.commit(tmp / "ref-old", OLD)
    files.commit(tmp / "ref-new", NEW)
    return tree(tmp / "ref-old"), tree(tmp / "ref-new")


def plant(out: Path, remove: list, listed: dict | None = None) -> Path:
    """A scratch folder inside ``out`` as a crash would leave it (or someone plants it)."""
    scratch = out / ".stackcad-new"
    scratch.mkdir()
    (scratch / ".remove.json").write_text(json.dumps(remove))
    (scratch / files.MANIFEST).write_bytes(files.manifest(listed or {}))
    return scratch


# -- issue 27 item 1: scratch state on disk is not a list of what to delete --------------------
@pytest.mark.parametrize("how", ["dotdot", "absolute", "link"])
def test_a_planted_remove_list_deletes_nothing_outside(place, how):
    out, before = place / "out", outside(place)
    if how == "link":
        (out / "link").symlink_to(place / "elsewhere")
    target = {"dotdot": "../victim.txt", "absolute": str(place / "victim.txt"), "link": "link/victim.txt"}[how]
    plant(out, [target, "../elsewhere/victim.txt"])
    try:
        files.commit(out, NEW, force=True)
    except OutputError:
        pass
    assert outside(place) == before
    assert (place / "victim.txt").read_text() == "keep me"


@pytest.mark.parametrize("listed", ["../victim.txt", "/etc/passwd", "link/victim.txt", "sub/../../victim.txt"])
def test_a_planted_manifest_naming_a_path_outside_is_refused_by_name(place, listed):
    out, before = place / "out", outside(place)
    scratch = plant(out, [], {listed: b"evil"})
    if listed.startswith("link/"):
        (scratch / "link").symlink_to(place / "elsewhere")
    planted = tree(out)
    with pytest.raises(OutputError, match=r"\.stackcad-new/ inside it was not left by stackcad.*remove \.stackcad-new/"):
        files.commit(out, NEW)
    assert outside(place) == before and tree(out) == planted  # nothing touched
    shutil.rmtree(scratch)
    files.commit(out, NEW)  # removed by the user: the next build goes on
    assert outside(place) == before


def test_a_planted_scratch_that_is_a_link_is_removed_as_a_link(place):
    out, elsewhere = place / "out", place / "elsewhere"
    (elsewhere / files.MANIFEST).write_bytes(files.manifest({}))
    (elsewhere / ".remove.json").write_text(json.dumps(["victim.txt", "../victim.txt"]))
    before = outside(place)
    (out / ".stackcad-new").symlink_to(elsewhere)
    files.commit(out, NEW)
    assert outside(place) == before and not (out / ".stackcad-new").exists()
    assert tree(out) == references(place)[1]


@pytest.mark.parametrize("force", [False, True], ids=["plain", "force"])
@pytest.mark.parametrize("which", ["new", "old"])
@pytest.mark.parametrize("exists", [True, False], ids=["out", "no-out"])
def test_a_scratch_name_beside_out_that_is_a_link_is_never_followed(place, which, exists, force):
    out, elsewhere = place / "out", place / "elsewhere"
    (elsewhere / files.MANIFEST).write_bytes(files.manifest({"victim.txt": b"keep me too"}))
    before = outside(place)
    if not exists:
        shutil.rmtree(out)
    (place / f".out.stackcad-{which}").symlink_to(elsewhere)
    files.commit(out, NEW, force=force)
    assert not out.is_symlink() and out.is_dir() and tree(out) == references(place)[1]
    assert outside(place) == before and not (place / f".out.stackcad-{which}").is_symlink()


def test_a_scratch_name_inside_out_that_leads_to_its_parent_is_ignored(place):
    """``OUT/....stackcad-new`` names the folder ``..``: recovering it would recover OUT's parent."""
    (place / files.MANIFEST).write_bytes(files.manifest({"victim.txt": b"keep me"}))  # the parent as a build
    plant(place, [], {})  # ... with an in-place commit that would remove it
    (place / "out" / "....stackcad-new").mkdir()
    (place / "out" / ".link.stackcad-old").mkdir()
    (place / "out" / "link").symlink_to(place / "elsewhere")
    before = outside(place)
    files.commit(place / "out", NEW, force=True)
    assert outside(place) == before and (place / ".stackcad-new").is_dir()
    assert not (place / "out" / "....stackcad-new").exists() and not (place / "out" / ".link.stackcad-old").exists()


PLANTS = ["../victim.txt", "../elsewhere/victim.txt", "link/victim.txt"]


def test_a_planted_scratch_deletes_nothing_outside_through_the_cli(tmp_path):
    out = tmp_path / "out"
    demo_job().save(out)
    (tmp_path / "victim.txt").write_text("keep me")
    (tmp_path / "elsewhere").mkdir()
    (tmp_path / "elsewhere" / "victim.txt").write_text("keep me too")
    (out / "link").symlink_to(tmp_path / "elsewhere")
    plant(out, [*PLANTS, str(tmp_path / "victim.txt")])
    before = outside(tmp_path)
    refused = build(CASE, "-o", out)  # the link is not stackcad's: refused, and nothing deleted
    assert refused.exit_code == EXIT_ERROR and "link" in refused.output and "internal" not in refused.output
    assert outside(tmp_path) == before
    plant(out, [*PLANTS, str(tmp_path / "victim.txt")])
    result = build(CASE, "-o", out, "--force")
    assert result.exit_code == EXIT_OK, result.output
    assert outside(tmp_path) == before and (out / "job.json").is_file() and (out / "link").is_symlink()


def test_a_planted_scratch_deletes_nothing_outside_through_job_save(place):
    out = place / "out"
    (out / "link").symlink_to(place / "elsewhere")
    plant(out, [*PLANTS, str(place / "victim.txt")])
    before = outside(place)
    with pytest.raises(OutputError, match="link/"):
        demo_job().save(out)
    assert outside(place) == before
    demo_job().save(out, force=True)
    assert outside(place) == before and (out / "job.json").is_file()


# -- issue 26 item 4: never write through a link ------------------------------------------------
@pytest.mark.parametrize("force", [False, True], ids=["plain", "force"])
def test_a_linked_subfolder_is_never_written_through(place, force):
    out, before = place / "out", outside(place)
    shutil.rmtree(out / "sub")
    (out / "sub").symlink_to(place / "elsewhere" / "sub")
    match = r"sub is a link where stackcad writes the folder of sub/y.txt.*remove the link" if force else "sub/"
    with pytest.raises(OutputError, match=match):
        files.commit(out, NEW, force=force)
    assert outside(place) == before and not list((place / "elsewhere" / "sub").iterdir())


def test_a_link_at_a_file_name_is_replaced_as_a_link(place):
    out, before = place / "out", outside(place)
    (out / "job.json").unlink()
    (out / "job.json").symlink_to(place / "elsewhere" / "victim.txt")
    (out / "kept.csv").symlink_to(place / "victim.txt")
    files.commit(out, NEW, force=True, keep=["kept.csv"])
    assert outside(place) == before
    assert not (out / "job.json").is_symlink() and (out / "job.json").read_bytes() == b"new job"
    assert "kept.csv" not in json.loads((out / files.MANIFEST).read_text()).get("kept", {})


def test_a_linked_machine_subfolder_through_the_cli(tmp_path):
    out = tmp_path / "out"
    (tmp_path / "elsewhere").mkdir()
    out.mkdir()
    (out / "lightburn-co2").symlink_to(tmp_path / "elsewhere")
    for args in ([], ["--force"]):
        result = build(CASE, "-o", out, "--machine", "uls-vls3.50,lightburn-co2", *args)
        assert result.exit_code == EXIT_ERROR and "lightburn-co2" in result.output, result.output
        assert "internal" not in result.output and not list((tmp_path / "elsewhere").iterdir())


def test_paths_the_caller_gives_must_stay_inside():
    with pytest.raises(OutputError, match=r"'\.\./x' is not a path inside it"):
        files.commit("unused", {"../x": b""})


# -- issue 26 item 3: one build at a time per folder ---------------------------------------------
HOLD = "import sys, time\nfrom stackcad.export.folderlock import locked\nwith locked(sys.argv[1]):\n" \
       "    print('held', flush=True)\n    time.sleep(float(sys.argv[2]))\n"


def _holder(out: Path, seconds: float) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, "-c", HOLD, str(out), str(seconds)], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "held"
    return proc


def test_the_lock_names_its_holder_and_goes_with_it(tmp_path):
    out = tmp_path / "out"
    holder = _holder(out, 30)
    try:
        with pytest.raises(OutputError, match=rf"another build \(pid {holder.pid}\) is writing it"):
            with locked(out, wait=False):
                pass
    finally:
        holder.send_signal(signal.SIGKILL)  # kill -9: the system lets go of the lock
        holder.wait()
    assert lock_path(out).exists()  # left by the killed build, taken over by the next
    with locked(out, wait=False):
        with locked(out, wait=False):  # the same build again: reentrant
            assert lock_path(out).read_text().strip() == str(os.getpid())
    assert not lock_path(out).exists() and sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_build_waits_for_the_holder_and_says_so(tmp_path):
    out, said = tmp_path / "out", []
    holder = _holder(out, 0.5)
    start = time.monotonic()
    with locked(out, say=said.append):
        waited = time.monotonic() - start
    holder.wait()
    assert said == [f"waiting for another build into {out}/ (pid {holder.pid}) to finish"] and waited > 0.2


def test_a_link_at_the_lock_name_is_removed_not_followed(tmp_path):
    (tmp_path / "victim.txt").write_text("keep me")
    lock_path(tmp_path / "out").symlink_to(tmp_path / "victim.txt")
    with locked(tmp_path / "out"):
        pass
    lock_path(tmp_path / "out").hardlink_to(tmp_path / "victim.txt")  # a second name of your file
    with locked(tmp_path / "out"):
        pass
    assert (tmp_path / "victim.txt").read_text() == "keep me" and not lock_path(tmp_path / "out").exists()


SLOW = "import time\n\ntime.sleep(1)\n"
"""A model that takes a second and then has no Stack: the first build holds the folder for
that second without the cost of a compile in a second process."""


def test_two_builds_into_one_folder_take_turns(tmp_path):
    model = tmp_path / "slow.py"
    model.write_text(SLOW)
    out = tmp_path / "out"
    first = subprocess.Popen([sys.executable, "-m", "stackcad.cli", "build", str(model), "-o", str(out)],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lock, deadline = lock_path(out), time.monotonic() + 60
    while not (lock.exists() and lock.read_text().strip() == str(first.pid)):
        assert first.poll() is None and time.monotonic() < deadline, "the first build never took the lock"
        time.sleep(0.01)
    busy = build(CASE, "-o", out, "--no-wait")
    assert busy.exit_code == EXIT_ERROR and f"another build (pid {first.pid}) is writing it" in busy.output
    second = build(CASE, "-o", out)
    assert second.exit_code == EXIT_OK, second.output
    assert f"waiting for another build into {out}/ (pid {first.pid}) to finish" in second.output
    assert first.wait(60) == EXIT_ERROR and "Stack" in first.stdout.read()  # it ran its second, then stopped
    doc = json.loads((out / files.MANIFEST).read_text())  # one whole build: every listed file, as listed
    assert {p for p in tree(out) if p != files.MANIFEST} == set(doc["files"])
    assert all(files.sha256((out / rel).read_bytes()) == digest for rel, digest in doc["files"].items())
    assert not lock.exists()


# -- issue 26 item 5: the in-place commit killed at any step ---------------------------------------
KILL_STEPS = [(os, "mkdir"), (os, "replace"), (os, "rename"), (os, "unlink"), (os, "rmdir"), (shutil, "rmtree"),
              (Path, "write_bytes")]


def _commit_killed_at(target: Path, step: int | None) -> int:
    """Commit NEW into ``target`` in place (a file of yours is there) in a child process that
    kills itself with SIGKILL at call ``step`` of KILL_STEPS; the number of calls made."""
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child
        try:
            os.close(read)
            calls = [0]
            for owner, attr in KILL_STEPS:
                real = getattr(owner, attr)

                def counted(*args, _real=real, **kwargs):
                    calls[0] += 1
                    if calls[0] == step:
                        os.kill(os.getpid(), signal.SIGKILL)
                    return _real(*args, **kwargs)

                setattr(owner, attr, counted)
            files.commit(target, NEW, force=True)
            os.write(write, str(calls[0]).encode())
        finally:
            os._exit(0)
    os.close(write)
    _, status = os.waitpid(pid, 0)
    made = os.read(read, 32).decode()
    os.close(read)
    if step is not None and not made:
        assert os.WIFSIGNALED(status) and os.WTERMSIG(status) == signal.SIGKILL
    return int(made) if made else step


def test_the_in_place_commit_killed_at_any_step_is_finished_by_the_next_build(tmp_path):
    old, new = references(tmp_path)
    (probe := tmp_path / "probe" / "out").parent.mkdir()
    files.commit(probe, OLD)
    (probe / "mine.txt").write_text("mine")
    total = _commit_killed_at(probe, None)
    assert total >= 15
    for k in range(1, total + 1):
        target = tmp_path / f"run{k}" / "out"
        files.commit(target, OLD)
        (target / "mine.txt").write_text("mine")
        _commit_killed_at(target, k)
        now = {rel: data for rel, data in tree(target).items() if not rel.startswith(".stackcad-new/")}
        assert now.pop("mine.txt") == b"mine"
        scratch_done = (target / ".stackcad-new" / files.MANIFEST).is_file()
        assert now in (old, new) or scratch_done, f"step {k} of {total}: neither build, and nothing to finish it"
        new_in = all(now.get(rel) == data for rel, data in new.items() if rel != files.MANIFEST)
        old_there = all(rel in now and now[rel] in (data, new.get(rel)) for rel, data in old.items() if rel != files.MANIFEST)
        assert new_in or old_there, f"step {k}: files of the old build gone before the new one is in"
        files.commit(target, NEW, force=True)  # the next build
        now = tree(target)
        assert now.pop("mine.txt") == b"mine" and now == new, f"step {k}: the next build did not finish"
        assert sorted(p.name for p in target.parent.iterdir()) == ["out"], f"step {k}: left beside"


# -- issue 27 item 4: the folder keeps its mode ------------------------------------------------------
def test_the_folder_keeps_its_mode_group_and_setgid_bit(place):
    out = place / "out"
    gid = 4242 if os.geteuid() == 0 else os.getgid()
    os.chown(out, -1, gid)
    os.chmod(out, 0o2770)
    files.commit(out, {**NEW, "deeper/z.txt": b"z"})
    assert stat.S_IMODE(out.stat().st_mode) == 0o2770 and out.stat().st_gid == gid
    assert (out / "deeper").stat().st_gid == gid  # the setgid bit took effect before the files went in
    assert tree(out) != {} and (out / "b.svg").read_bytes() == b"only new"


def test_a_read_only_folder_is_refused(place):
    out = place / "out"
    before = tree(out)
    os.chmod(out, 0o555)
    try:
        with pytest.raises(OutputError, match=r"out/: it is read-only \(mode 555\): make it writable"):
            files.commit(out, NEW)
        result = build(CASE, "-o", out)
        assert result.exit_code == EXIT_ERROR and "read-only" in result.output
    finally:
        os.chmod(out, 0o755)
    assert tree(out) == before


def test_a_lock_left_inside_the_folder_is_not_a_file_of_yours(place):
    out = place / "out"
    (out / ".b.stackcad-lock").write_text("12345\n")  # a subfolder's build, killed
    files.commit(out, NEW)
    (out / ".c.stackcad-lock").write_text("my notes, under a name like a lock's\n" * 3)
    with pytest.raises(OutputError, match=r"\.c\.stackcad-lock"):
        files.commit(out, NEW)


def test_a_lock_that_cannot_be_made_is_a_message(tmp_path):
    (tmp_path / "file").write_text("")
    result = build(CASE, "-o", tmp_path / "file" / "deeper" / "out")  # nothing to lock: the folder is refused
    assert result.exit_code == EXIT_ERROR and "is a file, not a folder" in result.output, result.output
    lock_path(tmp_path / "out").mkdir()  # a folder of yours at the lock's name
    result = build(CASE, "-o", tmp_path / "out")
    assert result.exit_code == EXIT_ERROR and ".out.stackcad-lock" in result.output and "internal" not in result.output


def test_a_manifest_naming_a_file_outside_is_never_read(place):
    out = place / "out"
    os.mkfifo(place / "elsewhere" / files.MANIFEST)  # reading it would hang the build
    doc = json.loads((out / files.MANIFEST).read_text())
    doc["files"]["../elsewhere/.stackcad.json"] = "0" * 64
    (out / files.MANIFEST).write_text(json.dumps(doc))
    files.commit(out, NEW)
    assert tree(out) == references(place)[1]
