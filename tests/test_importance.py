"""Tests of covplan.importance: every layer writes the values it should, and bad values fail."""

from __future__ import annotations

import geopandas as gpd
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely.geometry import LineString, Point, box

from covplan import (
    CovplanInputError,
    ImportanceError,
    classify_importance,
    grid_from_boundary,
    grid_from_dims,
    importance_from_gaussians,
    importance_from_lines,
    importance_from_polygons,
    importance_from_random,
    set_importance,
)
from covplan.importance import PAPER_LEVELS, importance_array, importance_from_points

UTM = "EPSG:32605"


def imp(G):
    return {n: d["importance"] for n, d in G.nodes(data=True)}


def test_set_importance_array_mapping_callable():
    G = grid_from_dims(2, 3)
    arr = np.arange(6, dtype=float).reshape(2, 3)
    set_importance(G, arr)
    assert imp(G) == {(r, c): float(arr[r, c]) for r in range(2) for c in range(3)}
    set_importance(G, {(1, 2): 42})
    assert G.nodes[(1, 2)]["importance"] == 42.0 and G.nodes[(0, 0)]["importance"] == 0.0
    set_importance(G, lambda x, y: 10 * x + y)
    for _, d in G.nodes(data=True):
        assert d["importance"] == pytest.approx(10 * d["x"] + d["y"])
    assert isinstance(G.nodes[(0, 0)]["importance"], float)


def test_set_importance_on_a_grid_with_missing_cells():
    G = grid_from_boundary(box(0, 0, 300, 300).difference(box(100, 100, 200, 200)), 100, crs=UTM)
    arr = np.arange(9, dtype=float).reshape(3, 3)
    set_importance(G, arr)
    assert (1, 1) not in G and G.nodes[(2, 2)]["importance"] == 8.0
    out = importance_array(G)
    assert np.isnan(out[1, 1]) and out[2, 2] == 8.0


@pytest.mark.parametrize(
    ("values", "match"),
    [
        (np.zeros((3, 2)), r"shape \(3, 2\) but the grid's shape is \(2, 3\)"),
        (np.full((2, 3), -1.0), r"negative or not finite, first -1\.0 at \(0, 0\)"),
        ([[0, 1, np.nan], [0, 0, 0]], r"first nan at \(0, 2\)"),
        ({(5, 5): 1.0}, r"node \(5, 5\) is not in the graph"),
        ({(0, 1): float("inf")}, r"first inf at \(0, 1\)"),
    ],
)
def test_set_importance_rejects_bad_values(values, match):
    G = grid_from_dims(2, 3)
    before = imp(G)
    with pytest.raises(ImportanceError, match=match):
        set_importance(G, values)
    assert imp(G) == before  # nothing written


def test_polygons_max_sum_replace_and_reprojection():
    G = grid_from_boundary(box(0, 0, 400, 100), 100, crs=UTM)  # cells (0, 0)..(0, 3)
    set_importance(G, {(0, 0): 5.0, (0, 1): 5.0})
    zones = gpd.GeoDataFrame(
        {"hazard": [10.0, 1.0]}, geometry=[box(0, 0, 260, 100), box(140, 0, 400, 100)], crs=UTM
    )
    importance_from_polygons(G, zones, "hazard")
    assert [G.nodes[(0, c)]["importance"] for c in range(4)] == [10.0, 10.0, 10.0, 1.0]
    G2 = grid_from_boundary(box(0, 0, 400, 100), 100, crs=UTM, importance=0.0)
    set_importance(G2, {(0, 0): 5.0})
    importance_from_polygons(G2, zones, "hazard", how="sum")
    assert [G2.nodes[(0, c)]["importance"] for c in range(4)] == [15.0, 11.0, 11.0, 1.0]
    G3 = set_importance(grid_from_boundary(box(0, 0, 400, 100), 100, crs=UTM), {(0, 0): 5.0})
    importance_from_polygons(G3, zones.to_crs(4326), "hazard", how="replace")  # reprojected back
    assert [G3.nodes[(0, c)]["importance"] for c in range(4)] == [10.0, 1.0, 1.0, 1.0]


