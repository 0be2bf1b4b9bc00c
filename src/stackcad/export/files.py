"""Output file names, and the output folder as one unit: stackcad owns what it writes.

Every folder stackcad writes holds a manifest, ``.stackcad.json``: the model and stack it was
built from, every file written and its sha256. :func:`commit` writes a new build into a
folder:

- **Only stackcad's files are touched.** The folder may hold only the files of its
  manifest, unchanged. Anything else (your own files, or a file stackcad wrote that you
  have changed since, where the new build would replace it) is refused with an
  :class:`~stackcad.errors.OutputError` listing them; ``force=True`` (``--force``) goes on:
  they stay, and one of the same name as a new file is replaced.
- **Nothing stale.** The new build replaces exactly the manifest's files and removes those
  it does not write. A file stackcad wrote that you changed, and that the new build does
  not write, is kept (it is yours now) and recorded as kept; so are the files the caller
  names in ``keep`` (a measurement file that holds your results).
- **Nothing half-written.** The whole new folder is written beside the old one
  (``.<name>.stackcad-new``), its manifest last, then swapped in: one atomic exchange on
  Linux (``renameat2``), else two renames. After a crash at any point the folder is the
  complete old build or the complete new one (with two renames, for an instant between
  them, the old build waits under ``.<name>.stackcad-old``); the next commit into the folder
  finishes or undoes whatever a crash left. A folder that cannot be swapped (the current
  directory or one holding it, one holding files of yours, one in a folder stackcad may not
  write, one whose owner or group a new folder could not take) is committed in place: the
  new files go into ``.stackcad-new`` inside it, manifest last, then are moved in, and only
  then are the old ones removed; a crash once that manifest is written is rolled forward
  by the next commit.
- **Nothing outside the folder.** Scratch state found on disk is never trusted: the old
  files to remove are found again from the files present, every path a scratch manifest
  names must lie inside the folder (else it is refused by name), and a link at a scratch
  name is removed as a link. Files go only into real folders: a link where a folder goes
  is refused by name, with or without ``force``; a link at a file's name is replaced as
  a link (export.folderpaths).
- **One build at a time** (export.folderlock): a lock beside the folder, held for the
  whole commit; a second build waits for it.
- **The folder stays yours.** The new folder takes the old one's mode, group and setgid
  bit before any file goes in; a folder made read-only is refused, not replaced.

Writers render into memory first (export.outputs), so a failing writer writes nothing.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import re
import shutil
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Iterable, Mapping

from ..errors import OutputError
from .folderlock import is_lock, locked
from .folderlock import shown as _shown
from .folderpaths import can_keep_owner, check_writable, inside, keep_mode, real_dirs, real_file

if TYPE_CHECKING:
    from ..job.pens import PenSet

_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")
TABLE = "settings.csv"
"""Kind (and file suffix) of the settings table written beside every set."""
MANIFEST = ".stackcad.json"
"""The manifest of an output folder: what stackcad wrote there."""
MANIFEST_FORMAT = "stackcad.output"
_INSIDE = ".stackcad-new"
"""Scratch folder inside a folder committed in place."""
_BESIDE = re.compile(r"\.(.+)\.stackcad-(new|old)")


def safe_name(name: str) -> str:
    """``name`` usable as a file stem on every system (runs of other characters become ``-``)."""
    return _UNSAFE.sub("-", name).strip(".-") or "job"


def stem(name: str, pen_set: "PenSet") -> str:
    """``<name>.stage<s>.set<k>``: the files of one pen set share it."""
    return f"{name}.stage{pen_set.stage_number}.set{pen_set.number}"


def set_files(name: str, pen_set: "PenSet", formats: list[str]) -> dict[str, str]:
    """The files of one pen set, file name -> kind (a format, or ``TABLE``), in writing order."""
    base = stem(name, pen_set)
    return {f"{base}.{kind}": kind for kind in [*formats, TABLE]}


# -- the manifest ------------------------------------------------------------------------


def sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def manifest(
    files: Mapping[str, bytes],
    *,
    name: str | None = None,
    model: str | None = None,
    stack: str | None = None,
    kept: Mapping[str, str] | None = None,
) -> bytes:
    """The manifest of a folder holding ``files`` (relative path -> bytes), as bytes.

    ``kept``: files of the folder carried over as they were (path -> sha256). No dates:
    the same build gives the same manifest.
    """
    doc: dict = {"format": MANIFEST_FORMAT, "version": 1, "name": name, "model": model, "stack": stack}
    doc["files"] = {path: sha256(files[path]) for path in sorted(files)}
    if kept:
        doc["kept"] = dict(sorted(kept.items()))
    return (json.dumps(doc, indent=1) + "\n").encode("utf-8")


def nested(folder: str, outputs: Mapping[str, bytes], **info) -> dict[str, bytes]:
    """``outputs`` moved into the subfolder ``folder``, with that subfolder's own manifest
    (``info``: name, model, stack), for a build that writes several folders at once."""
    out = {f"{folder}/{path}": data for path, data in outputs.items()}
    out[f"{folder}/{MANIFEST}"] = manifest(outputs, **info)
    return out


def _read_manifest(path: Path) -> dict | None:
    try:
        doc = json.loads(path.read_bytes())
    except (OSError, ValueError):
        return None
    if not isinstance(doc, dict) or doc.get("format") != MANIFEST_FORMAT or not isinstance(doc.get("files"), dict):
        return None
    if not isinstance(doc.get("kept", {}), dict):
        return None
    return doc


# -- what a folder holds -----------------------------------------------------------------


@dataclass
class Survey:
    """What an output folder holds now, against its manifest (paths relative, with ``/``)."""

    exists: bool = False
    owned: dict[str, str] = field(default_factory=dict)
    """stackcad's files, unchanged since it wrote them: path -> sha256."""
    changed: list[str] = field(default_factory=list)
    """stackcad's files changed since it wrote them, or kept by an earlier build: yours now."""
    foreign: list[str] = field(default_factory=list)
    """Files stackcad did not write (folders end with ``/``)."""


