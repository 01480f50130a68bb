"""Bad and odd inputs get a covplan error naming the value and the fix (one test per class)."""

from __future__ import annotations

import math

import geopandas as gpd
import matplotlib
import networkx as nx
import numpy as np
import pyproj
import pytest
import shapely
from shapely.geometry import LineString, MultiPolygon, Point, Polygon, box

from covplan import (
    BoundaryError,
    CovplanInputError,
    CovplanWarning,
    GraphSchemaError,
    ImportanceError,
    OutsideGridError,
    WalkError,
    cell_at,
    evaluate,
    grid_from_boundary,
    grid_from_dims,
    plan_coverage,
    set_importance,
)
from covplan._files import atomic_path, atomic_write, check_output_path
from covplan._validate import (
    as_float_array,
    check_choice,
    check_int,
    check_number,
    check_numbers,
    did_you_mean,
    nearest_node,
)
from covplan.convert import walk_coordinates
from covplan.grid import grid_arrays
from covplan.importance import (
    classify_importance,
    importance_array,
    importance_from_gaussians,
    importance_from_lines,
    importance_from_points,
    importance_from_polygons,
    importance_from_random,
)
from covplan.plot import plot_battery_sweep, plot_importance, plot_plan

matplotlib.use("Agg")

FIJI_NAIVE = Polygon([(179.5, -17.5), (-179.5, -17.5), (-179.5, -16.5), (179.5, -16.5)])
FIJI_SPLIT = MultiPolygon([box(179.5, -17.5, 180.0, -16.5), box(-180.0, -17.5, -179.5, -16.5)])


@pytest.fixture
def G():
    return set_importance(grid_from_dims(3, 3), np.arange(9.0).reshape(3, 3))


@pytest.fixture(scope="module")
def hawaii():
    return grid_from_boundary(box(-155.5, 19.5, -155.4, 19.6), 1000, crs="EPSG:4326")


# --------------------------------------------------------------------------- antimeridian
@pytest.mark.parametrize("boundary", [FIJI_NAIVE, FIJI_SPLIT], ids=["ring", "split"])
def test_antimeridian_boundary_keeps_the_schema_orientation(boundary):
    cell = 5000.0
    G = grid_from_boundary(boundary, cell, crs="EPSG:4326")
    crs = pyproj.CRS.from_user_input(G.graph["crs"])
    # a UTM zone next to the antimeridian (1 or 60), southern hemisphere
    assert crs.to_epsg() in (32701, 32760)
    # the box is about 106 km x 111 km: a compact grid, not a strip around the globe
    rows, cols = G.graph["shape"]
    assert 20 <= rows <= 25 and 20 <= cols <= 25
    area = G.number_of_nodes() * cell**2
    true_area = gpd.GeoSeries([box(179.5, -17.5, 180.5, -16.5)], crs=4326).to_crs(crs).area[0]
    assert abs(area - true_area) / true_area < 0.08
    # row 0 is the north edge, col 0 the west edge: (0, 0) is the north-west cell
    x00, y00 = G.nodes[(0, 0)]["x"], G.nodes[(0, 0)]["y"]
    xs = [d["x"] for _, d in G.nodes(data=True)]
    ys = [d["y"] for _, d in G.nodes(data=True)]
    assert y00 == max(ys) and x00 == min(xs)
    for (r, c), d in G.nodes(data=True):
        assert d["y"] == pytest.approx(y00 - r * cell) and d["x"] == pytest.approx(x00 + c * cell)
    lon, lat = pyproj.Transformer.from_crs(crs, 4326, always_xy=True).transform(x00, y00)
    assert 179.5 < lon < 179.6 and -16.6 < lat < -16.5
    # cell_at agrees on both sides of the antimeridian
    assert cell_at(G, 179.52, -16.52, crs="EPSG:4326") == (0, 0)
    east = cell_at(G, -179.52, -17.48, crs="EPSG:4326")
    assert east[0] == max(r for r, _ in G) and east[1] == max(c for _, c in G)


