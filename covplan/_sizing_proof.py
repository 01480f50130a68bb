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

A bound of the row's own, without a solver (:func:`moves_bound`,
:func:`count_bound`). A closed walk collects at most one new node per move
and its last move comes home, so with at most ``M`` moves it collects at most
the base and the ``M - 1`` most important other nodes of the reach (the nodes
``v`` with ``d(base, v) + d(v, base)`` within the budget). ``M`` comes from
the least energy per move, evened out by a potential: for any numbers
``φ_v``, a closed walk's energy is the sum of ``e'(u, v) = e(u, v) + φ_u -
φ_v`` over its moves (the ``φ`` cancel around the walk), so it has at most
``budget / min e'`` moves when ``min e' > 0``. With ``φ`` linear in the
cells' coordinates, fitted to the arcs' energies by least squares, a
headwind's cost and the tailwind's saving even out (in a uniform wind the
bound is that of flying every pair of opposite moves); in still air ``φ =
0``. On a bipartite graph ``M`` is even. Any walk that fits the row and
collects this bound is optimal for it, whatever found it (a walk of a
shorter row extended by detours, in :func:`covplan.size_battery`); the
margins only loosen the bound (``M`` and the reach taken a relative
``1e-6`` generously).

All of it is as exact as the solver's proof: ``U_a`` is the bound it
reports, within its own tolerances (the ones under which ``auto`` calls a
plan optimal).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Hashable
from typing import TYPE_CHECKING

import networkx as nx
import numpy as np

from covplan._csgraph import array_view
from covplan.planners._reach import reachable_nodes

if TYPE_CHECKING:
    from covplan.plan import Plan

__all__ = [
    "CLASS",
    "COVER",
    "LOOSE",
    "count_bound",
    "move_class",
    "move_times",
    "moves_bound",
    "upper_bound",
]

#: Relative margin by which the moves and the reach of :func:`moves_bound` and
#: :func:`count_bound` are taken generously (a looser bound, never a wrong one).
LOOSE = 1e-6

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


def _arcs(H: nx.Graph, moves: bool) -> tuple[np.ndarray, np.ndarray | None]:
    """Every arc's energy, and with ``moves`` its move ``(dx, dy)`` (else or without x, y: None)."""
    view = array_view(H)
    arcs = H.number_of_edges() * (1 if H.is_directed() else 2)
    if view is not None and view.csr.nnz == arcs:  # every arc stored, none of weight 0
        coo = view.csr.tocoo()
        e, u, v = coo.data.astype(float), coo.row, coo.col
        nodes = view.nodes
    else:
        edges = list(H.edges(data="energy", default=1.0))
        if not H.is_directed():
            edges += [(b, a, d) for a, b, d in edges]
        nodes = list(dict.fromkeys(n for a, b, _ in edges for n in (a, b)))
        at = {n: i for i, n in enumerate(nodes)}
        e = np.array([float(d) for _, _, d in edges], dtype=float)
        u = np.array([at[a] for a, _, _ in edges], dtype=np.int64)
        v = np.array([at[b] for _, b, _ in edges], dtype=np.int64)
    if not moves:
        return e, None
    try:
        xy = np.array([(H.nodes[n]["x"], H.nodes[n]["y"]) for n in nodes], dtype=float)
    except (KeyError, TypeError, ValueError):
        return e, None
    delta = xy[v] - xy[u]
    return e, (delta if np.all(np.isfinite(delta)) else None)


def moves_bound(H: nx.Graph, budget: float, bipartite: bool) -> int | None:
    """The most moves a closed walk within ``budget`` can make on ``H`` (``None``: no bound).

    ``budget / min e'`` with ``e'`` the arcs' energies evened out by a
    potential linear in the nodes' ``x``, ``y`` (module doc; ``φ = 0`` on an
    undirected graph or without coordinates), even on a bipartite graph.
    ``None`` when some ``e'`` is not positive.
    """
    if H.number_of_edges() == 0:
        return 0
    e, delta = _arcs(H, H.is_directed())
    least = float(e.min())
    if delta is not None:
        design = np.column_stack([np.ones(len(e)), delta])
        coef = np.linalg.lstsq(design, e, rcond=None)[0]
        # e' = e + φ_u - φ_v with φ = coef·(x, y): the headwind's and tailwind's even out
        least = max(least, float((e - delta @ coef[1:]).min()))
    if not (math.isfinite(least) and least > 0.0):
        return None
    moves = math.floor(budget * (1.0 + LOOSE) / (least * (1.0 - LOOSE)))
    return moves - moves % 2 if bipartite else moves


def count_bound(H: nx.Graph, base: Hashable, budget: float, moves: int) -> float:
    """What no closed walk of at most ``moves`` moves within ``budget`` collects more than.

    The base's importance and the ``moves - 1`` largest of the other nodes in
    reach (``d(base, v) + d(v, base)`` within the budget, taken a relative
    :data:`LOOSE` generously).
    """
    d_from, _ = reachable_nodes(H, base, budget * (1.0 + LOOSE))
    imp = H.nodes
    others = (float(imp[v].get("importance", 0.0)) for v in d_from if v != base)
    top = heapq.nlargest(max(0, moves - 1), others) if moves > 0 else []
    return math.fsum([float(imp[base].get("importance", 0.0)), *top])
