"""lookahead's bound: what no closed walk can beat, and the colours of a bipartite reach."""

from __future__ import annotations

import itertools

import networkx as nx
import pytest

from covplan import plan_coverage
from covplan.grid import grid_from_dims
from covplan.importance import importance_from_random, set_importance
from covplan.planners._reach import reachable_nodes
from covplan.planners.lookahead import _bound, _two_colours


def _best_closed_walk(G, base, moves):
    """The most any closed walk of at most ``moves`` unit moves collects (brute force)."""
    imp = dict(G.nodes(data="importance"))
    best = imp[base]
    frontier = {(base, frozenset([base]))}
    for _ in range(moves):
        frontier = {(v, seen | {v}) for u, seen in frontier for v in G[u]}
        for v, seen in frontier:
            if v == base:
                best = max(best, sum(imp[n] for n in seen))
    return best


def test_two_colours_of_a_grid_are_the_parity_of_row_plus_column():
    G = grid_from_dims(3, 4)
    reach, _ = reachable_nodes(G, (1, 1), 20)
    colour = _two_colours(G, (1, 1), reach)
    assert colour == {(r, c): (r + c) % 2 for r, c in G}


def test_an_odd_cycle_or_a_diagonal_has_no_two_colours():
    triangle = nx.cycle_graph(3)
    nx.set_edge_attributes(triangle, 1.0, "energy")
    reach, _ = reachable_nodes(triangle, 0, 10)
    assert _two_colours(triangle, 0, reach) is None
    G = grid_from_dims(2, 2)
    G.add_edge((0, 0), (1, 1), energy=1.0)
    reach, _ = reachable_nodes(G, (0, 0), 10)
    assert _two_colours(G, (0, 0), reach) is None


def test_the_colour_bound_by_hand():
    # a path 0-1-2-3-4 with importances 0, 5, 1, 5, 9 from base 0 and 4 moves:
    # positions 0..3 of a closed walk are colours 0,1,0,1: at most one other of
    # colour 0 (node 2 or 4) and two of colour 1 (nodes 1, 3)
    G = nx.path_graph(5)
    nx.set_edge_attributes(G, 1.0, "energy")
    set_importance(G, dict(enumerate([0.0, 5.0, 1.0, 5.0, 9.0])))
    reach, _ = reachable_nodes(G, 0, 4)
    assert set(reach) == {0, 1, 2}  # 3 and 4 are too far to come back from
    colour = _two_colours(G, 0, reach)
    imp = dict(G.nodes(data="importance"))
    # without colours: the base and the 3 most important in reach (5 + 1)
    assert _bound(0, reach, imp, 4.0, False) == 6.0
    assert _bound(0, reach, imp, 4.0, False, colour=colour) == 6.0
    # 3 moves: an odd number cannot close, so 2: the base and one neighbour
    assert _bound(0, reach, imp, 3.0, False) == 6.0
    assert _bound(0, reach, imp, 3.0, False, colour=colour) == 5.0
    assert _best_closed_walk(G, 0, 3) == 5.0


@pytest.mark.parametrize(("rows", "cols", "seed"), [(3, 3, 1), (2, 4, 4), (3, 4, 7), (2, 5, 2)])
def test_the_colour_bound_is_never_below_the_best_walk(rows, cols, seed):
    G = importance_from_random(grid_from_dims(rows, cols), seed=seed)
    imp = dict(G.nodes(data="importance"))
    tighter = 0
    for base, moves in itertools.product([(0, 0), (rows - 1, cols - 1)], range(0, 9)):
        reach, _ = reachable_nodes(G, base, moves)
        colour = _two_colours(G, base, reach)
        bound = _bound(base, reach, imp, float(moves), False, colour=colour)
        plain = _bound(base, reach, imp, float(moves), False)
        assert _best_closed_walk(G, base, moves) <= bound <= plain
        tighter += bound < plain
    assert tighter > 0  # the colours tell something on every map


def test_a_two_move_flight_is_the_paper_walk_at_once():
    # 3 units of battery on a grid allow 2 moves: the paper walk to the best
    # neighbour and back collects the colour bound, so no search runs
    G = importance_from_random(grid_from_dims(2, 4), seed=4)
    plan = plan_coverage(G, (1, 3), 3, method="lookahead")
    assert plan.info["source"] == "paper"
    best = max(G[(1, 3)], key=lambda v: G.nodes[v]["importance"])
    assert plan.walk == ((1, 3), best, (1, 3))
    assert plan.metrics.reward == G.nodes[(1, 3)]["importance"] + G.nodes[best]["importance"]
