"""The paper planner (``method="paper"``): invariants, known answers, bad input."""

from __future__ import annotations

import copy
import itertools
import math

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import covplan
from covplan import (
    CovplanInputError,
    GraphSchemaError,
    NodeNotInGraphError,
    grid_from_dims,
    plan_coverage,
    set_importance,
)
from covplan.planners.paper import PAPER_DEFAULTS, best_return, plan_paper

TOL = 1e-9


# --------------------------------------------------------------------------- helpers
def snapshot(G: nx.Graph):
    """Everything G holds, deep-copied, in a comparable form."""
    return (
        type(G),
        copy.deepcopy(G.graph),
        [(n, copy.deepcopy(d)) for n, d in G.nodes(data=True)],
        [(u, v, copy.deepcopy(d)) for u, v, d in G.edges(data=True)],
    )


def home_energy(G: nx.Graph, base) -> dict:
    H = G.reverse(copy=True) if G.is_directed() else G
    return nx.single_source_dijkstra_path_length(H, base, weight="energy")


def walk_energies(G: nx.Graph, walk) -> list[float]:
    return [float(G.edges[u, v]["energy"]) for u, v in itertools.pairwise(walk)]


def recompute(G: nx.Graph, walk, battery, *, alpha=(1.0, 1.0, 1.0), rp=100.0, up=1.0) -> dict:
    """An independent scorer (does not call covplan.evaluate)."""
    energy = sum(walk_energies(G, walk))
    cells = set(walk)
    revisits = 0
    seen = set()
    for i, n in enumerate(walk):
        if i < len(walk) - 1 and n in seen:
            revisits += 1
        seen.add(n)
    reward = sum(G.nodes[n]["importance"] for n in cells)
    area = G.graph.get("cell_size", 1.0) ** 2
    unspent = battery - energy
    return {
        "moves": len(walk) - 1,
        "energy": energy,
        "unspent": unspent,
        "distinct_cells": len(cells),
        "coverage_area": area * len(cells),
        "reward": reward,
        "importance_gain": area * reward,
        "J_total": -alpha[0] * area * len(cells) + alpha[1] * unspent - alpha[2] * area * reward,
        "revisits": revisits,
        "paper_score": reward - rp * revisits - up * unspent,
    }


def check_plan(G: nx.Graph, plan, base, battery, reserve, *, k: int = 5) -> None:
    """Every invariant of a paper plan, checked step by step."""
    walk = plan.walk
    # a closed walk along edges of G from the base
    assert walk[0] == base and walk[-1] == base
    for u, v in itertools.pairwise(walk):
        assert G.has_edge(u, v), (u, v)
    energies = walk_energies(G, walk)
    assert sum(energies) <= battery - reserve + TOL * max(1.0, battery)
    # at every prefix the battery left covers the energy home (+ reserve)
    home = home_energy(G, base)
    left = battery
    for i, n in enumerate(walk):
        assert left + TOL * max(1.0, battery) >= home[n] + reserve, (i, n, left, home[n])
        if i < len(energies):
            left -= energies[i]
    # the legs
    assert plan.outbound + plan.return_leg[1:] == walk
    assert plan.outbound[-1] == plan.return_leg[0]
    assert plan.battery == battery and plan.reserve == reserve and plan.method == "paper"
    assert plan.targets == tuple(s.target for s in plan.steps)
    # the steps: each leg starts where the UAV stands, passes the strict move rule
    pos, left, rebuilt = base, battery, [base]
    imp = nx.get_node_attributes(G, "importance")
    visited = {base}
    # lambda per unit of energy: on covplan's grids distance_weight per cheapest move (the
    # smallest positive edge energy; 1 when there is none), on other graphs as given
    e0 = min((float(e) for *_, e in G.edges(data="energy") if float(e) > 0), default=1.0)
    dw, unit = plan.params["distance_weight"], (e0 if "cell_size" in G.graph else 1.0)
    for s in plan.steps:
        assert s.position == pos
        assert math.isclose(s.battery_left, left, rel_tol=1e-9, abs_tol=1e-9)
        assert s.outbound[0] == pos and s.outbound[-1] == s.target
        assert s.target not in visited
        e = sum(walk_energies(G, s.outbound))
        assert left > e + home[s.target] + reserve - TOL  # the paper's strict inequality
        assert s.return_path[0] == s.target and s.return_path[-1] == base
        assert 1 <= len(s.candidates) <= k
        c0 = s.candidates[0]
        assert c0.target == s.target and c0.outbound == s.outbound and c0.feasible
        d = nx.single_source_dijkstra_path_length(G, pos, weight="energy")
        for c in s.candidates:
            assert c.target not in visited
            assert c.outbound[0] == pos and c.outbound[-1] == c.target
            for a, b in itertools.pairwise(c.outbound):
                assert G.has_edge(a, b)
            assert math.isclose(c.value, imp[c.target] - dw * (d[c.target] / unit), abs_tol=1e-9)
        # the ranking recomputed over every cell within reach: the chosen target is
        # the first of larger W (ties: smaller node) that fits by its least energy
        ranked = sorted(
            (-(imp[n] - dw * (dn / unit)), n)
            for n, dn in d.items()
            if n not in visited and dn <= left - reserve
        )
        fit = [n for _, n in ranked if left > d[n] + home.get(n, math.inf) + reserve]
        assert fit and fit[0] == s.target
        rest = [n for _, n in ranked if n != s.target][: k - 1]
        assert [c.target for c in s.candidates] == [s.target, *rest]
        others = s.candidates[1:]
        assert [c.value for c in others] == sorted((c.value for c in others), reverse=True)
        for c in others:  # anything ranked above the chosen target did not fit
            if c.value > c0.value + 1e-12:
                assert not c.feasible
            if c.feasible:
                assert c.value <= c0.value + 1e-12
        rebuilt.extend(s.outbound[1:])
        visited.update(s.outbound)
        left -= e
        pos = s.target
    assert tuple(rebuilt) == plan.outbound
    # no unvisited cell fits any more when the UAV turns home
    d = nx.single_source_dijkstra_path_length(G, pos, weight="energy")
    for n, dn in d.items():
        if n not in visited and n in home:
            assert not left > dn + home[n] + reserve + 1e-9, n
    # metrics recomputed independently
    got = plan.metrics.as_dict()
    want = recompute(G, walk, battery)
    for key, val in want.items():
        assert math.isclose(got[key], val, rel_tol=1e-9, abs_tol=1e-9), key
    assert got["battery"] == battery


