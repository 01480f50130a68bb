"""Planners and the one entry point :func:`plan_coverage`.

Each method lives in its own module and is registered in :data:`METHODS` as
``"module:function"``; a planner function has the signature
``planner(G, base, battery, *, reserve, end=None, **params) -> Plan`` and
receives inputs already validated by :func:`plan_coverage` (``end`` is
``None`` for a closed flight, else a landing node other than ``base`` that the
battery reaches).
"""

from __future__ import annotations

import importlib
from collections.abc import Hashable
from typing import Any

import networkx as nx

from covplan import _csgraph
from covplan._errors import CovplanInputError
from covplan._validate import check_battery, check_graph, check_node, did_you_mean
from covplan.plan import Plan
from covplan.planners._params import check_keywords, keyword_names, takes_any_keyword
from covplan.planners._reach import check_end
from covplan.visits import discounted

__all__ = ["METHODS", "plan_coverage", "refresh"]

#: Registered planning methods: name -> "module:function".
METHODS: dict[str, str] = {
    "paper": "covplan.planners.paper:plan_paper",
    "optimal": "covplan.planners.optimal:plan_optimal",
    "lookahead": "covplan.planners.lookahead:plan_lookahead",
    "auto": "covplan.planners.auto:plan_auto",
}


def _resolve(method: str) -> Any:
    if method not in METHODS:
        hint = did_you_mean(str(method), METHODS)
        msg = f"method={method!r} is not a planning method; choose one of {sorted(METHODS)}{hint}"
        raise CovplanInputError(msg)
    mod, func = METHODS[method].split(":")
    return getattr(importlib.import_module(mod), func)


