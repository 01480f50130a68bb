"""plan_fleet, Vehicle, FleetMetrics and the visit state (issue 18).

Every flight of every vehicle is checked by the independent walk checker of
``tests/_walks.py``; the team metrics are recomputed here from the walks.
"""

from __future__ import annotations

import itertools
import math

import networkx as nx
import numpy as np
import pytest
from _walks import check_walk, reward_of
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from covplan import (
    CovplanInputError,
    FleetPlan,
    InfeasibleError,
    NodeNotInGraphError,
    Vehicle,
    WalkError,
    evaluate_fleet,
    grid_from_dims,
    mark_visited,
    plan_coverage,
    plan_fleet,
    save_fleet,
    set_importance,
    visit_times,
)

FAST = {"iterations": 50, "beam_width": 30}


def random_grid(rows: int, cols: int, seed: int) -> nx.Graph:
    rng = np.random.default_rng(seed)
    return set_importance(
        grid_from_dims(rows, cols), rng.choice([0.0, 1.0, 10.0, 100.0], size=(rows, cols))
    )


def random_digraph(rows: int, cols: int, seed: int) -> nx.DiGraph:
    rng = np.random.default_rng(seed)
    G = random_grid(rows, cols, seed).to_directed()
    for a in sorted(G.edges):
        G.edges[a]["energy"] = float(rng.uniform(0.5, 2.0))
    return G


def random_complete(n: int, seed: int) -> nx.Graph:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 10, size=(n, 2))
    G = nx.Graph()
    for i in range(n):
        G.add_node(i, importance=float(rng.integers(0, 20)) if i else 0.0)
    for i, j in itertools.combinations(range(n), 2):
        G.add_edge(i, j, energy=float(math.dist(pts[i], pts[j])))
    return G


def team_recomputed(G: nx.Graph, walks) -> dict:
    """The team's scores from the walks alone (no covplan code)."""
    counts: dict = {}
    for w in walks:
        for n in w[:-1] if len(w) > 1 else w:
            counts[n] = counts.get(n, 0) + 1
    return {
        "reward": float(sum(G.nodes[n]["importance"] for n in counts)),
        "distinct": len(counts),
        "repeated": sum(1 for c in counts.values() if c > 1),
        "revisits": sum(c - 1 for c in counts.values()),
    }


def check_fleet(G: nx.Graph, fleet: FleetPlan, vehicles, reserve: float = 0.0) -> None:
    assert len(fleet.plans) == len(vehicles)
    energies = []
    for plan, v in zip(fleet.plans, vehicles, strict=True):
        energies.append(check_walk(G, plan.walk, v.base, v.battery - reserve))
        assert plan.metrics.reward == pytest.approx(reward_of(G, plan.walk))
    m = fleet.metrics
    want = team_recomputed(G, [p.walk for p in fleet.plans])
    assert m.reward == pytest.approx(want["reward"])
    assert m.distinct_cells == want["distinct"]
    assert m.repeated_cells == want["repeated"]
    assert m.revisits == want["revisits"]
    assert m.energy == pytest.approx(tuple(energies))
    assert m.unspent == pytest.approx(
        tuple(v.battery - e for v, e in zip(vehicles, energies, strict=True))
    )
    assert sum(m.vehicle_rewards) == pytest.approx(m.reward)
    assert m.paper_score == pytest.approx(m.reward - 100 * m.revisits - sum(m.unspent))


GRAPHS = {
    "grid": lambda seed: random_grid(4, 5, seed),
    "digraph": lambda seed: random_digraph(3, 5, seed),
    "complete": lambda seed: random_complete(9, seed),
}


@pytest.mark.parametrize("kind", sorted(GRAPHS))
@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 10_000),
    batteries=st.lists(st.floats(0, 14), min_size=1, max_size=3),
    reserve=st.floats(0, 1),
    data=st.data(),
)
def test_fleet_invariants(kind, seed, batteries, reserve, data):
    G = GRAPHS[kind](seed)
    nodes = sorted(G)
    vehicles = [
        Vehicle(data.draw(st.sampled_from(nodes)), b + reserve, name=f"v{i}")
        for i, b in enumerate(batteries)
    ]
    seq = plan_fleet(G, vehicles, method="sequential", reserve=reserve)
    look = plan_fleet(G, vehicles, method="lookahead", reserve=reserve, **FAST)
    for fleet in (seq, look):
        check_fleet(G, fleet, vehicles, reserve)
    assert look.metrics.reward >= seq.metrics.reward - 1e-9
    if look.metrics.reward == pytest.approx(seq.metrics.reward):
        assert look.metrics.total_energy <= seq.metrics.total_energy + 1e-9


