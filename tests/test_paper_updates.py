"""The paper planner's incremental searches on the compiled backend, against fresh ones.

The planner keeps the rewarded distances from the base (on the reversed
graph) across steps and updates them after cells are visited
(``WindowedSearch.update_reverse``); it keeps their window, with its memo of
tie-break predecessors and the paths home rebuilt from it, forgetting what
an update changed; and it sums a path's energy from the CSR. Each is checked
here against the plain computation (a fresh bounded search, a fresh window,
the edge attributes summed one by one), on grids with many ties (flat
importance, unit moves) as well as random ones, undirected and directed.
"""

from __future__ import annotations

import itertools

import networkx as nx
import numpy as np
import pytest

import covplan
from covplan import _paths, grid_from_dims
from covplan._csgraph import array_view
from covplan.planners import _dijkstra
from covplan.planners._dijkstra import Window, WindowedSearch
from covplan.planners._paper_context import Context
from covplan.planners.paper import plan_paper


def _grid(rows, cols, seed, *, conn=4, directed=False, flat=False, wind=False):
    G = grid_from_dims(rows, cols, connectivity=conn)
    rng = np.random.default_rng(seed)
    for n in sorted(G):
        G.nodes[n]["importance"] = 1.0 if flat else float(rng.choice([0.0, 1.0, 10.0, 100.0]))
    if wind:
        for u, v in sorted(G.edges):
            G.edges[u, v]["energy"] *= float(rng.choice([1.0, 1.0, 1.5]))
    if directed:
        G = nx.DiGraph(G)
        for u, v in sorted(G.edges):
            if u < v:
                G.edges[u, v]["energy"] *= 1.25
    return G


CASES = [
    # (rows, cols, seed, connectivity, directed, flat importance, varied energies)
    (18, 22, 0, 4, False, True, False),
    (18, 22, 1, 8, False, True, False),
    (16, 20, 2, 4, False, False, True),
    (16, 20, 3, 4, True, True, False),
    (15, 19, 4, 8, True, False, True),
]


def _context(G, base):
    with _paths.backend("csgraph"):
        ctx = Context(G, base, distance_weight=1.0, visited_penalty=None, leg_weight=1.0)
    assert ctx.fast is not None
    return ctx


@pytest.mark.parametrize("case", CASES)
def test_update_reverse_equals_a_fresh_search(case):
    rows, cols, seed, conn, directed, flat, wind = case
    G = _grid(rows, cols, seed, conn=conn, directed=directed, flat=flat, wind=wind)
    nodes = sorted(G)
    base = nodes[len(nodes) // 2 + cols // 3]
    ctx = _context(G, base)
    f, cost = ctx.fast, ctx.cost_array
    s = ctx.idx[base]
    ctx.visit(base)
    rng = np.random.default_rng(seed)
    for limit in (12.0, 40.0, np.inf):
        cost[:] = ctx.fresh_cost
        R = f.view.distances(s, cost=cost, cutoff=limit, reverse=True)
        updated = 0
        for _ in range(25):
            before = R.copy()
            k = int(rng.integers(1, 6))
            pick = np.unique(rng.choice(len(nodes), size=k))  # cells visited in one step
            # (the base is visited before the first search: its cost never changes after)
            pick = pick[(cost[pick] < ctx.visited_cost) & (pick != s)]
            cost[pick] = ctx.visited_cost
            moved = f.update_reverse(R, cost, ctx.fresh_cost, pick, limit)
            fresh = f.view.distances(s, cost=cost, cutoff=limit, reverse=True)
            if moved is None:  # too big an update: R untouched, a fresh search follows
                assert np.array_equal(R, before)
                R = fresh
                continue
            updated += 1
            assert np.array_equal(R, fresh)  # the same floats, inf included
            changed = np.flatnonzero(before != fresh)
            assert moved.tolist() == changed.tolist()
        assert updated > 20


@pytest.mark.parametrize("case", CASES)
def test_kept_window_rebuilds_the_paths_of_a_fresh_one(case):
    # the planner's own bookkeeping: visit cells step by step, update the kept window and
    # compare every path home (and the kept paths) with those of a new window
    rows, cols, seed, conn, directed, flat, wind = case
    G = _grid(rows, cols, seed, conn=conn, directed=directed, flat=flat, wind=wind)
    nodes = sorted(G)
    base = nodes[len(nodes) // 3]
    ctx = _context(G, base)
    ctx.visit(base)  # as the planner does first
    f = ctx.fast
    rng = np.random.default_rng(seed + 7)
    need = 30.0
    for step in range(20):
        win = ctx.rewarded_home_win(need)
        fresh = Window(
            None, win.d.copy(), (f.fwd.indptr, f.fwd.indices, f.fwd.data), ctx.cost_array
        )
        reached = np.flatnonzero(np.isfinite(win.d))
        for g in rng.choice(reached, size=min(40, len(reached)), replace=False).tolist():
            want = fresh.path(ctx.idx[base], g)
            assert win.path(ctx.idx[base], g) == want
            assert ctx.rewarded_return(nodes[g]) == [nodes[i] for i in reversed(want)]
        for n in rng.choice(len(nodes), size=3 + step % 4, replace=False).tolist():
            ctx.visit(nodes[n])


@pytest.mark.parametrize("case", CASES)
def test_path_energy_is_the_sum_of_the_edges_in_order(case):
    rows, cols, seed, conn, directed, flat, wind = case
    G = _grid(rows, cols, seed, conn=conn, directed=directed, flat=flat, wind=wind)
    f = WindowedSearch(array_view(G), 1.0)
    index = array_view(G).index
    rng = np.random.default_rng(seed)
    nodes = sorted(G)
    for _ in range(30):
        a, b = (nodes[i] for i in rng.choice(len(nodes), size=2, replace=False))
        path = nx.shortest_path(G, a, b)
        want = sum(float(G.edges[u, v]["energy"]) for u, v in itertools.pairwise(path))
        assert f.path_energy([index[n] for n in path]) == want  # the same float
    assert f.path_energy([index[nodes[0]]]) == 0.0


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("battery", [30, 70])
def test_plans_with_the_kept_searches_equal_networkx(case, battery):
    # many ties (flat importance) and long flights: many updates of the kept window
    rows, cols, seed, conn, directed, flat, wind = case
    G = _grid(rows, cols, seed, conn=conn, directed=directed, flat=flat, wind=wind)
    base = sorted(G)[len(G) // 2]
    with _paths.backend("networkx"):
        want = plan_paper(G, base, battery)
    with pytest.MonkeyPatch.context() as mp, _paths.backend("csgraph"):
        mp.setattr(_dijkstra, "WINDOW_MIN", 0)
        mp.setattr(_dijkstra, "WINDOW_FRACTION", 4)
        got = plan_paper(G, base, battery)
    assert len(want.steps) >= 8
    assert got == want  # walk, targets, every step and candidate record
    assert got.walk[0] == got.walk[-1] == base
    assert covplan.evaluate(G, got.walk, battery).energy <= battery + 1e-9