# --------------------------------------------------------------------------- strategies
@st.composite
def scenarios(draw, *, holes: bool = True, directed: bool = False):
    rows = draw(st.integers(1, 5))
    cols = draw(st.integers(1, 5))
    conn = draw(st.sampled_from([4, 8]))
    G = grid_from_dims(rows, cols, connectivity=conn)
    nodes = sorted(G)
    if holes and len(nodes) > 1:
        gone = draw(st.sets(st.sampled_from(nodes), max_size=len(nodes) - 1))
        G.remove_nodes_from(gone)
        nodes = sorted(G)
    levels = draw(st.sampled_from([(0, 1, 10, 100), (0.0, 0.5, 2.5), (3.0,)]))
    vals = draw(st.lists(st.sampled_from(levels), min_size=len(nodes), max_size=len(nodes)))
    set_importance(G, dict(zip(nodes, vals, strict=True)))
    if draw(st.booleans()):  # non-uniform energies
        for u, v in sorted(G.edges):
            G.edges[u, v]["energy"] *= draw(st.sampled_from([0.5, 1.0, 2.0]))
    if directed:
        D = nx.DiGraph(G)
        for u, v in sorted(D.edges):
            D.edges[u, v]["energy"] *= draw(st.sampled_from([1.0, 1.5]))
        G = D
    base = draw(st.sampled_from(nodes))
    battery = draw(st.floats(0, 30, allow_nan=False))
    reserve = draw(st.floats(0, 1)) * battery * draw(st.sampled_from([0.0, 0.2, 1.0]))
    params = draw(
        st.fixed_dictionaries(
            {},
            optional={
                "n_candidates": st.integers(1, 6),
                "distance_weight": st.sampled_from([0.0, 0.5, 1.0, 3.0]),
                "visited_penalty": st.sampled_from([0.0, 10.0, 100.0]),
                "leg_weight": st.sampled_from([0.0, 1.0, 4.0]),
            },
        )
    )
    return G, base, battery, reserve, params


def paper(G, base, battery, **kw):
    """``plan_coverage`` with ``method="paper"`` (the default method is ``auto``)."""
    return plan_coverage(G, base, battery, method="paper", **kw)


FAST = settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# --------------------------------------------------------------------------- properties
@FAST
@given(scenarios())
def test_plan_invariants_on_random_grids(case):
    G, base, battery, reserve, params = case
    before = snapshot(G)
    plan = paper(G, base, battery, reserve=reserve, **params)
    assert snapshot(G) == before  # G unchanged
    check_plan(G, plan, base, battery, reserve, k=params.get("n_candidates", 5))
    again = paper(G, base, battery, reserve=reserve, **params)
    assert again == plan  # determinism (dataclass equality: walk, steps, metrics...)


@settings(max_examples=25, deadline=None)
@given(scenarios(holes=False, directed=True))
def test_plan_invariants_on_directed_grids(case):
    G, base, battery, reserve, params = case
    before = snapshot(G)
    plan = paper(G, base, battery, reserve=reserve, **params)
    assert snapshot(G) == before
    check_plan(G, plan, base, battery, reserve, k=params.get("n_candidates", 5))


