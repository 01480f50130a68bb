"""One-way flights (``end=``): every planner, evaluate, Plan, exports, plots and fleets.

Walks are checked step by step by :mod:`_walks`-style helpers written here
(no covplan code), rewards recomputed from the walks, optimal plans compared
with a brute-force search over every walk.
"""

from __future__ import annotations

import itertools
import json
import math

import geopandas as gpd
import matplotlib
import networkx as nx
import numpy as np
import pyproj
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from covplan import (
    InfeasibleError,
    NodeNotInGraphError,
    Vehicle,
    WalkError,
    evaluate,
    evaluate_fleet,
    grid_from_dims,
    plan_coverage,
    plan_fleet,
    set_importance,
)
from covplan.datasets import HILO_AIRPORT, hawaii_grid
from covplan.grid import cell_at
from covplan.io import save_fleet, save_plan, save_qgc_plan, save_waypoints
from covplan.plan import make_plan
from covplan.planners.optimal import optimal_with_heuristic

matplotlib.use("Agg")

TOL = 1e-9
FAST = {"iterations": 50, "beam_width": 30}
METHODS = ("paper", "lookahead", "optimal", "auto")


# --------------------------------------------------------------------------- helpers
def check_one_way(G: nx.Graph, walk, base, end, budget: float) -> float:
    """Assert ``walk`` goes from ``base`` to ``end`` along arcs of G within budget; its energy."""
    assert walk[0] == base, walk
    assert walk[-1] == end, walk
    energy = 0.0
    for u, v in itertools.pairwise(walk):
        assert G.has_edge(u, v), (u, v)  # on a DiGraph: the arc u -> v
        energy += float(G.edges[u, v]["energy"])
    assert energy <= budget + TOL
    return energy


def reward_of(G: nx.Graph, walk) -> float:
    return float(sum(G.nodes[v]["importance"] for v in set(walk)))


def brute_force(G: nx.Graph, base, end, budget: float) -> float:
    """The best reward of any walk base -> end within budget (depth-first over all walks)."""
    imp = dict(G.nodes(data="importance"))
    best = -math.inf

    def rec(walk: list, used: float) -> None:
        nonlocal best
        if walk[-1] == end:
            best = max(best, float(sum(imp[v] for v in set(walk))))
        for v, data in G.adj[walk[-1]].items():
            e = used + float(data["energy"])
            if e <= budget + TOL:
                walk.append(v)
                rec(walk, e)
                walk.pop()

    rec([base], 0.0)
    return best


def grid(rows: int, cols: int, seed: int) -> nx.Graph:
    rng = np.random.default_rng(seed)
    return set_importance(
        grid_from_dims(rows, cols), rng.choice([0.0, 1.0, 10.0, 100.0], size=(rows, cols))
    )


def windy(G: nx.Graph) -> nx.DiGraph:
    """A DiGraph of G: moves east cost 1.5, west 0.75, north/south 1 (a wind from the west)."""
    D = G.to_directed()
    for u, v in D.edges:
        east = v[1] - u[1]
        D.edges[u, v]["energy"] = 1.5 if east > 0 else (0.75 if east < 0 else 1.0)
    return D


def complete(n: int, seed: int) -> nx.Graph:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 10, size=(n, 2))
    K = nx.Graph()
    for i in range(n):
        K.add_node(i, importance=float(rng.integers(0, 10)))
    for i, j in itertools.combinations(range(n), 2):
        K.add_edge(i, j, energy=float(np.hypot(*(pts[i] - pts[j]))))
    return K


def _params(method: str) -> dict:
    if method == "lookahead":
        return dict(FAST)
    if method == "optimal":
        return {"time_limit": 30}
    return {}


GRAPHS = {
    "grid": lambda: (grid(4, 5, 1), (0, 0), (3, 4), 12.0),
    "digraph": lambda: (windy(grid(4, 5, 2)), (0, 0), (3, 4), 12.0),
    "digraph-upwind": lambda: (windy(grid(4, 5, 2)), (3, 4), (0, 0), 12.0),
    "complete": lambda: (complete(7, 3), 0, 6, 18.0),
}


