"""The reach of a flight: the nodes a walk within the budget can visit.

Interface: :func:`reachable_nodes` ``(G, base, budget, end=None) -> (d_from,
d_to)``, the least energy from ``base`` and to the landing node (``end``, by
default ``base``: a closed flight) of every node ``v`` with ``d_from[v] +
d_to[v] <= budget`` (one bounded search each way through
:mod:`covplan._paths`; one search on an undirected graph when the flight is
closed), and :func:`check_end` ``(G, base, end, budget) -> end or None``,
which refuses a landing node the budget cannot reach. Used by every planner
that plans on the reach (``lookahead``, ``optimal``, ``auto``); it imports no
planner.
"""

from __future__ import annotations

import networkx as nx

from covplan._errors import InfeasibleError
from covplan._paths import TOL, distances_from, distances_to
from covplan._types import Node

__all__ = ["check_end", "reachable_nodes"]


def reachable_nodes(
    G: nx.Graph, base: Node, budget: float, end: Node | None = None
) -> tuple[dict[Node, float], dict[Node, float]]:
    """Find the nodes a walk ``base -> end`` within ``budget`` can visit, with their distances.

    Parameters
    ----------
    G
        Graph (or DiGraph) with edge ``energy``.
    base
        The node the walk starts at.
    budget
        Energy of the walk (``battery - reserve``).
    end
        The node it ends at (``None``: ``base``, a closed walk). On a DiGraph
        ``d_to`` is searched on the reversed arcs.

    Returns
    -------
    tuple of dict
        ``(d_from, d_to)`` (from ``base``, to ``end``) restricted to the nodes
        ``v`` with ``d_from[v] + d_to[v] <= budget``.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> d_from, d_to = reachable_nodes(grid_from_dims(1, 5), (0, 0), 4)
    >>> sorted(d_from)
    [(0, 0), (0, 1), (0, 2)]
    >>> d_from, d_to = reachable_nodes(grid_from_dims(1, 5), (0, 0), 4, end=(0, 4))
    >>> sorted(d_from), d_to[(0, 1)]
    ([(0, 0), (0, 1), (0, 2), (0, 3), (0, 4)], 3.0)
    """
    d_from = distances_from(G, base, cutoff=budget)
    if end is None or end == base:
        d_to = distances_to(G, base, cutoff=budget) if G.is_directed() else d_from
    else:
        d_to = distances_to(G, end, cutoff=budget)
    lim = budget + TOL * max(1.0, budget)
    keep = [v for v in d_from if v in d_to and d_from[v] + d_to[v] <= lim]
    return {v: d_from[v] for v in keep}, {v: d_to[v] for v in keep}


def check_end(G: nx.Graph, base: Node, end: Node | None, budget: float) -> Node | None:
    """The landing node of a one-way flight, or ``None`` for a closed one.

    Parameters
    ----------
    G
        Graph (or DiGraph) with edge ``energy``; ``base`` and ``end`` are
        nodes of it (checked before).
    base
        Where the flight takes off.
    end
        Where it lands (``None`` or ``base``: back at the base).
    budget
        Energy of the flight (``battery - reserve``).

    Returns
    -------
    Node or None
        ``None`` when the flight is closed (``end`` is ``None`` or ``base``),
        else ``end``.

    Raises
    ------
    InfeasibleError
        No walk from ``base`` reaches ``end`` within ``budget`` (the message
        gives the least energy it needs).

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> G = grid_from_dims(1, 5)
    >>> check_end(G, (0, 0), (0, 0), 4) is None, check_end(G, (0, 0), (0, 4), 4)
    (True, (0, 4))
    >>> check_end(G, (0, 0), (0, 4), 3)
    Traceback (most recent call last):
    ...
    covplan._errors.InfeasibleError: end=(0, 4) cannot be reached from base=(0, 0) ...
    """
    if end is None or end == base:
        return None
    lim = budget + TOL * max(1.0, budget)
    if end in distances_from(G, base, cutoff=lim):
        return end
    need = distances_from(G, base).get(end)  # only to say how far it is
    if need is None:
        msg = (
            f"end={end!r} cannot be reached from base={base!r}: no walk of the graph leads "
            "there; pass an end connected to the base"
        )
        raise InfeasibleError(msg)
    if need > lim:
        msg = (
            f"end={end!r} cannot be reached from base={base!r} within battery - reserve = "
            f"{budget:g} (the least energy to get there is {need:g}); pass a larger battery, "
            "a smaller reserve or a nearer end"
        )
        raise InfeasibleError(msg)
    return end