def test_boundaries_without_a_utm_zone_or_not_in_degrees():
    with pytest.raises(BoundaryError, match=r"no UTM zone covers the boundary's centre.*EPSG:3031"):
        grid_from_boundary(box(0, -89, 10, -85), 10_000, crs="EPSG:4326")
    with pytest.raises(
        BoundaryError, match=r"geographic CRS but coordinates x 0\.\.300000.*pass the CRS"
    ):
        grid_from_boundary(box(0, 0, 300_000, 200_000), 1000, crs="EPSG:4326")


# --------------------------------------------------------------------------- numbers
@pytest.mark.parametrize(
    ("call", "error", "match"),
    [
        (lambda: plan_coverage(grid_from_dims(2, 2), (0, 0), 10**400), CovplanInputError,
         r"battery=an integer of 401 digits must be a finite number >= 0"),
        (lambda: plan_coverage(grid_from_dims(2, 2), (0, 0), 1e309), CovplanInputError,
         r"battery=inf must be a finite number >= 0"),
        (lambda: grid_from_dims(2, 2, cell_size=10**400), CovplanInputError,
         r"cell_size=an integer of 401 digits must be a finite number > 0 \(the side of a cell"),
        (lambda: grid_from_dims(10**6, 10**6), CovplanInputError,
         r"raster of 1000000 x 1000000 cells; choose a larger cell_size or a smaller area"),
        (lambda: evaluate(grid_from_dims(1, 2), [(0, 0)], 10**400), WalkError,
         r"battery=an integer of 401 digits must be a finite number >= 0"),
        (lambda: importance_from_lines(grid_from_dims(2, 2), _layer([LINE]), "v", width=math.inf),
         CovplanInputError,
         r"width=inf must be a finite number >= 0 \(CRS units\)"),
        (lambda: importance_from_points(grid_from_dims(2, 2), _layer([Point(1, 1)]), "v",
                                        radius="far"), CovplanInputError,
         r"radius='far' is not a number; it must be a finite number >= 0"),
    ],
)  # fmt: skip
def test_numbers_that_overflow_or_are_not_finite(call, error, match):
    with pytest.raises(error, match=match):
        call()


def test_number_helpers():
    assert check_number(np.float32(2.5), "x") == 2.5
    assert check_number(-3, "x", minimum=None) == -3.0
    with pytest.raises(CovplanInputError, match=r"x=0 must be a finite number > 0 \(metres\)"):
        check_number(0, "x", above=True, meaning="metres")
    with pytest.raises(CovplanInputError, match=r"x=11 must be a finite number >= 0 and <= 10"):
        check_number(11, "x", maximum=10)
    with pytest.raises(CovplanInputError, match=r"x=True is not a number"):
        check_number(True, "x")
    assert check_int(np.int64(3), "k", minimum=1) == 3
    with pytest.raises(CovplanInputError, match=r"k=3\.0 must be a whole number >= 1"):
        check_int(3.0, "k", minimum=1)
    assert check_numbers(np.array([1, 2]), "p", 2) == (1.0, 2.0)
    with pytest.raises(CovplanInputError, match=r"p\[1\]='b' is not a number; .*p must be 2"):
        check_numbers([1, "b"], "p", 2)


def test_did_you_mean_and_choices():
    assert did_you_mean("lookahed", ["paper", "lookahead"]) == " (did you mean 'lookahead'?)"
    assert did_you_mean("xyz", ["paper", "lookahead"]) == ""
    assert check_choice("max", "how", ("max", "sum")) == "max"
    with pytest.raises(CovplanInputError, match=r"how='mx' must be one of 'max', 'sum' \(did"):
        check_choice("mx", "how", ("max", "sum"))
    with pytest.raises(CovplanInputError, match=r"how=None must be one of 'max', 'sum'$"):
        check_choice(None, "how", ("max", "sum"))


def test_nearest_node():
    H = grid_from_dims(3, 4)
    assert nearest_node(H, (10, 10)) == (2, 3)
    assert nearest_node(H, (-1.2, 1.6)) == (0, 2)
    assert nearest_node(H, "a") is None and nearest_node(H, (math.nan, 0)) is None
    assert nearest_node(nx.path_graph(3), (0, 0)) is None