# --------------------------------------------------------------------------- every planner
@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("graph", sorted(GRAPHS))
def test_every_planner_flies_from_base_to_end(method, graph):
    G, base, end, battery = GRAPHS[graph]()
    reserve = 1.0
    plan = plan_coverage(
        G, base, battery, method=method, reserve=reserve, end=end, **_params(method)
    )
    energy = check_one_way(G, plan.walk, base, end, battery - reserve)
    assert plan.base == base and plan.end == end and not plan.closed
    assert plan.metrics.energy == pytest.approx(energy)
    assert plan.metrics.reward == pytest.approx(reward_of(G, plan.walk))
    assert plan.metrics.unspent == pytest.approx(battery - energy)
    assert plan.outbound + plan.return_leg[1:] == plan.walk


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("graph", ["grid", "digraph", "complete"])
def test_end_equal_to_base_gives_the_closed_plan(method, graph):
    G, base, _, battery = GRAPHS[graph]()
    closed = plan_coverage(G, base, battery, method=method, **_params(method))
    same = plan_coverage(G, base, battery, method=method, end=base, **_params(method))
    assert same.walk == closed.walk and same.closed
    assert same.metrics == closed.metrics


@pytest.mark.parametrize("graph", sorted(GRAPHS))
def test_lookahead_is_never_below_paper(graph):
    G, base, end, battery = GRAPHS[graph]()
    paper = plan_coverage(G, base, battery, method="paper", end=end)
    look = plan_coverage(G, base, battery, method="lookahead", end=end, **FAST)
    assert look.metrics.reward >= paper.metrics.reward - TOL


def test_directed_distances_are_taken_to_the_end():
    """A one-way ring 0 -> 1 -> ... -> 5 -> 0: from 0 the end 2 is 2 moves away, 0 from 2 is 4."""
    R = nx.DiGraph()
    for i in range(6):
        R.add_node(i, importance=float(10 * i))
        R.add_edge(i, (i + 1) % 6, energy=1.0)
    for method in METHODS:
        plan = plan_coverage(R, 0, 2, method=method, end=2)
        assert plan.walk == (0, 1, 2), method
        # a battery of 8 goes once round the ring and on to 2 (every node)
        plan = plan_coverage(R, 0, 8, method=method, end=2)
        check_one_way(R, plan.walk, 0, 2, 8)
        assert plan.metrics.reward == 150.0, method
    with pytest.raises(InfeasibleError, match=r"end=5 cannot be reached from base=0"):
        plan_coverage(R, 0, 4, method="paper", end=5)


def test_paper_keeps_the_end_in_reach_on_a_digraph():
    """Every prefix of paper's walk leaves enough battery to reach the end (upwind)."""
    G = windy(grid(5, 6, 7))
    base, end, battery = (4, 5), (0, 0), 14.0
    plan = plan_coverage(G, base, battery, method="paper", end=end)
    check_one_way(G, plan.walk, base, end, battery)
    to_end = nx.single_source_dijkstra_path_length(G.reverse(), end, weight="energy")
    used = 0.0
    for u, v in itertools.pairwise(plan.walk):
        used += G.edges[u, v]["energy"]
        assert used + to_end[v] <= battery + TOL


# --------------------------------------------------------------------------- optimal
@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("directed", [False, True])
def test_optimal_equals_brute_force(seed, directed):
    G = grid(3, 3, 10 + seed)
    if directed:
        G = windy(G)
    rng = np.random.default_rng(seed)
    end = tuple(int(x) for x in rng.integers(0, 3, size=2))
    battery = float(rng.integers(4, 7))
    plan = plan_coverage(G, (0, 0), battery, method="optimal", end=end)
    check_one_way(G, plan.walk, (0, 0), end, battery)
    assert plan.metrics.reward == brute_force(G, (0, 0), end, battery)
    assert plan.info["status"] == "optimal"


