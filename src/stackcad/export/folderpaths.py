"""What may be written where in an output folder: paths that stay inside it, folders that
are real folders (never links), and the folder's own mode and owner.

A path named by a manifest, or by scratch state found on disk, is checked here before
anything is moved or removed: relative, without ``..``, and below real folders only.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from ..errors import OutputError
from .folderlock import shown


def inside(rel) -> bool:
    """A relative path that stays inside its folder: no ``..``, no absolute path or drive."""
    if not isinstance(rel, str) or not rel or "\\" in rel or "\0" in rel or rel.startswith("/") or rel[1:2] == ":":
        return False
    return all(part not in ("", ".", "..") for part in rel.split("/"))


def real_dirs(root: Path, rel: str) -> bool:
    """Every folder above ``rel`` inside ``root`` is a real folder or missing (no link)."""
    path = root
    for part in rel.split("/")[:-1]:
        path = path / part
        if path.is_symlink() or (path.exists() and not path.is_dir()):
            return False
    return True


def real_file(root: Path, rel: str) -> bool | None:
    """``root/rel`` is a real file (True), missing (None), or something else (False)."""
    path = root / rel
    if not real_dirs(root, rel):
        return False
    if not path.exists() and not path.is_symlink():
        return None
    return path.is_file() and not path.is_symlink()


def check_writable(directory) -> None:
    """A folder the user made read-only is theirs to open: refused, not replaced."""
    root = Path(directory)
    if root.is_dir():
        mode = stat.S_IMODE(root.stat().st_mode)
        if not mode & 0o222 or not os.access(root, os.W_OK):
            raise OutputError(
                f"cannot write {shown(directory)}: it is read-only (mode {mode:o}): make it writable "
                f"(chmod u+w) for stackcad to replace its files, or choose another folder"
            )


def can_keep_owner(root: Path) -> bool:
    """Whether a folder made beside ``root`` can take its owner and group (else: in place)."""
    if not hasattr(os, "geteuid") or os.geteuid() == 0:
        return True
    st = root.stat()
    return st.st_uid == os.geteuid() and (st.st_gid == os.getegid() or st.st_gid in os.getgroups())


def keep_mode(root: Path, new: Path) -> None:
    """``new`` takes ``root``'s owner, group and mode, setgid bit included."""
    st = root.stat()
    if hasattr(os, "chown"):
        now = new.stat()
        if (now.st_uid, now.st_gid) != (st.st_uid, st.st_gid):
            os.chown(new, st.st_uid if os.geteuid() == 0 else -1, st.st_gid)
    os.chmod(new, stat.S_IMODE(st.st_mode))
