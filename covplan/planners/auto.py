"""``method="auto"`` (the default): prove the optimum when that is quick, else plan well fast.

The rule (see :func:`auto_choice`): with ``budget = battery - reserve``, the
*reach* is the set of nodes ``v`` with ``dist(base, v) + dist(v, base) <=
budget`` (``dist(v, end)`` for a one-way flight to ``end``), and
``moves = floor(budget / smallest positive edge energy)`` is the longest
flight in moves. When the reach has at most :data:`AUTO_MAX_NODES`
nodes, at most :data:`AUTO_MAX_EDGES` edges, and ``moves <=``
:data:`AUTO_MAX_MOVES`, ``auto`` runs ``method="optimal"`` with the fastest
exact solver that imports (``solver="auto"``: SCIP, a dependency of covplan,
else HiGHS) and a time limit of :data:`AUTO_TIME_LIMIT` seconds and keeps its
plan **only when the optimum is proven**; when the proof does not finish in time it returns the
``method="lookahead"`` plan (not the solver's time-dependent incumbent), so
the same inputs give the same plan however busy the machine is — except right
at the edge, where a proof that takes about the time limit may finish on one
machine and not on another. Otherwise it runs ``method="lookahead"``. Either
way the plan is never worse than ``paper``.
"""

from __future__ import annotations

import inspect
import math
from typing import Any

import networkx as nx

from covplan._types import Node
from covplan.plan import Plan, make_plan
from covplan.planners._params import check_keywords, keyword_names
from covplan.planners._reach import reachable_nodes
from covplan.planners.lookahead import plan_lookahead
from covplan.planners.optimal import optimal_with_heuristic, plan_optimal
from covplan.planners.paper import SCORING

__all__ = [
    "AUTO_MAX_EDGES",
    "AUTO_MAX_MOVES",
    "AUTO_MAX_NODES",
    "AUTO_TIME_LIMIT",
    "auto_choice",
    "plan_auto",
]


#: Largest reach (nodes) for which ``auto`` tries the exact solver.
AUTO_MAX_NODES = 250
#: Largest number of edges within reach for which ``auto`` tries the exact solver.
AUTO_MAX_EDGES = 600
#: Longest flight (in moves of the cheapest edge) for which ``auto`` tries the exact solver.
AUTO_MAX_MOVES = 40
#: Seconds given to the exact solver by ``auto``.
AUTO_TIME_LIMIT = 10.0


def _own(planner: Any, other: Any, params: dict[str, Any]) -> dict[str, Any]:
    """``params`` without those only ``other`` takes (from the two signatures)."""
    mine = inspect.signature(planner).parameters
    theirs = inspect.signature(other).parameters
    return {k: v for k, v in params.items() if k in mine or k not in theirs}


def auto_choice(
    G: nx.Graph, base: Node, battery: float, *, reserve: float = 0.0, end: Node | None = None
) -> str:
    """Choose the method ``auto`` uses on this instance.

    Parameters
    ----------
    G
        Graph with ``energy`` edges.
    base
        The base node.
    battery
        Starting battery (units of ``energy``).
    reserve
        Energy that must be left at landing.
    end
        The landing node of a one-way flight (``None``: ``base``); the reach
        is then the nodes ``v`` with ``dist(base, v) + dist(v, end) <=
        battery - reserve``.

    Returns
    -------
    str
        ``"optimal"`` when the reach, its edges and its moves are within
        :data:`AUTO_MAX_NODES`, :data:`AUTO_MAX_EDGES` and
        :data:`AUTO_MAX_MOVES`, else ``"lookahead"``.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> G = grid_from_dims(15, 15)
    >>> auto_choice(G, (7, 7), 30), auto_choice(G, (7, 7), 60)
    ('optimal', 'lookahead')
    """
    budget = battery - reserve
    d_from, _ = reachable_nodes(G, base, budget, end)
    if len(d_from) > AUTO_MAX_NODES:
        return "lookahead"
    sub = G.subgraph(d_from)
    if sub.number_of_edges() > AUTO_MAX_EDGES:
        return "lookahead"
    energies = [float(e) for _, _, e in sub.edges(data="energy") if float(e) > 0]
    if energies:
        moves = math.floor(budget / min(energies) + 1e-9)
        if moves > AUTO_MAX_MOVES:
            return "lookahead"
    return "optimal"