@pytest.mark.parametrize("solver", ["highs", "scip"])
@pytest.mark.parametrize("directed", [False, True])
def test_the_milp_itself_finds_the_one_way_optimum(solver, directed):
    """With the least-energy path as the only incumbent, the model must find the optimum."""
    for seed in range(3):
        G = grid(3, 4, 20 + seed)
        if directed:
            G = windy(G)
        end, battery = (2, 3 - seed), 7.0
        least = nx.shortest_path(G, (0, 0), end, weight="energy")
        budget_walk = make_plan(G, least, battery=battery, method="least", end=end)
        plan = optimal_with_heuristic(
            G, (0, 0), battery, end=end, solver=solver, heuristic=lambda p=budget_walk: p
        )
        check_one_way(G, plan.walk, (0, 0), end, battery)
        assert plan.metrics.reward == brute_force(G, (0, 0), end, battery)


def test_optimal_on_a_complete_graph_equals_brute_force():
    K = complete(6, 5)
    plan = plan_coverage(K, 0, 14.0, method="optimal", end=5)
    check_one_way(K, plan.walk, 0, 5, 14.0)
    # on a complete graph with the triangle inequality no walk needs a node twice
    best = 0.0
    for k in range(5):
        for mid in itertools.permutations(range(1, 5), k):
            walk = (0, *mid, 5)
            if sum(K.edges[a, b]["energy"] for a, b in itertools.pairwise(walk)) <= 14.0:
                best = max(best, reward_of(K, walk))
    assert plan.metrics.reward == best


# --------------------------------------------------------------------------- hypothesis
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 10_000),
    end=st.tuples(st.integers(0, 3), st.integers(0, 3)),
    battery=st.integers(0, 14),
    directed=st.booleans(),
)
def test_random_ends_give_valid_flights(seed, end, battery, directed):
    G = grid(4, 4, seed)
    if directed:
        G = windy(G)
    base = (1, 1)
    need = nx.shortest_path_length(G, base, end, weight="energy")
    if need > battery:
        with pytest.raises(InfeasibleError, match="cannot be reached"):
            plan_coverage(G, base, battery, method="paper", end=end)
        return
    paper = plan_coverage(G, base, battery, method="paper", end=end)
    look = plan_coverage(G, base, battery, method="lookahead", end=end, **FAST)
    for plan in (paper, look):
        check_one_way(G, plan.walk, base, end, battery)
        assert plan.metrics.reward == pytest.approx(reward_of(G, plan.walk))
    assert look.metrics.reward >= paper.metrics.reward - TOL


# --------------------------------------------------------------------------- errors, evaluate
def test_errors_name_the_end():
    G = grid(3, 3, 0)
    with pytest.raises(NodeNotInGraphError, match=r"end \(9, 9\) is not a node"):
        plan_coverage(G, (0, 0), 5, end=(9, 9))
    msg = (
        r"end=\(2, 2\) cannot be reached from base=\(0, 0\) within battery - reserve = 3 "
        r"\(the least energy to get there is 4\); pass a larger battery"
    )
    for method in METHODS:
        with pytest.raises(InfeasibleError, match=msg):
            plan_coverage(G, (0, 0), 5, method=method, reserve=2, end=(2, 2))
    two = nx.Graph()
    two.add_nodes_from([0, 1], importance=1.0)
    with pytest.raises(
        InfeasibleError,
        match=r"end=1 cannot be reached from base=0: no walk of the graph leads there",
    ):
        plan_coverage(two, 0, 5, end=1)