@settings(max_examples=25, deadline=None)
@given(
    st.integers(2, 7),
    st.integers(0, 2**16),
    st.floats(0, 40, allow_nan=False),
)
def test_plan_invariants_on_complete_euclidean_graphs(n, seed, battery):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 10, size=(n, 2))
    G = nx.complete_graph(n)
    for u, v in G.edges:
        G.edges[u, v]["energy"] = float(np.hypot(*(pts[u] - pts[v])))
    for i in G:
        G.nodes[i]["importance"] = float(rng.choice([0, 1, 10, 100]))
    before = snapshot(G)
    plan = paper(G, 0, battery)
    assert snapshot(G) == before
    check_plan(G, plan, 0, battery, 0.0)


# --------------------------------------------------------------------------- known answers
def corridor(values):
    return set_importance(grid_from_dims(1, len(values)), [list(values)])


def test_corridor_valuable_cell_just_within_reach():
    G = corridor([0, 1, 1, 100])
    plan = paper(G, (0, 0), 7)  # 3 out + 3 back = 6 < 7
    assert plan.walk == ((0, 0), (0, 1), (0, 2), (0, 3), (0, 2), (0, 1), (0, 0))
    assert plan.targets == ((0, 3),)
    assert plan.metrics.reward == 102 and plan.metrics.unspent == 1
    assert plan.metrics.revisits == 2
    check_plan(G, plan, (0, 0), 7.0, 0.0)


def test_corridor_valuable_cell_just_beyond_reach():
    G = corridor([0, 1, 1, 100])
    plan = paper(G, (0, 0), 5)  # the 100-cell needs 6
    assert (0, 3) not in plan.walk
    assert plan.walk == ((0, 0), (0, 1), (0, 2), (0, 1), (0, 0))
    assert plan.metrics.reward == 2
    check_plan(G, plan, (0, 0), 5.0, 0.0)


def test_corridor_exactly_half_battery_is_not_a_target():
    # the paper's strict inequality: 3 + 3 = 6 is not < 6, so (0, 3) is no
    # target; the best return from (0, 2) with 4 left then picks it up (same
    # objective 100 - 2·100 as going straight home, one more new cell)
    plan = paper(corridor([0, 1, 1, 100]), (0, 0), 6)
    assert plan.targets == ((0, 1), (0, 2))
    assert plan.return_leg == ((0, 2), (0, 3), (0, 2), (0, 1), (0, 0))
    assert plan.info["return_value"] == -100.0


def test_reserve_shrinks_the_reach():
    G = corridor([0, 1, 1, 100])
    assert (0, 3) in paper(G, (0, 0), 8).walk
    plan = paper(G, (0, 0), 8, reserve=3)  # like battery 5
    assert (0, 3) not in plan.walk
    assert plan.metrics.unspent == 4  # 1 left over + the reserve
    check_plan(G, plan, (0, 0), 8.0, 3.0)
    assert paper(G, (0, 0), 8, reserve=2).targets == ((0, 1), (0, 2))  # like 6


def test_corridor_takes_the_richer_side():
    G = corridor([10, 1, 0, 1, 10])
    plan = paper(G, (0, 2), 5)
    # W = 10 - 2 on both ends: tie -> the smaller node (0, 0)
    assert plan.targets[0] == (0, 0)
    assert plan.walk[:4] == ((0, 2), (0, 1), (0, 0), (0, 1))


def test_distance_weight_is_per_cheapest_move_on_grids():
    # moves of 0.5 energy: W = r - distance_weight * d / 0.5, one point of importance per
    # move. From (0, 0): (0, 1) is 1 move away (W = 5 - 1), (0, 3) 3 moves (W = 6.5 - 3),
    # (0, 2) 2 moves (W = 0 - 2); per unit of energy (W = r - d) (0, 3) would come first
    # (6.5 - 1.5 > 5 - 0.5)
    G = corridor([0, 5, 0, 6.5])
    for _, _, d in G.edges(data=True):
        d["energy"] = 0.5
    plan = paper(G, (0, 0), 4.0)
    first = [(c.target, c.value) for c in plan.steps[0].candidates]
    assert first == [((0, 1), 4.0), ((0, 3), 3.5), ((0, 2), -2.0)]
    assert plan.targets == ((0, 1), (0, 3))
    assert plan.walk == ((0, 0), (0, 1), (0, 2), (0, 3), (0, 2), (0, 1), (0, 0))
    check_plan(G, plan, (0, 0), 4.0, 0.0)
    # half a point per move is one point per unit of energy here: the far cell first
    half = paper(G, (0, 0), 4.0, distance_weight=0.5)
    assert [(c.target, c.value) for c in half.steps[0].candidates][:2] == [
        ((0, 3), 5.0),
        ((0, 1), 4.5),
    ]
    assert half.targets == ((0, 3),)
    # a graph that is not a covplan grid (no cell_size): per unit of energy, as given
    H = G.copy()
    del H.graph["cell_size"]
    assert paper(H, (0, 0), 4.0).targets == ((0, 3),)


