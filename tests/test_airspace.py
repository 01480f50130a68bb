"""No-fly zones: restrict, exclude=, the base check, plots and the QGC geofence."""

from __future__ import annotations

import copy
import json

import geopandas as gpd
import matplotlib
import networkx as nx
import numpy as np
import pyproj
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, box

from covplan import CovplanInputError, NodeNotInGraphError, importance_from_random, plan_coverage
from covplan.airspace import no_fly_zones, restrict
from covplan.datasets import HILO_AIRPORT, hawaii_boundary, hawaii_grid
from covplan.grid import cell_at, grid_from_boundary, grid_from_dims
from covplan.io import save_qgc_plan
from tests._walks import check_walk

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from covplan.plot import plot_importance, plot_plan

UTM5 = "EPSG:32605"


def cell_box(G, n):
    d, h = G.nodes[n], G.graph["cell_size"] / 2
    return box(d["x"] - h, d["y"] - h, d["x"] + h, d["y"] + h)


def blocked_brute(G, zone) -> set:
    """Cells whose square shares area (or, for lines/points, interior points) with the zone."""
    out = set()
    for n in G:
        sq = cell_box(G, n)
        if zone.area > 0:
            if sq.intersection(zone).area > 0:
                out.add(n)
        elif sq.intersects(zone) and not sq.boundary.contains(sq.intersection(zone)):
            out.add(n)
    return out


# --------------------------------------------------------------------------- restrict
@pytest.mark.parametrize(
    "zone",
    [
        box(2.3, 1.0, 4.0, 2.7),  # edges on cell edges (2 of them), others inside cells
        Point(3.2, 3.6).buffer(1.4),
        LineString([(0.2, 0.2), (5.8, 4.1)]),
        Point(1.5, 1.5),  # a point inside a cell
    ],
)
def test_restrict_removes_exactly_the_cells_a_zone_meets(zone):
    G = grid_from_dims(6, 6)
    R = restrict(G, zone)
    assert set(G) - set(R) == blocked_brute(G, zone)
    assert G.number_of_nodes() == 36  # the input is unchanged
    assert set(R.edges) == set(G.subgraph(R).edges)
    assert [dict(R.nodes[n]) for n in R] == [dict(G.nodes[n]) for n in R]
    assert R.graph["no_fly"] == [
        {"name": "zone 0", "wkt": shapely.to_wkt(zone, rounding_precision=-1), "buffer": 0.0}
    ]


def _restrict_cases():
    island = hawaii_grid(10_000)  # the neighbour order of G.copy(), in UTM 5N
    kilauea = Point(260_000.0, 2_146_000.0).buffer(25_000.0)
    D = grid_from_dims(5, 6).to_directed()
    D.remove_edge((1, 1), (1, 2))
    D.edges[(3, 3), (3, 2)]["energy"] = 4.0
    G = grid_from_dims(5, 6, connectivity=8)
    G.graph["no_fly"] = [{"name": "old", "wkt": "POINT (0 0)", "buffer": 0.0}]
    return {
        "island": (island, kilauea),
        "digraph": (D, box(2.3, 1.0, 4.0, 2.7)),
        "8-connected, zones already": (G, LineString([(0.2, 0.2), (5.8, 4.1)])),
    }


@pytest.mark.parametrize("case", list(_restrict_cases()))
def test_restrict_equals_copy_then_remove_nodes(case):
    from tests.test_nxbulk import assert_same_graph

    G, zone = _restrict_cases()[case]
    before = (list(G.nodes(data=True)), list(G.edges(data=True)), copy.deepcopy(G.graph))
    R = restrict(G, zone)
    # the public-API result: G.copy(), then remove the cells
    ref = G.copy()
    ref.remove_nodes_from(blocked_brute(G, zone))
    entry = {"name": "zone 0", "wkt": shapely.to_wkt(zone, rounding_precision=-1), "buffer": 0.0}
    ref.graph["no_fly"] = [*(G.graph.get("no_fly") or []), entry]
    assert 0 < R.number_of_nodes() < G.number_of_nodes()
    assert_same_graph(R, ref)
    # a new graph: changing it leaves G as it was
    for _, d in R.nodes(data=True):
        d["importance"] = -1.0
    for _, _, d in R.edges(data=True):
        d["energy"] = -1.0
    R.graph["no_fly"].append({"name": "new"})
    R.remove_node(next(iter(R)))
    assert (list(G.nodes(data=True)), list(G.edges(data=True)), G.graph) == before


