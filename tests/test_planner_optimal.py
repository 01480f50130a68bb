"""The exact planner (``method="optimal"``) and the default ``method="auto"``."""

from __future__ import annotations

import itertools
import math

import networkx as nx
import numpy as np
import pytest
from _walks import TOL, check_walk, reward_of

from covplan import CovplanInputError, evaluate, grid_from_dims, plan_coverage, set_importance
from covplan.importance import importance_from_random
from covplan.planners.auto import (
    AUTO_MAX_MOVES,
    AUTO_TIME_LIMIT,
    auto_choice,
    plan_auto,
)
from covplan.planners.optimal import plan_optimal


# --------------------------------------------------------------------------- helpers
def brute_force(G: nx.Graph, base, budget: float, score=None) -> float:
    """Best score over every closed walk from base within budget (DFS; tiny graphs only)."""
    if score is None:
        score = reward_of
    best = score(G, [base])
    stack = [([base], 0.0)]
    while stack:
        walk, e = stack.pop()
        for v in G.adj[walk[-1]]:
            e2 = e + float(G.edges[walk[-1], v]["energy"])
            if e2 > budget + TOL:
                continue
            w2 = [*walk, v]
            if v == base:
                best = max(best, score(G, w2))
            stack.append((w2, e2))
    return best


def random_grid(rows: int, cols: int, seed: int) -> nx.Graph:
    G = grid_from_dims(rows, cols)
    return importance_from_random(G, seed=seed)


# --------------------------------------------------------------------------- exactness
@pytest.mark.parametrize(
    ("rows", "cols", "seed", "battery", "reserve"),
    [(2, 3, 0, 6, 0.0), (3, 3, 1, 6, 0.0), (3, 3, 2, 8, 1.0), (2, 4, 3, 7, 0.0), (3, 3, 4, 4, 0.0)],
)
def test_optimal_equals_brute_force_on_grids(rows, cols, seed, battery, reserve):
    G = random_grid(rows, cols, seed)
    base = (0, 0)
    plan = plan_optimal(G, base, battery, reserve=reserve)
    best = brute_force(G, base, battery - reserve)
    assert plan.info["status"] == "optimal"
    assert plan.metrics.reward == pytest.approx(best)
    energy = check_walk(G, plan.walk, base, battery - reserve)
    assert plan.metrics == evaluate(G, plan.walk, battery)  # the plan's score is evaluate's
    assert plan.metrics.energy == pytest.approx(energy)
    assert plan.metrics.reward == pytest.approx(reward_of(G, plan.walk))
    assert plan.info["gap"] == pytest.approx(0.0, abs=1e-6)
    assert plan.info["bound"] >= plan.metrics.reward - 1e-6


def weighted_complete_graph() -> nx.Graph:
    """Six random points, every pair joined, energy = Euclidean distance (seeded)."""
    rng = np.random.default_rng(7)
    G = nx.Graph()
    pts = rng.uniform(0, 10, size=(6, 2))
    for i in range(6):
        G.add_node(i, importance=float(rng.integers(0, 10)))
    for i, j in itertools.combinations(range(6), 2):
        G.add_edge(i, j, energy=float(np.hypot(*(pts[i] - pts[j]))))
    return G


def small_digraph() -> nx.DiGraph:
    """Five nodes, one-way arcs of different energies (base 0)."""
    G = nx.DiGraph()
    imp = {0: 0.0, 1: 5.0, 2: 3.0, 3: 9.0, 4: 1.0}
    for n, v in imp.items():
        G.add_node(n, importance=v)
    arcs = [(0, 1, 1), (1, 2, 1), (2, 0, 1), (1, 3, 3), (3, 0, 1), (0, 4, 1), (4, 0, 5), (3, 2, 1)]
    for u, v, e in arcs:
        G.add_edge(u, v, energy=float(e))
    return G