def _scaled(G, k):
    """G with every energy times ``k`` (a change of unit: Wh to J is 3600)."""
    H = G.copy()
    for _, _, d in H.edges(data=True):
        d["energy"] *= k
    return H


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    case=st.one_of(scenarios(), scenarios(directed=True)),
    k=st.sampled_from([0.25, 8.0, 3600.0]),
)
def test_scaled_energies_give_the_same_paper_walk_on_grids(case, k):
    # the same flight in another energy unit: every energy, the battery and the reserve
    # times k; W counts moves, so every step, candidate and value is the same (the values
    # to rounding: an 8-connected grid's diagonal moves of sqrt(2) are not exact times k)
    G, base, battery, reserve, params = case
    want = paper(G, base, battery, reserve=reserve, **params)
    got = paper(_scaled(G, k), base, battery * k, reserve=reserve * k, **params)
    assert got.walk == want.walk and got.targets == want.targets
    for a, b in zip(got.steps, want.steps, strict=True):
        assert a.outbound == b.outbound and a.return_path == b.return_path
        assert [(c.target, c.outbound, c.feasible) for c in a.candidates] == [
            (c.target, c.outbound, c.feasible) for c in b.candidates
        ]
        for ca, cb in zip(a.candidates, b.candidates, strict=True):  # (diagonals: rounding)
            assert math.isclose(ca.value, cb.value, rel_tol=1e-12, abs_tol=1e-12)


def ring(n, importance=1.0):
    G = nx.cycle_graph(n)
    nx.set_edge_attributes(G, 1.0, "energy")
    nx.set_node_attributes(G, importance, "importance")
    return G


def test_ring_full_battery_flies_the_whole_ring():
    G = ring(8)
    plan = paper(G, 0, 8)
    assert plan.walk == (0, 1, 2, 3, 4, 5, 6, 7, 0)
    assert plan.targets == (1, 2, 3)  # then the best return goes on round the ring
    assert plan.metrics.revisits == 0 and plan.metrics.unspent == 0
    assert plan.metrics.reward == 8
    check_plan(G, plan, 0, 8.0, 0.0)


def test_ring_one_short_turns_back():
    G = ring(8)
    plan = paper(G, 0, 7)
    assert plan.walk == (0, 1, 2, 3, 2, 1, 0)
    check_plan(G, plan, 0, 7.0, 0.0)


def test_candidates_recorded_with_paths():
    G = set_importance(grid_from_dims(3, 3), [[0, 0, 100], [0, 0, 0], [10, 0, 0]])
    plan = paper(G, (1, 1), 10, n_candidates=3)
    s = plan.steps[0]
    assert s.target == (0, 2)  # W = 100 - 2
    assert [c.target for c in s.candidates] == [(0, 2), (2, 0), (0, 1)]
    assert [c.value for c in s.candidates] == [98.0, 8.0, -1.0]
    # the rewarded leg and its return: (0, 1) before (1, 2) by the tie rule
    assert s.outbound == ((1, 1), (0, 1), (0, 2))
    assert s.return_path[0] == (0, 2) and s.return_path[-1] == (1, 1)
    check_plan(G, plan, (1, 1), 10.0, 0.0, k=3)


def test_leg_collects_reward_on_the_way():
    # two equally short ways to the 100-cell; the rewarded leg takes the 10-cell
    G = set_importance(grid_from_dims(2, 3), [[0, 0, 0], [0, 10, 100]])
    plan = paper(G, (0, 0), 20)
    s = plan.steps[0]
    assert s.target == (1, 2)
    assert (1, 1) in s.outbound
    # with leg_weight 0 the leg is the least-energy path by the tie rule (row 0 first)
    s0 = paper(G, (0, 0), 20, leg_weight=0.0).steps[0]
    assert s0.outbound == ((0, 0), (0, 1), (0, 2), (1, 2))


def test_small_battery_stays_home():
    G = grid_from_dims(3, 3)
    for b in (0, 0.5, 1.99):
        plan = paper(G, (1, 1), b)
        assert plan.walk == ((1, 1),) and plan.targets == () and plan.steps == ()
        assert plan.outbound == ((1, 1),) and plan.return_leg == ((1, 1),)
        assert plan.metrics.moves == 0 and plan.metrics.unspent == b
    assert paper(G, (1, 1), 10, reserve=10).walk == ((1, 1),)


def test_base_in_cut_off_component_plans_within_it():
    G = set_importance(grid_from_dims(3, 5), [[100] * 5] * 3)
    G.remove_nodes_from([(0, 2), (1, 2), (2, 2)])  # two components
    plan = paper(G, (1, 0), 40)
    left = nx.node_connected_component(G, (1, 0))
    assert set(plan.walk) == left  # all of its own component, nothing else
    check_plan(G, plan, (1, 0), 40.0, 0.0)


