"""The layout stays as docs/architecture.md draws it: rooms per stage of the flow, imports
pointing down it, no import cycle, no module over 600 lines, every declared dependency used.

Imports are read with ``ast`` (nothing is run): *top-level* ones (module body, including
``if TYPE_CHECKING:`` and ``try`` blocks) and *lazy* ones (inside functions).
"""

from __future__ import annotations

import ast
import re
import sys
import tomllib
from dataclasses import dataclass
from graphlib import CycleError, TopologicalSorter
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "stackcad"
MASTERS = ROOT / "masters"

# Rooms, lowest first: a module may import its own room and the rooms below it.
RANK = {
    "errors": 0,
    "process": 1,
    "model": 2,
    "machine": 2,
    "simulate": 3,
    "importers": 3,  # drawings and meshes in (SVG, DXF, STEP, STL...): builds Stacks from model/, machine/, process/, errors
    "plan": 4,
    "job": 5,
    "preview": 6,
    "export": 7,  # above preview: the job sheet (export.sheet) shows the preview's pictures
    "calibration": 8,
    "api": 9,  # the package's face, stackcad/__init__.py
    "masters": 10,
    "cli": 11,
}

# Facade methods of the public API, each a lazy import inside the method: the only imports
# that point up the flow (stack.compile(), job.save(), Jupyter's _repr_svg_ and _repr_html_, .show()), and the Job's
# methods over its own room (job.pen_plan(), .timing(), .optimise(), .report()), whose
# modules name the Job in their annotations. Without these edges the graph has no cycle.
FACADES = {
    ("stackcad.model.stack", "stackcad.job.compile"),
    ("stackcad.model.stack", "stackcad.preview"),
    ("stackcad.job.job", "stackcad.export"),
    ("stackcad.job.job", "stackcad.preview"),
    ("stackcad.job.job", "stackcad.job.pens"),
    ("stackcad.job.job", "stackcad.job.timing"),
    ("stackcad.job.job", "stackcad.job.order"),
    ("stackcad.job.job", "stackcad.job.report"),
}

MAX_LINES = 600


@dataclass(frozen=True)
class Import:
    source: str
    target: str
    lazy: bool
    line: int


