"""``paper_walk``: the paper planner's walk without its records, against ``plan_paper``.

It ranks the reward map for the chosen target alone (``n_candidates = 1``
in the exact ball search) and routes only that target's leg, without the
return paths: the walk and the targets must be ``plan_paper``'s, node by
node, on both backends, closed and one way, with a reserve, with ties (flat
importance) and for several distance weights (the far-sighted walk of
``lookahead``'s "large" mode among them).
"""

from __future__ import annotations

import itertools

import pytest
from test_paper_updates import CASES, _grid

import covplan
from covplan import _paths
from covplan.planners import _dijkstra
from covplan.planners.paper import paper_walk, plan_paper


def _check(G, base, battery, end, plan, reserve):
    # step by step: every move an edge, the energy recomputed within the battery
    walk = plan.walk
    assert walk[0] == base and walk[-1] == (base if end is None else end)
    energy = 0.0
    for u, v in itertools.pairwise(walk):
        assert G.has_edge(u, v)
        energy += G.edges[u, v]["energy"]
    assert energy <= battery - reserve + 1e-9
    m = covplan.evaluate(G, walk, battery, end=end)
    assert plan.metrics.reward == m.reward
    assert m.reward == sum(G.nodes[v]["importance"] for v in set(walk))


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("weight", [1.0, 0.25])
@pytest.mark.parametrize("backend", ["csgraph", "networkx"])
def test_paper_walk_is_the_paper_planners_walk(case, weight, backend):
    rows, cols, seed, conn, directed, flat, wind = case
    G = _grid(rows, cols, seed, conn=conn, directed=directed, flat=flat, wind=wind)
    nodes = sorted(G)
    base = nodes[len(G) // 2]
    for battery, end, reserve in ((40, None, 0.0), (70, None, 3.0), (45, nodes[7], 0.0)):
        with pytest.MonkeyPatch.context() as mp, _paths.backend(backend):
            mp.setattr(_dijkstra, "WINDOW_MIN", 0)  # windowed searches on these small grids
            want = plan_paper(G, base, battery, reserve=reserve, end=end, distance_weight=weight)
            got = paper_walk(G, base, battery, reserve=reserve, end=end, distance_weight=weight)
        assert len(want.steps) >= 8
        assert got.walk == want.walk
        assert got.targets == want.targets
        assert got.metrics == want.metrics
        assert got.steps == ()
        _check(G, base, battery, end, got, reserve)


def test_paper_walk_checks_its_weight():
    G = _grid(6, 6, 0)
    with pytest.raises(covplan.CovplanInputError, match="distance_weight"):
        paper_walk(G, (3, 3), 10, distance_weight="far")
