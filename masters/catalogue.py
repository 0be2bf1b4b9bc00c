"""The catalogue of masters: names, parameters (read from signatures and docstrings), examples.

``catalogue()`` lists every master; ``master(name)`` finds one. Each entry knows its
function, its family module, its parameters (name, default, the docstring's words) and
the example stack that shows it (``masters.examples``).
"""

from __future__ import annotations

import inspect
import re
from dataclasses import dataclass
from typing import Callable

from .base import MasterError

FAMILIES = {
    "axles": ["axle_with_cover", "pin_joint"],
    "gears": ["spur_gear", "gear_pair"],
    "racks": ["rack_and_pinion"],
    "sliders": ["slider_in_rail"],
    "springs": ["flexure_spring"],
    "ratchets": ["ratchet_and_pawl"],
    "linkages": ["crank_and_link"],
}
"""Family module -> the masters it defines, in catalogue order."""

_HIDDEN = {"stack", "name", "kerf"}
"""Parameters every master has that the catalogue does not repeat."""


@dataclass(frozen=True)
class Parameter:
    """One parameter of a master: its name, default (``inspect.Parameter.empty`` if required) and description."""

    name: str
    default: object
    doc: str

    @property
    def required(self) -> bool:
        return self.default is inspect.Parameter.empty

    @property
    def default_text(self) -> str:
        return "(required)" if self.required else repr(self.default)


@dataclass(frozen=True)
class Master:
    """A catalogue entry."""

    name: str
    family: str
    function: Callable
    example: Callable

    @property
    def summary(self) -> str:
        """The first line of the master's docstring."""
        return (inspect.getdoc(self.function) or "").splitlines()[0]

    def parameters(self, hidden: set[str] = _HIDDEN) -> list[Parameter]:
        """The master's parameters after ``stack``, with defaults and docstring text."""
        docs = parse_args(inspect.getdoc(self.function) or "")
        out = []
        for p in inspect.signature(self.function).parameters.values():
            if p.name in hidden:
                continue
            out.append(Parameter(p.name, p.default, docs.get(p.name, "")))
        return out


def parse_args(doc: str) -> dict[str, str]:
    """The ``Args:`` section of a Google-style docstring as name -> text (continuation lines joined)."""
    out: dict[str, str] = {}
    lines = doc.splitlines()
    try:
        start = next(i for i, line in enumerate(lines) if line.strip() == "Args:")
    except StopIteration:
        return out
    indent = None
    current = None
    for line in lines[start + 1 :]:
        if not line.strip():
            continue
        lead = len(line) - len(line.lstrip())
        if indent is None:
            indent = lead
        if lead < indent:
            break
        m = re.match(r"\s*(\w+)(?: \([^)]*\))?:\s*(.*)", line)
        if lead == indent and m:
            current = m.group(1)
            out[current] = m.group(2).strip()
        elif current is not None:
            out[current] += " " + line.strip()
    return out


def catalogue() -> list[Master]:
    """Every master, family by family."""
    import importlib

    from .examples import EXAMPLES

    out = []
    for family, names in FAMILIES.items():
        module = importlib.import_module(f"{__package__}.{family}")
        for name in names:
            out.append(Master(name, family, getattr(module, name), EXAMPLES[name]))
    return out


def master(name: str) -> Master:
    """The catalogue entry called ``name``; MasterError listing the names if there is none."""
    for m in catalogue():
        if m.name == name:
            return m
    names = ", ".join(m.name for m in catalogue())
    raise MasterError(f"no master called {name!r}: the masters are {names}")
