"""The process: docs/process.md's vocabulary. ``constants`` holds its numbers (``Process``),
``ops`` the operations a plan is made of (``Op``, ``Stage``). The simulator that executes
them is the room above, ``stackcad.simulate``."""

from __future__ import annotations

from .constants import DEFAULT_PROCESS, Process

__all__ = ["Process", "DEFAULT_PROCESS"]
