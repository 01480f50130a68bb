"""The legs of :class:`covplan.planners._legs.Tours` routed from one search per source, and detours.

On integer energies and importances a leg comes from the predecessors of
one lexicographic Dijkstra per source (``LexLegs``); it must be exactly the
leg of the per-leg search over the leg's shortest-path DAG (``_route``),
which these tests run with ``LexLegs`` switched off.
"""

from __future__ import annotations

import math
from itertools import pairwise

import networkx as nx
import numpy as np
import pytest

from covplan.grid import grid_from_dims
from covplan.importance import importance_from_random
from covplan.planners import _legs, _lexlegs
from covplan.planners._legs import Tours
from covplan.planners._reach import reachable_nodes
from covplan.planners._tour import node_rank
from covplan.planners.lookahead import plan_lookahead


def _grid(h, w, seed, flat):
    G = grid_from_dims(h, w)
    if flat:  # every cell worth 1: ties everywhere
        nx.set_node_attributes(G, 1.0, "importance")
        return G
    G = importance_from_random(G, seed=seed)
    for v in G:  # a few integer levels: many equal-valued paths
        G.nodes[v]["importance"] = float(round(3 * G.nodes[v]["importance"]))
    return G


def _pair(G, base, budget, end, monkeypatch):
    imp = {v: float(d) for v, d in G.nodes(data="importance")}
    rank = node_rank(G.nodes)
    d_from, d_to = reachable_nodes(G, base, budget, end)
    spent = {v: min(d, d_to[v]) for v, d in d_from.items()}
    cands = sorted(d_from)[::3]
    new = Tours(G, base, budget, cands, rank, imp, end=end, spent=spent)
    with monkeypatch.context() as m:
        m.setattr(_legs.LexLegs, "build", classmethod(lambda cls, *a: None))
        old = Tours(G, base, budget, cands, rank, imp, end=end, spent=spent)
    return new, old, cands, imp


def _check_walk(G, tours, a, b, leg, imp, old_leg):
    # step by step: a path of edges from a to b of exactly d(a, b), worth the old leg's value
    assert leg[0] == a and leg[-1] == b
    energy = 0.0
    for u, v in pairwise(leg):
        assert G.has_edge(u, v)
        energy += G.edges[u, v]["energy"]
    assert energy == tours.d(a, b)
    assert sum(imp[v] for v in leg) == sum(imp[v] for v in old_leg)


