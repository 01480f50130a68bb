"""plan_fleet(method="optimal"): the fleet MILP against an independent brute force (issue 18).

The brute force enumerates every walk of every vehicle within its battery
(depth first, pruned only by the shortest distance to the walk's end,
computed by networkx), keeps the least energy of each set of valued cells,
and combines the vehicles' sets: the team value is the importance of the
union, ties by less total energy.
"""

from __future__ import annotations

import itertools
import math

import networkx as nx
import numpy as np
import pytest
from _walks import check_walk

from covplan import (
    CovplanInputError,
    Vehicle,
    grid_from_dims,
    plan_coverage,
    plan_fleet,
    set_importance,
)
from covplan._fleet_milp import solve_fleet

FAST = {"iterations": 50, "beam_width": 30}
TOL = 1e-9


def grid(rows: int, cols: int, seed: int) -> nx.Graph:
    rng = np.random.default_rng(seed)
    return set_importance(
        grid_from_dims(rows, cols), rng.choice([0.0, 1.0, 10.0, 100.0], size=(rows, cols))
    )


def digraph(rows: int, cols: int, seed: int) -> nx.DiGraph:
    rng = np.random.default_rng(seed)
    G = grid(rows, cols, seed).to_directed()
    for a in sorted(G.edges):
        G.edges[a]["energy"] = float(rng.choice([1.0, 1.5, 2.0]))
    return G


def complete(n: int, seed: int) -> nx.Graph:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 4, size=(n, 2))
    G = nx.Graph()
    for i in range(n):
        G.add_node(i, importance=float(rng.integers(1, 20)) if i else 0.0)
    for i, j in itertools.combinations(range(n), 2):
        G.add_edge(i, j, energy=round(max(1.0, math.dist(pts[i], pts[j])), 1))
    return G


def walk_options(G: nx.Graph, start, end, budget: float) -> dict[frozenset, float]:
    """Every walk start -> end within budget: least energy per set of valued nodes it sees."""
    to_end = nx.single_source_dijkstra_path_length(
        G.reverse() if G.is_directed() else G, end, weight="energy"
    )
    valued = {v for v in G if G.nodes[v]["importance"] > 0}
    best: dict[frozenset, float] = {}

    def dfs(u, seen: frozenset, used: float) -> None:
        if u == end and used < best.get(seen, math.inf):
            best[seen] = used
        for v in G.successors(u) if G.is_directed() else G.neighbors(u):
            e = used + float(G.edges[u, v]["energy"])
            if e + to_end.get(v, math.inf) <= budget + TOL:
                dfs(v, seen | ({v} & valued), e)

    dfs(start, frozenset({start} & valued), 0.0)
    return best


def brute_force(G: nx.Graph, starts, ends, budgets) -> tuple[float, float]:
    """The best team (reward, least energy for it) over all combinations of walks."""
    options = [
        sorted(walk_options(G, s, e, b).items(), key=lambda kv: (sorted(map(str, kv[0])), kv[1]))
        for s, e, b in zip(starts, ends, budgets, strict=True)
    ]
    best = (-math.inf, math.inf)
    for combo in itertools.product(*options):
        cells = frozenset().union(*(c for c, _ in combo))
        reward = float(sum(G.nodes[v]["importance"] for v in cells))
        energy = sum(e for _, e in combo)
        if reward > best[0] + TOL or (abs(reward - best[0]) <= TOL and energy < best[1] - TOL):
            best = (reward, energy)
    return best


CASES = {
    "grid3x3-2": (lambda: grid(3, 3, 1), [((0, 0), 6), ((2, 2), 4)]),
    "grid3x3-3": (lambda: grid(3, 3, 2), [((1, 1), 4), ((1, 1), 4), ((0, 0), 2)]),
    "grid3x4-2": (lambda: grid(3, 4, 3), [((0, 0), 6), ((0, 0), 6)]),
    "grid3x4-3": (lambda: grid(3, 4, 4), [((0, 0), 4), ((2, 3), 4), ((0, 3), 4)]),
    "complete5-2": (lambda: complete(5, 5), [(0, 5.0), (0, 5.0)]),
    "complete6-3": (lambda: complete(6, 6), [(0, 4.0), (0, 4.0), (3, 3.0)]),
    "digraph3x3-2": (lambda: digraph(3, 3, 7), [((0, 0), 6.0), ((2, 2), 5.0)]),
}


def check_team(G, fleet, vehicles) -> float:
    """Every walk valid on its own; the team reward recomputed from the walks."""
    cells = set()
    for plan, v in zip(fleet.plans, vehicles, strict=True):
        check_walk(G, plan.walk, v.base, v.battery)
        cells |= set(plan.walk)
    reward = float(sum(G.nodes[n]["importance"] for n in cells))
    assert fleet.metrics.reward == pytest.approx(reward)
    return reward