def plan_auto(
    G: nx.Graph,
    base: Node,
    battery: float,
    *,
    reserve: float = 0.0,
    end: Node | None = None,
    time_limit: float = AUTO_TIME_LIMIT,
    solver: str = "auto",
    **params: Any,
) -> Plan:
    """Run ``optimal`` (short time limit) on small instances, ``lookahead`` on the rest.

    Parameters
    ----------
    G, base, battery, reserve, end
        As for :func:`covplan.plan_coverage` (``end=None``: a closed flight).
    time_limit
        Seconds for the exact solver when it is chosen.
    solver
        The exact solver (see :func:`covplan.planners.optimal.plan_optimal`):
        ``"auto"`` (SCIP when PySCIPOpt imports, else HiGHS), ``"scip"`` or
        ``"highs"``.
    **params
        Passed to the chosen planner; those only ``optimal`` takes
        (``mip_gap``, ``objective`` and its penalties) are left
        out when ``lookahead`` runs, and those only ``lookahead`` takes
        (``seed``, ``iterations``, ``max_candidates``, ``beam_width``,
        ``compare_paper``) when ``optimal`` runs. The scoring keywords
        (``revisit_penalty``, ``unspent_penalty``, ``alpha``) go to both and
        score the returned plan.

    Returns
    -------
    Plan
        ``plan.method == "auto"``; ``plan.info["auto"]`` names the method
        used and the rest of ``plan.info`` is that planner's.

    Raises
    ------
    CovplanInputError
        A parameter that neither ``auto``, ``optimal`` nor ``lookahead`` takes
        (the message names it and ``method='auto'``), or a bad value of one.
    InfeasibleError
        ``end`` cannot be reached within ``battery - reserve``.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> from covplan.importance import set_importance
    >>> G = set_importance(grid_from_dims(1, 4), [[0, 1, 5, 0]])
    >>> p = plan_auto(G, (0, 0), 4)
    >>> p.metrics.reward, p.info["auto"], p.info["status"]
    (6.0, 'optimal', 'optimal')
    """
    check_keywords("auto", params, keyword_names(plan_auto, plan_optimal, plan_lookahead))
    choice = auto_choice(G, base, battery, reserve=reserve, end=end)
    extra: dict[str, Any] = {}
    inner = None
    scoring = {k: v for k, v in params.items() if k in SCORING}
    # the scoring changes no lookahead walk: only lookahead's own search parameters count here
    heur = {k: v for k, v in _own(plan_lookahead, plan_optimal, params).items() if k not in SCORING}
    shared: list[Plan] = []

    def lookahead() -> Plan:
        """The default ``lookahead`` plan: the exact solver's cutoff, and the fallback."""
        if not shared:
            shared.append(plan_lookahead(G, base, battery, reserve=reserve, end=end, **scoring))
        return shared[0]

    if choice == "optimal":
        exact = _own(plan_optimal, plan_lookahead, params)
        inner = optimal_with_heuristic(
            G,
            base,
            battery,
            reserve=reserve,
            end=end,
            time_limit=time_limit,
            solver=solver,
            # with lookahead's defaults the fallback is the solver's own incumbent
            heuristic=None if heur else lookahead,
            **exact,
        )
        if inner.info.get("status") not in ("optimal", "trivial"):
            # determinism: a time-limited incumbent depends on the machine's speed
            extra = {
                "optimal_status": inner.info.get("status"),
                "optimal_gap": inner.info.get("gap"),
            }
            inner, choice = None, "lookahead"
    if inner is None:
        if heur:
            inner = plan_lookahead(G, base, battery, reserve=reserve, end=end, **heur, **scoring)
        else:
            inner = lookahead()
    info = {"auto": choice} | dict(inner.info) | extra
    return make_plan(
        G,
        inner.walk,
        battery=battery,
        reserve=reserve,
        method="auto",
        params={"time_limit": time_limit, "solver": solver} | dict(params),
        targets=inner.targets,
        info=info,
        end=end,
        **scoring,
    )
