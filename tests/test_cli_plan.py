"""`covplan plan` end to end in a subprocess on the bundled data, and every file it writes."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import geopandas as gpd
import matplotlib.image as mpimg
import numpy as np
import pytest
import shapely
from shapely.geometry import box
from test_demo import check_offline_map
from test_io import check_qgc_plan

from covplan import (
    Battery,
    CovplanInputError,
    FixedWing,
    apply_energy,
    evaluate,
    grid_from_boundary,
    importance_from_raster,
    restrict,
)
from covplan.cli.plan import parse_importance
from covplan.grid import cell_at
from covplan.importance import importance_from_lines, importance_from_points
from covplan.outputs import OUTPUT_FILES
from tests._walks import check_walk

DATA = Path(__file__).resolve().parents[1] / "data" / "hawaii"
ISLAND = DATA / "big_island.shp"
VOLCANOES = DATA / "volcanoes.gpkg"
HILO = (-155.048, 19.720)
KOHALA_ZONE = box(-155.90, 19.95, -155.60, 20.30)  # lon/lat, around the Kohala summit
RASTER_BOX = (-155.60, 19.70, -155.30, 19.95)  # lon/lat, value 50 (around Mauna Kea)
CELL = 10_000.0


def _run(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    return subprocess.run(
        [sys.executable, "-m", "covplan.cli", "plan", *args],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )


def _write_inputs(folder: Path) -> tuple[Path, Path]:
    import rasterio
    from rasterio.transform import Affine

    zones = folder / "zones.gpkg"
    gpd.GeoDataFrame({"name": ["Kohala"]}, geometry=[KOHALA_ZONE], crs="EPSG:4326").to_file(zones)
    raster = folder / "hazard.tif"
    w, s, e, n = RASTER_BOX
    with rasterio.open(
        raster, "w", driver="GTiff", width=30, height=25, count=1, dtype="float32",
        crs="EPSG:4326", transform=Affine((e - w) / 30, 0.0, w, 0.0, -(n - s) / 25, n),
    ) as dst:  # fmt: skip
        dst.write(np.full((1, 25, 30), 50.0, dtype="float32"))
    return zones, raster


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    folder = tmp_path_factory.mktemp("plan")
    zones, raster = _write_inputs(folder)
    out = folder / "out"
    args = [
        str(ISLAND), f"--base={HILO[0]},{HILO[1]}", "--battery-wh", "400",
        "--wind", "8,70", "--uav", "fixed-wing", "--cell-size", str(CELL),
        "--importance", str(VOLCANOES), "--raster", str(raster), "--no-fly", str(zones),
        "--point-radius", "5000", "--line-width", "3000", "--out", str(out),
    ]  # fmt: skip
    proc = _run(*args)
    assert proc.returncode == 0, proc.stderr
    return out, proc, zones, raster


def _rebuilt(raster: Path, zones: Path):
    """The graph of the fixture's command, built with the library calls it documents."""
    G = grid_from_boundary(ISLAND, CELL)
    volcanoes = gpd.read_file(VOLCANOES)
    points = volcanoes[volcanoes.geom_type == "Point"]
    lines = volcanoes[volcanoes.geom_type == "LineString"]
    importance_from_lines(G, lines, "importance", width=3000)
    importance_from_points(G, points, "importance", radius=5000)
    importance_from_raster(G, raster)
    base = cell_at(G, *HILO, crs="EPSG:4326")
    R = restrict(G, gpd.read_file(zones))
    return R, apply_energy(R, FixedWing(), Battery(400.0), wind=(8.0, 70.0)), base


def test_plan_writes_every_file(planned):
    out, proc, _, _ = planned
    assert sorted(p.name for p in out.iterdir()) == sorted(OUTPUT_FILES)
    for name in ("importance.png", "plan.png", "candidates.png"):
        img = mpimg.imread(out / name)
        assert img.ndim == 3 and img.std() > 0.05
    assert "covplan plan: big_island.shp" in proc.stdout
    assert "8 m/s from 70°" in proc.stdout and "400 Wh (320.0 Wh usable)" in proc.stdout
    check_offline_map(out / "map.html")
    assert "no-fly zones" in (out / "map.html").read_text()


def test_plan_walk_and_metrics_match_the_files(planned):
    out, _, zones, raster = planned
    info = json.loads((out / "metrics.json").read_text())
    R, H, base = _rebuilt(raster, zones)
    assert info["cells"] == R.number_of_nodes() and tuple(info["base"]["cell"]) == base
    assert info["battery"] == Battery(400.0).usable_wh == info["usable_wh"]
    wp = gpd.read_file(out / "plan.geojson")
    walk = [tuple(map(int, rc)) for rc in zip(wp["row"], wp["col"], strict=True)]
    # the walk in the GeoJSON is the plan of metrics.json, arc by arc, within the battery
    assert len(walk) - 1 == info["metrics"]["moves"] > 0
    energy = check_walk(H, walk, base, info["battery"])
    assert energy == pytest.approx(info["metrics"]["energy"])
    assert info["metrics"] == evaluate(H, walk, info["battery"]).as_dict()
    # the layers: a summit 100, the raster 50 around Mauna Kea, the zone removed
    kilauea = cell_at(R, -155.287, 19.421, crs="EPSG:4326")
    assert R.nodes[kilauea]["importance"] == 100
    assert R.nodes[cell_at(R, -155.45, 19.80, crs="EPSG:4326")]["importance"] == 50
    lon, lat = wp.geometry.x.to_numpy(), wp.geometry.y.to_numpy()
    assert not shapely.intersects_xy(KOHALA_ZONE, lon, lat).any()
    assert [d["file"] for d in info["importance"]] == [str(VOLCANOES)]
    assert info["no_fly"] == [str(zones)] and info["raster"] == str(raster)


