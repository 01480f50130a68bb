"""covplan.convert: plans as GeoDataFrames of waypoints and legs."""

from __future__ import annotations

import numpy as np
import pyproj
import pytest
import shapely

from covplan import CovplanInputError, GraphSchemaError, WalkError, plan_coverage
from covplan.convert import LEG_COLUMNS, WAYPOINT_COLUMNS, plan_to_gdf, walk_coordinates
from covplan.datasets import HILO_AIRPORT, hawaii_grid
from covplan.grid import cell_at, grid_from_dims
from covplan.importance import set_importance
from covplan.plan import make_plan


@pytest.fixture(scope="module")
def island():
    G = hawaii_grid(10_000)
    base = cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    return G, plan_coverage(G, base, 24, method="paper")


@pytest.fixture
def corridor():
    G = set_importance(grid_from_dims(2, 3), [[0, 1, 10], [1, 100, 0]])
    walk = [(1, 0), (1, 1), (0, 1), (0, 2), (0, 1), (0, 0), (1, 0)]
    return G, make_plan(G, walk, battery=8, method="manual", targets=[(1, 1), (0, 2)])


def test_waypoints_follow_the_walk_step_by_step(corridor):
    G, plan = corridor
    wp = plan_to_gdf(G, plan, crs=None)
    assert list(wp.columns) == [*WAYPOINT_COLUMNS, "geometry"]
    assert wp["order"].tolist() == list(range(len(plan.walk)))
    assert wp["cell"].tolist() == [str(n) for n in plan.walk]
    assert list(zip(wp["row"], wp["col"], strict=True)) == list(plan.walk)
    # the outbound leg ends at the last target (walk index 3), the rest is the return
    assert wp["leg"].tolist() == ["outbound"] * 4 + ["return"] * 3
    assert wp["target"].tolist() == [False, True, False, True, False, False, False]
    assert wp["first_visit"].tolist() == [True, True, True, True, False, True, False]
    assert wp["importance"].tolist() == [1.0, 100.0, 1.0, 10.0, 1.0, 0.0, 1.0]
    # battery left recomputed independently: one unit per move on this grid
    assert wp["battery_left"].tolist() == [8.0 - i for i in range(7)]
    assert wp["battery_left"].iloc[-1] == plan.metrics.unspent
    for n, geom in zip(plan.walk, wp.geometry, strict=True):
        assert (geom.x, geom.y) == (G.nodes[n]["x"], G.nodes[n]["y"])
    assert wp.crs is None


def test_battery_left_uses_edge_energies():
    G = grid_from_dims(1, 3, connectivity=8)
    G.edges[(0, 0), (0, 1)]["energy"] = 2.5
    plan = make_plan(G, [(0, 0), (0, 1), (0, 0)], battery=6, method="manual", targets=[(0, 1)])
    wp = plan_to_gdf(G, plan, crs=None)
    assert wp["energy_used"].tolist() == [0.0, 2.5, 5.0]
    assert wp["battery_left"].tolist() == [6.0, 3.5, 1.0]


def test_lonlat_within_one_metre_of_cell_centres(island):
    G, plan = island
    wp = plan_to_gdf(G, plan)
    assert wp.crs.to_epsg() == 4326
    back = pyproj.Transformer.from_crs("EPSG:4326", G.graph["crs"], always_xy=True)
    x, y = back.transform(wp.geometry.x.to_numpy(), wp.geometry.y.to_numpy())
    cx = np.array([G.nodes[n]["x"] for n in plan.walk])
    cy = np.array([G.nodes[n]["y"] for n in plan.walk])
    assert np.hypot(x - cx, y - cy).max() < 1.0
    # and plausibly on the Big Island
    assert wp.geometry.x.between(-156.1, -154.8).all()
    assert wp.geometry.y.between(18.9, 20.3).all()


def test_other_projected_crs(island):
    G, plan = island
    wp = plan_to_gdf(G, plan, crs="EPSG:3857")
    assert wp.crs.to_epsg() == 3857
    same = plan_to_gdf(G, plan, crs=G.graph["crs"])
    assert same.geometry.x.tolist() == [G.nodes[n]["x"] for n in plan.walk]


def test_legs_are_linestrings_of_the_two_legs(island):
    G, plan = island
    legs = plan_to_gdf(G, plan, crs=None, kind="legs")
    assert list(legs.columns) == [*LEG_COLUMNS, "geometry"]
    assert legs["leg"].tolist() == ["outbound", "return"]
    assert legs["moves"].sum() == plan.metrics.moves
    assert legs["energy"].sum() == pytest.approx(plan.metrics.energy)
    assert legs["reward"].sum() == pytest.approx(plan.metrics.reward)
    assert legs["battery_start"].iloc[0] == plan.battery
    assert legs["battery_end"].iloc[-1] == pytest.approx(plan.metrics.unspent)
    for geom, leg in zip(legs.geometry, (plan.outbound, plan.return_leg), strict=True):
        assert geom.geom_type == "LineString"
        coords = [(G.nodes[n]["x"], G.nodes[n]["y"]) for n in leg]
        assert list(geom.coords) == coords


def test_plan_that_stays_home():
    G = grid_from_dims(2, 2)
    plan = make_plan(G, [(0, 0)], battery=0, method="manual")
    wp = plan_to_gdf(G, plan, crs=None)
    assert len(wp) == 1 and wp["order"].tolist() == [0]
    legs = plan_to_gdf(G, plan, crs=None, kind="legs")
    assert len(legs) == 0 and list(legs.columns) == [*LEG_COLUMNS, "geometry"]


def test_non_grid_nodes_get_minus_one_rows():
    import networkx as nx

    G = nx.Graph(crs=None)
    G.add_node("a", x=0.0, y=0.0, importance=1.0)
    G.add_node("b", x=3.0, y=4.0, importance=5.0)
    G.add_edge("a", "b", energy=5.0)
    plan = make_plan(G, ["a", "b", "a"], battery=10, method="manual", targets=["b"])
    wp = plan_to_gdf(G, plan, crs=None)
    assert wp["cell"].tolist() == ["a", "b", "a"]
    assert wp["row"].tolist() == [-1, -1, -1]
    assert shapely.get_coordinates(wp.geometry.values).tolist() == [[0, 0], [3, 4], [0, 0]]


def test_errors(corridor):
    G, plan = corridor
    with pytest.raises(CovplanInputError, match=r"kind='lines' must be 'waypoints'"):
        plan_to_gdf(G, plan, crs=None, kind="lines")
    with pytest.raises(CovplanInputError, match=r"has no CRS.*pass crs=None"):
        plan_to_gdf(G, plan)
    with pytest.raises(CovplanInputError, match=r"expected a covplan Plan.*got list"):
        plan_to_gdf(G, list(plan.walk), crs=None)
    with pytest.raises(WalkError, match=r"walk position 0, \(1, 0\), is not a node of G"):
        plan_to_gdf(grid_from_dims(1, 1), plan, crs=None)
    H = hawaii_grid(10_000)
    with pytest.raises(CovplanInputError, match=r"crs='EPSG:nope' is not a CRS"):
        walk_coordinates(H, list(H)[:1], crs="EPSG:nope")
    del G.nodes[(1, 0)]["x"]
    with pytest.raises(GraphSchemaError, match=r"'x' is missing"):
        plan_to_gdf(G, plan, crs=None)