def test_evaluate_checks_the_end():
    G = grid(1, 3, 0)
    m = evaluate(G, [(0, 0), (0, 1), (0, 2)], 5, end=(0, 2))
    assert (m.moves, m.energy, m.unspent, m.revisits) == (2, 2.0, 3.0, 0)
    with pytest.raises(WalkError, match=r"ends at \(0, 1\), not at end=\(0, 2\)"):
        evaluate(G, [(0, 0), (0, 1)], 5, end=(0, 2))
    with pytest.raises(WalkError, match=r"must return to its base .*pass end="):
        evaluate(G, [(0, 0), (0, 1)], 5)
    # landing on a cell seen before is not a revisit, as the return to the base is not
    back = evaluate(G, [(0, 0), (0, 1), (0, 2), (0, 1)], 5, end=(0, 1))
    assert back.revisits == 0
    with pytest.raises(WalkError, match="not at end"):
        make_plan(G, [(0, 0), (0, 1)], battery=2, method="manual", end=(0, 2))


# --------------------------------------------------------------------------- exports
@pytest.fixture(scope="module")
def island_one_way():
    G = hawaii_grid(10_000)
    base = cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    end = next(
        v for v, d in sorted(nx.single_source_shortest_path_length(G, base).items()) if d == 6
    )
    plan = plan_coverage(G, base, 14, method="paper", end=end)
    assert plan.end == end != base and plan.metrics.moves > 6
    return G, plan


def _lonlat(G, node):
    to = pyproj.Transformer.from_crs(G.graph["crs"], "EPSG:4326", always_xy=True)
    lon, lat = to.transform(G.nodes[node]["x"], G.nodes[node]["y"])
    return float(lat), float(lon)


def test_qgc_plan_lands_at_the_end(island_one_way, tmp_path):
    G, plan = island_one_way
    doc = json.loads(save_qgc_plan(G, plan, tmp_path / "m.plan").read_text())
    items = doc["mission"]["items"]
    assert [i["command"] for i in items] == [22] + [16] * (len(plan.walk) - 2) + [21]
    land = items[-1]
    assert land["frame"] == 3 and land["doJumpId"] == len(items)
    lat, lon = _lonlat(G, plan.end)
    assert land["params"][4] == pytest.approx(lat, abs=1e-9)
    assert land["params"][5] == pytest.approx(lon, abs=1e-9)
    assert land["params"][6] == 0
    home = doc["mission"]["plannedHomePosition"]
    assert (home[0], home[1]) == pytest.approx(_lonlat(G, plan.base), abs=1e-9)


def test_waypoints_land_at_the_end(island_one_way, tmp_path):
    G, plan = island_one_way
    lines = save_waypoints(G, plan, tmp_path / "m.waypoints").read_text().splitlines()
    rows = [line.split("\t") for line in lines[1:]]
    assert [r[3] for r in rows] == ["16", "22"] + ["16"] * (len(plan.walk) - 2) + ["21"]
    lat, lon = _lonlat(G, plan.end)
    assert float(rows[-1][8]) == pytest.approx(lat, abs=1e-7)
    assert float(rows[-1][9]) == pytest.approx(lon, abs=1e-7)
    assert rows[-1][2] == "3" and float(rows[-1][10]) == 0.0


def test_gis_files_carry_the_end(island_one_way, tmp_path):
    G, plan = island_one_way
    back = gpd.read_file(save_plan(G, plan, tmp_path / "p.geojson"))
    assert back["cell"].tolist() == [str(v) for v in plan.walk]
    assert back["landing"].tolist() == [False] * (len(plan.walk) - 1) + [True]
    assert back["cell"].iloc[-1] == str(plan.end)
    wp = gpd.read_file(save_plan(G, plan, tmp_path / "p.gpkg"), layer="waypoints")
    assert wp["landing"].tolist()[-1] and wp["cell"].iloc[-1] == str(plan.end)


def test_fleet_missions_land_at_each_end(island_one_way, tmp_path):
    G, plan = island_one_way
    fleet = plan_fleet(
        G,
        [Vehicle(plan.base, 14, end=plan.end, name="oneway"), Vehicle(plan.base, 6, name="loop")],
        method="sequential",
    )
    out = save_fleet(G, fleet, tmp_path / "team.plan")
    docs = {p.name: json.loads(p.read_text()) for p in out}
    assert docs["team-oneway.plan"]["mission"]["items"][-1]["command"] == 21
    assert docs["team-loop.plan"]["mission"]["items"][-1]["command"] == 20


