"""Where a job came from: versions and the command, without dates (files stay reproducible)."""

from __future__ import annotations

import functools
import sys
from importlib import metadata


@functools.cache
def _version(pkg: str) -> str | None:
    """An installed package's version, read once a process: ``metadata.version`` walks
    every path entry (2-3 ms a package, a few per cent of a small model's compile)."""
    try:
        return metadata.version(pkg)
    except metadata.PackageNotFoundError:
        return None


def provenance(model_hash: str | None = None, command: str | None = None) -> dict:
    out = {
        "stackcad": _version("stackcad"),
        "build123d": _version("build123d"),
        "shapely": _version("shapely"),
        "python": ".".join(map(str, sys.version_info[:3])),
    }
    if model_hash:
        out["model_sha256"] = model_hash
    if command:
        out["command"] = command
    return out
