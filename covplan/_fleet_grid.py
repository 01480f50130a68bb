"""The team search of ``plan_fleet``'s ``lookahead`` on grids (sparse undirected graphs).

:func:`covplan._fleet_op.solve_team` (relocate, exchange, cross, a shared
pool of targets, perturbation) on a matrix small enough for a grid: not the
closure of every valuable node, but of a candidate set —

1. **Candidates**: the valuable nodes (``importance > 0``, not a base or an
   end) on the given walks, then the most important nodes some vehicle can
   reach (``dist(base, v) + dist(v, end) <= budget``; ties: the smaller such
   sum over the vehicles, then node order, as the single-flight
   ``lookahead`` ranks its candidates), at most ``max_candidates`` in all
   (the walks' own never left out).
2. **Legs**: the energies among the bases, ends and candidates, from one
   bounded Dijkstra per node (the leg closure of
   :class:`covplan.planners._legs.Tours`, cut off at the largest budget); a
   leg is, among the shortest paths, the one that collects the most
   importance on the way.
3. **Search**: :func:`~covplan._fleet_op.solve_team` from the given walks'
   targets (each valuable node to the first walk that sees it, in visiting
   order); a route's value is the importance of its targets.
4. **Walks**: each route's legs joined; then each vehicle in turn spends
   its leftover battery on detours
   (:func:`covplan.planners._detours.detours`) and, on grid-like graphs
   (degree <= 8) for walks of at most :data:`REROUTE_MAX_WALK` nodes,
   re-routes stretches of up to 7 moves
   (:func:`~covplan.planners._detours.reroute`), then detours again — all
   collecting cells no other walk of the team sees (the others' cells are
   worth 0 to it).

Every walk comes from a route within its budget (checked on the walks'
own energies: should rounding put one over, the given walks come back),
and the legs only add cells, so the team's walks see at least the
importance of the given walks (``walks``' targets are a feasible start and
the search never returns a worse one). Ties are broken by node order and
by the smallest matrix index; the search's draws come from ``seed``: the
same inputs give the same walks.

May import: `_fleet_op`, `_types`, `planners._detours`,
`planners._legs`, `planners._reach`, `planners._tour`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence

import networkx as nx
import numpy as np

from covplan._fleet_op import solve_team, start_routes
from covplan._types import Node
from covplan.planners._detours import detours, reroute
from covplan.planners._legs import Tours
from covplan.planners._reach import reachable_nodes
from covplan.planners._tour import node_rank

__all__ = ["GRID_CANDIDATES", "REROUTE_MAX_WALK", "grid_team_walks"]

#: At most this many candidates (the start walks' valuable nodes always among them).
GRID_CANDIDATES = 300
#: Walks of at most this many nodes are re-routed (as the single-flight ``lookahead``'s).
REROUTE_MAX_WALK = 200


def grid_team_walks(
    G: nx.Graph,
    bases: Sequence[Node],
    ends: Sequence[Node],
    lims: Sequence[float],
    walks: Sequence[Sequence[Node]],
    *,
    seed: int = 0,
    iterations: int = 1000,
    max_candidates: int = GRID_CANDIDATES,
) -> list[list[Node]]:
    """Walks of the team search on an undirected sparse ``G``, started from ``walks``' targets.

    Parameters
    ----------
    G
        Undirected graph with node ``importance`` and edge ``energy`` (> 0).
    bases, ends, lims
        Per vehicle: where it takes off and lands (the base: a closed walk),
        and its budget (battery less reserve).
    walks
        Per vehicle, a valid walk from its base to its end within its budget.
    seed, iterations
        Of :func:`covplan._fleet_op.solve_team`.
    max_candidates
        At most this many candidates (more when the walks hold more valuable nodes).

    Returns
    -------
    list of list
        One walk per vehicle, from its base to its end within its budget.

    Examples
    --------
    Two vehicles at the middle of a corridor; the search sends one each way:

    >>> from covplan import grid_from_dims, set_importance
    >>> G = set_importance(grid_from_dims(1, 5), [[5, 1, 0, 1, 5]])
    >>> grid_team_walks(G, [(0, 2)] * 2, [(0, 2)] * 2, [4, 4], [[(0, 2)], [(0, 2)]])
    [[(0, 2), (0, 1), (0, 0), (0, 1), (0, 2)], [(0, 2), (0, 3), (0, 4), (0, 3), (0, 2)]]
    """
    rank = node_rank(G.nodes)
    imp = {v: float(x) for v, x in G.nodes(data="importance")}
    fixed = set(bases) | set(ends)
    cands = _candidates(G, bases, ends, lims, walks, rank, imp, fixed, max_candidates)
    top = float(max(lims, default=0.0))
    ports = list(dict.fromkeys([*bases, *ends]))
    tours = Tours(G, ports[0], top, [*ports[1:], *cands], rank, imp)
    index, D = tours.matrix()
    D = np.minimum(D, D.T)  # one leg each way (sums in either order)
    D = np.where(np.isfinite(D), D, 2.0 * top + 1.0)
    np.fill_diagonal(D, 0.0)
    nodes = list(index)
    prize = np.array([0.0 if v in fixed else imp[v] for v in nodes])
    lim = np.asarray(lims, dtype=float)
    b = [index[v] for v in bases]
    e = [index[v] for v in ends]
    cand_idx = [index[v] for v in cands]
    starts = start_routes(walks, index, cand_idx, b, e, D, lim)
    routes = solve_team(D, prize, lim, starts, cand_idx, seed=seed, iterations=iterations)
    out = [tours.walk([nodes[i] for i in route]) for route in routes]
    pairs = max((d for _, d in G.degree()), default=0) <= 8
    for k in range(len(out)):  # leftover battery: cells no other walk sees
        others = {v for j, w in enumerate(out) if j != k for v in w}
        own = {v: (0.0 if v in others else x) for v, x in imp.items()}
        walk = detours(G, out[k], float(lim[k]), rank, own, pairs=pairs)
        if pairs and len(walk) <= REROUTE_MAX_WALK:
            walk = reroute(G, walk, float(lim[k]), rank, own)
            walk = detours(G, walk, float(lim[k]), rank, own)
        out[k] = walk
    adj = G.adj
    for w, cap in zip(out, lim, strict=True):  # (legs summed in another order than D's)
        used = sum(float(adj[a][c].get("energy", 1.0)) for a, c in itertools.pairwise(w))
        if used > cap + 1e-9 * max(1.0, cap):
            return [list(w) for w in walks]
    return out


def _candidates(
    G: nx.Graph,
    bases: Sequence[Node],
    ends: Sequence[Node],
    lims: Sequence[float],
    walks: Sequence[Sequence[Node]],
    rank: dict[Node, int],
    imp: dict[Node, float],
    fixed: set[Node],
    most: int,
) -> list[Node]:
    """The walks' valuable nodes, then the most important within some vehicle's reach."""
    on = list(dict.fromkeys(v for w in walks for v in w if v not in fixed and imp[v] > 0))
    span: dict[Node, float] = {}  # the least dist(base, v) + dist(v, end) over the vehicles
    for base, end, lim in zip(bases, ends, lims, strict=True):
        d_from, d_to = reachable_nodes(G, base, float(lim), None if end == base else end)
        for v, x in d_from.items():
            s = x + d_to[v]
            if s < span.get(v, math.inf):
                span[v] = s
    rest = [v for v in span if v not in fixed and imp[v] > 0]
    rest.sort(key=lambda v: (-imp[v], span[v], rank[v]))
    have = set(on)
    more = [v for v in rest if v not in have][: max(0, most - len(on))]
    return on + more