# --------------------------------------------------------------------------- cell_at
@pytest.mark.parametrize(
    ("x", "y", "match"),
    [
        (math.nan, 1.0, r"x=nan must be a finite number \(a coordinate\)"),
        (1.0, math.inf, r"y=inf must be a finite number"),
        ("a", 1.0, r"x='a' is not a number"),
        (None, 1.0, r"x=None is not a number"),
        (10**400, 1.0, r"x=an integer of 401 digits must be a finite number"),
    ],
)
def test_cell_at_refuses_coordinates_that_are_not_numbers(G, x, y, match):
    with pytest.raises(CovplanInputError, match=match):
        cell_at(G, x, y)


def test_cell_at_lon_lat_checks(hawaii):
    with pytest.raises(
        CovplanInputError, match=r"y=-155\.45 is not a latitude .*did you swap lon and lat\?"
    ):
        cell_at(hawaii, 19.55, -155.45, crs="EPSG:4326")
    with pytest.raises(CovplanInputError, match=r"y=200 is not a latitude \(latitudes lie in"):
        cell_at(hawaii, -155.45, 200, crs="EPSG:4326")
    with pytest.raises(CovplanInputError, match=r"x=600 is not a longitude"):
        cell_at(hawaii, 600, 19.5, crs="EPSG:4326")
    with pytest.raises(CovplanInputError, match=r"cell_at: crs='EPSG:99999' is not a CRS"):
        cell_at(hawaii, -155.45, 19.55, crs="EPSG:99999")
    # far away but finite: the nearest cell, no overflow warning
    with pytest.raises(OutsideGridError, match=r"outside every cell.*nearest cell is \(0, 0\)"):
        cell_at(hawaii, -1e308, 1e308)


def test_cell_at_suggests_swapping_when_the_swapped_point_is_on_the_grid():
    G = grid_from_boundary(box(10.0, 50.0, 10.5, 50.5), 5000, crs="EPSG:4326")
    inside = cell_at(G, 10.25, 50.25, crs="EPSG:4326")
    with pytest.raises(
        OutsideGridError, match=r"did you swap lon and lat\? \(x=10\.25, y=50\.25\) is cell .*"
    ):
        cell_at(G, 50.25, 10.25, crs="EPSG:4326")
    assert inside in G


# --------------------------------------------------------------------------- importance values
@pytest.mark.parametrize(
    ("values", "match"),
    [
        (np.array([["a"] * 3] * 3), r"found 'a' \(a str\) in set_importance: the array"),
        ([[1, 2, 3], [4, 5]], r"set_importance: the array is ragged"),
        ({(0, 0): "high"}, r"found 'high' \(a str\) in set_importance: the importance values"),
        ({(0, 0): None}, r"found None \(a NoneType\)"),
        ({(0, 0): 10**400}, r"an integer of 401 digits.*too large for a float"),
        (lambda x, y: np.ones(4), r"the callable returned 4 value\(s\) .* for 9 cells"),
        (lambda x, y: np.ones((3, 3)), r"the callable returned 9 value\(s\) of shape \(3, 3\)"),
        (lambda x, y: ["a"] * len(x), r"found 'a' \(a str\) in set_importance: the callable"),
        (-np.ones((3, 3)), r"9 importance value\(s\) are negative or not finite, first -1\.0"),
    ],
)
def test_set_importance_values_that_are_not_importance(G, values, match):
    before = importance_array(G).copy()
    with pytest.raises(ImportanceError, match=match):
        set_importance(G, values)
    np.testing.assert_array_equal(importance_array(G), before)  # nothing written


def test_set_importance_scalar_callable_and_non_graph(G):
    set_importance(G, lambda x, y: 7.0)
    assert {d["importance"] for _, d in G.nodes(data=True)} == {7.0}
    with pytest.raises(CovplanInputError, match=r"set_importance: G must be a networkx graph"):
        set_importance([1, 2], {(0, 0): 1})


