"""Every planner on DiGraphs: one-way rings, grids with one-way arcs, asymmetric energies.

Invariants checked for each method on every drawn graph: the walk is a
closed walk from the base along existing arcs (by :func:`_walks.check_walk`,
which follows arcs on a DiGraph), its directed energy fits
``battery - reserve``, and ``plan.metrics`` equals :func:`covplan.evaluate`
of the walk (with the reward recomputed independently).
"""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest
from _walks import check_walk, reward_of
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from covplan import evaluate, grid_from_dims, plan_coverage

METHODS = ("paper", "lookahead", "optimal", "auto")
PARAMS = {"optimal": {"time_limit": 5.0}, "auto": {"time_limit": 5.0}}


def _check(G: nx.DiGraph, base, battery: float, reserve: float, method: str) -> None:
    plan = plan_coverage(G, base, battery, method=method, reserve=reserve, **PARAMS.get(method, {}))
    energy = check_walk(G, plan.walk, base, battery - reserve)
    assert plan.metrics == evaluate(G, plan.walk, battery)
    assert plan.metrics.energy == pytest.approx(energy)
    assert plan.metrics.reward == pytest.approx(reward_of(G, plan.walk))


def one_way_ring(n: int, seed: int) -> nx.DiGraph:
    rng = np.random.default_rng(seed)
    G = nx.DiGraph()
    for i in range(n):
        G.add_node(i, importance=float(rng.integers(0, 10)))
    for i in range(n):
        G.add_edge(i, (i + 1) % n, energy=float(rng.uniform(0.5, 2.0)), length=1.0)
    return G


def one_way_grid(rows: int, cols: int, seed: int, drop: float, asymmetric: bool) -> nx.DiGraph:
    """A grid's two arcs per move, a share ``drop`` of them removed, energies maybe asymmetric."""
    rng = np.random.default_rng(seed)
    G = grid_from_dims(rows, cols).to_directed()
    for v in sorted(G):
        G.nodes[v]["importance"] = float(rng.choice([0.0, 1.0, 10.0, 100.0]))
    arcs = sorted(G.edges)
    for a in arcs:
        if rng.random() < drop:
            G.remove_edge(*a)
        elif asymmetric:
            G.edges[a]["energy"] = float(rng.uniform(0.5, 2.0))
    return G


@pytest.mark.parametrize("method", METHODS)
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(n=st.integers(2, 12), seed=st.integers(0, 10_000), battery=st.floats(0, 30))
def test_one_way_ring(method, n, seed, battery):
    G = one_way_ring(n, seed)
    _check(G, 0, battery, 0.0, method)


def test_one_way_ring_flown_once_round():
    G = one_way_ring(8, 1)
    for e in G.edges.values():
        e["energy"] = 1.0
    for method in METHODS:
        plan = plan_coverage(G, 0, 8, method=method)
        assert plan.walk == (0, 1, 2, 3, 4, 5, 6, 7, 0), method
        plan = plan_coverage(G, 0, 7.5, method=method)
        assert plan.walk == (0,), method  # the ring does not fit: stay home


@pytest.mark.parametrize("method", METHODS)
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    rows=st.integers(1, 4),
    cols=st.integers(2, 5),
    seed=st.integers(0, 10_000),
    drop=st.sampled_from([0.0, 0.15, 0.3]),
    asymmetric=st.booleans(),
    battery=st.floats(0, 16),
    reserve=st.floats(0, 2),
    data=st.data(),
)
def test_grid_with_one_way_arcs(method, rows, cols, seed, drop, asymmetric, battery, reserve, data):
    G = one_way_grid(rows, cols, seed, drop, asymmetric)
    base = data.draw(st.sampled_from(sorted(G)))
    _check(G, base, battery + reserve, reserve, method)


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), battery=st.floats(8, 20))
def test_lookahead_large_mode_on_digraphs(seed, battery):
    """The array/batch path of very large graphs, forced on a small one-way grid."""
    from covplan import _paths
    from covplan.planners import lookahead

    G = one_way_grid(5, 6, seed, 0.15, True)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(lookahead, "_LARGE", 10)
        for mode in ("networkx", "csgraph"):
            with _paths.backend(mode):
                plan = plan_coverage(G, (2, 2), battery, method="lookahead")
            assert plan.info["large"] or len(set(plan.walk)) <= 10  # (a reach of <= 10)
            check_walk(G, plan.walk, (2, 2), battery)
            assert plan.metrics == evaluate(G, plan.walk, battery)


def test_legs_search_distances_to_a_candidate_only_when_asked():
    # lookahead's leg closure on a DiGraph: the maps from every candidate, and the maps
    # to one only on first use (no move of the search needs them)
    from covplan._paths import distances_to
    from covplan.planners._legs import Tours

    G = nx.DiGraph(grid_from_dims(4, 5))
    for u, v, d in G.edges(data=True):
        d["energy"] = 1.0 + 0.5 * (v > u)
        G.nodes[u]["importance"] = float(u[0] + u[1])
    base, cands = (0, 0), [(3, 4), (2, 1), (1, 3)]
    rank = {v: i for i, v in enumerate(sorted(G))}
    imp = dict(G.nodes(data="importance"))
    for large in (False, True):
        t = Tours(G, base, 12.0, cands, rank, imp, large)
        assert set(t.dist) == {base, *cands} and len(t.dist_to) == 0
        want = distances_to(G, (3, 4), cutoff=12.0)
        got = t.dist_to[(3, 4)]
        assert {v: got.get(v) for v in G if got.get(v) is not None} == want
        assert list(t.dist_to) == [(3, 4)]  # kept once searched