@pytest.mark.parametrize("kind", sorted(GRAPHS))
@pytest.mark.parametrize("planner", ["paper", "lookahead"])
def test_one_vehicle_is_plan_coverage(kind, planner):
    G = GRAPHS[kind](7)
    base = sorted(G)[1]
    params = FAST if planner == "lookahead" else {}
    fleet = plan_fleet(G, [Vehicle(base, 9.0)], method="sequential", planner=planner, **params)
    single = plan_coverage(G, base, 9.0, method=planner, **params)
    assert fleet.plans[0].walk == single.walk
    assert fleet.plans[0].metrics == single.metrics
    assert fleet.metrics.reward == single.metrics.reward
    look = plan_fleet(G, [Vehicle(base, 9.0)], method="lookahead", **FAST)
    assert look.plans[0].walk == plan_coverage(G, base, 9.0, method="lookahead", **FAST).walk


def test_two_sorties_split_the_corridor():
    G = set_importance(grid_from_dims(1, 9), [[50, 1, 1, 1, 0, 1, 1, 1, 50]])
    vehicles = [Vehicle((0, 4), 8), Vehicle((0, 4), 8)]
    seq = plan_fleet(G, vehicles, method="sequential")
    assert seq.metrics.reward == 106.0
    assert {p.walk[4] for p in seq.plans} == {(0, 0), (0, 8)}
    # two out-and-backs revisit 3 cells each, the second take-off revisits the base
    assert seq.metrics.repeated_cells == 7
    assert seq.metrics.revisits == 7


def test_lookahead_gains_over_sequential_and_never_mutates():
    # the paper's greedy first flight takes the near cells the second one needed
    found = False
    for seed in range(30):
        G = random_grid(5, 6, seed)
        before = {n: dict(d) for n, d in G.nodes(data=True)}
        vehicles = [Vehicle((0, 0), 10), Vehicle((4, 5), 10), Vehicle((0, 0), 6)]
        seq = plan_fleet(G, vehicles, method="sequential")
        look = plan_fleet(G, vehicles, method="auto", **FAST)
        assert {n: dict(d) for n, d in G.nodes(data=True)} == before
        assert look.metrics.reward >= seq.metrics.reward
        if look.metrics.reward > seq.metrics.reward:
            found = True
            assert look.info["sequential_reward"] == seq.metrics.reward
            break
    assert found


def test_deterministic():
    G = random_grid(5, 5, 3)
    vehicles = [Vehicle((0, 0), 9), Vehicle((4, 4), 9)]
    a = plan_fleet(G, vehicles, **FAST)
    b = plan_fleet(G.copy(), vehicles, **FAST)
    assert [p.walk for p in a.plans] == [p.walk for p in b.plans]
    assert a.metrics == b.metrics


def test_evaluate_fleet_rejects_bad_walks():
    G = grid_from_dims(1, 3)
    with pytest.raises(WalkError, match="must return to its base"):
        evaluate_fleet(G, [[(0, 0), (0, 1)]], [5])
    with pytest.raises(WalkError, match="2 walks but 1 batteries"):
        evaluate_fleet(G, [[(0, 0)], [(0, 1)]], [5])


@pytest.mark.parametrize(
    ("make", "error", "match"),
    [
        (lambda: Vehicle((0, 0), -1), CovplanInputError, "Vehicle battery=-1"),
        (lambda: Vehicle((0, 0), 5, name=""), CovplanInputError, "name='' is not a non-empty"),
        (lambda: Vehicle([0, 0], 5), CovplanInputError, r"base=\[0, 0\] is not hashable"),
    ],
)
def test_vehicle_errors(make, error, match):
    with pytest.raises(error, match=match):
        make()


@pytest.mark.parametrize(
    ("vehicles", "kwargs", "error", "match"),
    [
        ([], {}, CovplanInputError, "vehicles is empty"),
        (Vehicle((0, 0), 3), {}, CovplanInputError, "is not a list of Vehicle"),
        ([((0, 0), 3)], {}, CovplanInputError, r"vehicles\[0\]=.* is not a Vehicle"),
        ([Vehicle((9, 9), 3)], {}, NodeNotInGraphError, r"vehicles\[0\]\.base"),
        ([Vehicle((0, 0), 3, end=(7, 7))], {}, NodeNotInGraphError, r"vehicles\[0\]\.end"),
        (
            [Vehicle((0, 0), 3, end=(0, 2))],
            {"reserve": 2},
            InfeasibleError,
            r"vehicles\[0\]: end=\(0, 2\) cannot be reached from base=\(0, 0\) within battery "
            r"- reserve = 1 \(the least energy to get there is 2\)",
        ),
        (
            [Vehicle((0, 0), 3, name="a"), Vehicle((0, 1), 3, name="a")],
            {},
            CovplanInputError,
            "two vehicles are named 'a'",
        ),
        ([Vehicle((0, 0), 3)], {"method": "greedy"}, CovplanInputError, "method='greedy'"),
        ([Vehicle((0, 0), 3)], {"planner": "papr"}, CovplanInputError, "did you mean 'paper'"),
        ([Vehicle((0, 0), 3)], {"reserve": 4}, CovplanInputError, "reserve"),
        ([Vehicle((0, 0), 3)], {"rounds": -1}, CovplanInputError, "rounds=-1"),
        ([Vehicle((0, 0), 3)], {"kk": 1}, CovplanInputError, r"unknown parameter\(s\) \['kk'\]"),
    ],
)
def test_plan_fleet_errors(vehicles, kwargs, error, match):
    G = grid_from_dims(2, 3)
    with pytest.raises(error, match=match):
        plan_fleet(G, vehicles, **kwargs)


