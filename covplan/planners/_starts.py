"""A start of ``lookahead``'s search with real legs that takes the most important targets first.

Interface: :func:`prize_first` ``(tours, cands)`` — ``tours`` a
:class:`covplan.planners._legs.Tours` whose maps hold every node of
``cands`` — builds a tour by insertion on the matrix of leg energies: the
candidate of the highest importance that still fits, at its cheapest
position (ties: the cheapest insertion, then node order), until none fits.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from covplan._types import Node
from covplan.planners._insert import cheapest

__all__ = ["prize_first"]


def prize_first(tours: Any, cands: list[Node]) -> list[Node]:
    """The tour of the most important candidates that fit, each at its cheapest position.

    Insertion on ``tours.matrix()`` (leg energies only; what a leg collects
    on the way is not counted): at each step the candidate of the highest
    importance whose cheapest insertion fits the budget ``tours.lim``, ties
    by the least extra energy, then node order, goes to its first cheapest
    position in the tour. Every candidate's least extra energy is kept up
    to date edge by edge (an insertion replaces one edge by two; only the
    candidates whose cheapest edge that was are costed again on every edge).
    """
    index, D = tours.matrix()
    rank = tours.rank
    names = [c for c in dict.fromkeys(cands) if c not in (tours.base, tours.end)]
    t = [index[tours.base], index[tours.end]]  # the tour, as rows of the matrix
    cost = float(D[t[0], t[1]])
    if not names:
        return [tours.base, tours.end]
    C = np.fromiter((index[c] for c in names), dtype=np.int64, count=len(names))
    prize = np.array([tours.imp[c] for c in names], dtype=float)
    order = np.array([rank[c] for c in names], dtype=np.int64)
    best = cheapest(D, t, C)[1]
    left = np.full(len(names), t[0], dtype=np.int64)  # the left end of a cheapest edge
    free = np.ones(len(names), dtype=bool)
    while True:
        ok = free & (cost + best <= tours.lim)
        if not ok.any():
            break
        pick = np.flatnonzero(ok & (prize == prize[ok].max()))
        j = int(pick[np.lexsort((order[pick], best[pick]))[0]])
        c = int(C[j])
        i = int(cheapest(D, t, C[j : j + 1])[0][0])  # the first cheapest position
        a, b = t[i], t[i + 1]
        cost += float(best[j])
        free[j] = False
        t.insert(i + 1, c)
        stale = np.flatnonzero(free & (left == a))  # their cheapest edge (a, b) is gone
        for u, w in ((a, c), (c, b)):
            ins = cheapest(D, [u, w], C)[1]
            closer = free & (ins < best)
            best[closer], left[closer] = ins[closer], u
        if stale.size:
            at, extra = cheapest(D, t, C[stale])
            best[stale] = extra
            left[stale] = np.asarray(t, dtype=np.int64)[at]
    nodes = list(index)
    return [nodes[r] for r in t]
