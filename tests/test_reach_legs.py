"""A DiGraph's legs from the predecessors of its maps of the reach, and exact value changes.

:class:`covplan.planners._reachlegs.ReachMaps` gives each leg of a DiGraph's
``lookahead`` from one array of tight predecessors per source; it must be
exactly the path :func:`covplan._paths.path_from_distances` rebuilds from the
same distances. :func:`covplan.planners._reachlegs.exact_change` must give
the value change that the walks themselves give. With both switched off
(the rebuild per leg, the Counter sums) the plans must be the same walks.
"""

from __future__ import annotations

import math
from itertools import pairwise

import networkx as nx
import numpy as np
import pytest

from covplan import Battery, FixedWing, apply_energy, grid_from_dims, plan_coverage
from covplan._paths import path_from_distances
from covplan.importance import set_importance
from covplan.planners import _legs
from covplan.planners._legs import ArrayDist, Tours
from covplan.planners._reach import reachable_nodes
from covplan.planners._reachlegs import ReachMaps, exact_change, whole
from covplan.planners._tour import node_rank


def _wind_grid(h, w, seed, whole_imp=True):
    rng = np.random.default_rng(seed)
    imp = rng.integers(0, 6, size=(h, w)).astype(float)
    if not whole_imp:
        imp = imp * 0.37
    G = set_importance(grid_from_dims(h, w, cell_size=100.0), imp)
    u, v = rng.normal(0, 6, size=(h, w)), rng.normal(0, 6, size=(h, w))
    return apply_energy(G, FixedWing(), Battery(300.0), wind=(u, v))


def _tours(H, base, moves, end=None):
    e = min(d for _, _, d in H.edges(data="energy"))
    budget = moves * e
    d_from, d_to = reachable_nodes(H, base, budget, end)
    imp = {v: float(d) for v, d in H.nodes(data="importance")}
    cands = [v for v in sorted(d_from) if imp[v] > 0][::2]
    tours = Tours(H, base, budget, cands, node_rank(H.nodes), imp, end=end, within=(d_from, d_to))
    return tours, cands, imp


def _as_dict(tours, dist):
    if isinstance(dist, ArrayDist):
        nodes = tours._sub.nodes
        at = np.flatnonzero(np.isfinite(dist.arr))
        return dict(zip([nodes[i] for i in at], dist.arr[at].tolist(), strict=True))
    return dist


