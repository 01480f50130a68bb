"""Which rows of a battery sweep an earlier row's proof of optimality settles.

Used by :func:`covplan.size_battery`. Every row's graph
``apply_energy(G, uav, battery, wind=wind)`` is one graph of move times
``t_e`` (they depend on the airspeed and the wind, not on the battery) with
each move's energy ``P · t_e`` for that row's power ``P``. A closed walk fits
the row's budget ``B`` exactly when its time is at most ``T = B / P``, so
the rows differ only in ``T``: the flights within row ``b``'s budget are the
closed walks of time at most ``T_b``.

The argument, for two rows ``a`` and ``b`` and the reward (the importance of
the distinct cells, the same on every row's graph):

1. Row ``a``'s plan came from the exact solver (``method="optimal"``, or
   ``"auto"`` when it ran ``optimal``), which also returns ``U_a``, an upper
   bound on the reward of every closed walk within ``T_a`` (with integer
   importances the optimum is an integer, so ``floor(U_a)``). Its model
   covers every closed walk (``x_e`` up to 2 on an undirected graph, where an
   optimal walk never needs an edge three times), so ``opt(a) <= U_a``.
2. If every flight within ``T_b`` is also within ``T_a`` — ``T_b <= T_a``,
   or the two allow the same flights (below) — then ``opt(b) <= opt(a) <=
   U_a``.
3. A known walk ``w`` (any row's) that fits ``b``'s budget on ``b``'s own
   graph and collects ``reward(w) >= U_a`` is then optimal for ``b``: any
   plan of ``b`` alone, by any method, collects at most ``opt(b) <=
   reward(w)``. So taking ``w`` never makes the row worse than its plan made
   alone; the row is "taken by proof" and needs no search. Its own bound is
   ``U_a`` too, for the rows ``b`` covers in turn.

The same flights. In still air every move of a square grid's cell takes the
same time ``τ``, and the 4-connected grid is bipartite (colour ``row + col``
mod 2), so every closed walk has an even number of moves: within ``T`` are
exactly the closed walks of at most ``M(T) = 2·floor(T / 2τ)`` moves. Two rows
with the same ``M`` allow the same flights, whichever has the larger ``T``.
:func:`move_times` checks the premises on the graph (undirected, all times
equal to a relative ``1e-9``, bipartite); :func:`move_class` gives ``M``, or
``None`` when ``T`` is within a relative :data:`CLASS` of allowing two moves
more (rounding or a planner's budget tolerance could then decide it). With
wind the times differ and only the first case (``T_b <= T_a``, by a margin
:data:`COVER`) applies.

All of it is as exact as the solver's proof: ``U_a`` is the bound it
reports, within its own tolerances (the ones under which ``auto`` calls a
plan optimal).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import networkx as nx
import numpy as np

if TYPE_CHECKING:
    from covplan.plan import Plan

__all__ = ["CLASS", "COVER", "move_class", "move_times", "upper_bound"]

#: Relative margin by which one row's flight time must exceed another's for its proof to cover it.
COVER = 1e-9
#: Relative margin above a row's flight time within which another even number of moves must
#: not fit for the row to join a class (larger than any planner's budget tolerance).
CLASS = 1e-6


def move_times(H: nx.Graph) -> tuple[float, float] | None:
    """``(shortest, longest)`` move time when every move takes the same time, else ``None``.

    Only on an undirected bipartite graph (a 4-connected grid): there every
    closed walk has an even number of moves, so a budget of ``T`` seconds
    allows exactly the closed walks of at most ``2·floor(T / 2τ)`` moves.
    """
    if H.is_directed() or H.number_of_edges() == 0:
        return None
    times = np.fromiter((t for _, _, t in H.edges(data="time_s", default=math.nan)), dtype=float)
    lo, hi = float(times.min()), float(times.max())
    if not (math.isfinite(hi) and lo > 0.0 and hi <= lo * (1.0 + COVER)):
        return None
    return (lo, hi) if nx.is_bipartite(H) else None


def move_class(seconds: float, times: tuple[float, float] | None) -> int | None:
    """The largest even number of moves a closed flight of ``seconds`` allows, if unambiguous.

    ``None`` without equal move times, or when ``seconds`` is so close to the
    next even number of moves that rounding could decide it.
    """
    if times is None:
        return None
    lo, hi = times
    moves = 2 * math.floor(seconds * (1.0 - COVER) / hi / 2.0)
    if (moves + 2) * lo <= seconds * (1.0 + CLASS):
        return None
    return moves


def upper_bound(plan: Plan, method: str, integral: bool) -> float | None:
    """The exact solver's bound on the reward of every flight within this plan's budget.

    ``None`` unless the plan is ``optimal``'s (or ``auto``'s when it ran
    ``optimal``) with ``objective="reward"`` and a bound; with integer
    importances the optimum is an integer, so the bound is rounded down.
    """
    info = plan.info
    if method not in ("auto", "optimal") or (method == "auto" and info.get("auto") != "optimal"):
        return None
    bound = info.get("bound")
    if info.get("objective") != "reward" or bound is None or not math.isfinite(bound):
        return None
    return float(math.floor(bound + 1e-6)) if integral else float(bound)