def test_a_square_only_touching_a_zone_is_kept():
    G = grid_from_dims(3, 3)
    R = restrict(G, box(1, 1, 2, 2))  # exactly the middle cell
    assert set(G) - set(R) == {(1, 1)}
    R = restrict(G, Point(1.0, 1.0))  # a corner shared by four cells
    assert set(R) == set(G)


def test_buffer_grows_the_zone_in_metres():
    G = grid_from_dims(9, 9, cell_size=100.0)
    zone = Point(450, 450)
    R = restrict(G, zone, buffer=120)
    assert set(G) - set(R) == blocked_brute(G, zone.buffer(120))
    assert R.graph["no_fly"][0]["buffer"] == 120.0
    assert no_fly_zones(R).geometry.iloc[0].area == pytest.approx(zone.buffer(120).area)


def test_zones_reprojected_named_and_appended(tmp_path):
    G = hawaii_grid(10_000)
    parks = gpd.GeoDataFrame(
        {"name": ["Volcano park", "Airport"]},
        geometry=gpd.GeoSeries([Point(-155.25, 19.40), Point(*HILO_AIRPORT)], crs="EPSG:4326")
        .to_crs(UTM5)
        .buffer([25_000, 6_000])
        .to_crs("EPSG:4326"),
        crs="EPSG:4326",
    )
    parks.iloc[:1].to_file(tmp_path / "park.gpkg")
    R = restrict(G, tmp_path / "park.gpkg")
    RR = restrict(R, parks.iloc[1:])
    in_utm = parks.to_crs(UTM5).geometry
    assert set(G) - set(R) == blocked_brute(G, in_utm.iloc[0])
    assert set(R) - set(RR) == blocked_brute(R, in_utm.iloc[1])
    assert [z["name"] for z in RR.graph["no_fly"]] == ["Volcano park", "Airport"]
    zones = no_fly_zones(RR)
    assert zones.crs == UTM5
    for got, want in zip(zones.geometry, in_utm, strict=True):
        assert got.equals_exact(want, 1e-6)


def test_zone_errors_name_the_problem(tmp_path):
    G = grid_from_dims(3, 3)
    with pytest.raises(CovplanInputError, match=r"buffer=-1 must be a finite number >= 0"):
        restrict(G, Point(1, 1), buffer=-1)
    with pytest.raises(CovplanInputError, match=r"zone file .*nope.gpkg' does not exist"):
        restrict(G, tmp_path / "nope.gpkg")
    with pytest.raises(CovplanInputError, match=r"zones of type int are not supported"):
        restrict(G, 5)
    with pytest.raises(CovplanInputError, match=r"the zones are empty"):
        restrict(G, shapely.Polygon())
    H = hawaii_grid(20_000)
    with pytest.raises(CovplanInputError, match=r"the zones have no CRS; set one"):
        restrict(H, gpd.GeoDataFrame(geometry=[Point(0, 0)]))
    with pytest.raises(CovplanInputError, match=r"the grid has no CRS"):
        restrict(G, gpd.GeoDataFrame(geometry=[Point(0, 0)], crs="EPSG:4326"))


def test_base_inside_a_zone_is_an_error_naming_the_zone():
    G = importance_from_random(grid_from_dims(6, 6), seed=0)
    zones = gpd.GeoDataFrame({"name": ["open", "Haleakalā NP"]},
                             geometry=[box(5, 5, 6, 6), box(2.2, 2.2, 3.8, 3.8)])  # fmt: skip
    R = restrict(G, zones)
    want = r"base \(3, 2\) lies in no-fly zone 'Haleakalā NP' \(G.graph\['no_fly'\]\[1\]\)"
    with pytest.raises(NodeNotInGraphError, match=want + ": covplan.restrict removed its cell"):
        plan_coverage(R, (3, 2), 10)
    with pytest.raises(NodeNotInGraphError, match=r"base \(9, 9\) is not a node"):
        plan_coverage(R, (9, 9), 10)


