"""The value changes of the search with real legs' moves, against values recomputed from walks.

:func:`covplan.planners._twoopt.reversal_change` values a reversal from its
end legs alone when every leg of its run comes back the same way;
``Tours._changed`` finds the nodes gained and lost by set operations. Both
must give exactly the value of the new tour's walk minus the old one's,
which these tests recompute from the walks node by node. ``lookahead``'s
reach energies (from the compiled backend's CSR) against networkx's edges,
and its plans without the maps no search reads against plans with every map.
"""

from __future__ import annotations

import math
from itertools import pairwise

import networkx as nx
import numpy as np
import pytest

from covplan._paths import AUTO_MIN_NODES
from covplan.grid import grid_from_dims
from covplan.importance import importance_from_random
from covplan.planners import _twoopt, lookahead
from covplan.planners._legs import Tours
from covplan.planners._reach import reachable_nodes
from covplan.planners._tour import node_rank
from covplan.planners.lookahead import plan_lookahead


def _tours(h, w, seed, flat, budget):
    G = grid_from_dims(h, w)
    if flat:  # every cell worth 1: ties everywhere, legs that come back the same way
        nx.set_node_attributes(G, 1.0, "importance")
    else:
        G = importance_from_random(G, seed=seed)
        for v in G:  # a few integer levels
            G.nodes[v]["importance"] = float(round(3 * G.nodes[v]["importance"]))
    base = (h // 2, w // 2)
    imp = {v: float(d) for v, d in G.nodes(data="importance")}
    d_from, d_to = reachable_nodes(G, base, budget, None)
    spent = {v: min(d, d_to[v]) for v, d in d_from.items()}
    cands = sorted(d_from)[::2]
    tours = Tours(G, base, budget, cands, node_rank(G.nodes), imp, spent=spent)
    return G, tours, base, cands, imp


def _walk_value(tours, tour, imp):
    # the walk node by node, each distinct node once
    walk = [tour[0]]
    for a, b in pairwise(tour):
        leg = tours.leg(a, b)
        assert leg[0] == a and leg[-1] == b
        walk.extend(leg[1:])
    return sum(imp[v] for v in set(walk))


def _random_tours(rng, base, cands, count, size):
    out = []
    for _ in range(count):
        pick = rng.choice(len(cands), size=size, replace=False)
        out.append([base, *(cands[int(i)] for i in pick), base])
    return out


@pytest.mark.parametrize(("seed", "flat"), [(0, True), (1, False), (2, True), (3, False)])
def test_reversal_change_is_the_walks_value_change(seed, flat):
    _, tours, base, cands, imp = _tours(11, 11, seed, flat, 30.0)
    assert tours._lex
    rng = np.random.default_rng(seed)
    fast = 0
    for tour in _random_tours(rng, base, cands, 6, 9):
        old = _walk_value(tours, tour, imp)
        counts = tours.counts(tour)
        back = tours._back_is_reverse
        st = np.fromiter(
            (_twoopt._STATE[back.get(q)] for q in pairwise(tour)), np.int8, count=len(tour) - 1
        )
        for i in range(1, len(tour) - 2):
            for j in range(i + 1, len(tour) - 1):
                new = tour[:i] + tour[i : j + 1][::-1] + tour[j + 1 :]
                want = _walk_value(tours, new, imp) - old
                fast += bool(st[i:j].min() == 1)
                assert _twoopt.reversal_change(tours, counts, tour, i, j, st) == want
                assert _twoopt.reversal_change(tours, counts, tour, i, j) == want
                # st keeps what is known of each leg's way back
                for q, (u, w) in enumerate(pairwise(tour)):
                    if st[q] != 2:
                        assert st[q] == back[(u, w)]
    assert fast > 20  # the short cut was taken


@pytest.mark.parametrize(("seed", "flat"), [(4, True), (5, False)])
def test_two_opt_walks_equal_the_full_valuing(seed, flat, monkeypatch):
    _, tours, base, cands, imp = _tours(12, 12, seed, flat, 40.0)
    rng = np.random.default_rng(seed)
    starts = _random_tours(rng, base, cands, 8, 10)
    got = [tours.two_opt(t) for t in starts]
    full = _twoopt.reversal_change
    # the reference: every reversal valued leg by leg (no short cut)
    monkeypatch.setattr(
        _twoopt, "reversal_change", lambda T, c, t, i, j, st=None: full(T, c, t, i, j)
    )
    _, ref_tours, _, _, _ = _tours(12, 12, seed, flat, 40.0)
    want = [ref_tours.two_opt(t) for t in starts]
    assert got == want
    assert sum(g != s for g, s in zip(got, starts, strict=True)) >= 4  # reversals were made
    for t, s in zip(got, starts, strict=True):
        assert _walk_value(tours, t, imp) >= _walk_value(tours, s, imp)
        assert tours.cost(t) <= tours.cost(s)


@pytest.mark.parametrize(("seed", "flat"), [(6, True), (7, False)])
def test_changed_is_the_walks_value_change(seed, flat):
    # or-opt's move (a target to another edge) and swap's (a target for a candidate)
    _, tours, base, cands, imp = _tours(11, 11, seed, flat, 30.0)
    rng = np.random.default_rng(seed)
    checked = 0
    for tour in _random_tours(rng, base, cands, 6, 8):
        old = _walk_value(tours, tour, imp)
        counts = tours.counts(tour)
        for i in range(1, len(tour) - 1):
            p, x, q = tour[i - 1], tour[i], tour[i + 1]
            rest = tour[:i] + tour[i + 1 :]
            for e in range(len(rest) - 1):
                if e in (i - 1,):
                    continue
                u, w = rest[e], rest[e + 1]
                new = [*rest[: e + 1], x, *rest[e + 1 :]]
                removed = [(p, x), (x, q), (u, w)]
                added = [(p, q), (u, x), (x, w)]
                got = tours.changed(counts, removed, added)
                assert got == _walk_value(tours, new, imp) - old
                checked += 1
            c = next(v for v in cands if v not in tour)
            new = [*tour[:i], c, *tour[i + 1 :]]
            got = tours.changed(counts, [(p, x), (x, q)], [(p, c), (c, q)])
            assert got == _walk_value(tours, new, imp) - old
    assert checked > 200


def _energies_by_networkx(G, within):
    energies = [e for u, v, e in G.edges(data="energy") if u in within and v in within]
    positive = [e for e in energies if e > 0]
    degree = max(len(G[v]) for v in within)
    return min(positive, default=math.inf), len(positive) < len(energies), degree


@pytest.mark.parametrize("case", ["ones", "mixed", "zero", "selfloop"])
def test_energies_within_reach(case):
    # the CSR path (>= AUTO_MIN_NODES nodes) against the edges read one by one
    G = grid_from_dims(40, 40, connectivity=8)
    assert len(G) >= AUTO_MIN_NODES
    rng = np.random.default_rng(3)
    if case != "ones":
        for u, v in G.edges:
            G.edges[u, v]["energy"] = float(rng.integers(2, 6))
    if case == "zero":
        G.edges[(10, 10), (10, 11)]["energy"] = 0.0
    if case == "selfloop":  # a self-loop counts twice in a degree: the networkx path
        G.add_edge((10, 10), (10, 10), energy=1.0)
    within = [v for v in G if abs(v[0] - 12) + abs(v[1] - 12) <= 9]
    got = lookahead._energies(G, within)
    want = _energies_by_networkx(G, within)
    if case == "selfloop":
        want = (want[0], want[1], want[2] + 1)
    assert got == want
    assert got[1] == (case == "zero")


@pytest.mark.parametrize(
    ("size", "battery"), [pytest.param(16, 30.0, marks=pytest.mark.slow), (21, 420.0)]
)
def test_unread_maps_do_not_change_the_plan(size, battery, monkeypatch):
    # a grid of more than 200 candidates: the maps of candidates beyond the first 200 that
    # no start visits are not searched; mapping every candidate gives the same plan
    G = importance_from_random(grid_from_dims(size, size), seed=9)
    for v in G:
        G.nodes[v]["importance"] = float(round(3 * G.nodes[v]["importance"]) + 1)
    base = (size // 2, size // 2)
    got = plan_lookahead(G, base, battery, iterations=20)
    made = []

    class Every(Tours):
        def __init__(self, *args, **kw):
            super().__init__(*args, **kw)
            made.append(len(self.dist))
            self.add([v for v in G if G.nodes[v]["importance"] > 0])

    monkeypatch.setattr(lookahead, "Tours", Every)
    want = plan_lookahead(G, base, battery, iterations=20)
    assert got.info["source"] == "lookahead"
    assert made and made[0] < len(G) - 30  # maps were left out
    assert got.walk == want.walk
    assert got.metrics.reward == want.metrics.reward


def test_real_leg_work_shrinks_with_long_flights():
    full = float(lookahead._GRID_CLASSIC_WORK)
    ops = [[0, 1, 2, 0], [0, 1, 0]]
    assert lookahead._classic_work(200.0, 5, ops) == full
    assert lookahead._classic_work(400.0, 2, ops) == full  # within 400 moves: always
    assert lookahead._classic_work(800.0, 5, ops) == full / 4
    assert lookahead._classic_work(1600.0, 5, ops) == full / 16
    assert lookahead._classic_work(800.0, 2, ops) == 0.0  # a tour holds every candidate
