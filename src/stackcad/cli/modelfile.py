"""Model files: Python scripts that define Stack objects at module level, or drawings.

The rule: every module-level variable holding a ``Stack`` is a model, in definition order;
``stack=NAME`` picks one by variable name. The script runs with ``__name__`` set to
``"__stackcad__"``, so ``if __name__ == "__main__":`` blocks (viewers, prints) are skipped.
A drawing (``.svg``, ``.dxf``, ``.step``/``.stp``) is one model, named ``stack``, read by
``stackcad.importers`` with the sheet ``thickness`` given.
"""

from __future__ import annotations

import hashlib
import runpy
import sys
import traceback
from pathlib import Path

from ..errors import ModelFileError, StackError

DRAWINGS = {".svg": "import_svg", ".dxf": "import_dxf", ".step": "import_step", ".stp": "import_step"}
"""Drawing suffixes and the importer that reads each."""


def load_stacks(path: str | Path, stack: str | None = None, thickness: float | None = None) -> dict:
    """Run a model file (or read a drawing) and return its stacks as {variable name: Stack}."""
    from ..model.stack import Stack

    path = Path(path)
    if not path.is_file():
        raise ModelFileError(f"model file {path} does not exist")
    if path.suffix.lower() in DRAWINGS:
        return {"stack": _drawing(path, stack, thickness)}
    if thickness is not None:
        raise ModelFileError(
            f"{path}: --thickness is for drawings ({', '.join(DRAWINGS)}); a model script gives its Stack's thickness"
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


def _drawing(path: Path, stack: str | None, thickness: float | None):
    from .. import importers

    if stack not in (None, "stack"):
        raise ModelFileError(f"{path} is a drawing, which makes one Stack named 'stack': leave out --stack {stack}")
    reader = getattr(importers, DRAWINGS[path.suffix.lower()])
    if thickness is None and reader is not importers.import_step:
        return reader(path)
    return reader(path, thickness=thickness)


def model_hash(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()
