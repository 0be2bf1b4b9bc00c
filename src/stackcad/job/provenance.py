"""Where a job came from: versions and the command, without dates (files stay reproducible)."""

from __future__ import annotations

import sys
from importlib import metadata


def provenance(model_hash: str | None = None, command: str | None = None) -> dict:
    def version(pkg: str) -> str | None:
        try:
            return metadata.version(pkg)
        except metadata.PackageNotFoundError:
            return None

    out = {
        "stackcad": version("stackcad"),
        "build123d": version("build123d"),
        "shapely": version("shapely"),
        "python": ".".join(map(str, sys.version_info[:3])),
    }
    if model_hash:
        out["model_sha256"] = model_hash
    if command:
        out["command"] = command
    return out
