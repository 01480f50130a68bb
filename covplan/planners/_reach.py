"""The reach of a closed flight: the nodes a closed walk within the budget can visit.

Interface: :func:`reachable_nodes` ``(G, base, budget) -> (d_from, d_to)``,
the least energy from and to ``base`` of every node ``v`` with
``d_from[v] + d_to[v] <= budget`` (one bounded search each way through
:mod:`covplan._paths`; one search on an undirected graph). Used by every
planner that plans on the reach (``lookahead``, ``optimal``, ``auto``); it
imports no planner.
"""

from __future__ import annotations

import networkx as nx

from covplan._paths import TOL, distances_from, distances_to
from covplan._types import Node

__all__ = ["reachable_nodes"]


def reachable_nodes(
    G: nx.Graph, base: Node, budget: float
) -> tuple[dict[Node, float], dict[Node, float]]:
    """Find the nodes a closed walk within ``budget`` can visit, with their distances.

    Parameters
    ----------
    G
        Graph (or DiGraph) with edge ``energy``.
    base
        The node the closed walk starts and ends at.
    budget
        Energy of the walk (``battery - reserve``).

    Returns
    -------
    tuple of dict
        ``(d_from, d_to)`` restricted to the nodes ``v`` with
        ``d_from[v] + d_to[v] <= budget``.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> d_from, d_to = reachable_nodes(grid_from_dims(1, 5), (0, 0), 4)
    >>> sorted(d_from)
    [(0, 0), (0, 1), (0, 2)]
    """
    d_from = distances_from(G, base, cutoff=budget)
    d_to = distances_to(G, base, cutoff=budget) if G.is_directed() else d_from
    lim = budget + TOL * max(1.0, budget)
    keep = [v for v in d_from if v in d_to and d_from[v] + d_to[v] <= lim]
    return {v: d_from[v] for v in keep}, {v: d_to[v] for v in keep}
