"""covplan.io: GIS files and ground-station missions read back exactly."""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET

import geopandas as gpd
import numpy as np
import pandas as pd
import pyogrio
import pyproj
import pytest

import covplan.io as cio
from covplan import CovplanInputError, InfeasibleError, plan_coverage
from covplan.datasets import HILO_AIRPORT, hawaii_grid
from covplan.grid import cell_at, grid_from_dims
from covplan.io import save_plan, save_qgc_plan, save_waypoints
from covplan.plan import make_plan


@pytest.fixture(scope="module")
def island():
    G = hawaii_grid(10_000)
    base = cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    plan = plan_coverage(G, base, 24, method="paper")
    assert plan.metrics.moves > 10  # a real flight, not a trivial one
    return G, plan


def _utm_error(G, walk, lon, lat) -> float:
    """Largest distance (m) between lon/lat points and the walk's cell centres."""
    back = pyproj.Transformer.from_crs("EPSG:4326", G.graph["crs"], always_xy=True)
    x, y = back.transform(np.asarray(lon, dtype=float), np.asarray(lat, dtype=float))
    cx = np.array([G.nodes[n]["x"] for n in walk])
    cy = np.array([G.nodes[n]["y"] for n in walk])
    return float(np.hypot(x - cx, y - cy).max())


def _no_leftovers(directory) -> None:
    assert [p.name for p in directory.iterdir() if p.name.startswith(".")] == []


# --------------------------------------------------------------------------- GIS files
def test_geojson_round_trip(island, tmp_path):
    G, plan = island
    out = save_plan(G, plan, tmp_path / "plan.geojson")
    assert out == tmp_path / "plan.geojson"
    back = gpd.read_file(out)
    assert back.crs.to_epsg() == 4326
    assert back["order"].tolist() == list(range(len(plan.walk)))
    assert back["cell"].tolist() == [str(n) for n in plan.walk]
    assert back["leg"].tolist().count("outbound") == len(plan.outbound)
    assert back["battery_left"].iloc[-1] == pytest.approx(plan.metrics.unspent)
    assert _utm_error(G, plan.walk, back.geometry.x, back.geometry.y) < 1.0
    raw = json.loads(out.read_text())
    assert raw["type"] == "FeatureCollection" and len(raw["features"]) == len(plan.walk)
    _no_leftovers(tmp_path)


def test_geojson_legs(island, tmp_path):
    G, plan = island
    back = gpd.read_file(save_plan(G, plan, tmp_path / "legs.geojson", kind="legs"))
    assert back["leg"].tolist() == ["outbound", "return"]
    coords = [c for g in back.geometry for c in list(g.coords)]
    # the two legs share the last target
    lon = [c[0] for c in coords]
    lat = [c[1] for c in coords]
    n_out = len(plan.outbound)
    lon = lon[:n_out] + lon[n_out + 1 :]
    lat = lat[:n_out] + lat[n_out + 1 :]
    assert _utm_error(G, plan.walk, lon, lat) < 1.0


def test_gpkg_has_waypoints_and_legs(island, tmp_path):
    G, plan = island
    out = save_plan(G, plan, tmp_path / "plan.gpkg")
    layers = dict(pyogrio.list_layers(out).tolist())
    assert set(layers) == {"waypoints", "legs"}
    wp = gpd.read_file(out, layer="waypoints")
    assert wp["order"].tolist() == list(range(len(plan.walk)))
    assert _utm_error(G, plan.walk, wp.geometry.x, wp.geometry.y) < 1.0
    legs = gpd.read_file(out, layer="legs")
    assert legs["moves"].sum() == plan.metrics.moves
    # a projected GeoPackage keeps the grid's own coordinates exactly
    utm = gpd.read_file(save_plan(G, plan, tmp_path / "utm.gpkg", crs=None), layer="waypoints")
    assert utm.crs.to_epsg() == 32605
    assert utm.geometry.x.tolist() == [G.nodes[n]["x"] for n in plan.walk]
    _no_leftovers(tmp_path)


def test_kml_round_trip(island, tmp_path):
    G, plan = island
    out = save_plan(G, plan, tmp_path / "plan.kml")
    assert {name for name, _ in pyogrio.list_layers(out).tolist()} == {"waypoints", "legs"}
    wp = gpd.read_file(out, layer="waypoints")
    assert [int(v) for v in wp["order"]] == list(range(len(plan.walk)))
    assert wp["cell"].tolist() == [str(n) for n in plan.walk]
    assert _utm_error(G, plan.walk, wp.geometry.x, wp.geometry.y) < 1.0
    ET.parse(out)  # well-formed XML


