"""Output file names, and writing a folder of outputs all at once or not at all.

Writers render into memory; :func:`commit` then writes every file into a temporary
directory beside the target and only moves them into place once all are on disk. A
writer that fails, or a full disk, leaves the target as it was (DESIGN.md: a failed
build writes no files).
"""

from __future__ import annotations

import glob
import os
import re
import shutil
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from ..job.pens import PenSet

_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")
TABLE = "settings.csv"
"""Kind (and file suffix) of the settings table written beside every set."""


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


def commit(directory: Path, outputs: dict[str, bytes], name: str) -> list[Path]:
    """Write ``outputs`` (file name -> bytes) into ``directory`` atomically, file by file.

    Files of an earlier build of the same ``name`` (``<name>.stage*``) that this build does
    not write are removed, so a stale set 3 cannot be run after a job shrank to two sets.

    Returns:
        The paths written, in the order of ``outputs``.
    """
    directory = Path(directory)
    directory.parent.mkdir(parents=True, exist_ok=True)
    # Beside the target, so the final moves are renames within one file system.
    scratch = Path(tempfile.mkdtemp(prefix=f".{directory.name}.", dir=directory.parent))
    try:
        for file_name, data in outputs.items():
            (scratch / file_name).write_bytes(data)
        directory.mkdir(exist_ok=True)
        for old in directory.glob(f"{glob.escape(name)}.stage*"):
            if old.name not in outputs and old.is_file():
                old.unlink()
        for file_name in outputs:
            os.replace(scratch / file_name, directory / file_name)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return [directory / file_name for file_name in outputs]
