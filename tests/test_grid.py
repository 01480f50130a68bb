"""Tests of covplan.grid: grids from boundaries and shapes, cell lookup, GeoDataFrames."""

from __future__ import annotations

import math

import geopandas as gpd
import networkx as nx
import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, MultiPolygon, Point, Polygon, box

import covplan
from covplan import (
    BoundaryError,
    CovplanInputError,
    CovplanWarning,
    OutsideGridError,
    cell_at,
    grid_from_boundary,
    grid_from_dims,
    read_boundary,
)
from covplan.datasets import hawaii_boundary

UTM = "EPSG:32605"


def expected_edges(rows: int, cols: int, connectivity: int) -> int:
    """Edges of a full rows x cols grid, counted independently."""
    orth = rows * (cols - 1) + (rows - 1) * cols
    diag = 2 * (rows - 1) * (cols - 1) if connectivity == 8 else 0
    return orth + diag


@pytest.mark.parametrize("connectivity", [4, 8])
@pytest.mark.parametrize(("w", "h"), [(1000, 1000), (700, 300), (100, 900)])
def test_rectangle_has_exact_nodes_and_edges(connectivity, w, h):
    G = grid_from_boundary(box(0, 0, w, h), 100, crs=UTM, connectivity=connectivity)
    rows, cols = h // 100, w // 100
    assert G.graph["shape"] == (rows, cols)
    assert set(G.nodes) == {(r, c) for r in range(rows) for c in range(cols)}
    assert G.number_of_edges() == expected_edges(rows, cols, connectivity)
    # every edge joins raster neighbours with the right energy and length
    for u, v, d in G.edges(data=True):
        dr, dc = abs(u[0] - v[0]), abs(u[1] - v[1])
        assert (dr, dc) in {(0, 1), (1, 0)} or (connectivity == 8 and (dr, dc) == (1, 1))
        diagonal = dr == dc == 1
        assert d["energy"] == pytest.approx(math.sqrt(2) if diagonal else 1.0)
        assert d["length"] == pytest.approx(100 * (math.sqrt(2) if diagonal else 1.0))
        assert set(d) == {"energy", "length"}


def test_schema_follows_design():
    G = grid_from_boundary(box(1000, 2000, 1300, 2200), 100, crs=UTM, name="box")
    assert G.graph == {
        "crs": UTM,
        "cell_size": 100.0,
        "shape": (2, 3),
        "origin": (1000.0, 2200.0),
        "connectivity": 4,
        "name": "box",
    }
    # row 0 is the north edge, col 0 the west edge
    assert G.nodes[(0, 0)] == {"x": 1050.0, "y": 2150.0, "importance": 1.0, "inside": True}
    assert G.nodes[(1, 2)]["x"] == 1250.0 and G.nodes[(1, 2)]["y"] == 2050.0
    for _, d in G.nodes(data=True):
        assert isinstance(d["importance"], float) and d["inside"] is True


def test_only_cells_with_centre_inside_are_nodes():
    # an L-shaped polygon: the top-right 2 x 2 block is outside
    poly = Polygon([(0, 0), (400, 0), (400, 200), (200, 200), (200, 400), (0, 400)])
    G = grid_from_boundary(poly, 100, crs=UTM)
    assert G.graph["shape"] == (4, 4)
    outside = {(0, 2), (0, 3), (1, 2), (1, 3)}
    assert set(G.nodes) == {(r, c) for r in range(4) for c in range(4)} - outside
    assert G.number_of_edges() == 16  # counted by hand on the L
    K = grid_from_boundary(poly, 100, crs=UTM, keep_outside=True)
    assert K.number_of_nodes() == 16
    assert {n for n, i in K.nodes(data="inside") if not i} == outside
    assert all(K.nodes[n]["importance"] == 0.0 for n in outside)
    assert K.number_of_edges() == expected_edges(4, 4, 4)


def test_holes_are_not_nodes():
    poly = box(0, 0, 500, 500).difference(box(200, 200, 300, 300))
    G = grid_from_boundary(poly, 100, crs=UTM)
    assert (2, 2) not in G and G.number_of_nodes() == 24


def test_sources_agree(tmp_path):
    poly = box(0, 0, 600, 400)
    gdf = gpd.GeoDataFrame(geometry=[poly], crs=UTM)
    shp, gpkg, geojson = tmp_path / "b.shp", tmp_path / "b.gpkg", tmp_path / "b.geojson"
    gdf.to_file(shp)
    gdf.to_file(gpkg, driver="GPKG")
    gdf.to_file(geojson, driver="GeoJSON")
    ref = grid_from_boundary(poly, 100, crs=UTM)
    for src in (gdf, gdf.geometry, shp, gpkg, str(geojson)):
        G = grid_from_boundary(src, 100)
        assert dict(G.nodes(data=True)) == dict(ref.nodes(data=True))
        assert sorted(G.edges(data=True)) == sorted(ref.edges(data=True))
        assert {k: v for k, v in G.graph.items() if k != "name"} == {
            k: v for k, v in ref.graph.items() if k != "name"
        }
    assert grid_from_boundary(shp, 100).graph["name"] == "b"


