"""One build at a time per output folder: an exclusive lock on a file beside the folder.

:func:`locked` holds ``.<name>.stackcad-lock`` beside the folder (inside it, as
``.stackcad-lock``, when the folder's parent may not be written: such a folder is never
swapped, so the file stays put) while a build reads and writes the folder. A second build
waits, saying so once, or with ``wait=False`` fails with an
:class:`~stackcad.errors.OutputError` naming the holder's pid. The lock is the system's
(``flock``): a build killed with -9 lets go of it at once. The holder removes the file as it
lets go, and a waiter that then finds it gone takes a fresh one, so that two builds never
hold two files of the same name. The lock file is opened without following a link, and a
link, a second hard link or a pipe planted at its name is removed (only the name; what it
points to is never opened).

On systems without ``fcntl`` (Windows) no lock is taken.
"""

from __future__ import annotations

import errno
import os
import re
import stat
import sys
import threading
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterator

from ..errors import OutputError

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows
    fcntl = None

SUFFIX = ".stackcad-lock"
_NAME = re.compile(r"(\..+)?\.stackcad-lock")
_HELD: dict[str, list] = {}
"""Lock file -> [fd, depth, the lock between this process's threads, folders made for it]."""
_GUARD = threading.Lock()


def is_lock(path: str | Path) -> bool:
    """Whether the file at ``path`` is a build's lock (its name, and a pid or nothing in it),
    not a file of the folder."""
    try:
        return _NAME.fullmatch(Path(path).name) is not None and os.path.getsize(path) <= 32
    except OSError:
        return False


def lock_path(directory: str | Path) -> Path:
    """The lock file of the output folder ``directory`` (of the folder it leads to, if a link)."""
    root = Path(directory).resolve()
    parent = root.parent
    if root.is_dir() and parent.is_dir() and not os.access(parent, os.W_OK):
        return root / SUFFIX  # never swapped: committed in place
    return parent / f".{root.name}{SUFFIX}"


def _say(message: str) -> None:
    print(f"stackcad: {message}", file=sys.stderr, flush=True)


@contextmanager
def locked(directory: str | Path, wait: bool = True, say: Callable[[str], None] | None = None) -> Iterator[None]:
    """Hold the output folder ``directory`` for this build (reentrant in one thread).

    Args:
        directory: the output folder (it need not exist yet).
        wait: wait for another build holding it; False raises at once. Defaults to True.
        say: told once, when this build has to wait. Defaults to a line on stderr.

    Raises:
        OutputError: ``wait`` is False and another build holds the folder (its pid named),
            or the lock file's name is taken by a folder.
    """
    if fcntl is None:  # pragma: no cover - Windows
        yield
        return
    path = lock_path(directory)
    with _GUARD:
        entry = _HELD.setdefault(str(path), [None, 0, threading.RLock(), []])
    if not entry[2].acquire(blocking=wait):
        raise _busy(directory, os.getpid())
    try:
        if entry[1] == 0:
            try:
                entry[3] = _make_parents(path.parent)
                entry[0] = None if entry[3] is None else _acquire(path, directory, wait, say or _say)
            except OSError as e:
                why = (e.strerror or type(e).__name__).lower()
                raise OutputError(f"cannot write {shown(directory)}: {why} ({path.name})") from None
        entry[1] += 1
        try:
            yield
        finally:
            entry[1] -= 1
            if entry[1] == 0 and entry[0] is not None:
                _release(path, entry[0], entry[3])
                entry[0], entry[3] = None, []
    finally:
        entry[2].release()


def _acquire(path: Path, directory, wait: bool, say: Callable[[str], None]) -> int:
    said = False
    while True:
        fd, writable = _open(path, directory)
        try:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                if not wait:
                    raise _busy(directory, _holder(fd)) from None
                if not said:
                    holder = _holder(fd)
                    say(f"waiting for another build into {shown(directory)}"
                        + (f" (pid {holder})" if holder else "") + " to finish")
                    said = True
                fcntl.flock(fd, fcntl.LOCK_EX)
            if _same_file(fd, path):
                if writable:
                    os.ftruncate(fd, 0)
                    os.pwrite(fd, f"{os.getpid()}\n".encode("ascii"), 0)
                    return fd
                os.unlink(path)  # someone else's, left behind: held, so safe to replace
        except BaseException:
            os.close(fd)
            raise
        os.close(fd)  # the holder removed it as it let go: take a fresh one


def _open(path: Path, directory) -> tuple[int, bool]:
    """The lock file, opened as a real file (never through a link); created if missing."""
    flags = os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    for attempt in range(3):
        try:
            try:
                fd, writable = os.open(path, flags | os.O_RDWR, 0o666), True
            except PermissionError:  # another user's lock file: read it, lock it, replace it
                fd, writable = os.open(path, flags | os.O_RDONLY), False
        except OSError as e:
            if e.errno == errno.ELOOP and attempt < 2:  # a link at the lock's name: removed, never followed
                os.unlink(path)
                continue
            if e.errno == errno.EISDIR:
                break
            raise
        st = os.fstat(fd)
        if stat.S_ISREG(st.st_mode) and st.st_nlink == 1:
            return fd, writable
        os.close(fd)
        os.unlink(path)  # a pipe or a second name of some other file: only the name goes
    raise OutputError(
        f"cannot write {shown(directory)}: {path} is in the way of stackcad's lock file: "
        f"remove it or choose another folder"
    )


def _holder(fd: int) -> int | None:
    try:
        return int(os.pread(fd, 32, 0).decode("ascii").strip())
    except (OSError, ValueError, UnicodeDecodeError):
        return None


def _same_file(fd: int, path: Path) -> bool:
    try:
        now = os.lstat(path)
    except FileNotFoundError:
        return False
    st = os.fstat(fd)
    return (st.st_dev, st.st_ino) == (now.st_dev, now.st_ino)


def _release(path: Path, fd: int, made: list[Path]) -> None:
    try:
        if _same_file(fd, path):
            os.unlink(path)
    except OSError:
        pass
    finally:
        os.close(fd)
    for folder in made:  # made only to hold the lock (a build that wrote nothing)
        try:
            folder.rmdir()
        except OSError:
            break


def _make_parents(folder: Path) -> list[Path] | None:
    """Create ``folder`` and any missing above it; the ones made, deepest first (None: a
    file is in the way, so nothing can be written there and there is nothing to lock)."""
    missing = []
    while not folder.exists() and not folder.is_symlink() and folder != folder.parent:
        missing.append(folder)
        folder = folder.parent
    if not folder.is_dir():
        return None
    for f in reversed(missing):
        f.mkdir(exist_ok=True)
    return missing


def _busy(directory, pid: int | None) -> OutputError:
    who = f"another build (pid {pid})" if pid else "another build"
    return OutputError(f"cannot write {shown(directory)}: {who} is writing it: wait for it to finish, "
                       f"or build without --no-wait to wait")


def shown(directory) -> str:
    """The folder as the user named it, ending in ``/``."""
    text = str(directory)
    return text if text.endswith(("/", os.sep)) else text + "/"