@pytest.mark.parametrize(("h", "w", "seed", "moves", "end"), [
    (9, 11, 0, 14, None),
    (12, 8, 1, 20, None),
    (10, 10, 2, 16, (9, 9)),
    (14, 13, 3, 24, None),
])  # fmt: skip
def test_reach_legs_equal_the_rebuild_from_distances(h, w, seed, moves, end):
    H = _wind_grid(h, w, seed)
    base = (h // 2, w // 3)
    tours, cands, _ = _tours(H, base, moves, end)
    assert tours._sub is not None and tours._sub.exact
    nodes = [base, *cands] + ([end] if end else [])
    checked = 0
    for a in nodes:
        dist = _as_dict(tours, tours.dist[a])
        for b in nodes:
            if b not in dist:
                continue
            leg = tours.leg(a, b)
            assert leg == tuple(path_from_distances(H, dist, a, b))
            # step by step: arcs of the DiGraph whose energies add up to d(a, b)
            assert leg[0] == a and leg[-1] == b
            energy = 0.0
            for x, y in pairwise(leg):
                assert H.has_edge(x, y)
                energy += H.edges[x, y]["energy"]
            assert energy == pytest.approx(tours.d(a, b), rel=1e-12, abs=1e-12)
            checked += 1
    assert checked > 50


def test_reach_legs_step_back_to_the_smallest_tight_predecessor():
    # a diamond where both ways are equally short: the rebuild takes the smaller node
    D = nx.DiGraph()
    for v in "sabt":
        D.add_node(v, importance=1.0)
    for u, v in [("s", "a"), ("s", "b"), ("a", "t"), ("b", "t"), ("t", "s")]:
        D.add_edge(u, v, energy=1.0)
    d_from, d_to = reachable_nodes(D, "s", 4.0)
    imp = {v: 1.0 for v in D}
    tours = Tours(D, "s", 4.0, ["t"], node_rank(D.nodes), imp, within=(d_from, d_to))
    assert tours.leg("s", "t") == ("s", "a", "t")
    pred = tours._sub.preds(tours.dist["s"].arr)
    nodes = tours._sub.nodes
    assert [nodes[p] if p >= 0 else None for p in pred] == ["s", "s", None, "a"]


def test_reach_legs_fall_back_on_arcs_of_no_energy():
    D = nx.DiGraph()
    for v in range(5):
        D.add_node(v, importance=1.0)
    for u, v, e in [(0, 1, 0.0), (1, 2, 1.0), (2, 3, 0.0), (3, 0, 1.0), (1, 4, 1.0), (4, 0, 1.0)]:
        D.add_edge(u, v, energy=e)
    d_from, d_to = reachable_nodes(D, 0, 6.0)
    imp = {v: 1.0 for v in D}
    tours = Tours(D, 0, 6.0, [2, 4], node_rank(D.nodes), imp, within=(d_from, d_to))
    assert not tours._sub.exact and tours._sub.preds(tours.dist[0].arr) is None
    for a, b in [(0, 2), (0, 4), (2, 0), (4, 2), (2, 4)]:
        dist = _as_dict(tours, tours.dist[a])
        assert tours.leg(a, b) == tuple(path_from_distances(D, dist, a, b))


def test_reach_maps_search_keeps_what_a_tour_that_fits_can_use():
    H = _wind_grid(10, 12, 5)
    base = (5, 5)
    tours, cands, _ = _tours(H, base, 18)
    d_from, d_to = reachable_nodes(H, base, tours.budget)
    sub = tours._sub
    lim = tours.lim + 1e-6 * max(1.0, tours.budget)
    for t in cands[:6]:
        arr = sub.search(sub.index[t])
        full = nx.single_source_dijkstra_path_length(H, t, weight="energy")
        for i, v in enumerate(sub.nodes):
            keep = v in full and d_from[t] + full[v] + d_to[v] <= lim
            if keep:
                assert arr[i] == pytest.approx(full[v], rel=1e-12)
            elif math.isfinite(arr[i]):  # kept only within rounding of the bound
                assert d_from[t] + arr[i] + d_to[v] <= lim * (1 + 1e-9)


def _walk_value(tours, tour, imp):
    return sum(imp[v] for v in set(tours.walk(tour)))


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_exact_change_is_the_change_of_the_walks(seed):
    H = _wind_grid(11, 11, seed)
    tours, cands, imp = _tours(H, (5, 5), 30)
    rng = np.random.default_rng(seed)
    base = tours.base
    tried = 0
    for _ in range(300):
        k = int(rng.integers(1, min(6, len(cands)) + 1))
        picks = [cands[i] for i in rng.choice(len(cands), size=k, replace=False)]
        tour = [base, *picks, base]
        if not all(b in tours.dist[a] for a, b in pairwise(tour)):
            continue
        counts = tours.counts(tour)
        c = cands[int(rng.integers(len(cands)))]
        i = int(rng.integers(len(tour) - 1))
        a, b = tour[i], tour[i + 1]
        if c in tour or c not in tours.dist[a] or b not in tours.dist[c]:
            continue
        new = [*tour[: i + 1], c, *tour[i + 1 :]]
        removed = [tours.leg(a, b)[1:]]
        added = [tours.leg(a, c)[1:], tours.leg(c, b)[1:]]
        got = exact_change(imp, counts, removed, added)
        assert got == _walk_value(tours, new, imp) - _walk_value(tours, tour, imp)
        assert got == tours._changed(counts, removed, added)  # the Counter sums, in order
        if len(tour) > 3:  # drop a target: two legs become one
            j = int(rng.integers(1, len(tour) - 1))
            x, y, z = tour[j - 1], tour[j], tour[j + 1]
            if z in tours.dist[x]:
                less = tour[:j] + tour[j + 1 :]
                removed = [tours.leg(x, y)[1:], tours.leg(y, z)[1:]]
                added = [tours.leg(x, z)[1:]]
                got = exact_change(imp, counts, removed, added)
                assert got == _walk_value(tours, less, imp) - _walk_value(tours, tour, imp)
                assert got == tours._changed(counts, removed, added)
        tried += 1
    assert tried > 20


def test_exact_change_counts_visits_made_more_than_once():
    imp = {"a": 1.0, "b": 2.0, "c": 4.0}
    counts = {"a": 1, "b": 2, "c": 1}
    # one of b's two visits goes: b stays; a's only visit goes: a is lost
    assert exact_change(imp, counts, [("a", "b")], []) == -1.0
    # both of b's visits go
    assert exact_change(imp, counts, [("b",), ("b",)], [("c",)]) == -2.0
    # a visit made again is no loss, a node not visited before is a gain
    assert exact_change(imp, {"a": 1}, [("a",)], [("a", "c")]) == 4.0


def test_whole_importances():
    assert whole({1: 0.0, 2: 7.0, 3: 100})
    assert not whole({1: 0.5})
    assert not whole({1: 2.0**52, 2: 1.0})  # sums no longer exact


@pytest.mark.parametrize(("seed", "moves", "whole_imp", "end"), [
    (0, 20, True, None),
    (3, 25, True, (12, 12)),
    (5, 18, False, None),
    pytest.param(1, 40, True, None, marks=pytest.mark.slow),
    pytest.param(2, 30, False, None, marks=pytest.mark.slow),
    pytest.param(4, 60, True, None, marks=pytest.mark.slow),
])  # fmt: skip
def test_plans_are_the_walks_of_the_rebuild_per_leg(seed, moves, whole_imp, end, monkeypatch):
    H = _wind_grid(13, 13, seed, whole_imp)
    e = min(d for _, _, d in H.edges(data="energy"))
    base = (6, 4)
    new = plan_coverage(H, base, moves * e, method="lookahead", end=end)
    with monkeypatch.context() as m:  # the rebuild per leg and the Counter sums
        m.setattr(ReachMaps, "preds", lambda self, dist: None)
        m.setattr(_legs, "whole", lambda imp: False)
        old = plan_coverage(H, base, moves * e, method="lookahead", end=end)
    assert new.walk == old.walk
    assert new.metrics.reward == old.metrics.reward
