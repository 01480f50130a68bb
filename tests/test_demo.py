"""`covplan demo` end to end, in a subprocess, and every file it writes."""

from __future__ import annotations

import inspect
import json
import os
import subprocess
import sys

import geopandas as gpd
import matplotlib.image as mpimg
import pytest
from test_io import _utm_error, check_qgc_plan

from covplan import evaluate, plan_coverage
from covplan.datasets import HILO_AIRPORT, hawaii_grid
from covplan.demo import DEFAULT_BATTERY_KM, DEFAULT_CELL_SIZE, DEMO_FILES
from covplan.grid import cell_at
from covplan.planners import METHODS


def _run(*args: str, cwd=None) -> subprocess.CompletedProcess:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run(
        [sys.executable, "-m", "covplan.cli", "demo", *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=cwd,
        timeout=300,
    )


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo") / "covplan-demo"
    proc = _run("--out", str(out))
    assert proc.returncode == 0, proc.stderr
    return out, proc


def test_demo_writes_every_file(demo):
    out, proc = demo
    assert sorted(p.name for p in out.iterdir()) == sorted(DEMO_FILES)
    for name in ("importance.png", "plan.png", "candidates.png"):
        img = mpimg.imread(out / name)
        assert img.ndim == 3 and img.shape[0] > 500 and img.shape[1] > 500
        assert img.std() > 0.05  # a drawn figure, not a blank page
    # progress on stderr, the summary table on stdout
    assert "from Hilo airport (" in proc.stderr and "with battery 60 moves" in proc.stderr
    assert "covplan demo: Island of Hawaiʻi" in proc.stdout
    for key in ("grid", "base", "battery", "reward", "unspent J2", "paper score"):
        assert f"  {key} " in proc.stdout


def test_demo_plan_is_the_real_planner(demo):
    out, _ = demo
    info = json.loads((out / "metrics.json").read_text())
    G = hawaii_grid(DEFAULT_CELL_SIZE)
    base = cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    battery = DEFAULT_BATTERY_KM * 1000 / DEFAULT_CELL_SIZE
    # the real planner with plan_coverage's own default method
    default = inspect.signature(plan_coverage).parameters["method"].default
    assert info["method"] == default and info["method_used"] in METHODS
    assert tuple(info["base"]["cell"]) == base
    assert info["battery_moves"] == battery and info["cells"] == G.number_of_nodes()
    wp = gpd.read_file(out / "plan.geojson")
    walk = list(zip(wp["row"].astype(int), wp["col"].astype(int), strict=True))
    assert walk[0] == walk[-1] == base
    assert wp["order"].tolist() == list(range(len(walk)))
    # metrics.json equals an independent evaluation of the walk in the GeoJSON
    assert info["metrics"] == evaluate(G, walk, battery).as_dict()
    assert _utm_error(G, walk, wp.geometry.x, wp.geometry.y) < 1.0
    items = check_qgc_plan(json.loads((out / "plan.plan").read_text()), fence=True)
    assert len(items) == 1 + (len(walk) - 2) + 1
    lines = (out / "plan.waypoints").read_text().splitlines()
    assert lines[0] == "QGC WPL 110" and len(lines) == 1 + 1 + len(items)


def test_demo_options(tmp_path, capsys):
    from covplan.cli import main

    args = ["demo", "--out", str(tmp_path), "--cell-size", "10000", "--battery", "100", "--quiet"]
    assert main(args) == 0
    captured = capsys.readouterr()
    assert captured.err == "" and "10 moves" in captured.out
    info = json.loads((tmp_path / "metrics.json").read_text())
    assert info["cell_size_m"] == 10_000 and info["battery_moves"] == 10
    assert info["metrics"]["energy"] <= 10
    assert sorted(info["files"]) == sorted(DEMO_FILES)


def test_demo_user_errors_exit_2(tmp_path, capsys):
    from covplan.cli import main

    assert main(["demo", "--out", str(tmp_path), "--cell-size", "-5"]) == 2
    assert "--cell-size -5 must be a positive number of metres" in capsys.readouterr().err
    target = tmp_path / "file.txt"
    target.write_text("x")
    assert main(["demo", "--out", str(target), "--cell-size", "10000"]) == 2
    assert "is a file; give a directory" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["demo", "--method", "nope"])
    assert exc.value.code == 2 and "invalid choice: 'nope'" in capsys.readouterr().err


def test_console_script_has_the_demo():
    import shutil
    from pathlib import Path

    exe = Path(sys.executable).with_name("covplan")
    script = str(exe) if exe.exists() else shutil.which("covplan")
    if script is None:
        pytest.skip("the covplan console script is not installed next to this Python")
    proc = subprocess.run([script, "demo", "--help"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    for option in ("--out", "--cell-size", "--battery", "--method", "--altitude", "--quiet"):
        assert option in proc.stdout


def _walk_of(path):
    wp = gpd.read_file(path)
    return list(zip(wp["row"].astype(int), wp["col"].astype(int), strict=True))


def test_demo_in_the_trade_wind_costs_watt_hours(tmp_path, capsys):
    from covplan import FixedWing, apply_energy
    from covplan.cli import main

    args = ["demo", "--out", str(tmp_path), "--cell-size", "10000", "--wind", "8,70", "--quiet"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "8 m/s from 70°" in out and " Wh" in out and " min" in out
    info = json.loads((tmp_path / "metrics.json").read_text())
    assert info["energy_unit"] == "Wh" and info["uav"]["kind"] == "fixed-wing"
    assert info["wind"] == {"speed_ms": 8.0, "from_deg": 70.0}
    uav = FixedWing()
    # the battery: the energy of 150 km in still air at cruise, P * d / V
    expected = uav.power_w(uav.total_mass_kg()) * 150_000 / uav.airspeed_ms / 3600
    assert info["battery"] == pytest.approx(expected)
    H = apply_energy(hawaii_grid(10_000), uav, wind=(8.0, 70.0))
    walk = _walk_of(tmp_path / "plan.geojson")
    assert info["metrics"] == evaluate(H, walk, info["battery"]).as_dict()
    assert 0 < info["metrics"]["energy"] <= info["battery"]
    assert f"{info['metrics']['time_s'] / 60:.1f} min" in out
    doc = json.loads((tmp_path / "plan.plan").read_text())
    check_qgc_plan(doc, fence=True)
    assert doc["mission"]["cruiseSpeed"] == uav.airspeed_ms


def test_demo_that_stays_at_base_skips_the_exports(tmp_path, capsys):
    from covplan.cli import main

    args = ["demo", "--out", str(tmp_path), "--cell-size", "10000", "--battery", "5", "--quiet"]
    assert main(args) == 0
    err = capsys.readouterr().err
    assert "note: the plan stays at its base (6, 10)" in err and "no candidates.png" in err
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["importance.png", "map.html", "metrics.json", "plan.png"]
    info = json.loads((tmp_path / "metrics.json").read_text())
    assert info["metrics"]["moves"] == 0 and sorted(info["files"]) == names


def check_offline_map(path) -> None:
    """Every script and stylesheet of the page is inline (or a data: URI), and the plan is drawn."""
    from test_explore import resources_of

    page = path.read_text(encoding="utf-8")
    res = resources_of(page)
    assert [u for _, u in res.urls if not u.startswith("data:")] == []
    assert res.inline_scripts > 0 and "L.map(" in page


def test_demo_map_is_offline(demo):
    out, _ = demo
    check_offline_map(out / "map.html")