def test_end_equal_to_base_is_a_closed_flight():
    G = grid_from_dims(1, 3)
    fleet = plan_fleet(G, [Vehicle((0, 0), 4, end=(0, 0))], method="sequential")
    assert fleet.plans[0].walk[-1] == (0, 0)


# ------------------------------------------------------------------ visit state
def test_mark_visited_counts_flights_and_times():
    G = set_importance(grid_from_dims(1, 5), [[0, 5, 5, 5, 5]])
    fleet = plan_fleet(G, [Vehicle((0, 0), 4), Vehicle((0, 0), 2)], method="sequential")
    assert mark_visited(G, fleet) is G
    for n in G:
        flights = sum(n in p.walk for p in fleet.plans)
        assert G.nodes[n].get("visits", 0) == flights
        assert G.nodes[n].get("last_visit") == (1.0 if flights else None)
    mark_visited(G, fleet.plans[1])
    assert G.nodes[(0, 0)]["visits"] == 3
    assert G.nodes[(0, 0)]["last_visit"] == 2.0
    mark_visited(G, fleet.plans[1], time=7.5)
    assert visit_times(G)[(0, 1)] == 7.5
    assert visit_times(G)[(0, 2)] == 1.0


def test_mark_visited_errors():
    G = grid_from_dims(1, 3)
    with pytest.raises(CovplanInputError, match="neither a Plan nor a FleetPlan"):
        mark_visited(G, [(0, 0)])
    plan = plan_coverage(G, (0, 0), 2, method="paper")
    with pytest.raises(CovplanInputError, match="time="):
        mark_visited(G, plan, time=float("nan"))
    with pytest.raises(NodeNotInGraphError, match="not in G"):
        mark_visited(grid_from_dims(1, 1), plan)


def test_visited_is_worth_nothing_and_G_unchanged():
    G = set_importance(grid_from_dims(1, 5), [[0, 5, 5, 5, 5]])
    first = plan_coverage(G, (0, 0), 4, method="paper")
    again = plan_coverage(G, (0, 0), 4, method="paper", visited=first)
    assert again.metrics.reward == 0.0
    assert G.nodes[(0, 1)]["importance"] == 5.0
    farther = plan_coverage(G, (0, 0), 8, method="lookahead", visited=first.walk)
    want = sum(G.nodes[n]["importance"] for n in set(farther.walk) - set(first.walk))
    assert farther.metrics.reward == want == 10.0


def test_revisit_after_rule():
    G = set_importance(grid_from_dims(1, 4), [[0, 8, 8, 8]])
    times = {(0, 1): 1.0, (0, 2): 3.0}
    # importance × min(1, (now − last) / T), now = 4, T = 4: 8·3/4 and 8·1/4
    plan = plan_coverage(G, (0, 0), 6, method="optimal", visited=times, revisit_after=4)
    assert plan.metrics.reward == pytest.approx(6.0 + 2.0 + 8.0)
    plan = plan_coverage(G, (0, 0), 6, method="optimal", visited=times, revisit_after=1, now=4)
    assert plan.metrics.reward == 24.0
    mark_visited(G, plan, time=10)
    day = plan_coverage(G, (0, 0), 6, method="optimal", visited=True, revisit_after=2)
    assert day.metrics.reward == pytest.approx(4.0 * 3)  # now = 11: half of each


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"visited": [(0, 1)], "revisit_after": 2}, "needs last-visit times"),
        ({"visited": [(5, 5)]}, "visited node"),
        ({"visited": 3}, "visited=3 is not a set of nodes"),
        ({"revisit_after": 2}, "need visited="),
        ({"visited": {(0, 1): 1.0}, "now": 3}, "now= is only used with revisit_after"),
        ({"visited": {(0, 1): 1.0}, "revisit_after": 0}, "revisit_after=0"),
    ],
)
def test_visited_errors(kwargs, match):
    G = grid_from_dims(1, 3)
    with pytest.raises(CovplanInputError, match=match):
        plan_coverage(G, (0, 0), 4, method="paper", **kwargs)