def survey(directory: str | Path) -> Survey:
    """Sort the files of ``directory`` into stackcad's own, changed since, and foreign."""
    root = Path(directory)
    if not root.exists() and not root.is_symlink():
        above = next((p for p in Path(os.path.abspath(root)).parents if p.exists()), None)
        if above is not None and not above.is_dir():
            raise OutputError(f"cannot write {_shown(directory)}: {above} is a file, not a folder: choose a folder")
        return Survey()
    if not root.is_dir():
        raise OutputError(f"cannot write {_shown(directory)}: it is a file, not a folder: choose a folder to write")
    doc = _read_manifest(root / MANIFEST)
    listed: dict[str, str] = dict(doc["files"]) if doc else {}
    kept: set[str] = set(doc.get("kept", {})) if doc else set()
    for rel in [r for r in listed if r.endswith("/" + MANIFEST) and inside(r) and real_file(root, r)]:
        inner = _read_manifest(root / rel)  # a subfolder rebuilt on its own speaks for itself
        if inner is not None:
            sub = rel[: -len(MANIFEST)]
            listed = {k: v for k, v in listed.items() if not k.startswith(sub) or k == rel}
            listed.update({sub + k: v for k, v in inner["files"].items()})
            kept |= {sub + k for k in inner.get("kept", {})}
    out = Survey(exists=True)
    known_dirs = {"/".join(p.split("/")[:k]) for p in [*listed, *kept] for k in range(1, p.count("/") + 1)}
    for folder, dirs, names in os.walk(root):
        base = Path(folder).relative_to(root).as_posix()
        prefix = "" if base == "." else base + "/"
        if prefix and not dirs and not names and prefix[:-1] not in known_dirs:
            out.foreign.append(prefix)
        for n in sorted(names) + sorted(d for d in dirs if os.path.islink(os.path.join(folder, d))):
            rel, path = prefix + n, os.path.join(folder, n)
            if (rel == MANIFEST and doc is not None) or (is_lock(path) and not os.path.islink(path)):
                continue
            if os.path.islink(path) or not os.path.isfile(path) or (rel not in listed and rel not in kept):
                out.foreign.append(rel + ("/" if os.path.isdir(path) else ""))
            elif rel in kept:
                out.changed.append(rel)
            else:
                digest = sha256(Path(path).read_bytes())
                if digest == listed[rel] or rel.endswith("/" + MANIFEST):
                    out.owned[rel] = digest
                else:
                    out.changed.append(rel)
        walk = []
        for d in sorted(dirs):
            if os.path.islink(os.path.join(folder, d)):
                continue
            if prefix + d in known_dirs:
                walk.append(d)
            else:  # a folder stackcad never wrote into: yours, whole (not walked: it may be big)
                out.foreign.append(prefix + d + "/")
        dirs[:] = walk
    out.foreign = _collapse(out.foreign, [*out.owned, *out.changed])
    return out