@pytest.mark.parametrize(
    ("h", "w", "seed", "budget", "end", "flat"),
    [
        (13, 13, 1, 18.0, None, False),
        (15, 12, 2, 24.0, (3, 3), False),
        (14, 14, 3, 20.0, None, True),
    ],
)
def test_bulk_legs_equal_the_per_leg_search(h, w, seed, budget, end, flat, monkeypatch):
    G = _grid(h, w, seed, flat)
    base = (h // 2, w // 2)
    new, old, cands, imp = _pair(G, base, budget, end, monkeypatch)
    assert new._lex and not old._lex
    home = base if end is None else end
    checked = ties = 0
    for a in [base, *cands]:
        for b in [*cands, home]:
            assert new.d(a, b) == old.d(a, b)
            if old.d(a, b) == math.inf:
                continue
            leg = new.leg(a, b)
            assert leg == old.leg(a, b)
            _check_walk(G, new, a, b, leg, imp, old.leg(a, b))
            checked += 1
            # on the flat map every shortest path of a diagonal leg is worth the same
            ties += flat and a[0] != b[0] and a[1] != b[1]
    assert checked > 500
    assert ties > 300 or not flat


def test_bulk_legs_keep_the_tie_break_path_of_large_dags(monkeypatch):
    # a DAG larger than _MAX_DAG takes the tie-break path, with or without the bulk search
    monkeypatch.setattr(_legs, "_MAX_DAG", 12)
    G = _grid(12, 12, 0, True)
    new, old, cands, _ = _pair(G, (6, 6), 16.0, None, monkeypatch)
    big = 0
    for a in [(6, 6), *cands]:
        for b in cands:
            if old.d(a, b) < math.inf:
                assert new.leg(a, b) == old.leg(a, b)
                big += abs(a[0] - b[0]) > 3 and abs(a[1] - b[1]) > 3
    assert big > 10


def test_bulk_search_only_on_exact_integers(monkeypatch):
    # fractional importances or energies: the per-leg search (the bulk one would round)
    G = _grid(10, 10, 4, False)
    for v in G:
        G.nodes[v]["importance"] += 0.25
    assert any(d % 1 for _, d in G.nodes(data="importance"))
    new, _, cands, _ = _pair(G, (5, 5), 14.0, None, monkeypatch)
    new.leg((5, 5), cands[0])
    assert new._lex is False
    H = _grid(10, 10, 4, False)
    nx.set_edge_attributes(H, 1.5, "energy")
    new, _, cands, _ = _pair(H, (5, 5), 21.0, None, monkeypatch)
    new.leg((5, 5), cands[0])
    assert new._lex is False


def test_bulk_predecessors_step_back_along_tight_edges(monkeypatch):
    G = _grid(11, 11, 5, False)
    new, _, cands, _ = _pair(G, (5, 5), 14.0, None, monkeypatch)
    new.leg((5, 5), cands[0])
    pred = new._back[(5, 5)]  # read node by node (LazyPreds)
    nodes, index = new._reach[0], new._reach[1]
    d = new._arrs[(5, 5)][0]
    read = [pred[i] for i in range(len(nodes))]
    # node by node the same entries as the one pass over every arc
    assert read == new._lex.preds(index[(5, 5)], d, pred.c).tolist()
    for i, p in enumerate(read):
        if i == index[(5, 5)] or not np.isfinite(d[i]):
            assert p == -1
            continue
        # one move back, one unit of energy less
        assert G.has_edge(nodes[i], nodes[p])
        assert d[p] + 1 == d[i]


def test_lazy_predecessors_switch_to_the_whole_array(monkeypatch):
    # past _LAZY nodes read, a source's predecessors come from the one pass: the same legs
    G = _grid(13, 13, 6, True)
    lazy, _, cands, _ = _pair(G, (6, 6), 18.0, None, monkeypatch)
    pairs = [(a, b) for a in cands for b in cands if lazy.d(a, b) < math.inf]
    legs = [lazy.leg(a, b) for a, b in pairs]
    monkeypatch.setattr(_lexlegs, "_LAZY", 3)
    whole, _, _, _ = _pair(G, (6, 6), 18.0, None, monkeypatch)
    assert [whole.leg(a, b) for a, b in pairs] == legs
    switched = [p for p in whole._back.values() if p.full is not None]
    assert switched and all(p.full is None for p in lazy._back.values())


def test_same_inputs_same_legs(monkeypatch):
    G = _grid(13, 13, 6, True)
    one, _, cands, _ = _pair(G, (6, 6), 18.0, None, monkeypatch)
    two, _, _, _ = _pair(G, (6, 6), 18.0, None, monkeypatch)
    pairs = [(a, b) for a in cands for b in cands if one.d(a, b) < math.inf]
    assert len(pairs) > 100
    for a, b in pairs:
        assert one.leg(a, b) == two.leg(a, b)


def _detours_by_full_scans(G, walk, budget, rank, imp, pairs, batch=False):
    """The detours as first written: every round scans the whole walk.

    One by one: the best detour; ``batch``: every detour of the best value per
    energy (by key, position) that fits and shares no position or node with
    one taken before it.
    """
    adj = G.adj

    def e(u, v):
        d = adj[u].get(v)
        return math.inf if d is None else float(d.get("energy", 1.0))

    energy = float(sum(e(u, v) for u, v in pairwise(walk)))
    lim = budget + 1e-9 * max(1.0, budget)
    seen = set(walk)
    while True:
        options = []
        for i, u in enumerate(walk):
            nxt = walk[i + 1] if i + 1 < len(walk) else None
            for w in adj[u]:
                if w in seen or imp[w] <= 0:
                    continue
                back = e(w, u)
                if not (G.is_directed() and back == math.inf):
                    extra = e(u, w) + back
                    if energy + extra <= lim:
                        options.append(((imp[w] / extra, imp[w], -rank[w], -i), i, (w, u), extra))
                if nxt is None:
                    continue
                if nxt in adj[w]:
                    extra = e(u, w) + e(w, nxt) - e(u, nxt)
                    if energy + extra <= lim:
                        options.append(((imp[w] / extra, imp[w], -rank[w], -i), i, (w,), extra))
                for x in adj[w] if pairs else ():
                    if x in (u, nxt) or x in seen or nxt not in adj[x]:
                        continue
                    extra = e(u, w) + e(w, x) + e(x, nxt) - e(u, nxt)
                    if energy + extra <= lim:
                        g = imp[w] + imp[x]
                        options.append(((g / extra, g, -rank[w], -i), i, (w, x), extra))
        if not options:
            return walk
        if batch:
            options.sort(key=lambda o: o[0], reverse=True)
            top, taken, at, nodes = options[0][0][0], [], set(), set()
            for key, i, ins, extra in options:
                spent = sum(t[3] for t in taken)
                if key[0] < top - 1e-12 or i in at or nodes.intersection(ins):
                    continue
                if energy + spent + extra > lim:
                    continue
                taken.append((key, i, ins, extra))
                at.add(i)
                nodes.update(ins)
            for _, i, ins, extra in sorted(taken, key=lambda t: t[1], reverse=True):
                walk = walk[: i + 1] + list(ins) + walk[i + 1 :]
                energy += extra
                seen.update(ins)
            continue
        _, i, ins, extra = max(options, key=lambda o: o[0])
        walk = walk[: i + 1] + list(ins) + walk[i + 1 :]
        energy += extra
        seen.update(ins)


@pytest.mark.parametrize("seed", range(12))
def test_detours_rescan_only_what_changed(seed):
    # the kept options of untouched positions give the walk of full scans, step by step,
    # one by one and in batches ("large" mode)
    from covplan.planners._detours import detours

    rng = np.random.default_rng(seed)
    h, w = int(rng.integers(5, 12)), int(rng.integers(5, 12))
    G = importance_from_random(grid_from_dims(h, w, connectivity=8 if seed % 3 else 4), seed=seed)
    if seed % 2:
        for v in G:  # few levels: equal keys, decided by node order and position
            G.nodes[v]["importance"] = float(rng.choice([0, 1, 1, 2]))
    base = (h // 2, w // 2)
    walk = [base]
    for _ in range(int(rng.integers(2, 25))):
        nbrs = sorted(G[walk[-1]])
        walk.append(nbrs[int(rng.integers(len(nbrs)))])
    walk += nx.shortest_path(G, walk[-1], base)[1:]
    if seed % 4 == 1:  # one-way arcs off the walk
        D = G.to_directed()
        on = set(pairwise(walk)) | {(v, u) for u, v in pairwise(walk)}
        D.remove_edges_from([a for a in sorted(D.edges)[::5] if a not in on])
        G = D
    budget = nx.path_weight(G, walk, "energy") + float(rng.integers(0, 20))
    imp = {v: float(d) for v, d in G.nodes(data="importance")}
    rank = node_rank(G.nodes)
    for pairs, batch in ((True, False), (False, False), (True, True), (False, True)):
        want = _detours_by_full_scans(G, list(walk), budget, rank, imp, pairs, batch)
        got = detours(G, list(walk), budget, rank, imp, pairs=pairs, batch=batch)
        assert got == want
        assert set(got) >= set(walk)
        assert all(G.has_edge(u, v) for u, v in pairwise(got))
        assert nx.path_weight(G, got, "energy") <= budget + 1e-9


@pytest.mark.parametrize(("seed", "flat"), [(7, False), (8, True)])
def test_large_mode_legs_from_one_search_equal_the_per_leg_search(seed, flat, monkeypatch):
    # "large" mode searches every map on the whole graph: LexLegs on its CSR gives the legs
    # that the per-leg search over each leg's shortest-path DAG (_route) gives
    G = _grid(14, 13, seed, flat)
    base, budget = (7, 6), 18.0
    imp = {v: float(d) for v, d in G.nodes(data="importance")}
    rank = node_rank(G.nodes)
    cands = sorted(G)[::4]
    new = Tours(G, base, budget, cands, rank, imp, large=True)
    with monkeypatch.context() as m:
        m.setattr(_legs.LexLegs, "build", classmethod(lambda cls, *a: None))
        old = Tours(G, base, budget, cands, rank, imp, large=True)
        assert new._lex and not old._lex
        checked = 0
        for a in [base, *cands]:
            for b in [*cands, base]:
                assert new.d(a, b) == old.d(a, b)
                if old.d(a, b) == math.inf:
                    continue
                leg = new.leg(a, b)
                assert leg == old.leg(a, b)
                _check_walk(G, new, a, b, leg, imp, old.leg(a, b))
                checked += 1
        assert checked > 800
        tour = [base, *cands[5:25:4], base]
        assert new.value(tour) == old.value(tour)
        assert new.walk(tour) == old.walk(tour)


@pytest.mark.parametrize(("seed", "flat"), [(9, False), (10, True)])
def test_lazy_predecessors_equal_the_array_ones(seed, flat, monkeypatch):
    # "large" mode's predecessors node by node (whole: from slices of each node's arcs,
    # never the whole array) are LexLegs.preds' for every reached node
    from covplan.planners._lexlegs import LazyPreds

    G = _grid(12, 15, seed, flat)
    new, _, _, _ = _pair(G, (6, 7), 20.0, None, monkeypatch)
    lex = new._lex_view()
    for at in (0, 40, new._reach[1][(6, 7)]):
        d, c = lex.search(at, 20.0)
        want = lex.preds(at, d, c)
        lazy = LazyPreds(lex, at, d, c, whole=True)
        reached = np.flatnonzero(np.isfinite(d))
        assert len(reached) > 100
        for v in reached.tolist():
            assert lazy[v] == (-1 if v == at else int(want[v]))
        assert lazy.full is None and len(lazy.memo) == len(reached)


@pytest.mark.parametrize(("seed", "flat"), [(8, True), (9, False)])
def test_short_maps_give_the_same_legs_and_energies(seed, flat, monkeypatch):
    # closed tours: a map first reaches 2 * spent; the legs, energies and the matrix
    # entries of every leg a tour that fits can fly are those of maps searched in full
    G = _grid(15, 15, seed, flat)
    short, _, cands, _ = _pair(G, (7, 7), 20.0, None, monkeypatch)
    monkeypatch.setattr(_legs, "_SHORT_MAPS", False)
    full, _, _, _ = _pair(G, (7, 7), 20.0, None, monkeypatch)
    assert not full._short and len(short._short) > 10
    index_s, Ds = short.matrix()
    index_f, Df = full.matrix()
    d_from, _ = reachable_nodes(G, (7, 7), 20.0, None)
    nodes = [(7, 7), *cands]
    fits = 0
    for a in nodes:
        for b in nodes:
            e = Df[index_f[a], index_f[b]]
            if d_from[a] + e + d_from[b] > 20.0:  # no closed tour that fits flies it
                continue
            fits += 1
            assert Ds[index_s[a], index_s[b]] == e
    assert fits > 1000
    pairs = [(a, b) for a in nodes for b in nodes if full.d(a, b) + d_from[a] + d_from[b] <= 20]
    kept = len(short._short)
    for a, b in pairs:
        assert short.leg(a, b) == full.leg(a, b)
        assert short.d(a, b) == full.d(a, b)
    assert 0 < len(short._short) < kept  # some searched in full for a leg, some never


def test_short_maps_same_plan(monkeypatch):
    # past the exact labels' 40 moves; the beam, both matrix runs and the real-leg search
    G = _grid(15, 15, 10, False)
    one = plan_lookahead(G, (7, 7), 44.0, iterations=20, beam_width=50)
    monkeypatch.setattr(_legs, "_SHORT_MAPS", False)
    two = plan_lookahead(G, (7, 7), 44.0, iterations=20, beam_width=50)
    assert one.walk == two.walk
