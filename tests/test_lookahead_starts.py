"""The prize-first start of ``lookahead`` and the greedy insertion of its search with real legs.

:func:`covplan.planners._starts.prize_first` against a plain re-implementation
(every position of every candidate costed at each step); a map where every
cell is worth 1 round the base and a far strip is worth 10 (as the island at
250 m: the land round Hilo and the rift zone), whose plan must fly to the
strip, its walk checked step by step and its reward recomputed;
:func:`covplan.planners._insert.insert_greedy` (counts, free candidates and
gains kept up to date from the changed legs) against the insertion that
values every option afresh at every step.
"""

from __future__ import annotations

import math
from itertools import pairwise

import networkx as nx
import numpy as np
import pytest

from covplan.grid import grid_from_dims
from covplan.importance import importance_from_random
from covplan.planners._legs import Tours
from covplan.planners._reach import reachable_nodes
from covplan.planners._starts import prize_first
from covplan.planners._tour import node_rank
from covplan.planners.lookahead import plan_lookahead


def _tours(G, base, budget, every=2):
    imp = {v: float(d) for v, d in G.nodes(data="importance")}
    d_from, d_to = reachable_nodes(G, base, budget, None)
    spent = {v: min(d, d_to[v]) for v, d in d_from.items()}
    cands = [v for v in sorted(d_from)[::every] if v != base]
    tours = Tours(G, base, budget, cands, node_rank(G.nodes), imp, spent=spent)
    return tours, cands, imp


def _levels(h, w, seed, fractional=False):
    G = importance_from_random(grid_from_dims(h, w), seed=seed)
    for v in G:  # a few levels: many ties
        x = float(round(3 * G.nodes[v]["importance"]))
        G.nodes[v]["importance"] = x + (0.25 if fractional and x else 0.0)
    return G


def _prize_first_plainly(tours, cands):
    # every step: the most important candidate that fits, the cheapest insertion among
    # those (ties: node order), at its first cheapest position, all costed afresh
    tour, cost = [tours.base, tours.end], 0.0
    free = [c for c in dict.fromkeys(cands) if c not in tour]
    while True:
        options = []
        for c in free:
            extra = [tours.d(a, c) + tours.d(c, b) - tours.d(a, b) for a, b in pairwise(tour)]
            i = int(np.argmin(extra))
            if cost + extra[i] <= tours.lim:
                options.append((-tours.imp[c], extra[i], tours.rank[c], c, i))
        if not options:
            return tour
        _, extra, _, c, i = min(options)
        tour.insert(i + 1, c)
        cost += extra
        free.remove(c)


@pytest.mark.parametrize(("seed", "budget"), [(0, 14.0), (1, 20.0), (2, 30.0)])
def test_prize_first_takes_the_most_important_that_fit(seed, budget):
    G = _levels(11, 11, seed)
    tours, cands, _ = _tours(G, (5, 5), budget)
    tour = prize_first(tours, cands)
    assert tour[0] == tour[-1] == (5, 5)
    assert len(set(tour[1:-1])) == len(tour) - 2  # each target once
    assert tours.cost(tour) <= tours.lim
    assert tour == _prize_first_plainly(tours, cands)
    assert len(tour) > 6
    # no candidate left out fits anywhere
    for c in set(cands) - set(tour):
        extra = min(tours.d(a, c) + tours.d(c, b) - tours.d(a, b) for a, b in pairwise(tour))
        assert tours.cost(tour) + extra > tours.lim


def test_the_plan_flies_to_the_far_strip():
    # every cell worth 1, the two southern rows 10 (18 moves from the base): a walk of 44
    # moves among the 1s collects at most 45, the strip is worth 8 cells of 10 at least
    G = grid_from_dims(20, 7)
    for v in G:
        G.nodes[v]["importance"] = 10.0 if v[0] >= 18 else 1.0
    base, battery = (0, 3), 44.0
    p = plan_lookahead(G, base, battery, iterations=30)
    walk = list(p.walk)
    assert walk[0] == walk[-1] == base
    energy = 0.0
    for u, v in pairwise(walk):  # step by step: moves along edges, within the battery
        assert G.has_edge(u, v)
        energy += G.edges[u, v]["energy"]
    assert energy <= battery
    reward = sum(G.nodes[v]["importance"] for v in set(walk))
    assert reward == p.metrics.reward
    strip = {v for v in walk if v[0] >= 18}
    assert len(strip) >= 8
    assert reward > battery + 1  # more than any walk among the cells of 1


def _insert_plainly(tours, tour, cands, power):
    # the insertion as first written: counts, free candidates and every gain afresh
    tour = list(tour)
    cost = tours.cost(tour)
    while True:
        counts = tours.counts(tour)
        free = [c for c in cands if c not in counts]
        options = []
        for c in free:
            extra = [tours.d(a, c) + tours.d(c, b) - tours.d(a, b) for a, b in pairwise(tour)]
            extra = [math.inf if math.isnan(x) else x for x in extra]
            i = int(np.argmin(extra))
            if cost + extra[i] <= tours.lim:
                est = tours.imp[c] / max(extra[i], 1e-9) ** power
                options.append((-est, tours.rank[c], c, i, extra[i]))
        options.sort(key=lambda o: (o[0], o[1]))
        best = None
        for _, rc, c, i, d in options[:25]:
            g = tours.gain(counts, tour[i], tour[i + 1], c)
            if g <= 0:
                continue
            key = (g / max(d, 1e-9) ** power, g, -d, -rc)
            if best is None or key > best[0]:
                best = (key, c, i, d)
        if best is None:
            return tour
        _, c, i, d = best
        tour.insert(i + 1, c)
        cost += d


@pytest.mark.parametrize(
    ("seed", "flat", "fractional"),
    [(3, True, False), (4, False, False), (5, False, True)],
)
def test_insertion_equals_valuing_every_option_afresh(seed, flat, fractional):
    G = _levels(13, 13, seed, fractional)
    if flat:
        nx.set_node_attributes(G, 1.0, "importance")
    tours, cands, _ = _tours(G, (6, 6), 24.0, every=3)
    rng = np.random.default_rng(seed)
    starts = [[(6, 6), (6, 6)]]
    near = [c for c in cands if tours.d((6, 6), c) <= 5]
    for _ in range(4):  # a few random tours near the base, to fill up
        pick = [near[int(i)] for i in rng.choice(len(near), size=3, replace=False)]
        t = [(6, 6), *pick, (6, 6)]
        if tours.cost(t) <= tours.lim:
            starts.append(t)
    assert len(starts) == 5
    most = 0  # the most targets one insertion added
    for t in starts:
        for power in (0.0, 0.5, 1.0, 2.0):
            got = tours.insert_greedy(t, cands, power)
            assert len(got) > len(t)
            most = max(most, len(got) - len(t))
            assert got == _insert_plainly(tours, t, cands, power)
            assert tours.cost(got) <= tours.lim
    assert most >= 5