def _collapse(foreign: list[str], ours: list[str]) -> list[str]:
    """A folder that holds nothing of stackcad's is listed once (``notes/``), not file by file."""
    mine = {"/".join(p.split("/")[:k]) for p in ours for k in range(1, p.count("/") + 1)}
    out: dict[str, None] = {}
    for path in foreign:
        parts = path.rstrip("/").split("/")
        top = next((k for k in range(1, len(parts)) if "/".join(parts[:k]) not in mine), None)
        out["/".join(parts[:top]) + "/" if top else path] = None
    return list(out)


def precheck(directory: str | Path, force: bool = False) -> Survey:
    """Finish what a crash left, then refuse a folder holding files stackcad did not write
    (unless ``force``): before a long compile, what ``commit`` will refuse anyway."""
    try:
        with locked(directory):
            recover(directory)
            found = survey(directory)
            check_writable(directory)
    except OSError as e:
        raise OutputError(f"cannot write {_shown(directory)}: {_why(e)}") from None
    if found.foreign and not force:
        raise _refusal(directory, found.foreign, [])
    return found


def _refusal(directory, foreign: list[str], changed: list[str]) -> OutputError:
    items = [*foreign, *(f"{c} (changed since stackcad wrote it)" for c in changed)]
    listed = ", ".join(items[:8]) + (f" and {len(items) - 8} more" if len(items) > 8 else "")
    return OutputError(
        f"cannot write {_shown(directory)}: it holds files stackcad did not write ({len(items)}): {listed}: "
        f"move {'them' if len(items) > 1 else 'it'} away or choose another folder; "
        f"--force (force=True) writes beside {'them' if len(items) > 1 else 'it'} and replaces any of the same name"
    )


# -- the commit ----------------------------------------------------------------------------


def commit(
    directory: str | Path,
    outputs: Mapping[str, bytes],
    name: str | None = None,
    *,
    force: bool = False,
    keep: Iterable[str] = (),
    model: str | None = None,
    stack: str | None = None,
) -> list[Path]:
    """Make ``directory`` hold exactly ``outputs`` (relative path -> bytes) and its manifest.

    Args:
        directory: the output folder, created if needed.
        outputs: every file of the new build; paths may name subfolders (``a/job.json``).
        name: the job's file stem, for the manifest.
        force: go on even if the folder holds files stackcad did not write.
        keep: files of the folder to carry over as they are (never overwritten or removed).
        model, stack: where the build came from, for the manifest.

    Returns:
        The paths written, in the order of ``outputs``.

    Raises:
        OutputError: files stackcad did not write are in the way (without ``force``), a
            link is where a folder goes, the folder is read-only, or the system refused
            (the message names ``directory`` and the cause).
    """
    keep = [k for k in keep if k not in outputs]
    unsafe = next((rel for rel in [*outputs, *keep] if not inside(rel)), None)
    if unsafe is not None:
        raise OutputError(f"cannot write {_shown(directory)}: {unsafe!r} is not a path inside it: "
                          f"name files relative to the folder, without '..'")
    try:
        with locked(directory):  # waits for another build into the folder
            recover(directory)
            root = Path(directory).resolve()
            found = survey(directory)
            check_writable(directory)
            blocking = [c for c in found.changed if c in outputs]
            foreign = [f for f in found.foreign if f not in keep]
            if (foreign or blocking) and not force:
                raise _refusal(directory, foreign, blocking)
            mine = [k for k in keep if real_file(root, k)]  # a link at a kept name is not carried
            carry = sorted({*(c for c in found.changed if c not in outputs), *mine})
            kept = {rel: sha256((root / rel).read_bytes()) for rel in carry}
            doc = manifest(outputs, name=name, model=model, stack=stack, kept=kept)
            in_place = found.exists and (found.foreign or _holds_cwd(root) or not os.access(root.parent, os.W_OK)
                                         or not can_keep_owner(root))
            if in_place:
                _check_clashes(directory, root, outputs)
                _commit_in_place(directory, root, outputs, doc)
            else:
                _commit_beside(root, outputs, doc, carry if found.exists else [])
    except OSError as e:
        raise OutputError(f"cannot write {_shown(directory)}: {_why(e)}") from None
    return [Path(directory) / rel for rel in outputs]


