"""The exact label search of short flights (covplan.planners._labels) against brute force."""

from __future__ import annotations

import networkx as nx
import numpy as np
import pytest

from covplan import grid_from_dims, importance_from_random, plan_coverage, set_importance
from covplan.planners._labels import best_walk, improve_walk, short_flight
from covplan.planners._reach import reachable_nodes
from covplan.planners._tour import node_rank
from tests._walks import check_walk, reward_of


def brute_force(G: nx.Graph, base, budget: float) -> float:
    """The best reward of any closed walk within budget (every walk enumerated)."""
    best = 0.0

    def walk(u, used, path):
        nonlocal best
        if u == base:
            best = max(best, reward_of(G, path))
        for w in G.adj[u]:
            e = float(G.edges[u, w]["energy"])
            if used + e <= budget + 1e-9:
                path.append(w)
                walk(w, used + e, path)
                path.pop()

    walk(base, 0.0, [base])
    return best


def tiny_graph(seed: int, directed: bool) -> nx.Graph:
    rng = np.random.default_rng(seed)
    G = set_importance(grid_from_dims(2, 3), rng.choice([0, 1, 10, 100], size=(2, 3)))
    if not directed:
        return G
    D = nx.DiGraph(G)
    for u, v in list(D.edges):
        D.edges[u, v]["energy"] = float(rng.choice([1.0, 1.5, 2.0]))
    for u, v in list(G.edges):  # a few one-way arcs, keeping every node on a cycle
        if rng.random() < 0.25 and nx.is_strongly_connected(nx.restricted_view(D, [], [(u, v)])):
            D.remove_edge(u, v)
    return D


def search(G, base, budget):
    d_to = reachable_nodes(G, base, budget)[1]
    imp = {v: float(i) for v, i in G.nodes(data="importance")}
    return best_walk(G, base, budget, d_to, imp, node_rank(G), [base])


@pytest.mark.parametrize("directed", [False, True])
@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("budget", [4, 6, 7])
def test_equals_brute_force(directed: bool, seed: int, budget: float) -> None:
    G = tiny_graph(seed, directed)
    base = (0, 0)
    walk, proven = search(G, base, budget)
    assert proven
    check_walk(G, walk, base, budget)
    assert reward_of(G, walk) == brute_force(G, base, budget)


def test_deterministic_and_keeps_an_equal_incumbent() -> None:
    G = nx.DiGraph(set_importance(grid_from_dims(2, 3), [[0, 5, 1], [1, 0, 9]]))
    G.edges[(0, 1), (0, 2)]["energy"] = 3.0  # one direction dearer than the other
    a, b = search(G, (0, 0), 7), search(G, (0, 0), 7)
    assert a == b
    assert reward_of(G, a[0]) == 16.0 and a[1]
    d_to = reachable_nodes(G, (0, 0), 7)[1]
    imp = {v: float(i) for v, i in G.nodes(data="importance")}
    same, tour = improve_walk(G, (0, 0), 7, d_to, imp, node_rank(G), a[0], ["t"])
    assert same == a[0]
    assert tour == ["t"]  # nothing better: the given tour comes back
    walk, tour = improve_walk(G, (0, 0), 7, d_to, imp, node_rank(G), [(0, 0)], ["t"])
    assert walk == a[0]
    assert tour == [(0, 0), *[v for v in dict.fromkeys(walk) if v != (0, 0) and imp[v] > 0], (0, 0)]


def test_short_flight_rule() -> None:
    G = grid_from_dims(15, 15)
    assert short_flight(G, (7, 7), 40, reachable_nodes(G, (7, 7), 40)[1])
    assert not short_flight(G, (7, 7), 41, reachable_nodes(G, (7, 7), 41)[1])


def test_lookahead_on_a_one_way_ring_uses_arcs() -> None:
    G = nx.DiGraph()
    ring = [(0, i) for i in range(6)]
    for u, v in zip(ring, ring[1:] + ring[:1], strict=True):
        G.add_edge(u, v, energy=1.0)
    nx.set_node_attributes(G, {v: float(i) for i, v in enumerate(ring)}, "importance")
    plan = plan_coverage(G, (0, 0), 6, method="lookahead")
    check_walk(G, list(plan.walk), (0, 0), 6)
    assert plan.metrics.reward == 15.0


def test_a_small_flight_where_lookahead_was_stuck():
    """benchmarks/small_flights.csv: 'mid' seed 3, battery 20 (optimum 351, proven by SCIP).

    Without the label search lookahead returned 340 (96.9 %); with it, the optimum.
    """
    G = importance_from_random(grid_from_dims(15, 15), p=(0.7, 0.15, 0.1, 0.05), seed=3)
    plan = plan_coverage(G, (7, 6), 20, method="lookahead")
    check_walk(G, list(plan.walk), (7, 6), 20)
    assert reward_of(G, plan.walk) == plan.metrics.reward == 351.0