def test_optimal_on_weighted_graph_equals_brute_force():
    G = weighted_complete_graph()
    battery = 18.0
    plan = plan_optimal(G, 0, battery)
    assert plan.info["status"] == "optimal"
    check_walk(G, plan.walk, 0, battery)
    # brute force over subsets: the cheapest closed tour through a subset
    best = G.nodes[0]["importance"]
    others = range(1, 6)
    for k in range(1, 6):
        for sub in itertools.combinations(others, k):
            for perm in itertools.permutations(sub):
                tour = [0, *perm, 0]
                e = sum(G.edges[u, v]["energy"] for u, v in itertools.pairwise(tour))
                if e <= battery + TOL:
                    best = max(best, reward_of(G, tour))
    assert plan.metrics.reward == pytest.approx(best)


def test_optimal_on_digraph_equals_brute_force():
    G = small_digraph()
    for battery in (3, 5, 6, 8):
        plan = plan_optimal(G, 0, battery)
        check_walk(G, plan.walk, 0, battery)
        assert plan.metrics.reward == pytest.approx(brute_force(G, 0, battery)), battery
        assert plan.info["status"] == "optimal"


def visited_sets(G: nx.Graph, base, budget: float) -> set[frozenset]:
    """The node set of every closed walk from base within budget (DFS; tiny graphs only)."""
    out = {frozenset([base])}
    stack = [([base], 0.0)]
    while stack:
        walk, e = stack.pop()
        for v in G.adj[walk[-1]]:
            e2 = e + float(G.edges[walk[-1], v]["energy"])
            if e2 <= budget + TOL:
                if v == base:
                    out.add(frozenset(walk))
                stack.append(([*walk, v], e2))
    return out


def _line(n: int) -> nx.Graph:
    return set_importance(grid_from_dims(1, n), [[1.0] * n])


def _digraph():
    G = nx.DiGraph()
    for n, v in {0: 0.0, 1: 5.0, 2: 3.0, 3: 9.0, 4: 1.0, 5: 2.0}.items():
        G.add_node(n, importance=v)
    arcs = [(0, 1, 1), (1, 2, 1), (2, 0, 1), (1, 3, 3), (3, 0, 1), (0, 4, 1), (4, 0, 5)]
    arcs += [(3, 2, 1), (2, 5, 2), (5, 3, 1), (4, 5, 1)]
    for u, v, e in arcs:
        G.add_edge(u, v, energy=float(e))
    return G


@pytest.mark.parametrize(
    ("graph", "base", "budget"),
    [
        (lambda: random_grid(3, 4, 5), (1, 1), 8),
        (lambda: random_grid(3, 4, 6), (0, 0), 9.5),
        (lambda: _line(7), (0, 3), 6),
        (_digraph, 0, 7),
    ],
)
def test_strengthening_cuts_keep_every_walk(graph, base, budget):
    """The radius and conflict cuts are valid: no closed walk within the budget violates one."""
    from covplan.planners._milp import Model, reduced_edges

    G = graph()
    d_from, d_to, _, nodes, edges, energy = reduced_edges(G, base, budget)
    model = Model(G, base, nodes, edges, energy, budget, budget, "reward", 1.0, 1.0, d_from, d_to)
    walks = visited_sets(G, base, budget)
    assert any(len(w) > 2 for w in walks)
    radius = [c for c in model.cuts if c[0][0] == "r"]
    for _, cols, _vals, lo, hi in radius:
        R = {nodes[c - model.m] for c in cols}
        best = max(len(w & R) for w in walks)  # the most nodes of R one walk visits
        assert lo <= best <= hi, (sorted(R), hi)
    if model.conflict is not None:
        together = {(u, v) for w in walks for u in w for v in w}
        for i, u in enumerate(nodes):
            for j, v in enumerate(nodes):
                # conflict exactly when no fitting walk visits both
                assert bool(model.conflict[i, j]) == (
                    (u, v) not in together and base not in (u, v) and u != v
                ), (u, v)