# --------------------------------------------------------------------------- plots
def test_plots_mark_the_end():
    from matplotlib import pyplot as plt

    from covplan.plot import plot_fleet, plot_plan

    G = grid(4, 5, 1)
    plan = plan_coverage(G, (0, 0), 10, method="paper", end=(3, 4))
    fig, ax = plot_plan(G, plan)
    (end,) = [line for line in ax.lines if line.get_gid() == "end"]
    assert (end.get_xdata()[0], end.get_ydata()[0]) == (G.nodes[3, 4]["x"], G.nodes[3, 4]["y"])
    plt.close(fig)
    fig, ax = plot_plan(G, plan_coverage(G, (0, 0), 10, method="paper"))
    assert not [line for line in ax.lines if line.get_gid() == "end"]
    plt.close(fig)
    fleet = plan_fleet(
        G, [Vehicle((0, 0), 10, end=(3, 4)), Vehicle((0, 0), 6)], method="sequential"
    )
    fig, ax = plot_fleet(G, fleet)
    gids = {line.get_gid() for line in ax.lines}
    assert "end-0" in gids and "end-1" not in gids
    plt.close(fig)


# --------------------------------------------------------------------------- fleets
@pytest.mark.parametrize("method", ["sequential", "lookahead"])
@pytest.mark.parametrize("graph", ["grid", "digraph", "complete"])
def test_fleet_flights_end_at_their_ends(method, graph):
    G, base, end, battery = GRAPHS[graph]()
    other = next(v for v in sorted(G) if v not in (base, end))
    vehicles = [
        Vehicle(base, battery, end=end),
        Vehicle(other, battery),
        Vehicle(end, battery, end=base),
    ]
    fleet = plan_fleet(
        G, vehicles, method=method, reserve=0.5, **(FAST if method != "sequential" else {})
    )
    for v, plan in zip(vehicles, fleet.plans, strict=True):
        check_one_way(G, plan.walk, v.base, v.base if v.end is None else v.end, battery - 0.5)
    seen = {n for p in fleet.plans for n in p.walk}
    assert fleet.metrics.reward == pytest.approx(reward_of(G, seen))
    again = evaluate_fleet(
        G, [p.walk for p in fleet.plans], [battery] * 3, ends=[v.end for v in vehicles]
    )
    assert again == fleet.metrics


def test_fleet_lookahead_is_never_below_sequential_with_ends():
    G = grid(5, 5, 4)
    vehicles = [Vehicle((0, 0), 8, end=(4, 4)), Vehicle((4, 0), 8, end=(0, 4))]
    seq = plan_fleet(G, vehicles, method="sequential")
    look = plan_fleet(G, vehicles, method="lookahead", **FAST)
    assert look.metrics.reward >= seq.metrics.reward - TOL


def test_evaluate_fleet_checks_each_end():
    G = grid(1, 4, 0)
    walks = [[(0, 0), (0, 1), (0, 2)], [(0, 3), (0, 2), (0, 3)]]
    m = evaluate_fleet(G, walks, [2, 2], ends=[(0, 2), None])
    # the second flight's visit of (0, 2), seen by the first, is a revisit; its landing is not
    assert m.revisits == 1 and m.distinct_cells == 4
    with pytest.raises(WalkError, match=r"not at end=\(0, 3\)"):
        evaluate_fleet(G, walks, [2, 2], ends=[(0, 3), None])
    with pytest.raises(WalkError, match="2 walks but 1 ends"):
        evaluate_fleet(G, walks, [2, 2], ends=[None])


def test_explore_marks_the_end(island_one_way):
    from covplan.explore import explore

    G, plan = island_one_way
    html = explore(G, plan).get_root().render()
    diamond = "border-box; transform: rotate(45deg)"
    assert html.count(f"end {plan.end}") == 1 and html.count(diamond) == 1
    closed = plan_coverage(G, plan.base, 6, method="paper")
    assert diamond not in explore(G, closed).get_root().render()
