"""Exact search over the walks of a short flight: labels with dominance and an upper bound.

Interface (``lookahead`` calls :func:`improve_walk` on short flights):
:func:`short_flight` ``(G, base, budget, d_to, imp, rank) -> bool``
says whether a flight is short enough for the search (at most
:data:`MAX_MOVES` moves of the cheapest edge, at most :data:`MAX_REACH`
nodes within reach); :func:`best_walk` ``(G, base, budget, d_to, imp, rank,
incumbent) -> (walk, proven)`` returns a closed walk from ``base`` within
``budget`` whose reward (importance of its distinct nodes) is the largest
there is — at least ``incumbent``'s, which it returns when nothing collects
strictly more — and whether the search finished (``proven``: no walk
collects more) within :data:`MAX_LABELS` expanded labels. It works on Graphs
and DiGraphs (it follows arcs ``u -> w`` with their own energies) and
imports no planner. :func:`improve_walk` ``(...same..., walk, tour) ->
(walk, tour)`` is :func:`best_walk` started from ``walk``: the same pair
when nothing collects more, else the better walk and the tour of its
valuable nodes in visiting order (``[base, ..., base]``).

A label is a walk from the base: its node, the energy used and the set of
valuable nodes (importance > 0, within reach) it has visited, a bit mask.
Labels are expanded depth first along every arc after which the base can
still be reached (``energy + d_to[w] <= budget``). A label is dropped when

* another label at the same node with the same visited set used no more
  energy (dominance), or
* its upper bound — its reward plus the largest importances of the
  unvisited valuable nodes that a walk with the energy left can still visit
  and bring home (``d(node, v) + d_to[v] <=`` energy left), at most as many
  as the moves left — does not beat the best walk found so far.

The search is exact when it finishes: every walk that collects more than
the incumbent extends a label that was never dropped. Tie-break: arcs are
tried in the order of the importance they add (largest first), then the
node order ``rank``; the first walk found with the largest reward is kept,
so the same inputs give the same walk.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping, Sequence

import networkx as nx
import numpy as np

from covplan._paths import TOL, distances_to
from covplan._types import Node

__all__ = ["MAX_LABELS", "MAX_MOVES", "MAX_REACH", "best_walk", "improve_walk", "short_flight"]

#: Longest flight (moves of the cheapest positive edge) searched.
MAX_MOVES = 40
#: Largest reach (nodes) searched.
MAX_REACH = 400
#: Labels expanded at most; past this the best walk found so far is returned, unproven.
MAX_LABELS = 60_000


def _moves(G: nx.Graph, reach: Sequence[Node], budget: float) -> float:
    energies = [float(e) for _, _, e in G.subgraph(reach).edges(data="energy")]
    positive = [e for e in energies if e > 0]
    if len(positive) < len(energies):
        return math.inf  # free moves: no bound on the length of a walk
    return budget / min(positive) if positive else 0.0


def short_flight(
    G: nx.Graph,
    base: Node,
    budget: float,
    d_to: Mapping[Node, float],
) -> bool:
    """Whether the flight is short enough for :func:`best_walk` (moves and reach).

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> from covplan.planners._reach import reachable_nodes
    >>> G = grid_from_dims(15, 15)
    >>> short_flight(G, (7, 7), 20, reachable_nodes(G, (7, 7), 20)[1])
    True
    >>> short_flight(G, (7, 7), 60, reachable_nodes(G, (7, 7), 60)[1])
    False
    """
    if len(d_to) > MAX_REACH:
        return False
    return _moves(G, list(d_to), budget) <= MAX_MOVES + 1e-9


def _reward(imp: Mapping[Node, float], walk: Sequence[Node]) -> float:
    return float(sum(imp[v] for v in set(walk)))


def best_walk(
    G: nx.Graph,
    base: Node,
    budget: float,
    d_to: Mapping[Node, float],
    imp: Mapping[Node, float],
    rank: Mapping[Node, int],
    incumbent: Sequence[Node],
    *,
    max_labels: int = MAX_LABELS,
    end: Node | None = None,
) -> tuple[list[Node], bool]:
    """The closed walk within ``budget`` that collects the most, and whether that is proven.

    Parameters
    ----------
    G
        Graph or DiGraph with edge ``energy``.
    base
        Start and end of the walk.
    budget
        Energy of the walk (``battery - reserve``).
    d_to
        Least energy to ``base`` (to ``end`` when given) of every node within
        reach (as from :func:`covplan.planners._reach.reachable_nodes`).
    imp, rank
        Importance and tie-break rank of every node.
    incumbent
        A closed walk within ``budget`` (e.g. ``[base]``); returned unless a
        walk collects strictly more.
    max_labels
        Labels expanded at most.
    end
        The end of a one-way walk (``None``: ``base``, a closed walk); the
        incumbent must end there too.

    Returns
    -------
    tuple
        ``(walk, proven)``.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> from covplan.importance import set_importance
    >>> from covplan.planners._reach import reachable_nodes
    >>> G = set_importance(grid_from_dims(2, 3), [[0, 5, 1], [1, 0, 9]])
    >>> d_to = reachable_nodes(G, (0, 0), 6)[1]
    >>> imp = dict(G.nodes(data="importance"))
    >>> best_walk(G, (0, 0), 6, d_to, imp, {v: i for i, v in enumerate(sorted(G))}, [(0, 0)])
    ([(0, 0), (0, 1), (0, 2), (1, 2), (1, 1), (1, 0), (0, 0)], True)
    """
    lim = budget + TOL * max(1.0, budget)
    home = base if end is None else end
    reach = sorted(d_to, key=lambda v: rank[v])
    valuable = [v for v in reach if v != base and imp[v] > 0]
    valuable.sort(key=lambda v: (-imp[v], rank[v]))
    bit = {v: 1 << i for i, v in enumerate(valuable)}
    where = {v: i for i, v in enumerate(valuable)}
    vimp = np.array([imp[v] for v in valuable], dtype=float)
    vto = np.array([d_to[v] for v in valuable], dtype=float)
    # dist[u][i]: least energy from u to valuable node i (searches towards each valuable node)
    index = {u: j for j, u in enumerate(reach)}
    dist = np.full((len(reach), len(valuable)), math.inf)
    for i, v in enumerate(valuable):
        for u, d in distances_to(G, v, cutoff=budget).items():
            j = index.get(u)
            if j is not None:
                dist[j, i] = d
    energies = [float(e) for _, _, e in G.subgraph(reach).edges(data="energy")]
    e0 = min((e for e in energies if e > 0), default=math.inf)
    succ: dict[Node, list[tuple[Node, float]]] = {}
    for u in reach:
        arcs = [(w, float(data["energy"])) for w, data in G.adj[u].items() if w in d_to]
        arcs.sort(key=lambda a: (-imp[a[0]], rank[a[0]]))
        succ[u] = arcs
    best = list(incumbent)
    best_val = _reward(imp, best)
    seen: dict[tuple[Node, int], float] = {}
    path: list[Node] = [base]
    visited = np.zeros(len(valuable), dtype=bool)
    expanded = 0
    exhausted = False

    def bound(u: Node, left: float, value: float) -> float:
        k = len(valuable) if math.isinf(e0) else int(left / e0 + 1e-9)
        if k <= 0 or not len(valuable):
            return value
        ok = ~visited & (dist[index[u]] + vto <= left + TOL * max(1.0, budget))
        return value + float(vimp[ok][:k].sum())

    def extend(u: Node, used: float, mask: int, value: float) -> None:
        nonlocal best, best_val, expanded, exhausted
        if u == home and value > best_val + 1e-9:
            best, best_val = list(path), value
        expanded += 1
        if expanded > max_labels:
            exhausted = True
            return
        for w, e in succ[u]:
            if exhausted:
                return
            used_w = used + e
            if used_w + d_to[w] > lim:
                continue
            b = bit.get(w, 0)
            fresh = b and not mask & b
            mask_w = mask | b
            key = (w, mask_w)
            if seen.get(key, math.inf) <= used_w:
                continue
            seen[key] = used_w
            value_w = value + (imp[w] if fresh else 0.0)
            if fresh:
                visited[where[w]] = True
            if bound(w, budget - used_w, value_w) > best_val + 1e-9:
                path.append(w)
                extend(w, used_w, mask_w, value_w)
                path.pop()
            if fresh:
                visited[where[w]] = False

    value0 = imp[base]
    seen[(base, 0)] = 0.0
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 10 * len(reach) + 1000))
    try:
        extend(base, 0.0, 0, value0)
    finally:
        sys.setrecursionlimit(limit)
    return best, not exhausted


def improve_walk(
    G: nx.Graph,
    base: Node,
    budget: float,
    d_to: Mapping[Node, float],
    imp: Mapping[Node, float],
    rank: Mapping[Node, int],
    walk: Sequence[Node],
    tour: Sequence[Node],
    end: Node | None = None,
) -> tuple[list[Node], list[Node]]:
    """:func:`best_walk` from ``walk`` and its tour: ``(walk, tour)`` unchanged, or a better walk.

    The tour of a better walk is its valuable nodes in visiting order, base
    first and last (``end`` last for a one-way walk to ``end``).

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> from covplan.importance import set_importance
    >>> from covplan.planners._reach import reachable_nodes
    >>> G = set_importance(grid_from_dims(1, 4), [[0, 1, 0, 7]])
    >>> d_to = reachable_nodes(G, (0, 0), 6)[1]
    >>> imp = dict(G.nodes(data="importance"))
    >>> improve_walk(G, (0, 0), 6, d_to, imp, {v: v[1] for v in G}, [(0, 0)], [(0, 0)])[1]
    [(0, 0), (0, 1), (0, 3), (0, 0)]
    """
    best, _ = best_walk(G, base, budget, d_to, imp, rank, walk, end=end)
    if best == list(walk):
        return best, list(tour)
    home = base if end is None else end
    valuable = [v for v in dict.fromkeys(best) if v not in (base, home) and imp[v] > 0]
    return best, [base, *valuable, home]