def test_exclude_equals_restrict():
    area = Point(0, 0).buffer(5_000)
    zone = box(-1_000, -6_000, 1_500, 0)
    G = grid_from_boundary(area, 500, crs=UTM5, exclude=zone)
    R = restrict(grid_from_boundary(area, 500, crs=UTM5), zone)
    assert nx.utils.graphs_equal(G, R)
    assert list(G) == list(R)
    assert G.graph["no_fly"] == R.graph["no_fly"]


def test_a_zone_cutting_the_area_in_two_is_fine():
    G = importance_from_random(grid_from_dims(5, 9), seed=2)
    R = restrict(G, box(4.1, -1, 4.9, 6))  # column 4 removed: two halves
    assert nx.number_connected_components(R) == 2
    for method in ("paper", "lookahead", "optimal", "auto"):
        plan = plan_coverage(R, (2, 1), 14, method=method)
        check_walk(R, plan.walk, (2, 1), 14)
        assert all(c < 4 for _, c in plan.walk)


# --------------------------------------------------------------------------- property
def _zone(kind, x, y, a, b):
    return box(x, y, x + a, y + b) if kind == "box" else Point(x, y).buffer(a / 2)


zones_st = st.lists(
    st.tuples(
        st.sampled_from(["box", "circle"]),
        st.floats(-1, 7, allow_nan=False),
        st.floats(-1, 7, allow_nan=False),
        st.floats(0.1, 3, allow_nan=False),
        st.floats(0.1, 3, allow_nan=False),
    ),
    min_size=1,
    max_size=3,
)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    zones=zones_st,
    seed=st.integers(0, 10_000),
    battery=st.integers(0, 14),
    method=st.sampled_from(["paper", "lookahead", "optimal", "auto"]),
)
def test_no_walk_enters_a_restricted_cell(zones, seed, battery, method):
    G = importance_from_random(grid_from_dims(7, 7), seed=seed)
    geoms = [_zone(*z) for z in zones]
    R = restrict(G, gpd.GeoDataFrame(geometry=geoms))
    if not R.number_of_nodes():
        return
    base = sorted(R)[seed % R.number_of_nodes()]
    plan = plan_coverage(R, base, battery, method=method)
    check_walk(R, plan.walk, base, battery)
    for n in plan.walk:
        assert all(cell_box(G, n).intersection(z).area == 0 for z in geoms), n


# --------------------------------------------------------------------------- plots
def test_plots_draw_the_zones_hatched():
    G = importance_from_random(grid_from_dims(6, 6), seed=1)
    ring = Point(3, 3).buffer(2).difference(Point(3, 3).buffer(1))
    zones = gpd.GeoDataFrame({"name": ["ring", "corner"]}, geometry=[ring, box(0, 0, 1, 1)])
    R = restrict(G, zones)
    fig, ax = plot_importance(R)
    (patch,) = [p for p in ax.patches if p.get_gid() == "no_fly"]
    assert patch.get_hatch() == "////"
    verts = patch.get_path().vertices
    # the exterior and the hole of the ring, and the box: three closed rings
    assert (patch.get_path().codes == 79).sum() == 3
    r = np.hypot(verts[:-5, 0] - 3, verts[:-5, 1] - 3)  # the box's 5 vertices come last
    assert np.isclose(r.max(), 2) and np.isclose(r.min(), 1)
    plt.close(fig)
    plan = plan_coverage(R, (5, 5), 6, method="paper")
    fig, ax = plot_plan(R, plan)
    assert [p.get_gid() for p in ax.patches].count("no_fly") == 1
    assert "no-fly zone" in [t.get_text() for t in ax.get_legend().get_texts()]
    plt.close(fig)
    fig, ax = plot_importance(G)
    assert [p for p in ax.patches if p.get_gid() == "no_fly"] == []
    plt.close(fig)


