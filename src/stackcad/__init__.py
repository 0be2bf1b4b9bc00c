"""stackcad: laser cutters that build assembled 3D objects from stacks of acrylic sheets.

Public API: ``Stack`` (the model), ``Job`` (the compiled job), ``StackError`` (every
error; ``suggest_keywords`` makes a mistyped keyword say "did you mean"), and ``import_svg``,
``import_dxf``, ``import_step``, ``import_mesh`` (a drawing, an assembly or a mesh into a Stack).
build123d is imported only when geometry is first touched, so ``import stackcad``
stays fast.
"""

from __future__ import annotations

from .errors import StackError, suggest_keywords
from .process.constants import Process

__version__ = "0.1.0"

__all__ = [
    "Stack", "Job", "StackError", "Process", "suggest_keywords",
    "import_svg", "import_dxf", "import_step", "import_mesh", "__version__",
]
_IMPORTERS = ("import_svg", "import_dxf", "import_step", "import_mesh")


def __getattr__(name: str):
    # Stack and Job pull in shapely/build123d; load them on first use.
    if name == "Stack":
        from .model.stack import Stack

        return Stack
    if name == "Job":
        from .job.job import Job

        return Job
    if name in _IMPORTERS:
        from . import importers

        return getattr(importers, name)
    raise AttributeError(f"module 'stackcad' has no attribute {name!r}")