def test_kml_without_gdal_driver(island, tmp_path, monkeypatch):
    G, plan = island
    monkeypatch.setattr(cio, "_gdal_kml_writable", lambda: False)
    out = save_plan(G, plan, tmp_path / "plain.kml")
    ns = {"k": "http://www.opengis.net/kml/2.2"}
    root = ET.parse(out).getroot()
    folders = root.findall("k:Document/k:Folder", ns)
    assert [f.find("k:name", ns).text for f in folders] == ["waypoints", "legs"]
    points = folders[0].findall("k:Placemark/k:Point/k:coordinates", ns)
    lonlat = [tuple(map(float, p.text.split(",")[:2])) for p in points]
    assert len(lonlat) == len(plan.walk)
    assert _utm_error(G, plan.walk, [c[0] for c in lonlat], [c[1] for c in lonlat]) < 1.0
    # GDAL reads it back too
    wp = gpd.read_file(out, layer="waypoints")
    assert [int(v) for v in wp["order"]] == list(range(len(plan.walk)))


def test_csv_round_trip(island, tmp_path):
    G, plan = island
    out = save_plan(G, plan, tmp_path / "plan.csv")
    back = pd.read_csv(out)
    assert list(back.columns[:3]) == ["lon", "lat", "order"]
    assert back["order"].tolist() == list(range(len(plan.walk)))
    assert back["cell"].tolist() == [str(n) for n in plan.walk]
    assert _utm_error(G, plan.walk, back["lon"], back["lat"]) < 1.0


def test_atomic_write_keeps_the_old_file_on_failure(island, tmp_path, monkeypatch):
    G, plan = island
    target = tmp_path / "plan.geojson"
    target.write_text("old content")

    def boom(self, path, **kwargs):
        with open(path, "w") as fh:
            fh.write('{"type": "FeatureCollection", "features": [')  # half written
        raise OSError("disk full")

    monkeypatch.setattr(gpd.GeoDataFrame, "to_file", boom)
    with pytest.raises(OSError, match="disk full"):
        save_plan(G, plan, target)
    assert target.read_text() == "old content"
    _no_leftovers(tmp_path)
    monkeypatch.undo()
    save_plan(G, plan, target)
    assert len(json.loads(target.read_text())["features"]) == len(plan.walk)


def test_save_errors(island, tmp_path):
    G, plan = island
    with pytest.raises(CovplanInputError, match=r"extension '\.shp' is not one of \.geojson"):
        save_plan(G, plan, tmp_path / "plan.shp")
    with pytest.raises(
        CovplanInputError, match=r"for ground stations use covplan.io.save_qgc_plan"
    ):
        save_plan(G, plan, tmp_path / "plan.plan")
    with pytest.raises(CovplanInputError, match=r"extension '\(none\)'"):
        save_plan(G, plan, tmp_path / "plan")
    with pytest.raises(CovplanInputError, match=r"kind='points' must be 'waypoints'"):
        save_plan(G, plan, tmp_path / "plan.geojson", kind="points")
    with pytest.raises(CovplanInputError, match=r"\.csv holds waypoints only"):
        save_plan(G, plan, tmp_path / "plan.csv", kind="legs")
    with pytest.raises(CovplanInputError, match=r"directory .*missing.* does not exist"):
        save_plan(G, plan, tmp_path / "missing" / "plan.csv")
    flat = grid_from_dims(1, 3)
    p = make_plan(flat, [(0, 0), (0, 1), (0, 0)], battery=2, method="manual")
    for ext in (".csv", ".kml", ".geojson"):
        with pytest.raises(CovplanInputError, match=r"needs lon/lat, but the grid has no CRS"):
            save_plan(flat, p, tmp_path / f"p{ext}")
    # a grid without CRS can still go to a GeoPackage in its own units
    out = save_plan(flat, p, tmp_path / "flat.gpkg", crs=None)
    assert gpd.read_file(out, layer="waypoints").geometry.x.tolist() == [0.5, 1.5, 0.5]


