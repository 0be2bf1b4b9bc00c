"""The job: what compile makes of a Stack and everything computed from it.

``job`` (the ``Job`` and job.json), ``compile`` (Stack -> Job), ``pens`` (ops -> laser
pens per machine), ``order`` with ``merges``, ``precedence`` and ``tours`` (path order
inside every pen), ``timing`` (the estimate and its bound), ``report`` (the text a user
reads), ``provenance`` (where a job came from)."""

from __future__ import annotations

from .job import Job

__all__ = ["Job"]