@pytest.mark.parametrize(
    ("call", "error", "match"),
    [
        (lambda G: importance_from_gaussians(G, "a", [1]), CovplanInputError, r"found 'a' .*means"),
        (lambda G: importance_from_gaussians(G, [1, 2, 3], [1]), CovplanInputError,
         r"means of shape \(3,\) must be a list of finite \(x, y\) pairs"),
        (lambda G: importance_from_gaussians(G, [], []), CovplanInputError, r"at least one"),
        (lambda G: importance_from_gaussians(G, [(1, 1)], [math.nan]), CovplanInputError,
         r"covariance nan must be a finite variance or a 2 x 2 matrix"),
        (lambda G: importance_from_gaussians(G, [(1, 1)], [[1, 2, 3]]), CovplanInputError,
         r"covariance \[1\.0, 2\.0, 3\.0\] must be"),
        (lambda G: importance_from_gaussians(G, [(1, 1)], 1), CovplanInputError,
         r"covariances=1 must be a list with one covariance"),
        (lambda G: importance_from_random(G, levels=[], seed=1), ImportanceError,
         r"levels of shape \(0,\) must be a non-empty flat list"),
        (lambda G: importance_from_random(G, levels=[[1, 2]], seed=1), ImportanceError,
         r"levels of shape \(1, 2\)"),
        (lambda G: importance_from_random(G, levels=["a"], seed=1), ImportanceError, r"found 'a'"),
        (lambda G: importance_from_random(G, seed="a"), CovplanInputError,
         r"seed='a' must be a whole number >= 0"),
        (lambda G: importance_from_random(G, seed=-1), CovplanInputError,
         r"seed=-1 must be a whole"),
        (lambda G: importance_from_random(G, p=["a"] * 4, seed=1), CovplanInputError,
         r"found 'a'.* p"),
        (lambda G: classify_importance(G, ["a", "b", "c"]), CovplanInputError,
         r"found 'a'.*thresholds"),
        (lambda G: classify_importance(G, [math.nan, 1, 2]), CovplanInputError,
         r"thresholds \[nan, 1\.0, 2\.0\] must be finite and strictly increasing"),
        (lambda G: classify_importance(G, [1], [[0], [1]]), ImportanceError,
         r"levels of shape \(2, 1\)"),
    ],
)  # fmt: skip
def test_synthetic_importance_arguments(G, call, error, match):
    with pytest.raises(error, match=match):
        call(G)


# --------------------------------------------------------------------------- layers
def _layer(geoms, values=None):
    return gpd.GeoDataFrame({"v": values or [1.0] * len(geoms)}, geometry=geoms)


POLY = box(0, 2, 1, 3)
LINE = LineString([(0, 0.5), (3, 0.5)])
PT = Point(1.5, 1.5)


@pytest.mark.parametrize(
    ("func", "geoms", "match"),
    [
        (importance_from_polygons, [LINE], r"takes polygon features, but the layer holds "
         r"1 LineString feature\(s\) \(first at index 0\); use importance_from_lines for lines"),
        (importance_from_polygons, [PT], r"1 Point feature\(s\).*use importance_from_points"),
        (importance_from_polygons, [POLY, LINE, PT], r"holds 1 LineString, 1 Point feature\(s\) "
         r"\(first at index 1\); use importance_from_lines for lines and importance_from_points"),
        (importance_from_lines, [POLY], r"takes line features.*importance_from_polygons"),
        (importance_from_points, [LINE, POLY], r"takes point features.*1 LineString, 1 Polygon"),
        (importance_from_polygons, [shapely.GeometryCollection([POLY, PT])],
         r"1 GeometryCollection feature\(s\).*split it into polygons, lines and points"),
    ],
)  # fmt: skip
def test_layers_of_the_wrong_geometry_are_refused(G, func, geoms, match):
    kw = {"width": 1.0} if func is importance_from_lines else {}
    before = importance_array(G).copy()
    with pytest.raises(ImportanceError, match=match):
        func(G, _layer(geoms), "v", **kw)
    np.testing.assert_array_equal(importance_array(G), before)