@pytest.mark.parametrize("case", sorted(CASES))
def test_optimal_equals_brute_force(case):
    make, spec = CASES[case]
    G = make()
    vehicles = [Vehicle(b, battery) for b, battery in spec]
    fleet = plan_fleet(G, vehicles, method="optimal")
    reward = check_team(G, fleet, vehicles)
    want_reward, want_energy = brute_force(
        G, [v.base for v in vehicles], [v.base for v in vehicles], [v.battery for v in vehicles]
    )
    assert reward == pytest.approx(want_reward)
    assert fleet.metrics.total_energy == pytest.approx(want_energy)  # ties: less energy
    info = fleet.info
    assert info["status"] == "optimal"
    assert info["source"] == "milp"
    assert info["solver"] in ("scip", "highs")
    assert info["bound"] >= reward - 1e-6
    assert info["gap"] == pytest.approx(0.0, abs=1e-6)
    look = plan_fleet(G, vehicles, method="lookahead", **FAST)
    seq = plan_fleet(G, vehicles, method="sequential")
    assert reward >= look.metrics.reward - TOL
    assert look.metrics.reward >= seq.metrics.reward - TOL


@pytest.mark.parametrize("solver", ["highs", "scip"])
def test_both_solvers_agree(solver):
    G = grid(3, 4, 3)
    vehicles = [Vehicle((0, 0), 5), Vehicle((2, 3), 5)]
    fleet = plan_fleet(G, vehicles, method="optimal", solver=solver)
    check_team(G, fleet, vehicles)
    assert fleet.info["solver"] == solver
    assert fleet.params["solver"] == solver
    want = brute_force(G, [(0, 0), (2, 3)], [(0, 0), (2, 3)], [5, 5])
    assert (fleet.metrics.reward, fleet.metrics.total_energy) == pytest.approx(want)


@pytest.mark.parametrize(
    "make", [lambda: grid(3, 4, 8), lambda: complete(6, 9), lambda: digraph(3, 3, 10)]
)
def test_one_vehicle_is_single_flight_optimal(make):
    G = make()
    base = sorted(G)[0]
    fleet = plan_fleet(G, [Vehicle(base, 6.0)], method="optimal")
    single = plan_coverage(G, base, 6.0, method="optimal")
    assert fleet.metrics.reward == pytest.approx(single.metrics.reward)
    assert fleet.info["bound"] >= single.metrics.reward - 1e-6
    check_team(G, fleet, [Vehicle(base, 6.0)])


@pytest.mark.parametrize("solver", ["highs", "scip"])
def test_one_way_fleet_equals_brute_force(solver):
    G = grid(3, 4, 11)
    vehicles = [Vehicle((0, 0), 7.0, end=(2, 3)), Vehicle((2, 3), 5.0, end=(2, 0))]
    fleet = plan_fleet(G, vehicles, method="optimal", solver=solver)
    assert fleet.info["status"] == "optimal"
    cells = set()
    for plan, v in zip(fleet.plans, vehicles, strict=True):
        assert plan.walk[0] == v.base and plan.walk[-1] == v.end and plan.end == v.end
        used = 0.0
        for a, b in itertools.pairwise(plan.walk):
            assert G.has_edge(a, b)
            used += float(G.edges[a, b]["energy"])
        assert used <= v.battery + TOL
        assert plan.metrics.energy == pytest.approx(used)
        cells |= set(plan.walk)
    reward = float(sum(G.nodes[n]["importance"] for n in cells))
    want = brute_force(G, [(0, 0), (2, 3)], [(2, 3), (2, 0)], [7.0, 5.0])
    assert fleet.metrics.reward == pytest.approx(reward) == pytest.approx(want[0])
    assert fleet.metrics.total_energy == pytest.approx(want[1])
    look = plan_fleet(G, vehicles, method="lookahead", **FAST)
    assert [p.walk[-1] for p in look.plans] == [(2, 3), (2, 0)]
    assert reward >= look.metrics.reward - TOL


def test_one_way_walks_in_the_model():
    G = grid(3, 4, 11)
    starts, ends, budgets = [(0, 0), (2, 3)], [(2, 3), (2, 0)], [7.0, 5.0]
    for solver in ("highs", "scip"):
        walks, info = solve_fleet(
            G, starts, ends, budgets, solver=solver, time_limit=60, mip_gap=1e-6
        )
        assert info["status"] == "optimal"
        cells = set()
        energy = 0.0
        for w, s, e, b in zip(walks, starts, ends, budgets, strict=True):
            assert w[0] == s and w[-1] == e
            for u, v in itertools.pairwise(w):
                assert G.has_edge(u, v)
                energy += float(G.edges[u, v]["energy"])
            assert sum(G.edges[u, v]["energy"] for u, v in itertools.pairwise(w)) <= b
            cells |= set(w)
        want = brute_force(G, starts, ends, budgets)
        assert float(sum(G.nodes[n]["importance"] for n in cells)) == pytest.approx(want[0])
        assert energy == pytest.approx(want[1])
        assert info["bound"] >= want[0] - 1e-6