def _commit_beside(root: Path, outputs: Mapping[str, bytes], doc: bytes, carry: list[str]) -> None:
    """The whole new folder beside ``root``, then swapped in."""
    new, old = _beside(root, "new"), _beside(root, "old")
    root.parent.mkdir(parents=True, exist_ok=True)
    new.mkdir()
    try:
        if root.exists():
            keep_mode(root, new)  # before any file: a setgid folder's group reaches them
        _write_all(new, outputs)
        for rel in carry:
            _link_or_copy(root / rel, new / rel)
        _write_marker(new, doc)
        if not root.exists():
            os.rename(new, root)
        elif _exchange(new, root):
            _discard(new)  # the old build, now
        else:
            os.rename(root, old)
            try:
                os.rename(new, root)
            except Exception:
                os.rename(old, root)
                raise
            _discard(old)
    except Exception:
        if root.exists() or not old.exists():  # else both wait for ``recover``: the rollback failed
            _discard(new)
        raise


def _commit_in_place(directory, root: Path, outputs: Mapping[str, bytes], doc: bytes) -> None:
    """New files into ``root/.stackcad-new`` (the manifest last), then moved in (``_roll_forward``)."""
    scratch = root / _INSIDE
    scratch.mkdir()
    try:
        _write_all(scratch, outputs)
        _write_marker(scratch, doc)
    except Exception:
        _discard(scratch)
        raise
    _roll_forward(directory, root)


def _roll_forward(directory, root: Path) -> None:
    """Finish an in-place commit whose scratch folder holds its manifest (idempotent).

    Nothing the scratch folder says is trusted as a list of what to remove: the old files
    to remove are found again (``survey``: stackcad's own, unchanged, real files of the
    folder), and every file moved in must be a safe path, a real file whose hash the
    manifest gives, going into real folders of ``root``. New files go in first and old ones
    out after, so a crash leaves the old build with some files already replaced, and the
    next commit finishes the move.
    """
    scratch = root / _INSIDE
    new = _read_manifest(scratch / MANIFEST)
    listed = [*new["files"], *new.get("kept", {})]
    bad = next((rel for rel in listed if not inside(rel) or not real_dirs(scratch, rel)), None)
    if bad is None:
        bad = next((rel for rel in new["files"] if real_file(scratch, rel) is False), None)
    if bad is not None:
        raise OutputError(
            f"cannot write {_shown(directory)}: {_INSIDE}/ inside it was not left by stackcad (its manifest "
            f"names {bad!r}, not a file of the folder): remove {_INSIDE}/ and build again"
        )
    moves = [rel for rel in new["files"] if real_file(scratch, rel)]
    for rel in moves:
        if sha256((scratch / rel).read_bytes()) != new["files"][rel]:
            raise OutputError(
                f"cannot write {_shown(directory)}: {_INSIDE}/{rel} inside it is not the file its manifest "
                f"names: remove {_INSIDE}/ and build again"
            )
        _check_clashes(directory, root, [rel])
    stale = sorted(rel for rel in set(survey(root).owned) - set(new["files"]) if not rel.startswith(_INSIDE + "/"))
    for rel in moves:
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        os.replace(scratch / rel, root / rel)
    for rel in stale:
        if real_dirs(root, rel):
            (root / rel).unlink(missing_ok=True)
            _prune(root, rel)
    os.replace(scratch / MANIFEST, root / MANIFEST)
    _discard(scratch)


def recover(directory: str | Path) -> None:
    """Finish or undo what a crashed commit into ``directory`` left (nothing if none did).

    A link at a scratch name is removed as a link, never followed; a scratch folder
    beside the folder is removed whole or renamed into place as a unit.
    """
    root = Path(directory).resolve()
    new, old = _beside(root, "new"), _beside(root, "old")
    for path in (new, old, root / _INSIDE):
        if path.is_symlink():
            path.unlink()
    if root.is_dir():
        _discard(new)
        _discard(old)
        scratch = root / _INSIDE
        if scratch.is_dir():
            if _read_manifest(scratch / MANIFEST) is not None:
                _roll_forward(directory, root)
            else:
                _discard(scratch)
        for child in list(root.iterdir()):  # a crash while writing a subfolder of this one
            m = _BESIDE.fullmatch(child.name)
            if m and inside(m.group(1)) and not (root / m.group(1)).is_symlink():
                recover(root / m.group(1))
            elif m:  # beside a link, or named to lead outside: never stackcad's
                _discard(child)
    elif not root.exists():
        if new.is_dir() and _read_manifest(new / MANIFEST) is not None:
            os.rename(new, root)
            _discard(old)
        elif old.is_dir():
            os.rename(old, root)
            _discard(new)
        else:
            _discard(new)


