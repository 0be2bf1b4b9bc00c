"""stackcad: laser cutters that build assembled 3D objects from stacks of acrylic sheets.

Public API: ``Stack`` (the model), ``Job`` (the compiled job), ``StackError`` (every
error). build123d is imported only when geometry is first touched, so ``import stackcad``
stays fast.
"""

from __future__ import annotations

from .errors import StackError
from .process.constants import Process

__version__ = "0.1.0"

__all__ = ["Stack", "Job", "StackError", "Process", "__version__"]


def __getattr__(name: str):
    # Stack and Job pull in shapely/build123d; load them on first use.
    if name == "Stack":
        from .model.stack import Stack

        return Stack
    if name == "Job":
        from .job.job import Job

        return Job
    raise AttributeError(f"module 'stackcad' has no attribute {name!r}")