def test_isolated_base():
    G = grid_from_dims(1, 3)
    G.add_node("pad", importance=5.0)
    plan = paper(G, "pad", 10)
    assert plan.walk == ("pad",) and plan.metrics.reward == 5


def test_works_on_paper_maps_and_params_recorded():
    from covplan.datasets import paper_base, paper_gaussian_map

    G = paper_gaussian_map()
    base = paper_base(7, 6)
    plan = paper(G, base, 50)
    check_plan(G, plan, base, 50.0, 0.0)
    assert plan.params["visited_penalty"] == 100.0  # the largest importance
    assert set(plan.params) == set(PAPER_DEFAULTS)
    assert plan.info["steps"] == len(plan.steps)
    assert plan.metrics.reward > 1000


def test_scoring_params_reach_metrics():
    G = corridor([0, 1, 1, 100])
    plan = paper(G, (0, 0), 7, revisit_penalty=1.0, unspent_penalty=0.0)
    assert plan.metrics.paper_score == 102 - 2


def test_plan_paper_direct_call_matches_dispatch():
    G = corridor([0, 1, 1, 100])
    assert plan_paper(G, (0, 0), 7.0, reserve=0.0) == paper(G, (0, 0), 7)


def test_top_level_exports():
    assert covplan.plan_coverage is plan_coverage
    assert covplan.Plan.__name__ == "Plan" and covplan.Metrics.__name__ == "Metrics"
    assert callable(covplan.evaluate)


# --------------------------------------------------------------------------- best_return
def brute_best(G, start, base, budget, visited, P):
    """Best (objective, fresh count) over every walk start -> base within budget."""
    best = None
    stack = [(start, (start,), 0.0)]
    while stack:
        v, path, e = stack.pop()
        if v == base:
            seen, value = set(), 0.0
            for i, n in enumerate(path[1:], start=1):
                if n in visited or n in seen or n == start:
                    if i != len(path) - 1:
                        value -= P
                else:
                    value += G.nodes[n]["importance"]
                    seen.add(n)
            key = (value, len(seen))
            best = key if best is None or key > best else best
        for w in G[v]:
            e2 = e + G.edges[v, w]["energy"]
            if e2 <= budget + 1e-9:
                stack.append((w, (*path, w), e2))
    return best


@settings(max_examples=40, deadline=None)
@given(
    st.integers(1, 3),
    st.integers(2, 3),
    st.lists(st.sampled_from([0, 1, 10, 100]), min_size=9, max_size=9),
    st.integers(0, 6),
    st.data(),
)
def test_best_return_matches_brute_force(rows, cols, vals, budget, data):
    G = grid_from_dims(rows, cols)
    nodes = sorted(G)
    set_importance(G, dict(zip(nodes, vals, strict=False)))
    base = data.draw(st.sampled_from(nodes))
    start = data.draw(st.sampled_from(nodes))
    visited = data.draw(st.sets(st.sampled_from(nodes), max_size=3))
    hops = nx.shortest_path_length(G, start, base)
    if hops > budget:
        with pytest.raises(nx.NetworkXNoPath, match="cannot be reached"):
            best_return(G, start, base, budget)
        return
    path = best_return(
        G, start, base, budget, visited=sorted(visited), visited_penalty=100.0, beam=10_000
    )
    assert path[0] == start and path[-1] == base
    assert sum(walk_energies(G, path)) <= budget
    seen, value = set(), 0.0
    done = visited | {start, base}
    for i, n in enumerate(path[1:], start=1):
        if n in done or n in seen:
            if i != len(path) - 1:
                value -= 100.0
        else:
            value += G.nodes[n]["importance"]
            seen.add(n)
    assert (value, len(seen)) == brute_best(G, start, base, budget, done, 100.0)


def test_best_return_counts_each_cell_once():
    # a 100-cell next to the start: going back and forth must not count it twice
    G = corridor([0, 0, 100])
    path = best_return(G, (0, 1), (0, 0), 5.0, visited_penalty=0.0)
    assert path.count((0, 2)) == 1
    assert path == [(0, 1), (0, 2), (0, 1), (0, 0)]


def test_best_return_label_budget_still_returns_home():
    G = set_importance(grid_from_dims(6, 6), [[1] * 6] * 6)
    path = best_return(G, (5, 5), (0, 0), 30.0, max_labels=5)
    assert path[0] == (5, 5) and path[-1] == (0, 0)
    assert sum(walk_energies(G, path)) <= 30


# --------------------------------------------------------------------------- bad input
def test_base_not_in_graph_has_nearest_hint():
    G = grid_from_dims(3, 3)
    hint = r"base \(7, 1\) is not a node.*nearest node is \(2, 1\)"
    with pytest.raises(NodeNotInGraphError, match=hint):
        paper(G, (7, 1), 10)
    with pytest.raises(nx.NodeNotFound, match="is not a node"):
        paper(G, "hilo", 10)