def test_big_island_area_and_crs():
    boundary = hawaii_boundary()
    area = boundary.to_crs(UTM).area.iloc[0]
    for cell in (5_000, 1_000):
        G = grid_from_boundary(boundary, cell)
        assert G.graph["crs"] == "EPSG:32605"  # lon/lat in -> its UTM zone (5N)
        assert G.number_of_nodes() * cell**2 == pytest.approx(area, rel=0.03)
        assert nx.is_connected(G)


def test_multipolygon_gives_one_component_per_island():
    islands = MultiPolygon(
        [box(0, 0, 1000, 1000), box(3000, 0, 4000, 500), box(0, 3000, 500, 3500)]
    )
    G = grid_from_boundary(islands, 100, crs=UTM)
    comps = sorted(len(c) for c in nx.connected_components(G))
    assert comps == [25, 50, 100]


def test_projected_target_crs_is_used():
    lonlat = box(-155.2, 19.6, -155.1, 19.7)
    G = grid_from_boundary(gpd.GeoDataFrame(geometry=[lonlat], crs=4326), 1000, crs="EPSG:3857")
    assert G.graph["crs"] == "EPSG:3857"
    H = grid_from_boundary(lonlat, 1000, crs="EPSG:4326")
    assert H.graph["crs"] == "EPSG:32605"


def test_invalid_polygon_is_repaired_with_a_warning():
    bowtie = Polygon([(0, 0), (1000, 1000), (1000, 0), (0, 1000)])
    with pytest.warns(CovplanWarning, match="invalid polygon.*make_valid"):
        G = grid_from_boundary(bowtie, 100, crs=UTM)
    assert G.number_of_nodes() > 0
    assert all(
        shapely.contains_xy(shapely.make_valid(bowtie), d["x"], d["y"])
        for _, d in G.nodes(data=True)
    )


@pytest.mark.parametrize(
    ("boundary", "kwargs", "match"),
    [
        (Polygon(), {"crs": UTM}, "is empty"),
        (LineString([(0, 0), (1, 1)]), {"crs": UTM}, "LineString.*must be Polygon or MultiPolygon"),
        (Point(0, 0), {"crs": UTM}, "Point"),
        (box(0, 0, 10, 10), {}, "has no CRS; pass crs="),
        (box(0, 0, 10, 10), {"crs": "not-a-crs"}, "not a CRS pyproj understands"),
        (42, {}, "type int is not supported"),
    ],
)
def test_bad_boundaries(boundary, kwargs, match):
    with pytest.raises(BoundaryError, match=match):
        grid_from_boundary(boundary, 100, **kwargs)


def test_missing_and_non_vector_files(tmp_path):
    with pytest.raises(BoundaryError, match=r"does not exist"):
        grid_from_boundary(tmp_path / "nope.gpkg", 100)
    junk = tmp_path / "junk.geojson"
    junk.write_text("this is not a vector file")
    with pytest.raises(BoundaryError, match=r"junk.geojson.*not a vector file"):
        grid_from_boundary(junk, 100)
    nocrs = tmp_path / "nocrs.geojson"
    nocrs.write_text('{"type": "FeatureCollection", "features": []}')
    with pytest.raises(BoundaryError, match="empty"):
        grid_from_boundary(nocrs, 100)


@pytest.mark.parametrize("bad", [0, -5, float("nan"), float("inf"), "100", True])
def test_bad_cell_size(bad):
    with pytest.raises(CovplanInputError, match=r"cell_size="):
        grid_from_boundary(box(0, 0, 1000, 1000), bad, crs=UTM)


def test_cell_size_too_large():
    ring = box(0, 0, 1000, 1000).difference(box(100, 100, 900, 900))
    with pytest.raises(CovplanInputError, match=r"so large that no cell centre.*smaller cell_size"):
        grid_from_boundary(ring, 1000, crs=UTM)


def test_bad_connectivity():
    with pytest.raises(CovplanInputError, match=r"connectivity=6 must be 4"):
        grid_from_dims(3, 3, connectivity=6)