# -- helpers -------------------------------------------------------------------------------


def _check_clashes(directory, root: Path, outputs: Iterable[str]) -> None:
    """A folder of yours where a new file goes, a file of yours where it needs a folder, or a
    link where it needs a folder (never written through: it leads outside the folder)."""
    for rel in outputs:
        parts = Path(rel).parts
        for k in range(1, len(parts)):
            path = root.joinpath(*parts[:k])
            if path.is_symlink():
                raise OutputError(
                    f"cannot write {_shown(directory)}: {Path(*parts[:k]).as_posix()} is a link where stackcad "
                    f"writes the folder of {rel}, and stackcad never writes through a link: remove the link "
                    f"or choose another folder"
                )
        for k in range(1, len(parts) + 1):
            path = root.joinpath(*parts[:k])
            mid = k < len(parts)
            if (mid and path.exists() and not path.is_dir()) or (not mid and path.is_dir() and not path.is_symlink()):
                what = "a folder" if k == len(parts) else "a file"
                raise OutputError(
                    f"cannot write {_shown(directory)}: {Path(*parts[:k]).as_posix()} is {what} of yours where "
                    f"stackcad writes {rel}: move it away or choose another folder"
                )


def _write_all(folder: Path, outputs: Mapping[str, bytes]) -> None:
    for rel, data in outputs.items():
        path = folder / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)


def _write_marker(folder: Path, doc: bytes) -> None:
    """The manifest, last and whole: it marks the folder complete."""
    tmp = folder / (MANIFEST + ".tmp")
    tmp.write_bytes(doc)
    os.replace(tmp, folder / MANIFEST)


def _link_or_copy(src: Path, dst: Path) -> None:
    dst.parent.mkdir(parents=True, exist_ok=True)
    try:
        os.link(src, dst)
    except OSError:
        shutil.copy2(src, dst)


def _beside(root: Path, which: str) -> Path:
    return root.parent / f".{root.name}.stackcad-{which}"


def _discard(path: Path) -> None:
    """Remove a scratch folder, if there is one (a link as a link); a failure is left for
    the next commit."""
    try:
        if path.is_symlink():
            path.unlink()
        elif path.is_dir():
            shutil.rmtree(path)  # removes links inside as links, never following them
    except Exception:
        pass


def _prune(root: Path, rel: str) -> None:
    """Remove the folders ``rel`` leaves empty, up to ``root``."""
    parent = (root / rel).parent
    while parent != root and root in parent.parents:
        try:
            parent.rmdir()
        except OSError:
            return
        parent = parent.parent


def _holds_cwd(root: Path) -> bool:
    try:
        here = Path.cwd().resolve()
    except OSError:
        return False
    return here == root or root in here.parents


_RENAMEAT2 = []


def _exchange(a: Path, b: Path) -> bool:
    """Swap two folders in one atomic rename (Linux ``renameat2(RENAME_EXCHANGE)``); False
    where the system or the file system cannot (the caller then uses two renames)."""
    if not sys.platform.startswith("linux"):
        return False
    if not _RENAMEAT2:
        import ctypes

        try:
            fn = ctypes.CDLL(None, use_errno=True).renameat2
            fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
        except (AttributeError, OSError):
            fn = None
        _RENAMEAT2.append(fn)
    fn = _RENAMEAT2[0]
    if fn is None:
        return False
    import ctypes

    at_fdcwd, rename_exchange = -100, 2
    if fn(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP, errno.EOPNOTSUPP, errno.EPERM):
        return False
    raise OSError(err, os.strerror(err))


def _why(e: OSError) -> str:
    if e.strerror:
        return e.strerror[0].lower() + e.strerror[1:]
    return str(e) or type(e).__name__