def test_radius_cuts_known_right_hand_sides():
    # base in the middle of a line of 7 cells, budget 6: the cells at distance >= rho cost
    # 2 rho to reach and get back from, 1 per further cell: at most 1 + (6 - 2 rho) of them
    from covplan.planners._milp import Model, reduced_edges

    G = _line(7)
    d_from, d_to, _, nodes, edges, energy = reduced_edges(G, (0, 3), 6)
    model = Model(G, (0, 3), nodes, edges, energy, 6, 6, "reward", 1.0, 1.0, d_from, d_to)
    rhs = {c[0][1]: c[4] for c in model.cuts if c[0][0] == "r"}
    assert rhs == {1.0: 5.0, 2.0: 3.0, 3.0: 1.0}
    # the farthest one is tight: one walk reaches (0, 0) or (0, 6), none both
    walks = visited_sets(G, (0, 3), 6)
    assert max(len(w & {(0, 0), (0, 6)}) for w in walks) == 1


def paper_score_7(G: nx.Graph, walk) -> float:
    """The paper's score of a walk with battery 7 and penalties 100 / 1, recounted."""
    revisits = sum(1 for i, v in enumerate(walk[:-1]) if v in walk[:i])
    energy = sum(G.edges[u, v]["energy"] for u, v in itertools.pairwise(walk))
    return reward_of(G, walk) - 100.0 * revisits - 1.0 * (7 - energy)


def test_paper_score_objective_equals_brute_force():
    G = set_importance(grid_from_dims(2, 3), [[0, 100, 1], [10, 0, 100]])
    plan = plan_optimal(G, (0, 0), 7, objective="paper_score")
    assert plan.info["status"] == "optimal"
    assert plan.metrics.paper_score == pytest.approx(brute_force(G, (0, 0), 7, paper_score_7))
    assert plan.info["value"] == pytest.approx(plan.metrics.paper_score)


def test_trivial_when_nothing_in_reach():
    G = random_grid(3, 3, 0)
    plan = plan_optimal(G, (1, 1), 1.5)
    assert plan.walk == ((1, 1),)
    assert plan.info["status"] == "trivial"
    assert plan.metrics.reward == G.nodes[(1, 1)]["importance"]


def test_same_inputs_same_plan():
    G = random_grid(3, 4, 5)
    a = plan_optimal(G, (1, 1), 8)
    b = plan_optimal(G, (1, 1), 8)
    assert a.walk == b.walk


def test_time_limit_returns_valid_plan_with_gap():
    G = importance_from_random(grid_from_dims(15, 15), seed=1)
    plan = plan_optimal(G, (7, 7), 40, time_limit=0.2)
    assert plan.info["status"] == "time_limit"
    check_walk(G, plan.walk, (7, 7), 40)
    assert plan.info["bound"] is not None
    assert plan.info["bound"] >= plan.metrics.reward - 1e-6
    assert 0.0 <= plan.info["gap"] < 1.0
    assert plan.info["gap"] == pytest.approx(
        (plan.info["bound"] - plan.metrics.reward) / max(1.0, abs(plan.info["bound"]))
    )
    assert plan.info["source"] in {"milp", "lookahead"}


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"objective": "coverage"}, "objective='coverage' is not known"),
        (
            {"time_limit": 0},
            r"time_limit=0 must be a finite number > 0 \(seconds; None for no limit\)",
        ),
        ({"time_limit": "10"}, "time_limit='10' is not a number; it must be"),
        (
            {"mip_gap": 1.5},
            r"mip_gap=1.5 must be a finite number >= 0 and < 1 \(a relative gap below 1",
        ),
    ],
)
def test_bad_parameters(kwargs, match):
    G = random_grid(2, 2, 0)
    with pytest.raises(CovplanInputError, match=match):
        plan_coverage(G, (0, 0), 4, method="optimal", **kwargs)


def test_plan_coverage_optimal_respects_reserve():
    G = random_grid(3, 3, 3)
    plan = plan_coverage(G, (0, 0), 8, method="optimal", reserve=2)
    assert plan.method == "optimal"
    assert plan.metrics.energy <= 6 + TOL
    assert plan.metrics.reward == pytest.approx(brute_force(G, (0, 0), 6))