def test_grid_from_dims():
    G = grid_from_dims(15, 15)
    assert G.number_of_nodes() == 225 and G.number_of_edges() == expected_edges(15, 15, 4)
    assert G.graph["crs"] is None and G.graph["shape"] == (15, 15)
    assert G.nodes[(14, 0)]["x"] == 0.5 and G.nodes[(14, 0)]["y"] == 0.5
    G8 = grid_from_dims(4, 5, cell_size=2.0, connectivity=8)
    assert G8.number_of_edges() == expected_edges(4, 5, 8)
    assert G8.edges[(0, 0), (1, 1)]["length"] == pytest.approx(2 * math.sqrt(2))
    with pytest.raises(CovplanInputError, match=r"rows=0 must be a whole number"):
        grid_from_dims(0, 3)


def test_cell_at_in_grid_and_lonlat():
    G = grid_from_boundary(hawaii_boundary(), 5_000)
    # every node's own centre maps back to it
    for n in list(G.nodes)[::25]:
        assert cell_at(G, G.nodes[n]["x"], G.nodes[n]["y"]) == n
    hilo = cell_at(G, -155.048, 19.720, crs="EPSG:4326")
    tr = covplan.grid.pyproj.Transformer.from_crs(4326, UTM, always_xy=True)
    x, y = tr.transform(-155.048, 19.720)
    assert abs(G.nodes[hilo]["x"] - x) <= 2_500 and abs(G.nodes[hilo]["y"] - y) <= 2_500


def test_cell_at_outside_names_nearest():
    G = grid_from_dims(3, 3, cell_size=10.0)
    with pytest.raises(OutsideGridError, match=r"outside every cell.*nearest cell is \(0, 2\)"):
        cell_at(G, 45.0, 35.0)
    H = G.copy()
    H.remove_node((1, 1))
    with pytest.raises(OutsideGridError, match=r"raster cell \(1, 1\)"):
        cell_at(H, 15.0, 15.0)


def test_grid_to_gdfs_squares_and_moves():
    from covplan.convert import grid_to_gdfs

    G = grid_from_boundary(box(0, 0, 300, 200), 100, crs=UTM)
    G.nodes[(0, 1)]["visits"] = 2
    gdf, moves = grid_to_gdfs(G)
    assert gdf.visits.isna().tolist() == [True, False, True, True, True, True]
    assert gdf.visits[1] == 2
    assert len(moves) == G.number_of_edges() == 7 and moves.crs.to_epsg() == 32605
    for m in moves.itertuples():
        (x0, y0), (x1, y1) = m.geometry.coords
        assert (x0, y0, x1, y1) == (
            G.nodes[m.u]["x"],
            G.nodes[m.u]["y"],
            G.nodes[m.v]["x"],
            G.nodes[m.v]["y"],
        )
        assert m.energy == G.edges[m.u, m.v]["energy"] and m.length == 100.0
    assert grid_to_gdfs(G, edges=False).equals(gdf)
    assert len(gdf) == 6 and gdf.crs.to_epsg() == 32605
    assert list(zip(gdf.row, gdf.col, strict=True)) == sorted(G.nodes)
    assert np.allclose(gdf.geometry.area, 100 * 100)
    for row in gdf.itertuples():
        c = row.geometry.centroid
        assert (c.x, c.y) == (row.x, row.y)
        assert row.geometry.bounds == (row.x - 50, row.y - 50, row.x + 50, row.y + 50)


def test_read_boundary_dissolves_features():
    gdf = gpd.GeoDataFrame(geometry=[box(0, 0, 1, 1), box(1, 0, 2, 1)], crs=UTM)
    out = read_boundary(gdf)
    assert len(out) == 1 and out.area.iloc[0] == pytest.approx(2.0)


def test_a_new_grid_starts_at_importance_one_inside_and_zero_outside():
    area = Polygon([(0, 0), (300, 0), (0, 300)])  # a triangle: some raster cells are outside
    G = grid_from_boundary(area, 100, crs="EPSG:32605", keep_outside=True)
    imp = {n: d["importance"] for n, d in G.nodes(data=True)}
    assert {imp[n] for n in G if G.nodes[n]["inside"]} == {1.0}
    assert {imp[n] for n in G if not G.nodes[n]["inside"]} == {0.0}
    assert all(type(v) is float for v in imp.values())
    assert {d["importance"] for _, d in grid_from_dims(3, 3).nodes(data=True)} == {1.0}
    H = grid_from_boundary(area, 100, crs="EPSG:32605", importance=0.0)
    assert {d["importance"] for _, d in H.nodes(data=True)} == {0.0}
    assert {d["importance"] for _, d in grid_from_dims(2, 2, importance=7).nodes(data=True)} == {
        7.0
    }
    for bad in (-1, float("nan"), "1", True):
        with pytest.raises(CovplanInputError, match=r"importance=.* (must be a finite|is not a)"):
            grid_from_dims(2, 2, importance=bad)
