"""The tutorial notebook runs top to bottom (so that it never rots), quickly."""

import base64
import time
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOK = Path(__file__).resolve().parents[2] / "examples" / "tutorial.ipynb"


@pytest.mark.timeout(300)
def test_tutorial_notebook_runs_top_to_bottom(tmp_path):
    nb = nbformat.read(NOTEBOOK, as_version=4)
    t0 = time.perf_counter()
    NotebookClient(nb, timeout=120, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    seconds = time.perf_counter() - t0
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.output_type == "error"]
    images = [o for o in outputs if "image/png" in o.get("data", {})]
    assert len(images) == 4                       # trajectory, section, diagram, the sweep (two panels)
    assert all(len(base64.b64decode(o["data"]["image/png"])) > 5000 for o in images)
    assert (tmp_path / "tutorial.zarr" / "zarr.json").is_file()
    assert seconds < 60, seconds
