"""Helpers shared by the optimal and lookahead planners: node order and Euler tours.

The node order is the sort order of the node keys (``sorted(G)``); graphs
whose keys do not compare (mixed types) fall back to the order of ``repr``.
Every tie in these planners is broken by this order.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import networkx as nx

from covplan._types import Node

__all__ = ["euler_walk", "node_rank"]


def node_rank(nodes: Iterable[Node]) -> dict[Node, int]:
    """Rank of every node in the stated order (sort order, else ``repr`` order).

    Examples
    --------
    >>> node_rank([(1, 0), (0, 2), (0, 1)])
    {(0, 1): 0, (0, 2): 1, (1, 0): 2}
    """
    nodes = list(nodes)
    try:
        ordered = sorted(nodes)  # type: ignore[type-var]
    except TypeError:
        ordered = sorted(nodes, key=repr)
    return {n: i for i, n in enumerate(ordered)}


def euler_walk(
    G: nx.Graph,
    base: Node,
    multiplicity: Mapping[tuple[Node, Node], int],
    rank: Mapping[Node, int] | None = None,
    end: Node | None = None,
) -> list[Node]:
    """A closed Euler walk from ``base`` (a trail to ``end``) using edges ``multiplicity`` times.

    Hierholzer's algorithm; at every node the walk leaves by the smallest
    neighbour (in ``rank`` order) that still has an unused copy of its edge,
    so the result is deterministic. For an undirected ``G`` a key ``(u, v)``
    stands for the edge either way; for a DiGraph it is the arc ``u -> v``.
    The multiset must be connected to ``base`` and have even degrees (balanced
    in/out degrees for a DiGraph); an empty multiset gives ``[base]``. With
    ``end`` (a one-way walk) ``base`` and ``end`` have odd degrees instead
    (one more arc out of ``base``, one more into ``end``), and the walk is
    the Euler trail from ``base``, which ends at ``end``.

    Examples
    --------
    >>> G = nx.path_graph(3)
    >>> euler_walk(G, 0, {(0, 1): 2, (1, 2): 2})
    [0, 1, 2, 1, 0]
    >>> euler_walk(G, 0, {(0, 1): 1, (1, 2): 1}, end=2)
    [0, 1, 2]
    """
    if rank is None:
        rank = node_rank(G.nodes)
    directed = G.is_directed()
    adj: dict[Node, dict[Node, int]] = {}
    for (u, v), k in multiplicity.items():
        k = int(k)
        if k <= 0:
            continue
        adj.setdefault(u, {})
        adj[u][v] = adj[u].get(v, 0) + k
        if not directed:
            adj.setdefault(v, {})
            adj[v][u] = adj[v].get(u, 0) + k
    stack = [base]
    circuit: list[Node] = []
    while stack:
        u = stack[-1]
        nbrs = adj.get(u)
        if nbrs:
            v = min(nbrs, key=rank.__getitem__)
            nbrs[v] -= 1
            if nbrs[v] == 0:
                del nbrs[v]
            if not directed:
                back = adj[v]
                back[u] -= 1
                if back[u] == 0:
                    del back[u]
            stack.append(v)
        else:
            circuit.append(stack.pop())
    circuit.reverse()
    if any(adj.values()):
        msg = "the edge multiset is not connected to the base; it has no closed walk from it"
        raise ValueError(msg)
    if end is not None and circuit[-1] != end:
        msg = f"the edge multiset has no Euler trail from {base!r} to end={end!r}"
        raise ValueError(msg)
    return circuit