# --------------------------------------------------------------------------- QGC geofence
def qgc_fence_errors(fence) -> list[str]:
    """QGroundControl's GeoFenceController/QGCFencePolygon/QGCMapPolygon load rules."""
    errs = []
    if not isinstance(fence, dict) or fence.get("version") != 2:
        return ["geoFence version must be 2 (QGC ignores version 1 or none)"]
    for key in ("circles", "polygons"):
        if not isinstance(fence.get(key), list):
            errs.append(f"{key} must be an array")
    for i, poly in enumerate(fence.get("polygons", [])):
        if not isinstance(poly, dict):
            errs.append(f"polygon {i} not an object")
            continue
        if not isinstance(poly.get("version"), int | float) or poly["version"] != 1:
            errs.append(f"polygon {i}: version must be the number 1")
        if not isinstance(poly.get("inclusion"), bool):
            errs.append(f"polygon {i}: inclusion must be a bool")
        pts = poly.get("polygon")
        if not isinstance(pts, list):
            errs.append(f"polygon {i}: polygon must be an array")
            continue
        for p in pts:
            ok = isinstance(p, list) and len(p) in (2, 3)
            ok = ok and all(isinstance(v, int | float) and not isinstance(v, bool) for v in p)
            if not ok or not (-90 <= p[0] <= 90 and -180 <= p[1] <= 180):
                errs.append(f"polygon {i}: vertex {p!r} is not [lat, lon]")
                break
        if len(pts) < 3 or pts[0] == pts[-1]:
            errs.append(f"polygon {i}: needs >= 3 vertices, not closed")
    return errs


def test_qgc_plan_carries_zones_and_boundary_as_geofence(tmp_path):
    G = hawaii_grid(10_000)
    base = cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    park = gpd.GeoDataFrame(
        {"name": ["Volcano park"]},
        geometry=gpd.GeoSeries([Point(-155.25, 19.40)], crs="EPSG:4326").to_crs(UTM5).buffer(25e3),
        crs=UTM5,
    )
    R = restrict(G, park)
    plan = plan_coverage(R, base, 20, method="paper")
    doc = json.loads(save_qgc_plan(R, plan, tmp_path / "a.plan", boundary=hawaii_boundary())
                     .read_text())  # fmt: skip
    fence = doc["geoFence"]
    assert qgc_fence_errors(fence) == []
    inc = [p for p in fence["polygons"] if p["inclusion"]]
    exc = [p for p in fence["polygons"] if not p["inclusion"]]
    # the island's polygon(s) in, the park out
    island = hawaii_boundary().to_crs("EPSG:4326").geometry.iloc[0]
    parts = list(getattr(island, "geoms", [island]))
    assert len(inc) == len(parts)
    for p, part in zip(inc, parts, strict=True):
        lonlat = np.asarray(part.exterior.coords)[:-1]
        assert np.allclose(np.asarray(p["polygon"])[:, ::-1], lonlat, atol=1e-7)
    (zone,) = exc
    to_ll = pyproj.Transformer.from_crs(UTM5, "EPSG:4326", always_xy=True)
    xy = np.asarray(park.geometry.iloc[0].exterior.coords)[:-1]
    lon, lat = to_ll.transform(xy[:, 0], xy[:, 1])
    assert np.allclose(zone["polygon"], np.column_stack([lat, lon]), atol=1e-9)
    # the base (home) is inside the fence, outside the zone
    home = Point(doc["mission"]["plannedHomePosition"][1], doc["mission"]["plannedHomePosition"][0])
    assert shapely.Polygon(np.asarray(zone["polygon"])[:, ::-1]).disjoint(home)
    # without boundary: the grid's raster rectangle is the inclusion polygon
    doc = json.loads(save_qgc_plan(R, plan, tmp_path / "b.plan").read_text())
    assert qgc_fence_errors(doc["geoFence"]) == []
    (rect,) = [p for p in doc["geoFence"]["polygons"] if p["inclusion"]]
    back = pyproj.Transformer.from_crs("EPSG:4326", UTM5, always_xy=True)
    x, y = back.transform([v[1] for v in rect["polygon"]], [v[0] for v in rect["polygon"]])
    (x0, y0), size, (rows, cols) = G.graph["origin"], G.graph["cell_size"], G.graph["shape"]
    assert np.allclose(sorted(x), [x0, x0, x0 + cols * size, x0 + cols * size], atol=1e-3)
    assert np.allclose(sorted(y), [y0 - rows * size] * 2 + [y0] * 2, atol=1e-3)
    # a grid without zones and no boundary: an empty fence, as before
    doc = json.loads(save_qgc_plan(G, plan_coverage(G, base, 6), tmp_path / "c.plan").read_text())
    assert doc["geoFence"] == {"circles": [], "polygons": [], "version": 2}


