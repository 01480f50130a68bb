"""The team search of ``plan_fleet(method="lookahead")`` on dense graphs (covplan._fleet_op).

Every walk is checked step by step with no covplan code (arcs exist, from
the base to the end, within the battery less the reserve), the team reward
is recomputed from the walks, and on tiny complete graphs the team reward is
compared with a brute force over every split of the customers.
"""

from __future__ import annotations

import functools
import itertools
import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from covplan import Vehicle, plan_fleet
from covplan._fleet_op import _Team, solve_team

TOL = 1e-9


def complete(n: int, seed: int) -> tuple[nx.Graph, np.ndarray]:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 10, size=(n, 2))
    G = nx.Graph()
    for i in range(n):
        G.add_node(i, importance=float(rng.integers(1, 20)) if 0 < i < n - 1 else 0.0)
    for i, j in itertools.combinations(range(n), 2):
        G.add_edge(i, j, energy=float(math.dist(pts[i], pts[j])))
    return G, pts


def check_team(G: nx.Graph, fleet, vehicles, reserve: float = 0.0) -> float:
    """Each walk valid on its own; the team reward recomputed from the walks."""
    seen = set()
    for plan, v in zip(fleet.plans, vehicles, strict=True):
        w = plan.walk
        end = v.base if v.end is None else v.end
        assert w[0] == v.base and w[-1] == end
        energy = 0.0
        for a, b in itertools.pairwise(w):
            assert G.has_edge(a, b)
            energy += G.edges[a, b]["energy"]
        assert energy <= v.battery - reserve + TOL
        seen |= set(w)
    reward = float(sum(G.nodes[n]["importance"] for n in seen))
    assert fleet.metrics.reward == pytest.approx(reward)
    return reward


def brute_force(G: nx.Graph, base, end, lim: float, m: int) -> float:
    """The best team reward: every split of the customers into m routes and the pool."""
    customers = [v for v in G if v not in (base, end)]

    def d(a, b):
        return 0.0 if a == b else G.edges[a, b]["energy"]

    @functools.cache
    def fits(group) -> bool:
        for perm in itertools.permutations(group):
            route = [base, *perm, end]
            if sum(d(a, b) for a, b in itertools.pairwise(route)) <= lim + TOL:
                return True
        return not group and d(base, end) <= lim + TOL

    best = 0.0
    for split in itertools.product(range(m + 1), repeat=len(customers)):
        groups = [
            [c for c, s in zip(customers, split, strict=True) if s == k] for k in range(1, m + 1)
        ]
        value = sum(G.nodes[c]["importance"] for g in groups for c in g)
        if value > best and all(fits(tuple(g)) for g in groups):
            best = value
    return best + G.nodes[base]["importance"] + (G.nodes[end]["importance"] if end != base else 0)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("one_way", [False, True])
def test_team_search_equals_brute_force_on_tiny_instances(seed, one_way):
    G, pts = complete(7, seed)  # base 0, end 6 (one way) or 0
    base, end = 0, (6 if one_way else 0)
    lim = 1.2 * math.dist(pts[0], pts[6]) + 6.0
    vehicles = [Vehicle(base, lim, end=end if one_way else None)] * 2
    fleet = plan_fleet(G, vehicles, method="lookahead")
    assert fleet.info["team_search"] is True
    got = check_team(G, fleet, vehicles)
    assert got == pytest.approx(brute_force(G, base, end, lim, 2))


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 10_000),
    m=st.integers(2, 3),
    battery=st.floats(0, 25),
    reserve=st.floats(0, 2),
    one_way=st.booleans(),
)
def test_team_search_invariants(seed, m, battery, reserve, one_way):
    G, pts = complete(14, seed)
    base, end = 0, 13
    need = math.dist(pts[0], pts[13]) if one_way else 0.0
    b = battery + reserve + need
    vehicles = [Vehicle(base, b, end=end if one_way else None, name=f"v{i}") for i in range(m)]
    seq = plan_fleet(G, vehicles, method="sequential", reserve=reserve)
    look = plan_fleet(G, vehicles, method="lookahead", reserve=reserve)
    assert look.info["team_search"] is True
    check_team(G, seq, vehicles, reserve)
    got = check_team(G, look, vehicles, reserve)
    assert got >= seq.metrics.reward - 1e-9
    assert plan_fleet(G, vehicles, method="lookahead", reserve=reserve).plans == look.plans