# --------------------------------------------------------------------------- missions
def check_qgc_plan(doc: dict, *, fence: bool = False) -> list[dict]:
    """Apply QGroundControl's plan-loader rules; return the mission items.

    ``fence``: the geoFence has polygons (checked by QGC's fence rules), else it is empty.
    """
    assert doc["fileType"] == "Plan"
    assert doc["version"] == 1
    assert isinstance(doc["groundStation"], str) and doc["groundStation"]
    if fence:
        from test_airspace import qgc_fence_errors

        assert qgc_fence_errors(doc["geoFence"]) == []
        assert any(p["inclusion"] for p in doc["geoFence"]["polygons"])
    else:
        assert doc["geoFence"] == {"version": 2, "circles": [], "polygons": []}
    assert doc["rallyPoints"] == {"version": 2, "points": []}
    mission = doc["mission"]
    assert mission["version"] == 2
    home = mission["plannedHomePosition"]
    assert len(home) == 3 and all(isinstance(v, int | float) for v in home)
    assert -90 <= home[0] <= 90 and -180 <= home[1] <= 180
    assert mission["firmwareType"] in (12, 3)
    assert isinstance(mission["vehicleType"], int)
    assert mission["cruiseSpeed"] > 0 and mission["hoverSpeed"] > 0
    items = mission["items"]
    for jump, item in enumerate(items, start=1):
        assert item["type"] == "SimpleItem"
        assert item["command"] in (22, 16, 20)
        assert item["frame"] == (2 if item["command"] == 20 else 3)
        assert item["autoContinue"] is True
        assert item["doJumpId"] == jump
        params = item["params"]
        assert len(params) == 7
        assert all(p is None or (isinstance(p, int | float) and math.isfinite(p)) for p in params)
    assert items[0]["command"] == 22 and items[-1]["command"] == 20
    assert all(i["command"] == 16 for i in items[1:-1])
    return items


def test_qgc_plan_follows_the_loader_rules(island, tmp_path):
    G, plan = island
    out = save_qgc_plan(G, plan, tmp_path / "m.plan", altitude=90.0)
    doc = json.loads(out.read_text())
    items = check_qgc_plan(doc)
    # takeoff + one waypoint per position between leaving and reaching the base + RTL
    assert len(items) == 1 + (len(plan.walk) - 2) + 1
    home = doc["mission"]["plannedHomePosition"]
    wps = [i["params"] for i in items[1:-1]]
    assert all(p[:4] == [0.0, 0.0, 0.0, None] and p[6] == 90.0 for p in wps)
    lat = [home[0]] + [p[4] for p in wps] + [home[0]]
    lon = [home[1]] + [p[5] for p in wps] + [home[1]]
    assert _utm_error(G, plan.walk, lon, lat) < 1.0
    assert items[0]["params"][4:] == [home[0], home[1], 90.0]
    assert doc["mission"]["firmwareType"] == 12 and doc["mission"]["vehicleType"] == 2
    _no_leftovers(tmp_path)


def test_qgc_plan_options(island, tmp_path):
    G, plan = island
    doc = json.loads(
        save_qgc_plan(
            G, plan, tmp_path / "a.plan", firmware="ArduPilot", vehicle="fixed-wing",
            cruise_speed=25, hover_speed=1, hold=2, acceptance_radius=30, home_altitude=11,
        ).read_text()
    )  # fmt: skip
    check_qgc_plan(doc)
    assert doc["mission"]["firmwareType"] == 3 and doc["mission"]["vehicleType"] == 1
    assert doc["mission"]["cruiseSpeed"] == 25 and doc["mission"]["plannedHomePosition"][2] == 11
    assert doc["mission"]["items"][1]["params"][:3] == [2.0, 30.0, 0.0]


def test_simplify_keeps_the_corners_only(island, tmp_path):
    G, plan = island
    full = check_qgc_plan(json.loads(save_qgc_plan(G, plan, tmp_path / "f.plan").read_text()))
    short = check_qgc_plan(
        json.loads(save_qgc_plan(G, plan, tmp_path / "s.plan", simplify=True).read_text())
    )
    assert len(short) < len(full)
    # independently: a walk position is a corner when the moves in and out differ
    walk = plan.walk
    corners = [
        i
        for i in range(1, len(walk) - 1)
        if (walk[i][0] - walk[i - 1][0], walk[i][1] - walk[i - 1][1])
        != (walk[i + 1][0] - walk[i][0], walk[i + 1][1] - walk[i][1])
    ]
    assert len(short) == 2 + len(corners)
    kept = [(i["params"][4], i["params"][5]) for i in short[1:-1]]
    assert kept == [(full[i]["params"][4], full[i]["params"][5]) for i in corners]


def test_waypoints_file(island, tmp_path):
    G, plan = island
    out = save_waypoints(G, plan, tmp_path / "m.waypoints", altitude=100)
    lines = out.read_text().splitlines()
    assert lines[0] == "QGC WPL 110"
    rows = [line.split("\t") for line in lines[1:]]
    assert all(len(r) == 12 for r in rows)
    assert [int(r[0]) for r in rows] == list(range(len(rows)))
    # home + takeoff + waypoints + RTL
    assert len(rows) == 1 + 1 + (len(plan.walk) - 2) + 1
    home, takeoff, *wps, rtl = rows
    assert (home[1], home[2], home[3]) == ("1", "0", "16")
    assert (takeoff[1], takeoff[2], takeoff[3], float(takeoff[10])) == ("0", "3", "22", 100.0)
    assert all((r[1], r[2], r[3], r[11]) == ("0", "3", "16", "1") for r in wps)
    assert rtl[3] == "20"
    lat = [float(home[8])] + [float(r[8]) for r in wps] + [float(home[8])]
    lon = [float(home[9])] + [float(r[9]) for r in wps] + [float(home[9])]
    assert _utm_error(G, plan.walk, lon, lat) < 1.0