def test_fence_checker_rejects_what_qgc_rejects():
    tri = [[1, 2], [1, 3], [2, 2]]
    good = {
        "version": 2,
        "circles": [],
        "polygons": [{"version": 1, "inclusion": True, "polygon": tri}],
    }
    assert qgc_fence_errors(good) == []
    for bad in (
        {**good, "version": 1},
        {"version": 2, "polygons": []},
        {**good, "polygons": [{"version": 2, "inclusion": True, "polygon": [[1, 2]] * 3}]},
        {**good, "polygons": [{"version": 1, "inclusion": 1, "polygon": [[1, 2], [1, 3], [2, 2]]}]},
        {**good, "polygons": [{"version": 1, "inclusion": True, "polygon": [[1, 200], [1, 3]]}]},
    ):
        assert qgc_fence_errors(bad)


def _band_zones():
    from shapely.geometry import GeometryCollection, MultiPoint, MultiPolygon, Polygon

    ring = Point(7.3, 6.1).buffer(5.2)
    holed = Polygon(ring.exterior.coords, [Point(7.0, 6.4).buffer(2.1).exterior.coords])
    return {
        "disc": Point(6.2, 7.7).buffer(4.4),
        "disc with a hole": holed,
        "two boxes": MultiPolygon([box(1.0, 1.0, 3.0, 2.5), box(8.5, 9.0, 13.2, 12.0)]),
        "box on cell edges": box(2.0, 3.0, 9.0, 8.0),
        "thin sliver": Polygon([(0.5, 0.5), (13.5, 9.7), (13.5, 9.71)]),
        "long line": LineString([(0.2, 13.1), (7.7, 0.3), (13.9, 6.6)]),
        "line on a cell edge": LineString([(3.0, 1.0), (3.0, 9.0)]),
        "points": MultiPoint([(4.5, 4.5), (6.0, 6.0), (11.2, 3.9)]),
        "collection": GeometryCollection([box(1.2, 1.2, 4.6, 3.3), LineString([(6, 9), (12, 11)])]),
    }


@pytest.mark.parametrize("cell", [1.0, 0.7])
@pytest.mark.parametrize("name", list(_band_zones()))
def test_zone_cells_away_from_the_edges_equal_the_square_test(name, cell):
    # the squares far from a zone's edges are decided by their centre alone; every
    # square must get the answer of the square-by-square test
    from covplan.airspace import _zone_cells

    zone = _band_zones()[name]
    G = grid_from_dims(20, 20, cell_size=cell)
    zone = shapely.affinity.scale(zone, cell, cell, origin=(0, 0))
    hit = _zone_cells(G, [zone])
    # the rule square by square: the square meets the zone, and not only on its edges
    want = {n for n in G if cell_box(G, n).intersects(zone) and not cell_box(G, n).touches(zone)}
    if name != "collection":  # (blocked_brute reads a collection's area only)
        assert want == blocked_brute(G, zone)
    assert {n for n, h in zip(G, hit.tolist(), strict=True) if h} == want
    assert len(want) < G.number_of_nodes()
    assert want or name == "line on a cell edge"  # only touches the squares it runs between