def test_layer_errors():
    G = grid_from_boundary(box(0, 0, 400, 100), 100, crs=UTM)
    zones = gpd.GeoDataFrame({"v": [1.0]}, geometry=[box(0, 0, 100, 100)], crs=UTM)
    with pytest.raises(
        ImportanceError, match=r"column 'hazard' is not in the layer.*\['v', 'geometry'\]"
    ):
        importance_from_polygons(G, zones, "hazard")
    with pytest.raises(ImportanceError, match="the layer has no CRS"):
        importance_from_polygons(G, gpd.GeoDataFrame({"v": [1.0]}, geometry=[box(0, 0, 1, 1)]), "v")
    neg = zones.assign(v=[-3.0])
    with pytest.raises(ImportanceError, match=r"column 'v'.*first -3\.0 at 'feature 0'"):
        importance_from_polygons(G, neg, "v")
    with pytest.raises(CovplanInputError, match=r"how='min' must be one of"):
        importance_from_polygons(G, zones, "v", how="min")
    with pytest.raises(CovplanInputError, match=r"width=-1 must be a finite number >= 0"):
        importance_from_lines(G, zones, "v", width=-1)


def test_lines_mark_cells_near_or_crossed():
    G = grid_from_boundary(box(0, 0, 500, 500), 100, crs=UTM)
    rift = gpd.GeoDataFrame({"v": [10.0]}, geometry=[LineString([(0, 250), (500, 250)])], crs=UTM)
    importance_from_lines(G, rift, "v", width=0)
    hot = {n for n, v in imp(G).items() if v == 10.0}
    assert hot == {(2, c) for c in range(5)}  # the row the line runs through
    G2 = grid_from_boundary(box(0, 0, 500, 500), 100, crs=UTM)
    importance_from_lines(G2, rift, "v", width=400)  # 200 m either side: rows 1..3
    assert {n for n, v in imp(G2).items() if v == 10.0} == {
        (r, c) for r in (1, 2, 3) for c in range(5)
    }


def test_points_radius():
    G = grid_from_boundary(box(0, 0, 500, 500), 100, crs=UTM)
    pts = gpd.GeoDataFrame({"v": [100.0]}, geometry=[Point(250, 250)], crs=UTM)
    importance_from_points(G, pts, "v", radius=100)
    assert {n for n, v in imp(G).items() if v == 100} == {(2, 2), (1, 2), (3, 2), (2, 1), (2, 3)}


def test_importance_from_gaussians_matches_formula():
    G = grid_from_dims(6, 6)
    mean, cov = np.array([2.0, 3.0]), np.array([[2.0, 0.5], [0.5, 1.0]])
    importance_from_gaussians(G, [mean], [cov], [3.0])
    inv, det = np.linalg.inv(cov), np.linalg.det(cov)
    for _, d in G.nodes(data=True):
        v = np.array([d["x"], d["y"]]) - mean
        expect = 3.0 * np.exp(-0.5 * v @ inv @ v) / (2 * np.pi * np.sqrt(det))
        assert d["importance"] == pytest.approx(expect)
    with pytest.raises(CovplanInputError, match="not symmetric positive definite"):
        importance_from_gaussians(G, [mean], [[[1.0, 2.0], [2.0, 1.0]]])
    with pytest.raises(CovplanInputError, match="2 means but 1 covariances"):
        importance_from_gaussians(G, [mean, mean], [cov])


def test_importance_from_random_seeded_and_distribution():
    G = importance_from_random(grid_from_dims(30, 30), seed=7)
    H = importance_from_random(grid_from_dims(30, 30), seed=7)
    K = importance_from_random(grid_from_dims(30, 30), seed=8)
    assert imp(G) == imp(H) and imp(G) != imp(K)
    assert set(imp(G).values()) <= set(PAPER_LEVELS)
    only = importance_from_random(grid_from_dims(5, 5), levels=(1, 100), p=(0.0, 1.0), seed=0)
    assert set(imp(only).values()) == {100.0}
    with pytest.raises(CovplanInputError, match="probabilities >= 0 summing to 1"):
        importance_from_random(grid_from_dims(2, 2), p=(0.5, 0.5, 0.5, 0.5), seed=0)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(0, 1000, allow_nan=False), min_size=1, max_size=30))
def test_classify_property(values):
    G = grid_from_dims(1, len(values))
    set_importance(G, np.array([values]))
    th = [10.0, 100.0, 500.0]
    classify_importance(G, th)
    for c, v in enumerate(values):
        k = sum(t <= v for t in th)
        assert G.nodes[(0, c)]["importance"] == PAPER_LEVELS[k]


def test_classify_errors():
    G = grid_from_dims(2, 2)
    with pytest.raises(CovplanInputError, match="4 levels need 3 thresholds"):
        classify_importance(G, [1, 2])
    with pytest.raises(CovplanInputError, match="strictly increasing"):
        classify_importance(G, [3, 2, 1])