def test_polygon_layer_with_empty_geometries_and_multipoints(G):
    layer = _layer([POLY, Polygon(), None], [50.0, 60.0, 70.0])
    importance_from_polygons(G, layer, "v", how="replace")
    assert G.nodes[(0, 0)]["importance"] == 50.0
    pts = _layer([shapely.MultiPoint([(0.5, 2.5), (2.5, 0.5)])], [40.0])
    importance_from_points(G, pts, "v", how="replace")
    assert G.nodes[(0, 0)]["importance"] == 40.0 and G.nodes[(2, 2)]["importance"] == 40.0


def test_layer_that_covers_no_cell_warns(hawaii):
    far = gpd.GeoDataFrame({"v": [5.0]}, geometry=[box(0, 0, 1, 1)], crs=3857)
    with pytest.warns(CovplanWarning, match=r"none of the layer's 1 feature\(s\) covers a cell.*"
                      r"check that the layer's CRS is right"):  # fmt: skip
        importance_from_polygons(hawaii, far, "v")
    with pytest.raises(ImportanceError, match=r"found 'x' \(a str\) in importance_from_polygons"):
        importance_from_polygons(hawaii, far.assign(v=["x"]), "v")


# --------------------------------------------------------------------------- evaluate
@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"alpha": (1, 2)}, r"alpha=\(1, 2\) must be 3 finite numbers, e\.g\. \(1\.0, 1\.0"),
        ({"alpha": "abc"}, r"alpha='abc' must be 3 finite numbers"),
        ({"alpha": 1}, r"alpha=1 must be 3 finite numbers"),
        ({"alpha": (1, math.nan, 1)}, r"alpha\[1\]=nan must be a finite number"),
        ({"revisit_penalty": "a"}, r"revisit_penalty='a' is not a number"),
        ({"unspent_penalty": math.inf}, r"unspent_penalty=inf must be a finite number"),
    ],
)
def test_evaluate_scoring_arguments(G, kwargs, match):
    with pytest.raises(CovplanInputError, match=match):
        evaluate(G, [(0, 0), (0, 1), (0, 0)], 2, **kwargs)


@pytest.mark.parametrize(
    ("mutate", "match"),
    [
        (lambda H: H.nodes[(0, 1)].update(importance=-5),
         r"node \(0, 1\) importance=-5 must be a finite number >= 0 \(the graph schema; set it "
         r"with covplan\.set_importance\)"),
        (lambda H: H.nodes[(0, 1)].update(importance=math.nan), r"importance=nan must be"),
        (lambda H: H.nodes[(0, 0)].update(importance="a"), r"importance='a' is not a number"),
        (lambda H: H.nodes[(0, 1)].pop("importance"), r"node \(0, 1\) of the walk has no"),
        (lambda H: H.edges[(0, 0), (0, 1)].update(energy=-1),
         r"edge \(0, 0\) -> \(0, 1\) energy=-1 must be a finite number >= 0"),
        (lambda H: H.edges[(0, 0), (0, 1)].update(energy="a"), r"energy='a' is not a number"),
        (lambda H: H.graph.update(cell_size="a"), r"G.graph\['cell_size'\]='a' is not a number"),
    ],
)  # fmt: skip
def test_evaluate_refuses_what_the_schema_forbids(G, mutate, match):
    mutate(G)
    with pytest.raises(GraphSchemaError, match=match):
        evaluate(G, [(0, 0), (0, 1), (0, 0)], 2)


def test_evaluate_walk_and_graph_types(G):
    with pytest.raises(WalkError, match=r"walk=None is not a sequence of nodes"):
        evaluate(G, None, 2)
    with pytest.raises(WalkError, match=r"walk='ab' is not a sequence of nodes"):
        evaluate(G, "ab", 2)
    with pytest.raises(CovplanInputError, match=r"evaluate: G must be a networkx graph"):
        evaluate({"a": 1}, [(0, 0)], 2)
    # a negative importance elsewhere in G does not matter to this walk
    G.nodes[(2, 2)]["importance"] = -1.0
    assert evaluate(G, [(0, 0), (0, 1), (0, 0)], 2).reward == 1.0


