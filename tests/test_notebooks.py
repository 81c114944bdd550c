"""Every notebook executes without error from a clean kernel (nbclient)."""

from pathlib import Path

import pytest

# the meshcat viewers these tests start take the first free port from 7000: one worker runs
# them all, one after the other (pytest -n with --dist loadgroup), so none takes another's
pytestmark = pytest.mark.xdist_group("meshcat")

NOTEBOOKS = sorted((Path(__file__).resolve().parent.parent / "notebooks").glob("*.ipynb"))


def test_there_are_notebooks():
    names = [p.name for p in NOTEBOOKS]
    assert "01_quickstart.ipynb" in names and "04_qp_vs_pseudoinverse.ipynb" in names
    assert "05_on_your_robot.ipynb" in names and "06_interactive_tuning.ipynb" in names


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs(path):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(
        nb,
        timeout=300,
        kernel_name="python3",
        resources={"metadata": {"path": str(path.parent)}},
    )
    client.execute()  # raises CellExecutionError with the failing cell and its traceback
    errors = [
        out
        for cell in nb.cells
        if cell.cell_type == "code"
        for out in cell.get("outputs", [])
        if out.get("output_type") == "error"
    ]
    assert not errors