@pytest.mark.parametrize(
    ("battery", "match"),
    [
        (-1, r"battery=-1 must be a finite number >= 0"),
        (float("nan"), r"battery=nan must be a finite number >= 0"),
        (float("inf"), r"battery=inf must be a finite number >= 0"),
        ("10", r"battery='10' is not a number"),
        (None, r"battery=None is not a number"),
        (True, r"battery=True is not a number"),
    ],
)
def test_bad_battery(battery, match):
    with pytest.raises(CovplanInputError, match=match):
        paper(grid_from_dims(2, 2), (0, 0), battery)


def test_reserve_over_battery_and_negative_reserve():
    G = grid_from_dims(2, 2)
    with pytest.raises(CovplanInputError, match=r"reserve=6 is larger than battery=5"):
        paper(G, (0, 0), 5, reserve=6)
    with pytest.raises(CovplanInputError, match=r"reserve=-1 must be a finite number >= 0"):
        paper(G, (0, 0), 5, reserve=-1)


def test_graph_without_importance_or_energy():
    G = grid_from_dims(2, 2)
    del G.nodes[(0, 1)]["importance"]
    with pytest.raises(GraphSchemaError, match=r"node \(0, 1\) has no 'importance' attribute"):
        paper(G, (0, 0), 5)
    G = grid_from_dims(2, 2)
    del G.edges[(0, 0), (0, 1)]["energy"]
    with pytest.raises(GraphSchemaError, match=r"edge .* has no 'energy' attribute"):
        paper(G, (0, 0), 5)


def test_negative_energy_and_importance():
    G = grid_from_dims(2, 2)
    G.edges[(0, 0), (0, 1)]["energy"] = -1.0
    msg = r"has energy -1.0; energies must be finite numbers >= 0"
    with pytest.raises(GraphSchemaError, match=msg):
        paper(G, (0, 0), 5)
    G = grid_from_dims(2, 2)
    G.nodes[(1, 1)]["importance"] = -3.0
    with pytest.raises(GraphSchemaError, match=r"importance must be a finite number >= 0"):
        paper(G, (0, 0), 5)


@pytest.mark.parametrize(
    ("params", "match"),
    [
        ({"lookahead": 2}, r"unknown parameter\(s\) \['lookahead'\] for method='paper'"),
        ({"n_candidates": 0}, r"n_candidates=0 must be a whole number >= 1"),
        ({"n_candidates": 2.5}, r"n_candidates=2.5 must be a whole number >= 1"),
        ({"distance_weight": -1}, r"distance_weight=-1 must be a finite number >= 0"),
        ({"visited_penalty": float("nan")}, r"visited_penalty=nan must be a finite number"),
        (
            {"leg_weight": "big"},
            r"leg_weight='big' is not a number; it must be a finite number >= 0",
        ),
        ({"beam": 0}, r"beam=0 must be a whole number >= 1"),
    ],
)
def test_bad_params(params, match):
    with pytest.raises(CovplanInputError, match=match):
        paper(grid_from_dims(2, 2), (0, 0), 5, **params)


def test_unknown_method_suggests():
    with pytest.raises(CovplanInputError, match=r"method='papr' is not a planning method.*'paper'"):
        plan_coverage(grid_from_dims(2, 2), (0, 0), 5, method="papr")


@pytest.mark.parametrize(
    ("seed", "params"),
    [
        (0, {}),
        (1, {"n_candidates": 2}),
        (2, {"distance_weight": 3.0, "n_candidates": 1}),
        (3, {"leg_weight": 2.0}),
    ],
)
def test_invariants_on_a_larger_random_map(seed, params):
    # big enough that the reward map is searched in growing balls
    G = covplan.importance_from_random(grid_from_dims(12, 12), seed=seed)
    plan = paper(G, (6, 5), 40, reserve=1.5, **params)
    check_plan(G, plan, (6, 5), 40.0, 1.5, k=params.get("n_candidates", 5))
    assert len(plan.steps) > 5


def test_shortest_instant_returns_change_only_the_records():
    G = covplan.importance_from_random(grid_from_dims(8, 8), seed=4)
    a = paper(G, (0, 0), 30)
    b = paper(G, (0, 0), 30, instant_returns="shortest")
    assert a.walk == b.walk and a.targets == b.targets
    home = home_energy(G, (0, 0))
    for s in b.steps:
        for c in s.candidates:
            assert sum(walk_energies(G, c.return_path)) == home[c.target]
    with pytest.raises(CovplanInputError, match=r"instant_returns='best' must be"):
        paper(G, (0, 0), 30, instant_returns="best")