def plan_coverage(
    G: nx.Graph,
    base: Hashable,
    battery: float,
    *,
    method: str = "auto",
    reserve: float = 0.0,
    end: Hashable | None = None,
    visited: Any = None,
    revisit_after: float | None = None,
    now: float | None = None,
    progress: bool = False,
    **params: Any,
) -> Plan:
    """Plan a flight from ``base`` that fits the battery: closed, or one-way to ``end``.

    Parameters
    ----------
    G
        Graph whose nodes carry ``importance`` and edges ``energy`` (a covplan
        grid, or any networkx graph such as a complete graph). Never mutated.
    base
        The node the flight starts at (and ends at, unless ``end`` is given).
    battery
        Starting battery, in the units of the edges' ``energy``.
    method
        The planner (see :data:`METHODS`): ``"paper"`` (the seed paper's
        one-step planner), ``"lookahead"`` (whole-tour orienteering
        heuristic, never worse than ``paper``), ``"optimal"`` (exact MILP,
        HiGHS; ``time_limit``, ``mip_gap``, ``solver="scip"`` for SCIP's
        branch-and-cut) or ``"auto"`` (default):
        ``optimal`` with SCIP (HiGHS when PySCIPOpt does not import) and a
        10 s limit when the reach (nodes ``v`` with
        ``dist(base, v) + dist(v, end) <= battery - reserve``) has <= 250
        nodes and <= 600 edges and the flight is <= 40 moves of the cheapest
        edge, else ``lookahead`` (see :mod:`covplan.planners.auto`).
    reserve
        Energy that must remain at landing.
    end
        Where the flight lands: ``None`` (default) or ``base`` for a closed
        flight back to the base (the plans are exactly those of a closed
        flight), another node for a one-way flight to a recovery site. Every
        method then plans a walk ``base -> ... -> end``: ``paper``'s safe
        return rule becomes "always able to reach ``end``", the other
        methods plan on the nodes ``v`` with ``dist(base, v) + dist(v, end)
        <= battery - reserve`` (on a DiGraph the distances to ``end``
        follow the arcs).
    visited, revisit_after, now
        Visit state (:mod:`covplan.visits`): the nodes already seen (an
        iterable of nodes, a mapping node -> last visit time, a Plan or
        FleetPlan, or ``True`` for G's ``last_visit`` marks) are worth
        nothing this time; with ``revisit_after=T`` a node's importance
        returns as ``importance × min(1, (now − last_visit) / T)``, ``now``
        by default one time unit after the latest visit. The plan is made
        and scored on that effective importance (``G`` is not modified).
    progress
        Show a :mod:`tqdm` progress bar of the search on stderr when the plan
        runs longer than two seconds (``lookahead``, and ``auto`` when it runs
        ``lookahead``; the other methods show none). It never changes the plan.
    **params
        The method's own parameters, and for every method the scoring
        keywords of :func:`covplan.evaluate` — ``revisit_penalty``,
        ``unspent_penalty`` and ``alpha`` — with which ``plan.metrics`` is
        scored (``optimal`` also optimises them with
        ``objective="paper_score"``).
        ``lookahead`` and ``auto`` also take
        ``deadline=`` (seconds of wall clock: the best plan found by then,
        never worse than ``paper``'s; machine-dependent, while without it the
        same inputs give the same plan).

    Returns
    -------
    Plan
        The walk (closed, or ending at ``end``: ``plan.end``) and how it
        scores (``plan.metrics``, on the effective importance when
        ``visited`` is given).

    Raises
    ------
    CovplanInputError
        Bad battery/reserve/method, or a parameter the method does not take
        (the message names it, the method and its parameters);
        :class:`NodeNotInGraphError` for a base or end not
        in G; :class:`GraphSchemaError` for missing or negative attributes.
    InfeasibleError
        ``end`` cannot be reached from ``base`` within ``battery - reserve``.

    Examples
    --------
    A corridor of five cells with one valuable cell at the far end; a battery
    of 8 moves reaches it and comes back:

    >>> from covplan import grid_from_dims, set_importance
    >>> G = set_importance(grid_from_dims(1, 5), [[0, 1, 1, 1, 100]])
    >>> plan = plan_coverage(G, (0, 0), 8, method="paper")
    >>> plan.walk[0] == plan.walk[-1] == (0, 0), plan.metrics.reward
    (True, 103.0)
    >>> plan_coverage(G, (0, 0), 6, method="optimal").metrics.reward
    3.0

    The same flight again, once the first one has been seen:

    >>> plan_coverage(G, (0, 0), 8, method="paper", visited=plan).metrics.reward
    0.0

    A one-way flight landing at the far end, 4 moves away:

    >>> one_way = plan_coverage(G, (0, 0), 4, method="paper", end=(0, 4))
    >>> one_way.walk[-1], one_way.metrics.reward
    ((0, 4), 103.0)
    """
    check_graph(G)
    base = check_node(G, base)
    if end is not None:
        end = check_node(G, end, "end")
    b, r = check_battery(battery, reserve)
    planner = _resolve(method)
    if not takes_any_keyword(planner):  # those with **params check their own
        check_keywords(method, params, keyword_names(planner))
    end = check_end(G, base, end, b - r)
    G = discounted(G, visited, revisit_after=revisit_after, now=now)
    if progress and (method == "auto" or "progress" in keyword_names(planner)):
        params["progress"] = True
    if end is not None:
        params["end"] = end
    return planner(G, base, b, reserve=r, **params)


def refresh(G: nx.Graph) -> nx.Graph:
    """Make the planners see edits made to ``G``'s attribute dicts in place.

    The planners keep an array view of each graph's edge energies (built
    once, reused by every plan on that graph). It is rebuilt by itself after
    every change made through networkx's API (``add_*``, ``remove_*``,
    ``nx.set_edge_attributes``, ``nx.set_node_attributes``), but not after an
    assignment into an edge's attribute dict such as
    ``G.edges[u, v]["energy"] = 2.0``, which nothing can see: call
    ``refresh(G)`` after such edits (or make them with
    ``nx.set_edge_attributes``).

    Parameters
    ----------
    G
        The graph whose attributes were edited.

    Returns
    -------
    networkx.Graph
        ``G`` itself, so that calls chain.

    Examples
    --------
    >>> from covplan import grid_from_dims, set_importance
    >>> G = set_importance(grid_from_dims(1, 3), [[0, 1, 5]])
    >>> plan_coverage(G, (0, 0), 4, method="paper").metrics.reward
    6.0
    >>> G.edges[(0, 1), (0, 2)]["energy"] = 3.0  # in place: the planners cannot see it...
    >>> plan_coverage(refresh(G), (0, 0), 4, method="paper").metrics.reward  # ...until now
    1.0
    """
    _csgraph.invalidate(G)
    return G