def _modules() -> dict[str, Path]:
    """Module name -> file, for stackcad (src/) and stackcad.masters (masters/)."""
    out = {}
    for base, prefix in ((SRC, ["stackcad"]), (MASTERS, ["stackcad", "masters"])):
        for path in base.rglob("*.py"):
            parts = list(path.relative_to(base).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            if parts and parts[-1] == "__main__":
                continue
            out[".".join(prefix + parts)] = path
    return out


MODULES = _modules()


def _package_of(name: str) -> str:
    return name if MODULES[name].name == "__init__.py" else name.rsplit(".", 1)[0]


def _imports(name: str) -> list[Import]:
    path = MODULES[name]
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found: list[Import] = []

    def visit(node, lazy: bool) -> None:
        for child in ast.iter_child_nodes(node):
            inner = lazy or isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            if isinstance(child, ast.Import):
                for alias in child.names:
                    if alias.name.startswith("stackcad"):
                        found.append(Import(name, _known(alias.name), lazy, child.lineno))
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = _package_of(name).split(".")
                    base = base[: len(base) - (child.level - 1)]
                    module = ".".join(base + ([child.module] if child.module else []))
                else:
                    module = child.module or ""
                if not module.startswith("stackcad"):
                    continue
                for alias in child.names:
                    sub = f"{module}.{alias.name}"
                    found.append(Import(name, sub if sub in MODULES else _known(module), lazy, child.lineno))
            visit(child, inner)

    visit(tree, False)
    return found


def _known(module: str) -> str:
    while module not in MODULES:
        module = module.rsplit(".", 1)[0]
    return module


IMPORTS = [imp for name in sorted(MODULES) for imp in _imports(name)]


def room(module: str) -> str:
    parts = module.split(".")
    if len(parts) == 1:
        return "api"
    return parts[1]


def _cycle(edges) -> list[str] | None:
    graph: dict[str, set[str]] = {name: set() for name in MODULES}
    for a, b in edges:
        if a != b:
            graph[a].add(b)
    try:
        tuple(TopologicalSorter(graph).static_order())
    except CycleError as e:
        return e.args[1]
    return None


def test_every_module_is_in_a_room():
    assert set(room(name) for name in MODULES) <= set(RANK), sorted(set(room(n) for n in MODULES) - set(RANK))
    # the top of the package holds only its face and the exception family
    assert sorted(p.name for p in SRC.glob("*.py")) == ["__init__.py", "errors.py"]


def test_no_cycle_among_top_level_imports():
    cycle = _cycle((i.source, i.target) for i in IMPORTS if not i.lazy)
    assert cycle is None, " -> ".join(cycle)


def test_no_cycle_even_counting_lazy_imports_but_the_facades():
    edges = [(i.source, i.target) for i in IMPORTS if (i.source, i.target) not in FACADES]
    cycle = _cycle(edges)
    assert cycle is None, " -> ".join(cycle)


def test_imports_point_down_the_flow():
    wrong = [
        f"{MODULES[i.source].relative_to(ROOT)}:{i.line} imports {i.target} ({room(i.source)} -> {room(i.target)})"
        for i in IMPORTS
        if RANK[room(i.target)] > RANK[room(i.source)]
        or (RANK[room(i.target)] == RANK[room(i.source)] and room(i.target) != room(i.source))
        if (i.source, i.target) not in FACADES
    ]
    assert not wrong, "\n".join(wrong)


def test_facades_are_lazy_and_still_there():
    """Each facade is one import inside a method; a stale entry in FACADES fails here."""
    seen = {(i.source, i.target): i for i in IMPORTS if (i.source, i.target) in FACADES}
    assert set(seen) == FACADES
    assert all(i.lazy for i in seen.values())


def test_the_layout_test_sees_real_cycles():
    assert _cycle([("stackcad.errors", "stackcad.model.stack"), ("stackcad.model.stack", "stackcad.errors")])
    assert _cycle([("stackcad.errors", "stackcad.process")]) is None


@pytest.mark.parametrize("name", sorted(MODULES))
def test_no_module_over_600_lines(name):
    lines = len(MODULES[name].read_text(encoding="utf-8").splitlines())
    assert lines <= MAX_LINES, f"{MODULES[name].relative_to(ROOT)} has {lines} lines: split it by idea"


# -- declared dependencies ------------------------------------------------------------

# imported under another name than the distribution's
IMPORT_NAME = {"bd_warehouse": "bd_warehouse"}
# imported directly but installed by a declared dependency (build123d brings its OCP build)
PROVIDED_BY = {"OCP": "build123d"}
# declared because a dependency needs them at run time without declaring them itself
# (trimesh's scene graph and face adjacency use networkx)
NEEDED_BY = {"networkx": "trimesh"}


def _third_party_imports() -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    for name, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            tops = []
            if isinstance(node, ast.Import):
                tops = [a.name.split(".")[0] for a in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
                tops = [node.module.split(".")[0]]
            for top in tops:
                if top != "stackcad" and top not in sys.stdlib_module_names and top != "__future__":
                    out.setdefault(top, []).append(name)
    return out


def _declared(extras: bool = False) -> set[str]:
    """The distributions pyproject.toml declares, by import name: the dependencies, and with
    ``extras`` the optional ones a user installs for a feature (``[viewer]``), not ``[test]``."""
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    wanted = list(meta["dependencies"])
    if extras:
        wanted += [d for extra, deps in meta["optional-dependencies"].items() if extra != "test" for d in deps]
    names = {re.split(r"[<>=!~\[; ]", d, maxsplit=1)[0].strip() for d in wanted}
    return {IMPORT_NAME.get(n, n.replace("-", "_")) for n in names}


def test_every_declared_dependency_is_imported():
    used = _third_party_imports()
    dead = sorted(_declared() - set(used) - set(PROVIDED_BY.values()) - set(NEEDED_BY))
    assert not dead, f"declared in pyproject.toml but imported nowhere in src/ or masters/: {dead}"


def test_every_imported_package_is_declared():
    declared = _declared(extras=True)  # an extra's package is imported lazily, where its feature is
    missing = {
        top: sorted(set(where))[:3]
        for top, where in _third_party_imports().items()
        if top not in declared and PROVIDED_BY.get(top) not in declared
    }
    assert not missing, f"imported but not declared in pyproject.toml: {missing}"