@pytest.mark.parametrize("seed", [0, 1])
def test_same_plan_on_every_paths_backend(seed):
    from covplan import _paths

    G = covplan.importance_from_random(grid_from_dims(9, 11), seed=seed)
    plans = []
    for name in ("networkx", "csgraph", "auto"):
        with _paths.backend(name):
            plans.append(paper(G, (4, 5), 36, reserve=0.5))
    assert plans[0] == plans[1] == plans[2]
    check_plan(G, plans[1], (4, 5), 36.0, 0.5)


# --------------------------------------------------------------------------- the paper's runs
def test_every_paper_run_is_a_valid_plan():
    from covplan.datasets import paper_gaussian_map, paper_hawaii_map, paper_scenarios

    runs = paper_scenarios()
    assert len(runs) == 28 and len({r["name"] for r in runs}) == 28
    assert {(r["base_xy"], r["base"]) for r in runs} == {((7, 6), (8, 7)), ((13, 8), (6, 13))}
    assert sorted({r["battery"] for r in runs if r["figure"] in (5, 6)}) == [25.0, 50.0]
    maps = {"gaussian": paper_gaussian_map(), "hawaii": paper_hawaii_map()}
    for r in runs:
        G = maps[r["map"]]
        assert {G.nodes[n]["importance"] for n in G} <= set(r["levels"])
        plan = paper(G, r["base"], r["battery"])
        check_plan(G, plan, r["base"], r["battery"], 0.0)
        assert plan.metrics.moves >= r["battery"] - 2  # the battery is (nearly) all used


def test_docs_paper_table_is_up_to_date():
    import importlib.util
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("paper_table", root / "scripts/paper_table.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    page = (root / "docs" / "paper.md").read_text(encoding="utf-8")
    assert page == mod.build(), "docs/paper.md is stale: run python scripts/paper_table.py"


# --------------------------------------------------------------------------- compiled = networkx
# The compiled backend searches windows of the array view (grid boxes or move-bounded
# balls) and memoises the tie-break rebuild; these force the windows on small graphs
# (every window allowed, or only those up to a quarter of the graph) and compare every
# plan, records included, with the networkx backend's.
WINDOWS = [(0, 1), (0, 4)]  # (WINDOW_MIN, WINDOW_FRACTION) of covplan.planners._dijkstra


def plans_by_backend(G, base, battery, windows, **kw):
    from covplan import _paths
    from covplan.planners import _dijkstra

    with _paths.backend("networkx"):
        want = paper(G, base, battery, **kw)
    got = []
    for lo, frac in windows:
        with pytest.MonkeyPatch.context() as mp, _paths.backend("csgraph"):
            mp.setattr(_dijkstra, "WINDOW_MIN", lo)
            mp.setattr(_dijkstra, "WINDOW_FRACTION", frac)
            got.append(paper(G, base, battery, **kw))
    return want, got


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenarios(), st.booleans())
def test_windowed_compiled_plans_equal_networkx_on_random_grids(case, directed):
    G, base, battery, reserve, params = case
    if directed:  # a DiGraph with asymmetric energies
        G = nx.DiGraph(G)
        for i, (u, v) in enumerate(sorted(G.edges)):
            G.edges[u, v]["energy"] *= (1.0, 1.5, 1.25)[i % 3]
    want, got = plans_by_backend(G, base, battery, WINDOWS, reserve=reserve, **params)
    for plan in got:
        assert plan == want  # walk, targets, every step and candidate record


def _island(rows, cols, seed, *, conn=8, directed=False, relabel=False):
    """A random-levels grid with a lake and a separate islet (several components)."""
    G = covplan.importance_from_random(grid_from_dims(rows, cols, connectivity=conn), seed=seed)
    G.remove_nodes_from([(r, c) for r in range(rows) for c in range(cols) if c == cols - 4])
    G.remove_nodes_from([(r, c) for r in range(3, 7) for c in range(4, 9)])  # a hole
    rng = np.random.default_rng(seed)
    for u, v in sorted(G.edges):
        G.edges[u, v]["energy"] *= float(rng.choice([1.0, 1.0, 1.5, 2.0]))
    if directed:
        G = nx.DiGraph(G)
        for u, v in sorted(G.edges):
            if u < v:
                G.edges[u, v]["energy"] *= 1.25
    if relabel:  # integer nodes: no grid box, the move-bounded ball instead
        G = nx.relabel_nodes(G, {n: n[0] * 1000 + n[1] for n in G})
    return G