# --------------------------------------------------------------------------- auto
def test_auto_rule():
    G = grid_from_dims(15, 15)
    assert auto_choice(G, (7, 7), AUTO_MAX_MOVES) == "optimal"
    assert auto_choice(G, (7, 7), AUTO_MAX_MOVES + 1) == "lookahead"
    big = grid_from_dims(30, 30)  # 900 nodes within reach of a 40-move flight
    assert auto_choice(big, (15, 15), 40) == "lookahead"
    # half-energy moves: 40 battery units are 80 moves
    half = grid_from_dims(5, 5)
    nx.set_edge_attributes(half, 0.5, "energy")
    assert auto_choice(half, (2, 2), 20) == "optimal"
    assert auto_choice(half, (2, 2), 21) == "lookahead"
    assert math.isclose(AUTO_TIME_LIMIT, 10.0)


def test_default_method_is_auto_and_small_instances_are_proved():
    G = random_grid(3, 3, 2)
    plan = plan_coverage(G, (0, 0), 6)
    assert plan.method == "auto"
    assert plan.info["auto"] == "optimal"
    assert plan.info["status"] == "optimal"
    assert plan.metrics.reward == pytest.approx(brute_force(G, (0, 0), 6))


def test_auto_uses_lookahead_on_long_flights():
    G = random_grid(6, 6, 4)
    plan = plan_auto(G, (0, 0), 60)
    assert plan.info["auto"] == "lookahead"
    check_walk(G, plan.walk, (0, 0), 60)
    paper = plan_coverage(G, (0, 0), 60, method="paper")
    assert plan.metrics.reward >= paper.metrics.reward


@pytest.mark.slow
@pytest.mark.parametrize("battery", [20, 40])
def test_paper_hawaii_map_is_proved(battery):
    from covplan.datasets import paper_base, paper_hawaii_map

    G = paper_hawaii_map()
    plan = plan_optimal(G, paper_base(7, 6), battery, time_limit=120)
    assert plan.info["status"] == "optimal"
    check_walk(G, plan.walk, paper_base(7, 6), battery)


def test_targets_are_the_valuable_cells_in_visiting_order():
    G = random_grid(3, 3, 1)
    plan = plan_optimal(G, (0, 0), 8)
    firsts = [v for v in dict.fromkeys(plan.walk) if v != (0, 0) and G.nodes[v]["importance"] > 0]
    if plan.info["source"] == "milp":
        assert list(plan.targets) == firsts
    assert set(plan.targets) <= set(plan.walk)
    assert plan.outbound + plan.return_leg[1:] == plan.walk
    assert len(plan.return_leg) < len(plan.walk)


def test_moves_of_no_energy_end_and_are_optimal():
    # energy 0 is allowed; walks of free moves never run out of battery, so every search
    # must still end (the lookahead beam used to run for ever here)
    G = nx.Graph()
    for n, v in {0: 1.0, 1: 1.0, 2: 5.0, 3: 10.0, 4: 0.0}.items():
        G.add_node(n, importance=v)
    for u, v, e in [(0, 2, 0.0), (0, 3, 1.0), (0, 4, 3.0), (1, 3, 3.0), (2, 3, 2.5), (3, 4, 0.0)]:
        G.add_edge(u, v, energy=e)
    for battery in (0.0, 2.0, 4.0, 6.5):
        # brute force over (node, visited, energy) states: finite although walks are not
        best, seen = reward_of(G, [0]), set()
        stack = [(0, frozenset([0]), 0.0)]
        while stack:
            u, vis, e = stack.pop()
            for v in G.adj[u]:
                e2 = e + G.edges[u, v]["energy"]
                state = (v, vis | {v}, e2)
                if e2 <= battery + TOL and state not in seen:
                    seen.add(state)
                    if v == 0:
                        best = max(best, sum(G.nodes[w]["importance"] for w in state[1]))
                    stack.append(state)
        for method in ("optimal", "lookahead", "auto"):
            plan = plan_coverage(G, 0, battery, method=method)
            check_walk(G, plan.walk, 0, battery)
            if method != "lookahead":
                assert plan.metrics.reward == pytest.approx(best), (method, battery)
        assert best == {0.0: 6.0, 2.0: 16.0, 4.0: 16.0, 6.5: 16.0}[battery]  # (1) costs 8
