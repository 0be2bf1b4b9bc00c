"""Every notebook in notebooks/ runs from top to bottom without an error.

Each one is executed with nbclient on an ipykernel of *this* interpreter (a kernel spec
written to a temporary folder, so a ``python3`` kernel installed elsewhere on the machine
cannot stand in for it), with the notebook's own folder as its working directory, as
Jupyter runs it (``jupyter lab notebooks/``, ``jupyter execute``): a notebook's paths are
relative to the notebook, e.g. ``Path("..") / "examples"``. A failing
cell fails the test with the cell's source and traceback. Notebooks are stored without
outputs, so the ones in the repository never show stale results.
"""

from __future__ import annotations

from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

ROOT = Path(__file__).resolve().parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
KERNEL = "stackcad-tests"
TIMEOUT = 300
"""Seconds one cell may take."""


@pytest.fixture(scope="session")
def kernel_specs(tmp_path_factory):
    """A kernel spec manager that knows only ``KERNEL``: ipykernel on ``sys.executable``."""
    from ipykernel.kernelspec import install
    from jupyter_client.kernelspec import KernelSpecManager

    prefix = tmp_path_factory.mktemp("jupyter")
    install(prefix=str(prefix), kernel_name=KERNEL, display_name="stackcad tests")
    return KernelSpecManager(kernel_dirs=[str(prefix / "share" / "jupyter" / "kernels")])


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_runs_without_errors(path, kernel_specs):
    from jupyter_client.manager import KernelManager

    nb = nbformat.read(path, as_version=4)
    km = KernelManager(kernel_name=KERNEL, kernel_spec_manager=kernel_specs)
    client = nbclient.NotebookClient(
        nb, km=km, timeout=TIMEOUT, kernel_name=KERNEL, resources={"metadata": {"path": str(path.parent)}}
    )
    try:
        client.execute()
    except nbclient.exceptions.CellExecutionError as exc:
        pytest.fail(f"{path.name}: a cell failed\n{exc}", pytrace=False)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_is_stored_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    dirty = [i for i, cell in enumerate(nb.cells) if cell.cell_type == "code" and (cell.outputs or cell.execution_count)]
    assert not dirty, (
        f"{path.name}: cells {dirty} hold outputs; clear them before committing "
        f"(jupyter nbconvert --clear-output --inplace {path.relative_to(ROOT)})"
    )