@pytest.mark.parametrize(
    ("conn", "directed", "relabel", "seed"),
    [
        (8, False, False, 0),
        (4, False, False, 1),
        (8, True, False, 2),
        (8, False, True, 3),
        (4, True, True, 4),
    ],
)
def test_windowed_compiled_plans_equal_networkx_on_larger_grids(conn, directed, relabel, seed):
    G = _island(24, 30, seed, conn=conn, directed=directed, relabel=relabel)
    base = sorted(G)[len(G) // 3]
    for battery, kw in ((70, {}), (45, {"reserve": 2.5, "n_candidates": 3, "leg_weight": 2.0})):
        want, got = plans_by_backend(G, base, battery, WINDOWS, **kw)
        assert len(want.steps) > 5
        for plan in got:
            assert plan == want
        check_plan(
            G, got[0], base, float(battery), kw.get("reserve", 0.0), k=kw.get("n_candidates", 5)
        )


# --------------------------------------------------------------------------- the reward map's ball
def _far_summits(rows, cols, scale, *, conn=4, directed=False):
    """Importance 1 everywhere, 10 on a few cells, 100 on a far corner; energies ``scale``."""
    G = grid_from_dims(rows, cols, connectivity=conn)
    for (r, c), d in G.nodes(data=True):
        d["importance"] = 100.0 if r >= rows - 3 and c >= cols - 3 else 1.0
        if (r * 7 + c * 3) % 29 == 0:
            d["importance"] = 10.0
    for _, _, d in G.edges(data=True):
        d["energy"] *= scale
    if directed:
        G = nx.DiGraph(G)
        for u, v in sorted(G.edges):
            if u < v:
                G.edges[u, v]["energy"] *= 1.25
    return G


@pytest.mark.parametrize(("conn", "directed"), [(4, False), (4, True), (8, False)])
def test_moves_bound_on_the_reward_ball_keeps_the_plan(conn, directed):
    # distance_weight 2.5 per move of 0.25 energy: lambda = 10 per unit of energy. A reward
    # ball of (gamma_max - thr) / lambda = 10 energy (40 moves) would reach the summits; on
    # the 4-connected grid the least moves to them (60 and more) say that none of them can
    # rank
    from covplan import _paths
    from covplan.planners import _dijkstra

    G = _far_summits(30, 40, 0.25, conn=conn, directed=directed)
    base, battery = (2, 2), 25.0
    with _paths.backend("networkx"):
        want = paper(G, base, battery, distance_weight=2.5)
    radii = []
    real = _dijkstra.WindowedSearch.search

    def search(self, s, *, cost, cutoff, reverse):
        if cost is None and not reverse and cutoff is not None:
            radii.append(cutoff)
        return real(self, s, cost=cost, cutoff=cutoff, reverse=reverse)

    with pytest.MonkeyPatch.context() as mp, _paths.backend("csgraph"):
        mp.setattr(_dijkstra.WindowedSearch, "search", search)
        got = paper(G, base, battery, distance_weight=2.5)
    assert got == want  # walk, targets, every step and candidate record
    check_plan(G, got, base, battery, 0.0)
    assert len(want.steps) > 20
    if conn == 4:  # the first ball (4 e0 (k + 1) = 6) is always enough: no wider search
        assert max(radii) <= 6.0
    else:  # 35 diagonal moves reach the summits: they can rank, the ball widens
        assert max(radii) > 10.0


def test_least_energy_bounds_every_path_on_grids():
    from covplan._csgraph import array_view
    from covplan.planners._dijkstra import WindowedSearch

    targets = [(1, 1), (2, 3), (5, 4), (4, 0)]
    for conn, want in ((4, [0, 3, 7, 4]), (8, [0, 2, 4, 3])):
        G = grid_from_dims(6, 6, connectivity=conn)
        view = array_view(G)
        ids = np.array([view.index[n] for n in targets])
        got = WindowedSearch(view, 1.0).least_energy(view.index[(1, 1)], ids)
        assert got.tolist() == want
        d = nx.single_source_shortest_path_length(G, (1, 1))
        assert [d[n] for n in targets] == want  # exact on a full grid of unit moves
    # a DiGraph in wind: moves to the right cost 2, the others 1 (up) to 1.5 (down)
    D = nx.DiGraph(grid_from_dims(6, 6))
    for u, v, d in D.edges(data=True):
        d["energy"] = {(0, 1): 2.0, (0, -1): 1.0, (1, 0): 1.5, (-1, 0): 1.0}[
            (v[0] - u[0], v[1] - u[1])
        ]
    view = array_view(D)
    ids = np.array([view.index[n] for n in targets])
    got = WindowedSearch(view, 1.0).least_energy(view.index[(1, 1)], ids)
    assert got.tolist() == [0.0, 1.5 + 4.0, 6.0 + 6.0, 4.5 + 1.0]
    exact = nx.single_source_dijkstra_path_length(D, (1, 1), weight="energy")
    assert got.tolist() == [exact[n] for n in targets]
    H = nx.relabel_nodes(
        grid_from_dims(3, 3), {(r, c): 3 * r + c for r, c in itertools.product(range(3), range(3))}
    )
    assert WindowedSearch(array_view(H), 1.0).least_energy(0, np.array([4])) is None
