"""The notebooks run from top to bottom, and are stored without outputs.

Each notebook is executed with nbclient on the ``python3`` kernel (ipykernel;
jupyter_client starts it with the interpreter running the tests) in a fresh copy of the repository's
layout (``notebooks/`` next to ``data/``), at 10 km cells
(``COVPLAN_CELL_SIZE``) so the run stays quick. Any failing cell fails the
test with the cell's source and traceback.
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
Config = pytest.importorskip("traitlets.config").Config

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ["hawaii_coverage.ipynb", "paper_figures.ipynb"]


def _read(name: str):
    return nbformat.read(ROOT / "notebooks" / name, as_version=4)


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_is_stored_without_outputs(name: str) -> None:
    nb = _read(name)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert code, f"{name} has no code"
    for cell in code:
        assert cell.outputs == [], f"{name}: a cell was saved with outputs"
        assert cell.execution_count is None, f"{name}: a cell was saved with an execution count"
    assert nb.metadata["kernelspec"]["name"] == "python3"


def test_notebooks_match_their_generator(tmp_path: Path) -> None:
    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        import make_notebooks
    finally:
        sys.path.pop(0)
    make_notebooks.main(["--out", str(tmp_path)])
    for name in NOTEBOOKS:
        made = json.loads((tmp_path / name).read_text(encoding="utf-8"))
        stored = json.loads((ROOT / "notebooks" / name).read_text(encoding="utf-8"))
        assert made == stored, f"notebooks/{name} differs from scripts/make_notebooks.py; rerun it"


def _execute(name: str, tmp_path: Path, monkeypatch) -> tuple[object, Path]:
    work = tmp_path / "repo"
    shutil.copytree(ROOT / "data", work / "data")
    (work / "notebooks").mkdir()
    monkeypatch.setenv("COVPLAN_CELL_SIZE", "10000")
    # the kernel draws with matplotlib's inline backend (headless; PNG outputs)
    monkeypatch.delenv("MPLBACKEND", raising=False)
    nb = _read(name)
    # IPC sockets, not TCP ports: no port clashes with other kernels on the machine
    config = Config()
    config.KernelManager.transport = "ipc"
    config.KernelManager.ip = str(tmp_path / "kernel")
    client = nbclient.NotebookClient(
        nb,
        timeout=300,
        kernel_name="python3",
        config=config,
        resources={"metadata": {"path": str(work / "notebooks")}},
    )
    try:
        client.execute()
    except nbclient.exceptions.CellExecutionError as exc:
        pytest.fail(f"{name}: a cell failed:\n{exc}")
    return nb, work / "notebooks"


def _outputs_text(nb) -> str:
    parts = []
    for cell in nb.cells:
        for out in cell.get("outputs", []):
            parts.append(out.get("text", ""))
            parts.append(out.get("data", {}).get("text/plain", ""))
    return "\n".join(parts)


def test_hawaii_notebook_runs(tmp_path: Path, monkeypatch) -> None:
    nb, where = _execute("hawaii_coverage.ipynb", tmp_path, monkeypatch)
    text = _outputs_text(nb)
    # the importance map, the four plans (one figure), the sweep, the battery sizing, the fleet days
    assert _images(nb) == 5
    assert "capacity_wh" in text and "refined" in text  # the sizing table
    assert "seen so far" in text  # the table of the three days
    assert "cells of 10000 m" in text
    assert "EPSG:32605" in text
    # the chosen plan was exported: GeoJSON waypoints and a QGroundControl mission
    geojson = json.loads((where / "output" / "hawaii_plan.geojson").read_text(encoding="utf-8"))
    mission = json.loads((where / "output" / "hawaii.plan").read_text(encoding="utf-8"))
    assert geojson["type"] == "FeatureCollection" and geojson["features"]
    assert mission["fileType"] == "Plan"
    items = mission["mission"]["items"]
    assert items[0]["command"] == 22 and items[-1]["command"] == 20
    # as many waypoints as the walk has positions between leaving and reaching the base
    assert len(items) - 2 == len(geojson["features"]) - 2


def _images(nb) -> int:
    return sum(
        "image/png" in out.get("data", {}) for cell in nb.cells for out in cell.get("outputs", [])
    )


def test_paper_figures_notebook_runs(tmp_path: Path, monkeypatch) -> None:
    nb, _ = _execute("paper_figures.ipynb", tmp_path, monkeypatch)
    text = _outputs_text(nb)
    assert "(8, 7)" in text and "(6, 13)" in text  # the paper's bases as (row, col)
    assert _images(nb) == 3  # Figs. 5, 6 and 7