def test_fleet_days_build_on_each_other():
    G = random_grid(5, 6, 11)
    vehicles = [Vehicle((0, 0), 8), Vehicle((4, 5), 8)]
    seen: set = set()
    for day in range(1, 4):
        fleet = plan_fleet(G, vehicles, method="sequential", visited=True)
        cells = {n for p in fleet.plans for n in p.walk}
        want = sum(G.nodes[n]["importance"] for n in cells - seen)
        assert fleet.metrics.reward == pytest.approx(want)
        mark_visited(G, fleet)
        seen |= cells
        assert max(visit_times(G).values()) == day


# ------------------------------------------------------------------ plots and exports
def _hilo_fleet():
    from covplan import cell_at
    from covplan.datasets import HILO_AIRPORT, KONA_AIRPORT, hawaii_grid

    G = hawaii_grid(10_000)
    hilo = cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    kona = cell_at(G, *KONA_AIRPORT, crs="EPSG:4326")
    vehicles = [Vehicle(hilo, 6, name="hilo"), Vehicle(kona, 6, name="kona"), Vehicle(hilo, 0)]
    return G, plan_fleet(G, vehicles, method="sequential")


def test_plot_fleet_one_line_per_vehicle():
    import matplotlib.pyplot as plt

    from covplan.plot import plot_fleet

    G, fleet = _hilo_fleet()
    fig, ax = plot_fleet(G, fleet)
    lines = {a.get_gid(): a for a in ax.lines if a.get_gid()}
    for i, plan in enumerate(fleet.plans):
        x, y = lines[f"vehicle-{i}"].get_data()
        assert list(x) == [G.nodes[n]["x"] for n in plan.walk]
        assert list(y) == [G.nodes[n]["y"] for n in plan.walk]
        assert f"base-{i}" in lines
    colours = {lines[f"vehicle-{i}"].get_color() for i in range(3)}
    assert len(colours) == 3
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    m = fleet.metrics
    assert texts[0] == f"hilo: reward {m.vehicle_rewards[0]:.4g}, energy {m.energy[0]:.4g}"
    assert texts[2].startswith("vehicle3: reward 0")
    plt.close(fig)
    with pytest.raises(CovplanInputError, match="is not a FleetPlan"):
        plot_fleet(G, fleet.plans[0])
    with pytest.raises(CovplanInputError, match="2 colours for 3 vehicles"):
        plot_fleet(G, fleet, colors=["red", "blue"])


def test_save_fleet_gis_and_missions(tmp_path):
    import json

    import geopandas as gpd

    from covplan.io import save_plan

    G, fleet = _hilo_fleet()
    (gj,) = save_fleet(G, fleet, tmp_path / "team.geojson")
    gdf = gpd.read_file(gj)
    assert list(gdf.columns[:2]) == ["vehicle", "vehicle_index"]
    # vehicle3 never leaves its base: left out
    assert sorted(set(gdf["vehicle"])) == ["hilo", "kona"]
    for i, name in enumerate(["hilo", "kona"]):
        alone = gpd.read_file(save_plan(G, fleet.plans[i], tmp_path / f"{name}.geojson"))
        mine = gdf[gdf["vehicle"] == name].reset_index(drop=True)
        assert len(mine) == len(fleet.plans[i].walk)
        assert list(mine.geometry.x) == pytest.approx(list(alone.geometry.x))
        assert list(mine["order"]) == list(alone["order"])
    (gp,) = save_fleet(G, fleet, tmp_path / "team.gpkg", crs=None)
    legs = gpd.read_file(gp, layer="legs")
    from covplan.convert import plan_to_gdf

    want = [len(plan_to_gdf(G, p, crs=None, kind="legs")) for p in fleet.plans[:2]]
    assert list(legs["vehicle"].value_counts().loc[["hilo", "kona"]]) == want
    plans = save_fleet(G, fleet, tmp_path / "m.plan", altitude=80)
    assert [p.name for p in plans] == ["m-hilo.plan", "m-kona.plan"]
    items = json.loads(plans[1].read_text())["mission"]["items"]
    assert items[1]["params"][6] == 80
    wps = save_fleet(G, fleet, tmp_path / "m.waypoints")
    assert [p.name for p in wps] == ["m-hilo.waypoints", "m-kona.waypoints"]
    assert wps[0].read_text().startswith("QGC WPL 110")
    with pytest.raises(CovplanInputError, match=r"extension '\.kml' is not one of"):
        save_fleet(G, fleet, tmp_path / "team.kml")
    with pytest.raises(CovplanInputError, match="mission options"):
        save_fleet(G, fleet, tmp_path / "team.geojson", altitude=80)
    stay = plan_fleet(G, [Vehicle(fleet.plans[0].base, 0)], method="sequential")
    with pytest.raises(InfeasibleError, match="no flight to export"):
        save_fleet(G, stay, tmp_path / "none.geojson")
