"""save_grid / load_grid: GeoPackage round trips compared attribute by attribute."""

from __future__ import annotations

import math
import warnings

import geopandas as gpd
import networkx as nx
import pyogrio
import pytest
from shapely.geometry import Point, box

from covplan import CovplanInputError, CovplanWarning, GraphSchemaError, plan_coverage
from covplan.airspace import restrict
from covplan.datasets import HILO_AIRPORT, hawaii_grid
from covplan.grid import cell_at, grid_from_dims
from covplan.gridio import load_grid, save_grid
from covplan.importance import importance_from_random
from covplan.io import save_plan
from covplan.plan import make_plan


def same_value(a, b) -> bool:
    """Equal and of the same type, recursively (NaN equals NaN)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, float) and math.isnan(a):
        return math.isnan(b)
    if isinstance(a, tuple | list):
        return len(a) == len(b) and all(same_value(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, dict):
        return list(a) == list(b) and all(same_value(a[k], b[k]) for k in a)
    return a == b


def same_dict(a: dict, b: dict) -> bool:
    return set(a) == set(b) and all(same_value(a[k], b[k]) for k in a)


def assert_identical(G, H) -> None:
    assert type(G) is type(H)
    assert list(G) == list(H)  # node keys and their order
    assert all(same_value(n, m) for n, m in zip(G, H, strict=True))
    for n in G:
        assert same_dict(G.nodes[n], H.nodes[n]), n
    assert set(G.edges) == set(H.edges)
    assert G.number_of_edges() == H.number_of_edges()
    for u, v in G.edges:
        assert same_dict(G.edges[u, v], H.edges[u, v]), (u, v)
    assert list(G.graph) == list(H.graph)
    assert same_dict(G.graph, H.graph)
    if not any(isinstance(v, float) and math.isnan(v) for _, d in G.nodes(data=True)
               for v in d.values()):  # fmt: skip
        assert nx.utils.graphs_equal(G, H)


def round_trip(G, tmp_path, name="g.gpkg"):
    out = save_grid(G, tmp_path / name)
    assert out == tmp_path / name
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # atomic
    return load_grid(out)


@pytest.fixture(scope="module")
def island():
    G = importance_from_random(hawaii_grid(10_000), seed=3)
    base = cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    return G, base


def test_grid_with_importance_and_visits(island, tmp_path):
    G, base = island
    G = G.copy()
    plan = plan_coverage(G, base, 20, method="paper")
    for i, n in enumerate(G):
        G.nodes[n]["visits"] = plan.walk.count(n)
        if n in plan.walk:
            G.nodes[n]["last_visit"] = "2026-12-15T09:00:00"
        if i % 7 == 0:
            G.nodes[n]["note"] = None  # None on some nodes, missing on the others
    H = round_trip(G, tmp_path)
    assert_identical(G, H)
    assert H.graph["shape"] == G.graph["shape"] and isinstance(H.graph["shape"], tuple)
    assert "last_visit" not in H.nodes[next(n for n in G if n not in plan.walk)]
    # the same plan on the loaded grid
    assert plan_coverage(H, base, 20, method="paper").walk == plan.walk


def test_digraph_with_asymmetric_energies_and_a_callable_wind(island, tmp_path):
    G, base = island
    D = nx.DiGraph(G)
    for u, v, d in D.edges(data=True):
        tail = 1.0 + 0.25 * ((u[1] - v[1]) + 2 * (u[0] - v[0]))  # a wind from the north-east
        d["energy"] = tail
        d["time_s"] = 60 * tail
    D.graph["uav"] = {"kind": "fixedwing", "cruise_m_s": 22.0, "battery_wh": (500, 0.8)}
    D.graph["wind"] = lambda x, y: (5.0, 45.0)
    u, v = next(iter(D.edges))
    assert D.edges[u, v]["energy"] != D.edges[v, u]["energy"]
    with pytest.warns(CovplanWarning, match=r"graph attribute 'wind' \(a function\) could not be"):
        H = round_trip(D, tmp_path)
    assert isinstance(H, nx.DiGraph)
    assert H.graph["wind"] == repr(D.graph["wind"])
    H.graph["wind"] = D.graph["wind"]
    assert_identical(D, H)
    walk = plan_coverage(D, base, 20, method="paper").walk
    assert plan_coverage(H, base, 20, method="paper").walk == walk


def test_restricted_grid(island, tmp_path):
    G, base = island
    zone = Point(-155.25, 19.40).buffer(0.25)
    park = gpd.GeoDataFrame({"name": ["Volcano park"]}, geometry=[zone], crs="EPSG:4326")
    R = restrict(G, park, buffer=1_000)
    H = round_trip(R, tmp_path)
    assert_identical(R, H)
    assert H.graph["no_fly"] == R.graph["no_fly"]
    assert plan_coverage(H, base, 20, method="lookahead").walk == (
        plan_coverage(R, base, 20, method="lookahead").walk
    )


def test_every_kind_of_value_and_key(tmp_path):
    G = nx.Graph(cell_size=1.0, crs=None, name="odd", shape=(1, 3), origin=(0.0, 1.0))
    G.graph.update(nested={"a": [1, (2, 3)], (1, 2): None}, flag=True, big=2**70, nan=math.nan)
    G.add_node("a", x=0.5, y=0.5, importance=1, geometry="not a geometry", fid=7)
    G.add_node(("b", 1), x=1.5, y=0.5, importance=2.5, tags=("lava", 3), when=None)
    G.add_node(3, x=2.5, y=0.5, importance=math.nan, big=2**64, flag=False, i64=2**62)
    G.nodes["a"].update(flag=True, i64=-5, w=1.0)
    G.nodes[3]["w"] = 2.5
    G.add_edge("a", ("b", 1), energy=1, length=1.0, u="x")
    G.add_edge(("b", 1), 3, energy=2.5, length=1.0, meta={"k": (1,)})
    H = round_trip(G, tmp_path)
    assert_identical(G, H)
    layers = dict(pyogrio.list_layers(tmp_path / "g.gpkg"))
    assert set(layers) == {"cells", "edges", "graph", "covplan_schema"}


def test_files_are_plain_gis_layers(island, tmp_path):
    G, _ = island
    out = save_grid(G, tmp_path / "island.gpkg")
    layers = dict(pyogrio.list_layers(out))
    assert layers["cells"] == "Polygon" and layers["edges"] == "LineString"
    assert layers["graph"] is None and layers["covplan_schema"] is None
    cells = gpd.read_file(out, layer="cells")
    assert cells.crs == G.graph["crs"]
    assert list(cells.columns[:2]) == ["row", "col"]
    assert {"x", "y", "importance", "inside"} <= set(cells.columns)
    assert cells["importance"].dtype == float and cells["inside"].dtype == bool
    n0 = next(iter(G))
    sq = cells.geometry.iloc[0]
    d = G.nodes[n0]
    assert sq.equals(box(d["x"] - 5_000, d["y"] - 5_000, d["x"] + 5_000, d["y"] + 5_000))
    lines = gpd.read_file(out, layer="edges")
    assert len(lines) == G.number_of_edges()
    assert float(lines.geometry.length.max()) == pytest.approx(10_000)
    graph = pyogrio.read_dataframe(out, layer="graph")
    assert dict(zip(graph["name"], graph["value"], strict=True))["crs"] == '"EPSG:32605"'


def test_small_plain_grid_no_edges_and_no_warning(tmp_path):
    G = grid_from_dims(1, 1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        H = round_trip(G, tmp_path)
    assert_identical(G, H)


def test_errors_name_the_problem(island, tmp_path):
    G, base = island
    with pytest.raises(CovplanInputError, match=r"must be a GeoPackage file ending in .gpkg"):
        save_grid(G, tmp_path / "g.geojson")
    with pytest.raises(CovplanInputError, match=r"the directory .* does not exist"):
        save_grid(G, tmp_path / "nope" / "g.gpkg")
    H = nx.Graph(cell_size=1.0)
    H.add_node((0, 0), x=0.5)
    with pytest.raises(GraphSchemaError, match=r"node \(0, 0\) has no 'x'/'y'"):
        save_grid(H, tmp_path / "h.gpkg")
    with pytest.raises(GraphSchemaError, match=r"save_grid needs G.graph\['cell_size'\]"):
        save_grid(nx.path_graph(3), tmp_path / "h.gpkg")
    with pytest.raises(CovplanInputError, match=r"load_grid: .*missing.gpkg' does not exist"):
        load_grid(tmp_path / "missing.gpkg")
    step = next(iter(G.adj[base]))
    plan = make_plan(G, [base, step, base], battery=2, method="manual")
    other = save_plan(G, plan, tmp_path / "plan.gpkg")
    with pytest.raises(CovplanInputError, match=r"not those of a grid saved by covplan.save_grid"):
        load_grid(other)
    (tmp_path / "junk.gpkg").write_text("junk")
    with pytest.raises(CovplanInputError, match=r"is not a GeoPackage"):
        load_grid(tmp_path / "junk.gpkg")