def test_team_search_only_on_dense_undirected_graphs():
    from covplan import grid_from_dims

    G = grid_from_dims(4, 4)
    fleet = plan_fleet(G, [Vehicle((0, 0), 6), Vehicle((3, 3), 6)], method="lookahead")
    assert fleet.info["team_search"] == "grid"  # grids: the candidates' search (_fleet_grid)
    H, _ = complete(14, 3)
    one = plan_fleet(H, [Vehicle(0, 20)], method="lookahead")
    assert "team_search" not in one.info  # one vehicle: plan_coverage's plan
    D = H.to_directed()
    assert "team_search" not in plan_fleet(D, [Vehicle(0, 9)] * 2, method="lookahead").info


def _valid(team: _Team, routes, bases, ends) -> None:
    targets = [int(v) for t in routes for v in t[1:-1]]
    assert len(targets) == len(set(targets))
    assert set(targets) <= set(int(c) for c in team.cands)
    for k, t in enumerate(routes):
        assert t[0] == bases[k] and t[-1] == ends[k]
        assert team.cost(t) <= team.lims[k] + TOL


@pytest.mark.parametrize("seed", range(6))
def test_each_move_keeps_routes_valid_and_the_key_never_drops(seed):
    rng = np.random.default_rng(seed)
    n = 16
    pts = rng.uniform(0, 10, size=(n, 2))
    D = np.sqrt(((pts[:, None, :] - pts[None, :, :]) ** 2).sum(-1))
    P = rng.integers(1, 10, size=n).astype(float)
    bases, ends = [0, 1, 0], [0, 2, 2]
    P[[0, 1, 2]] = 0.0
    lims = np.array([D[0, 0] + 12, D[1, 2] + 8, D[0, 2] + 10])
    team = _Team(D, P, lims, np.arange(3, n))
    routes = [np.array([b, e]) for b, e in zip(bases, ends, strict=True)]
    team.insert(routes, 1.0)
    _valid(team, routes, bases, ends)
    for move in (team.relocate, team.exchange, team.cross):
        before = team.key(routes)
        moved = move(routes)
        _valid(team, routes, bases, ends)
        after = team.key(routes)
        assert after[0] == pytest.approx(before[0])  # the same targets
        assert after[1] >= before[1] - 1e-9 if moved else after == before  # shorter
    before = team.key(routes)
    if team.swap(routes):
        assert team.key(routes)[0] > before[0]
    _valid(team, routes, bases, ends)
    out = solve_team(D, P, lims, [list(t) for t in routes], list(range(3, n)), iterations=30)
    _valid(team, [np.array(t) for t in out], bases, ends)
    got, start = team.key([np.array(t) for t in out]), team.key(routes)
    assert got[0] > start[0] or (got[0] == pytest.approx(start[0]) and got[1] >= start[1] - 1e-9)


def test_cross_exchanges_tails():
    # two routes from 0 to 0 on a line of points: a = 0 1 4 0, b = 0 3 2 0 (crossed);
    # exchanging the tails after 1 and after 3 gives 0 1 2 0 and 0 3 4 0, shorter
    xs = np.array([0.0, 1.0, 2.0, -1.0, -2.0])
    D = np.abs(xs[:, None] - xs[None, :])
    team = _Team(D, np.ones(5), np.array([10.0, 10.0]), np.arange(1, 5))
    routes = [np.array([0, 1, 4, 0]), np.array([0, 3, 2, 0])]
    before = -team.key(routes)[1]
    assert team.cross(routes)
    assert sorted(map(tuple, (r.tolist() for r in routes))) == [(0, 1, 2, 0), (0, 3, 4, 0)]
    assert -team.key(routes)[1] < before


def test_large_graphs_plan_one_lookahead_start(monkeypatch):
    import covplan.fleet as fleet_mod
    from covplan import grid_from_dims, set_importance

    rng = np.random.default_rng(5)
    G = set_importance(grid_from_dims(5, 6), rng.choice([0.0, 1.0, 10.0], size=(5, 6)))
    vehicles = [Vehicle((0, 0), 8, name="a"), Vehicle((4, 5), 8, name="b")]
    fast = {"iterations": 50, "beam_width": 30}
    monkeypatch.setattr(fleet_mod, "LARGE_NODES", 20)  # 30 nodes: "large"
    look = plan_fleet(G, vehicles, method="lookahead", **fast)
    assert look.info["large"] is True and look.info["planning_calls"] == 2
    seq = plan_fleet(G, vehicles, method="sequential", planner="lookahead", **fast)
    assert [p.walk for p in look.plans] == [p.walk for p in seq.plans]
    check_team(G, look, vehicles)
    monkeypatch.setattr(fleet_mod, "LARGE_NODES", 100_000)
    assert "large" not in plan_fleet(G, vehicles, method="lookahead", **fast).info
