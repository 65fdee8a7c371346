"""Every notebook in notebooks/ runs from top to bottom, and is stored with its outputs.

The stored outputs (figures inline as image/png) are written by
``python notebooks/refresh.py``; the run test executes a copy in memory and never writes.
"""

import json
from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))
IDS = [p.name for p in NOTEBOOKS]


def _code_cells(nb: dict) -> list[dict]:
    return [c for c in nb["cells"] if c["cell_type"] == "code"]


def _plots(nb: dict) -> bool:
    src = "".join("".join(c["source"]) for c in _code_cells(nb))
    return "matplotlib" in src or "jaxentry.plot" in src


@pytest.mark.parametrize("path", NOTEBOOKS, ids=IDS)
def test_notebook_is_stored_with_its_outputs(path):
    nb = json.loads(path.read_text())
    cells = _code_cells(nb)
    assert cells, "no code cells"
    not_run = [i for i, c in enumerate(cells) if c.get("execution_count") is None]
    assert not not_run, f"code cells {not_run} not executed: run python notebooks/refresh.py"
    outputs = [o for c in cells for o in c.get("outputs", [])]
    assert outputs, "no outputs stored: run python notebooks/refresh.py"
    assert not [o for o in outputs if o.get("output_type") == "error"]
    if _plots(nb):
        images = [o for o in outputs if "image/png" in o.get("data", {})]
        assert images, "a notebook that plots stores its figures (inline, image/png)"
    src = "".join("".join(c["source"]) for c in cells)
    assert "matplotlib.use(" not in src  # the notebooks keep Jupyter's inline backend
    assert "jaxentry.cli" not in src  # public API only


# each notebook is a fresh kernel (its own imports and compilations): minutes in all
@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=IDS)
def test_notebook_runs(path, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(
        nb,
        timeout=600,
        kernel_name="python3",
        resources={"metadata": {"path": str(path.parent)}},
    )
    client.execute()
    errors = [
        o
        for c in nb.cells
        if c.cell_type == "code"
        for o in c.get("outputs", [])
        if o.get("output_type") == "error"
    ]
    assert not errors