# --------------------------------------------------------------------------- graphs and CRS
def test_graph_attributes_and_crs(G, hawaii):
    with pytest.raises(GraphSchemaError, match=r"node \(0, 0\) has no 'nope' attribute"):
        grid_arrays(G, "nope")
    G.nodes[(1, 1)]["x"] = "left"
    with pytest.raises(GraphSchemaError, match=r"node \(1, 1\) has x='left', which is not a"):
        grid_arrays(G, "x")
    with pytest.raises(CovplanInputError, match=r"grid_arrays: G must be a networkx graph"):
        grid_arrays(5, "x")
    with pytest.raises(WalkError, match=r"position 0, \(99, 99\), is not a node of G"):
        walk_coordinates(hawaii, [(99, 99)])
    with pytest.raises(WalkError, match=r"position 0, \[0, 0\], is not a node of G"):
        walk_coordinates(hawaii, [[0, 0]])
    broken = hawaii.copy()
    broken.graph["crs"] = "garbage"
    with pytest.raises(CovplanInputError, match=r"G.graph\['crs'\]='garbage' is not a CRS"):
        walk_coordinates(broken, [sorted(broken)[0]])
    with pytest.raises(CovplanInputError, match=r"grid_from_boundary: crs='nonsense' is not a CRS"):
        grid_from_boundary(gpd.GeoDataFrame(geometry=[box(0, 0, 1, 1)], crs=4326), 1000,
                           crs="nonsense")  # fmt: skip
    H = set_importance(grid_from_dims(2, 2), [[0, 1], [2, 3]])
    H.nodes[(0, 0)]["importance"] = "high"
    with pytest.raises(GraphSchemaError, match=r"node \(0, 0\) importance='high' is not a"):
        importance_array(H)
    with pytest.raises(GraphSchemaError, match=r"node \(0, 0\) importance='high'"):
        plot_importance(H)


# --------------------------------------------------------------------------- plots
def test_plot_arguments(G):
    from covplan.plan import make_plan

    p = make_plan(G, [(0, 0), (0, 1), (0, 0)], battery=2, method="manual")
    G2 = set_importance(grid_from_dims(2, 2), [[0.5, 2], [3, 4]])
    with pytest.raises(CovplanInputError, match=r"cmap='virdis' is not a matplotlib colour map"
                       r".*\(did you mean 'viridis'\?\)"):  # fmt: skip
        plot_importance(G2, cmap="virdis")
    with pytest.raises(CovplanInputError, match=r"figsize='a' must be 2 finite numbers >= 0\.5"):
        plot_importance(G2, figsize="a")
    with pytest.raises(CovplanInputError, match=r"plot_plan: lane='a' is not a number"):
        plot_plan(G, p, lane="a")
    with pytest.raises(CovplanInputError, match=r"results of type int is not a table"):
        plot_battery_sweep(5)
    with pytest.raises(CovplanInputError, match=r"results of type str is not a table"):
        plot_battery_sweep("results.csv")


# --------------------------------------------------------------------------- files
def test_atomic_writer(tmp_path):
    out = atomic_write(tmp_path / "a.bin", b"\x00\x01")
    assert out.read_bytes() == b"\x00\x01"
    atomic_write(tmp_path / "b.txt", lambda fh: fh.write(b"via callable"))
    assert (tmp_path / "b.txt").read_text() == "via callable"
    (tmp_path / "c.txt").write_text("old")
    with pytest.raises(RuntimeError, match="boom"), atomic_path(tmp_path / "c.txt") as tmp:
        tmp.write_text("half")
        raise RuntimeError("boom")
    assert (tmp_path / "c.txt").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.bin", "b.txt", "c.txt"]
    with pytest.raises(CovplanInputError, match=r"cannot write the output to '.*': it is a dir"):
        check_output_path(tmp_path)
    with pytest.raises(CovplanInputError, match=r"b'x' \(a bytes\) is not a file path"):
        check_output_path(b"x")


def test_as_float_array():
    assert as_float_array([[1, 2], [3, 4]], "v").dtype == float
    assert as_float_array(np.array([True, False]), "v").tolist() == [1.0, 0.0]
    with pytest.raises(CovplanInputError, match=r"found '1' \(a str\) in v"):
        as_float_array(["1"], "v")
    with pytest.raises(CovplanInputError, match=r"v is ragged or nested too deeply"):
        as_float_array([[1], [2, 3]], "v")