def test_mission_errors(island, tmp_path):
    G, plan = island
    for kwargs, pattern in [
        ({"altitude": 0}, r"altitude=0 must be a finite number > 0"),
        ({"altitude": float("nan")}, r"altitude=nan must be a finite"),
        ({"altitude": 20_000}, r"above 10 000 m"),
        (
            {"firmware": "betaflight"},
            r"firmware='betaflight' must be one of \['ardupilot', 'px4'\]",
        ),
        ({"vehicle": "boat"}, r"vehicle='boat' must be one of"),
        ({"cruise_speed": -1}, r"cruise_speed=-1 must be a finite number > 0"),
        ({"hold": "long"}, r"hold='long' is not a number; it must be a finite number >= 0"),
        ({"altitude": 10**400}, r"altitude=an integer of 401 digits must be a finite number > 0"),
        ({"home_altitude": "1"}, r"home_altitude='1' is not a number"),
        ({"firmware": "px5"}, r"firmware='px5' must be one of .* \(did you mean 'px4'\?\)"),
    ]:
        with pytest.raises(CovplanInputError, match=pattern):
            save_qgc_plan(G, plan, tmp_path / "x.plan", **kwargs)
    assert not (tmp_path / "x.plan").exists()
    flat = grid_from_dims(1, 3)
    p = make_plan(flat, [(0, 0), (0, 1), (0, 0)], battery=2, method="manual")
    with pytest.raises(
        CovplanInputError, match=r"save_qgc_plan needs lon/lat, but the grid has no CRS"
    ):
        save_qgc_plan(flat, p, tmp_path / "x.plan")
    with pytest.raises(CovplanInputError, match=r"save_waypoints needs lon/lat"):
        save_waypoints(flat, p, tmp_path / "x.waypoints")
    with pytest.raises(CovplanInputError, match=r"expected a covplan Plan"):
        save_qgc_plan(G, {"walk": plan.walk}, tmp_path / "x.plan")
    # a CRS that does not match the coordinates gives impossible lon/lat
    wrong = G.copy()
    wrong.graph["crs"] = "EPSG:4326"
    with pytest.raises(CovplanInputError, match=r"does not map to a valid lon/lat"):
        save_qgc_plan(wrong, plan, tmp_path / "x.plan")


@pytest.mark.parametrize(
    ("export", "name"),
    [
        (lambda G, p, d: save_plan(G, p, d / "h.geojson"), "save_plan"),
        (lambda G, p, d: save_plan(G, p, d / "h.gpkg"), "save_plan"),
        (lambda G, p, d: save_qgc_plan(G, p, d / "h.plan"), "save_qgc_plan"),
        (lambda G, p, d: save_waypoints(G, p, d / "h.waypoints"), "save_waypoints"),
    ],
)
def test_a_plan_that_stays_home_is_refused(island, tmp_path, export, name):
    G, plan = island
    home_only = make_plan(G, [plan.base], battery=1, method="manual")
    with pytest.raises(
        InfeasibleError,
        match=rf"{name}: the plan stays at its base \({plan.base[0]}, {plan.base[1]}\) "
        r".*battery 1; "
        r"the cheapest trip out and back costs 2\): there is no flight to export; plan again "
        r"with a larger battery",
    ):
        export(G, home_only, tmp_path)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize(
    ("make_path", "pattern"),
    [
        (lambda d: d, r"cannot write the \w+ to '.*': it is a directory; pass a file name"),
        (lambda d: 5, r"cannot write the \w+: 5 \(a int\) is not a file path; pass a str"),
        (lambda d: None, r"cannot write the \w+: None \(a NoneType\) is not a file path"),
        (lambda d: d / "no" / "x.geojson", r"the directory '.*no' of '.*' does not exist"),
    ],
)
@pytest.mark.parametrize("export", [save_plan, save_qgc_plan, save_waypoints])
def test_unusable_output_paths(island, tmp_path, make_path, pattern, export):
    G, plan = island
    if make_path(tmp_path) is tmp_path:
        target = tmp_path / "taken.geojson"
        target.mkdir()
        path = target
    else:
        path = make_path(tmp_path)
    with pytest.raises(CovplanInputError, match=pattern):
        export(G, plan, path)
