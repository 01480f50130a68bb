"""Visit state: what earlier flights have seen, and what it is worth now.

:func:`mark_visited` writes the node attributes ``visits`` (int, the number of
flights that saw the cell) and ``last_visit`` (the time of the latest of
them) into ``G``. A node that no flight has seen carries neither.

:func:`covplan.plan_coverage` and :func:`covplan.plan_fleet` take
``visited=`` and ``revisit_after=``: a node already seen is worth nothing this
time, or, for persistent monitoring with ``revisit_after=T``, its importance
comes back linearly with the time since its last visit::

    importance × min(1, (now − last_visit) / T)

so a cell seen ``T`` time units ago (or longer) is worth its full importance
again, one seen just now nothing. ``now`` defaults to one time unit after the
latest visit (the next day, with :func:`mark_visited`'s default counter).
The time unit is the caller's (days, hours, sortie numbers): only
differences of times are used.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable, Mapping
from typing import Any

import networkx as nx

from covplan._errors import CovplanInputError, NodeNotInGraphError
from covplan._types import Node
from covplan._validate import check_is_graph, check_number

__all__ = ["mark_visited", "visit_times"]


def _walks_of(plan_or_fleet: Any) -> list[tuple[Node, ...]]:
    """The walks of a Plan (one) or a FleetPlan (one per vehicle)."""
    if hasattr(plan_or_fleet, "plans"):
        return [tuple(p.walk) for p in plan_or_fleet.plans]
    if hasattr(plan_or_fleet, "walk"):
        return [tuple(plan_or_fleet.walk)]
    msg = (
        f"plan_or_fleet={plan_or_fleet!r} is neither a Plan nor a FleetPlan; "
        "pass the result of covplan.plan_coverage or covplan.plan_fleet"
    )
    raise CovplanInputError(msg)


def _latest(G: nx.Graph) -> float | None:
    times = [float(t) for _, t in G.nodes(data="last_visit") if t is not None]
    return max(times) if times else None


def mark_visited(G: nx.Graph, plan_or_fleet: Any, *, time: float | None = None) -> nx.Graph:
    """Record in ``G`` the cells a flight (or a fleet's flights) saw.

    Every distinct node of each walk gets ``visits`` incremented by one per
    flight that saw it (a cell flown over twice by one flight counts once)
    and ``last_visit = time``. Written in place, in bulk.

    Parameters
    ----------
    G
        The graph the plan was made on (the caller's; modified in place).
    plan_or_fleet
        A :class:`covplan.Plan` or a :class:`covplan.FleetPlan`.
    time
        When the flights were flown, in the caller's unit (days, hours,
        sortie numbers). ``None``: a counter, one more than the latest
        ``last_visit`` in ``G`` (1 on a graph never marked), so successive
        calls mark days 1, 2, 3...

    Returns
    -------
    networkx.Graph
        ``G`` itself.

    Raises
    ------
    CovplanInputError
        ``plan_or_fleet`` is not a plan; ``time`` is not a finite number.
    NodeNotInGraphError
        A node of a walk is not in ``G``.

    Examples
    --------
    >>> from covplan import grid_from_dims, plan_coverage, set_importance
    >>> G = set_importance(grid_from_dims(1, 4), [[0, 1, 1, 100]])
    >>> plan = plan_coverage(G, (0, 0), 2, method="paper")
    >>> cell = mark_visited(G, plan).nodes[(0, 1)]
    >>> cell["visits"], cell["last_visit"]
    (1, 1.0)
    >>> mark_visited(G, plan).nodes[(0, 1)]["visits"], G.nodes[(0, 1)]["last_visit"]
    (2, 2.0)
    """
    check_is_graph(G, "mark_visited")
    walks = _walks_of(plan_or_fleet)
    if time is None:
        latest = _latest(G)
        t = 1.0 if latest is None else latest + 1.0
    else:
        t = check_number(time, "time", minimum=None, meaning="when the flights were flown")
    counts: dict[Node, int] = {}
    for walk in walks:
        for n in dict.fromkeys(walk):
            counts[n] = counts.get(n, 0) + 1
    for n in counts:
        if n not in G:
            msg = f"node {n!r} of the plan is not in G; mark the graph the plan was made on"
            raise NodeNotInGraphError(msg)
    visits = {n: int(G.nodes[n].get("visits", 0)) + c for n, c in counts.items()}
    nx.set_node_attributes(G, visits, "visits")
    nx.set_node_attributes(G, dict.fromkeys(counts, t), "last_visit")
    return G


def visit_times(G: nx.Graph) -> dict[Node, float]:
    """The nodes of ``G`` that a flight has seen, with their ``last_visit``.

    Parameters
    ----------
    G
        A graph marked by :func:`mark_visited`.

    Returns
    -------
    dict
        Node -> last visit time (empty on a graph never marked).

    Examples
    --------
    >>> from covplan import grid_from_dims, plan_coverage
    >>> G = grid_from_dims(1, 3)
    >>> visit_times(mark_visited(G, plan_coverage(G, (0, 0), 2, method="paper"), time=5))
    {(0, 0): 5.0, (0, 1): 5.0}
    """
    check_is_graph(G, "visit_times")
    return {n: float(t) for n, t in G.nodes(data="last_visit") if t is not None}


def _visited_times(G: nx.Graph, visited: Any) -> dict[Node, float | None]:
    """``visited=`` as node -> last visit time (None: time unknown)."""
    if visited is True:
        return dict(visit_times(G))
    if hasattr(visited, "plans") or hasattr(visited, "walk"):
        return {n: None for w in _walks_of(visited) for n in w}
    if isinstance(visited, Mapping):
        out: dict[Node, float | None] = {}
        for n, t in visited.items():
            out[n] = check_number(t, f"visited[{n!r}]", minimum=None, meaning="a last-visit time")
    elif isinstance(visited, Iterable) and not isinstance(visited, str | bytes):
        out = dict.fromkeys(visited)
    else:
        msg = (
            f"visited={visited!r} is not a set of nodes; pass an iterable of nodes, a mapping "
            "node -> last visit time, a Plan or FleetPlan, or True (read G's 'last_visit')"
        )
        raise CovplanInputError(msg)
    for n in out:
        if not isinstance(n, Hashable) or n not in G:
            msg = f"visited node {n!r} is not in G; pass nodes of the graph being planned on"
            raise NodeNotInGraphError(msg)
    return out


def discounted(
    G: nx.Graph,
    visited: Any,
    *,
    revisit_after: float | None = None,
    now: float | None = None,
) -> nx.Graph:
    """A copy of ``G`` whose importance is what it is worth given ``visited`` (module doc).

    ``G`` itself is returned when ``visited`` is ``None``.

    Examples
    --------
    >>> from covplan import grid_from_dims, set_importance
    >>> G = set_importance(grid_from_dims(1, 3), [[4, 4, 4]])
    >>> H = discounted(G, {(0, 1): 1.0, (0, 2): 2.0}, revisit_after=4, now=3)
    >>> [H.nodes[n]["importance"] for n in sorted(H)], G.nodes[(0, 1)]["importance"]
    ([4.0, 2.0, 1.0], 4.0)
    """
    if visited is None:
        if revisit_after is not None or now is not None:
            msg = "revisit_after= and now= need visited= (the nodes seen and when)"
            raise CovplanInputError(msg)
        return G
    times = _visited_times(G, visited)
    factor: dict[Node, float] = dict.fromkeys(times, 0.0)
    if revisit_after is not None:
        period = check_number(
            revisit_after, "revisit_after", above=True, meaning="time for importance to return"
        )
        unknown = [n for n, t in times.items() if t is None]
        if unknown:
            msg = (
                f"revisit_after={revisit_after!r} needs last-visit times, but visited gives "
                f"none for {unknown[0]!r}; pass visited=True (G marked by mark_visited) or "
                "a mapping node -> time"
            )
            raise CovplanInputError(msg)
        known = [t for t in times.values() if t is not None]
        if now is None:
            t_now = (max(known) + 1.0) if known else 0.0
        else:
            t_now = check_number(now, "now", minimum=None, meaning="the time of this flight")
        for n, t in times.items():
            assert t is not None
            factor[n] = min(1.0, max(0.0, (t_now - t) / period))
    elif now is not None:
        msg = "now= is only used with revisit_after=; drop it or give revisit_after"
        raise CovplanInputError(msg)
    H = G.copy()
    imp = {n: float(G.nodes[n]["importance"]) * f for n, f in factor.items()}
    nx.set_node_attributes(H, imp, "importance")
    return H