def test_reserve_counts_per_flight():
    G = grid(3, 3, 12)
    vehicles = [Vehicle((0, 0), 6), Vehicle((2, 2), 6)]
    fleet = plan_fleet(G, vehicles, method="optimal", reserve=2)
    for plan in fleet.plans:
        assert plan.metrics.energy <= 4 + TOL
    assert fleet.metrics.reward == pytest.approx(
        brute_force(G, [(0, 0), (2, 2)], [(0, 0), (2, 2)], [4, 4])[0]
    )


def test_time_limit_gives_a_bound_and_valid_plans():
    G = grid(5, 5, 13)
    vehicles = [Vehicle((0, 0), 10), Vehicle((4, 4), 10)]
    fleet = plan_fleet(G, vehicles, method="optimal", time_limit=0.3, **FAST)
    reward = check_team(G, fleet, vehicles)
    assert fleet.info["status"] in ("optimal", "time_limit")
    assert fleet.info["bound"] >= reward - 1e-6
    assert fleet.info["gap"] == pytest.approx(
        (fleet.info["bound"] - reward) / max(1.0, fleet.info["bound"])
    )


def test_auto_rule():
    G = grid(3, 4, 3)
    small = [Vehicle((0, 0), 4), Vehicle((2, 3), 4)]
    fleet = plan_fleet(G, small)
    assert fleet.info["auto"] == "optimal"
    assert fleet.metrics.reward == plan_fleet(G, small, method="optimal").metrics.reward
    G = grid(6, 8, 3)
    large = [Vehicle((0, 0), 12), Vehicle((5, 7), 12)]
    fleet = plan_fleet(G, large, **FAST)
    assert fleet.info["auto"] == "lookahead"
    look = plan_fleet(G, large, method="lookahead", **FAST)
    assert [p.walk for p in fleet.plans] == [p.walk for p in look.plans]
    four = [Vehicle((0, 0), 1)] * 4
    assert plan_fleet(G, [*four[:3], Vehicle((0, 0), 1, name="d")], **FAST).info["auto"] == (
        "lookahead"
    )


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"solver": "gurobi"}, r"solver='gurobi' is not known; choose one of"),
        ({"mip_gap": 1.5}, r"mip_gap=1.5 must be a finite number >= 0 and < 1"),
        ({"time_limit": -1}, r"time_limit"),
        ({"kk": 1}, r"unknown parameter\(s\) \['kk'\]"),
    ],
)
def test_optimal_errors(kwargs, match):
    G = grid_from_dims(2, 3)
    with pytest.raises(CovplanInputError, match=match):
        plan_fleet(G, [Vehicle((0, 0), 3)], method="optimal", **kwargs)


def test_solver_params_rejected_by_sequential():
    G = grid_from_dims(2, 3)
    with pytest.raises(CovplanInputError, match=r"unknown parameter\(s\) \['mip_gap'\]"):
        plan_fleet(G, [Vehicle((0, 0), 3)], method="sequential", mip_gap=0.1)


def test_chained_bound_bounds_the_team():
    from covplan._fleet_milp import chained_bound

    G = grid(3, 4, 14)
    vehicles = [Vehicle((0, 0), 4), Vehicle((0, 0), 4), Vehicle((2, 3), 3)]
    fleet = plan_fleet(G, vehicles, method="optimal", reserve=1)
    res = chained_bound(G, [v.base for v in vehicles], [v.battery - 1 for v in vehicles])
    assert [(b, budget) for b, budget, *_ in res["bases"]] == [((0, 0), 6.0), ((2, 3), 2.0)]
    # each base's bound is the optimum of one flight of the summed budgets
    for base, budget, bound, _, status in res["bases"]:
        assert status == "optimal"
        assert bound == pytest.approx(brute_force(G, [base], [base], [budget])[0])
    assert res["bound"] == pytest.approx(sum(r[2] for r in res["bases"]))
    assert res["bound"] >= fleet.metrics.reward - 1e-9


def test_sequential_with_single_flight_optimal_gets_its_time_limit():
    G = grid(3, 4, 15)
    fleet = plan_fleet(
        G, [Vehicle((0, 0), 5)], method="sequential", planner="optimal", time_limit=7.5
    )
    assert fleet.plans[0].params["time_limit"] == 7.5
    assert fleet.plans[0].method == "optimal"
