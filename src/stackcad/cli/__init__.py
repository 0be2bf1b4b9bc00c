"""The ``stackcad`` command: ``main`` (the group, ``build``, ``verify``), ``calibrate``,
``masters``, and ``modelfile`` (loading a user's model script)."""

from __future__ import annotations

from .calibrate import calibrate
from .main import EXIT_ERROR, EXIT_FAILED_VERIFY, EXIT_OK, main
from .masters import masters

main.add_command(calibrate)
main.add_command(masters)

__all__ = ["main", "EXIT_OK", "EXIT_FAILED_VERIFY", "EXIT_ERROR"]
