"""The matrix search's moves and the beam against plain reference computations.

The matrix search (``planners._op``) evaluates its moves on arrays with
shortcuts (one gather on a symmetric matrix, candidates pruned by a bound,
no insertion matrix, tours it already knows); the beam (``planners._beam``)
looks visited sets up by a residue. These tests check the moves against
brute force written here and each shortcut against the search without it.
"""

from __future__ import annotations

import itertools

import networkx as nx
import numpy as np
import pytest
from _walks import check_walk, reward_of

import covplan.planners._beam as beam_mod
import covplan.planners._op as op
from covplan import grid_from_dims
from covplan.importance import importance_from_random
from covplan.planners._tour import node_rank


def _instance(seed: int, n: int, *, spread: float = 10.0):
    """A random metric (integer Euclidean closure), integer prizes, prize 0 at index 0."""
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, spread, size=(n, 2))
    D = np.round(np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1)))
    D = np.array(nx.floyd_warshall_numpy(nx.from_numpy_array(D)))
    prize = rng.integers(1, 6, size=n).astype(float)
    prize[0] = 0.0
    return rng, D, prize


def _cost(D, t) -> float:
    return float(sum(D[a, b] for a, b in itertools.pairwise(t)))


def _random_tour(rng, D, n, lim):
    tour = [0, *rng.permutation(np.arange(1, n)).tolist(), 0]
    while len(tour) > 2 and _cost(D, tour) > lim:
        tour.pop(int(rng.integers(1, len(tour) - 1)))
    return np.array(tour, dtype=np.int64)


@pytest.mark.parametrize("seed", range(25))
def test_swap_makes_the_best_exchange_of_brute_force(seed):
    rng, D, prize = _instance(seed, 14)
    lim = float(rng.uniform(0.8, 1.6)) * float(D[0].max()) * 2
    t = _random_tour(rng, D, 14, 0.5 * lim)
    if seed % 2:  # filled up to the limit first, as the search swaps
        t = op._Search(D, prize, lim, 0).insert(t, 1.0)
    cost, value = _cost(D, t), float(prize[t[1:-1]].sum())
    # every target out, every unvisited node in at every place of the rest
    best = None  # (gain, -delta)
    for i in range(1, len(t) - 1):
        rest = [*t[:i], *t[i + 1 :]]
        for c in sorted(set(range(1, 14)) - set(t.tolist())):
            gain = prize[c] - prize[t[i]]
            for j in range(len(rest) - 1):
                new = [*rest[: j + 1], c, *rest[j + 1 :]]
                delta = _cost(D, new) - cost
                if cost + delta > lim + 1e-9:
                    continue
                better = gain > 1e-9 or (abs(gain) <= 1e-9 and delta < -1e-9)
                if better and (best is None or (gain, -delta) > best):
                    best = (gain, -delta)
    s = op._Search(D, prize, lim, 0)
    got, moved = s.swap(t)
    assert moved == (best is not None)
    if best is None:
        assert got is t
        return
    assert got[0] == 0 and got[-1] == 0 and len(set(got[1:-1].tolist())) == len(got) - 2
    assert len(got) == len(t) and len(set(got.tolist()) ^ set(t.tolist())) == 2  # one out, one in
    assert float(prize[got[1:-1]].sum()) == pytest.approx(value + best[0])
    assert _cost(D, got) == pytest.approx(cost - best[1])
    assert _cost(D, got) <= lim + 1e-9


def _insert_reference(D, prize, lim, t, power):
    """Greedy insertion scanned in full after every step (independent of the search's arrays)."""
    t = list(t)
    while True:
        cost = _cost(D, t)
        best = None  # (score, candidate, edge): the first best candidate, its first cheapest edge
        for c in range(len(prize)):
            if c in t or prize[c] <= 0:
                continue
            extra = [D[t[e], c] + D[c, t[e + 1]] - D[t[e], t[e + 1]] for e in range(len(t) - 1)]
            e = int(np.argmin(extra))
            if cost + extra[e] > lim:
                continue
            score = prize[c] / max(extra[e], 1e-6) ** power
            if best is None or score > best[0]:
                best = (score, c, e)
        if best is None:
            return t
        t.insert(best[2] + 1, best[1])


@pytest.mark.parametrize("seed", range(20))
@pytest.mark.parametrize("power", [0.5, 2.0])
def test_insert_is_the_greedy_insertion_scanned_in_full(seed, power):
    rng, D, prize = _instance(seed, 16)
    lim = float(rng.uniform(1.0, 3.0)) * float(D[0].max())
    t = _random_tour(rng, D, 16, 0.3 * lim)
    got = op._Search(D, prize, lim, 0).insert(t, power)
    assert got.tolist() == _insert_reference(D, prize, lim, t.tolist(), power)


@pytest.mark.parametrize("seed", range(4))
def test_matrix_search_shortcuts_leave_its_tours_unchanged(seed, monkeypatch):
    """One gather (symmetric D) and the known tours give the tours of the search without them."""
    rng, D, prize = _instance(seed, 40, spread=30.0)
    lim = 0.6 * float(D[0].sum()) / 4
    start = _random_tour(rng, D, 40, lim).tolist()
    kw = {"starts": [start], "iterations": 40, "seed": seed, "patience": 40}
    fast = op.solve(D, prize, lim, **kw)
    assert _cost(D, fast) <= lim + 1e-9
    init = op._Search.__init__

    def plain(self, *args, **kwargs):
        init(self, *args, **kwargs)
        self.sym = False  # two gathers, as for a matrix that is not symmetric

    monkeypatch.setattr(op._Search, "__init__", plain)
    monkeypatch.setattr(op, "_remember", lambda known, t: None)  # never a known tour
    assert op.solve(D, prize, lim, **kw) == fast


def test_known_tours_set_is_emptied_when_full(monkeypatch):
    monkeypatch.setattr(op, "_KNOWN", 2)
    known: set[bytes] = set()
    tours = [np.array([0, i, 0], dtype=np.int64) for i in (1, 2, 3)]
    for t in tours:
        op._remember(known, t)
    assert known == {tours[2].tobytes()}


@pytest.mark.parametrize("budget", [8, 14, 20])
def test_beam_walk_is_the_same_when_visited_sets_share_residues(budget, monkeypatch):
    """With a tiny modulus most visited sets clash: the walk stays the one of the full sets."""
    G = importance_from_random(grid_from_dims(6, 7), seed=budget)
    base = (2, 3)
    d_to = nx.single_source_dijkstra_path_length(G, base, weight="energy")
    rank = node_rank(G.nodes)
    imp = {v: float(d) for v, d in G.nodes(data="importance")}
    walk = beam_mod.beam_walk(G, base, budget, d_to, rank, 20, imp)
    check_walk(G, walk, base, budget)
    assert len(walk) > 2
    monkeypatch.setattr(beam_mod, "_P", 3)
    assert beam_mod.beam_walk(G, base, budget, d_to, rank, 20, imp) == walk
    # the beam keeps the best walk home: at least the plain out-and-back to a neighbour
    best_pair = max(imp[v] for v in G[base]) + imp[base]
    assert reward_of(G, walk) >= best_pair
