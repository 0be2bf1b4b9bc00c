"""Model files: Python scripts that define Stack objects at module level, or drawings.

The rule: every module-level variable holding a ``Stack`` is a model, in definition order;
``stack=NAME`` picks one by variable name. The script runs with ``__name__`` set to
``"__stackcad__"``, so ``if __name__ == "__main__":`` blocks (viewers, prints) are skipped.
A drawing (``.svg``, ``.dxf``, ``.step``/``.stp``) or a mesh (``.stl``, ``.3mf``, ``.obj``,
``.ply``) is one model, named ``stack``, read by ``stackcad.importers`` with the sheet
``thickness`` given (and a mesh's ``fit`` and ``scale``; a STEP file's ``fit``).
"""

from __future__ import annotations

import hashlib
import runpy
import sys
import traceback
from pathlib import Path

from ..errors import ModelFileError, StackError

DRAWINGS = {
    ".svg": "import_svg", ".dxf": "import_dxf", ".step": "import_step", ".stp": "import_step",
    ".stl": "import_mesh", ".3mf": "import_mesh", ".obj": "import_mesh", ".ply": "import_mesh",
}
"""Drawing and mesh suffixes and the importer that reads each."""


def load_stacks(path: str | Path, stack: str | None = None, thickness: float | None = None, *,
                fit: str | None = None, scale: float | None = None) -> dict:
    """Run a model file (or read a drawing or mesh) and return its stacks as {variable name: Stack}."""
    from ..model.stack import Stack

    path = Path(path)
    if not path.is_file():
        raise ModelFileError(f"model file {path} does not exist")
    if path.suffix.lower() in DRAWINGS:
        return {"stack": _drawing(path, stack, thickness, fit, scale)}
    for option, value in (("--thickness", thickness), ("--fit", fit), ("--scale", scale)):
        if value is not None:
            raise ModelFileError(
                f"{path}: {option} is for drawings and meshes ({', '.join(DRAWINGS)}); a model script gives its "
                f"Stack's sheets and its parts' fit="
            )
    sys.path.insert(0, str(path.parent.resolve()))
    try:
        namespace = runpy.run_path(str(path), run_name="__stackcad__")
    except StackError:
        raise
    except SyntaxError as e:
        raise ModelFileError(f"{path}:{e.lineno}: syntax error: {e.msg}") from e
    except Exception as e:
        tb = traceback.extract_tb(e.__traceback__)
        where = next((f"{path}:{f.lineno}" for f in reversed(tb) if Path(f.filename).resolve() == path.resolve()), str(path))
        raise ModelFileError(f"{where}: the model raised {type(e).__name__}: {e}") from e
    finally:
        sys.path.pop(0)
    stacks = {k: v for k, v in namespace.items() if isinstance(v, Stack) and not k.startswith("_")}
    if not stacks:
        raise ModelFileError(f"{path} defines no Stack at module level: assign one, e.g. stack = Stack(...)")
    if stack is not None:
        if stack not in stacks:
            raise ModelFileError(f"{path} has no Stack named '{stack}' (it has: {', '.join(stacks)})")
        return {stack: stacks[stack]}
    return stacks


def _drawing(path: Path, stack: str | None, thickness: float | None, fit: str | None, scale: float | None):
    from .. import importers

    if stack not in (None, "stack"):
        raise ModelFileError(f"{path} is a drawing, which makes one Stack named 'stack': leave out --stack {stack}")
    reader = getattr(importers, DRAWINGS[path.suffix.lower()])
    options = {} if thickness is None and reader is not importers.import_step else {"thickness": thickness}
    if thickness == "adaptive" and reader is not importers.import_mesh:
        raise ModelFileError(f"{path}: --thickness adaptive is for meshes (.stl, .3mf, .obj, .ply); give the sheets' mm")
    if reader is importers.import_mesh:
        options.update({k: v for k, v in (("fit", fit), ("scale", scale)) if v is not None})
    elif scale is not None:
        raise ModelFileError(f"{path}: --scale is for meshes (.stl, .3mf, .obj, .ply)")
    elif fit is not None:
        if reader is not importers.import_step:
            raise ModelFileError(f"{path}: --fit is for meshes and STEP files; a drawing's parts are prisms already")
        options["fit"] = fit
    return reader(path, **options)


def model_hash(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()