def test_plan_mission_has_the_geofence(planned):
    out, _, _, _ = planned
    doc = json.loads((out / "plan.plan").read_text())
    items = check_qgc_plan(doc, fence=True)
    info = json.loads((out / "metrics.json").read_text())
    assert len(items) == 1 + (info["metrics"]["moves"] - 1) + 1
    (zone,) = [p for p in doc["geoFence"]["polygons"] if not p["inclusion"]]
    lonlat = np.asarray(KOHALA_ZONE.exterior.coords)[:-1]
    got = np.asarray(zone["polygon"])[:, ::-1]
    assert len(got) == len(lonlat) and np.allclose(np.sort(got, 0), np.sort(lonlat, 0), atol=1e-7)
    assert doc["mission"]["cruiseSpeed"] == FixedWing().airspeed_ms
    assert doc["mission"]["vehicleType"] == 1
    lines = (out / "plan.waypoints").read_text().splitlines()
    assert lines[0] == "QGC WPL 110" and len(lines) == 1 + 1 + len(items)


def test_plan_in_moves_with_columns_and_constants(tmp_path, capsys):
    from covplan.cli import main

    args = [
        "plan", str(ISLAND), f"--base={HILO[0]},{HILO[1]}", "--battery", "150",
        "--cell-size", "20000",
        "--importance", f"{VOLCANOES}:=7", "--out", str(tmp_path), "--quiet",
    ]  # fmt: skip
    assert main(args) == 0
    assert "150 km = 7.5 moves" in capsys.readouterr().out
    info = json.loads((tmp_path / "metrics.json").read_text())
    assert info["energy_unit"] == "moves" and info["battery"] == 7.5
    assert info["importance"] == [
        {"file": str(VOLCANOES), "column": None, "value": 7.0, "features": 9}
    ]
    assert info["metrics"]["energy"] <= 7.5


def test_parse_importance():
    assert parse_importance("a.gpkg") == ("a.gpkg", "importance", None)
    assert parse_importance("a.gpkg:hazard") == ("a.gpkg", "hazard", None)
    assert parse_importance("a.gpkg:hazard=2.5") == ("a.gpkg", "hazard", 2.5)
    assert parse_importance("a.gpkg:=9") == ("a.gpkg", None, 9.0)
    with pytest.raises(CovplanInputError, match=r"VALUE 'x' must be a finite number"):
        parse_importance("a.gpkg:=x")
    with pytest.raises(CovplanInputError, match=r"give a COLUMN after ':'"):
        parse_importance("a.gpkg:")


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--importance", f"{VOLCANOES}:nope"], r"has no column 'nope' \(its columns: name, kind"),
        (["--importance", f"{VOLCANOES}:name"], r"column 'name' holds non-numbers"),
        (["--importance", "missing.gpkg"], r"--importance file 'missing.gpkg' not found"),
        (["--no-fly", "missing.gpkg"], r"--no-fly file 'missing.gpkg' not found"),
        (["--raster", "missing.tif"], r"--raster 'missing.tif' not found"),
        (["--uav", "glider"], r"kind 'glider' is not an aircraft kind"),
        (["--uav", "nope.toml"], r"aircraft file 'nope.toml' not found"),
        (["--cell-size", "10"], r"--cell-size 10 must be a finite number > 50"),
    ],
)
def test_plan_user_errors_exit_2(tmp_path, capsys, extra, message):
    from covplan.cli import main

    base = [str(ISLAND), f"--base={HILO[0]},{HILO[1]}", "--battery", "100"]
    args = ["plan", *base, "--cell-size", "20000", "--out", str(tmp_path), "--quiet", *extra]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("covplan plan: error: ") and err.count("\n") == 1
    import re

    assert re.search(message, err), err


def test_plan_errors_of_the_command_line(tmp_path, capsys):
    from covplan.cli import main

    with pytest.raises(SystemExit) as exc:
        main(["plan", str(ISLAND), "--base=-155,19.7"])
    assert exc.value.code == 2
    assert "one of the arguments --battery --battery-wh is required" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["plan", str(ISLAND), "--base=19.7", "--battery", "5"])
    assert "'19.7' is not LON,LAT" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["plan", str(ISLAND), "--base=-155,19.7", "--battery", "5", "--wind", "8"])
    assert "'8' is not SPEED,FROM" in capsys.readouterr().err
    assert main(["plan", "nowhere.gpkg", "--base=-155,19.7", "--battery", "5"]) == 2
    assert "BOUNDARY 'nowhere.gpkg' not found" in capsys.readouterr().err


def test_plan_with_an_aircraft_file(tmp_path, capsys):
    from covplan.cli import main

    toml = tmp_path / "uav.toml"
    toml.write_text('kind = "multirotor"\npayload_kg = 1.0\n')
    args = [
        "plan", str(ISLAND), f"--base={HILO[0]},{HILO[1]}", "--battery", "30",
        "--uav", str(toml), "--cell-size", "10000", "--out", str(tmp_path / "o"), "--quiet",
    ]  # fmt: skip
    assert main(args) == 0
    info = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert info["uav"]["kind"] == "multirotor" and info["uav"]["payload_kg"] == 1.0
    assert "multirotor, 10 m/s cruise" in capsys.readouterr().out
    toml.write_text('kind = "multirotor"\npayload = 1.0\n')
    assert main(args) == 2
    assert "'payload' is not a field of a multirotor aircraft" in capsys.readouterr().err
