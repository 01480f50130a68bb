"""The 2-opt move of ``lookahead``'s search with real legs, on undirected graphs.

Interface: :func:`two_opt` ``(tours, tour)`` — ``tours`` a
:class:`covplan.planners._legs.Tours` on an undirected graph — reverses runs
of targets while that shortens the tour without losing value (first
improvement in the order of ``(i, j)``), the move ``Tours.two_opt`` makes
there; :func:`reversal_change` ``(tours, counts, tour, i, j)`` is the value
change of one reversal (what ``Tours.changed`` of its legs gives).
"""

from __future__ import annotations

import math
from collections import Counter
from itertools import pairwise
from typing import Any

import numpy as np

from covplan._types import Node

__all__ = ["reversal_change", "two_opt"]

#: Codes of a tour's leg in :func:`reversal_change`'s ``st``: its way back is its
#: reverse (1), is not (0), not known yet (2).
_STATE = {True: 1, False: 0, None: 2}


def two_opt(tours: Any, tour: list[Node]) -> list[Node]:
    """Reverse segments while that shortens the tour without losing value.

    First improvement in the order of (i, j): the energy change of every
    reversal comes from one array operation on ``tours.matrix()``, and only
    the reversals that shorten the tour are valued.
    """
    D = tours.matrix()[1]
    val = tours.value(tour)
    cost = tours.cost(tour)
    exact = bool(tours._lex)  # integer energies and importances: sums are exact
    while True:
        k = len(tour)
        if k < 4:
            return tour
        counts = tours.counts(tour)
        t = tours._at(tour)
        i_s = np.arange(1, k - 2)
        j_s = np.arange(1, k - 1)
        ab = D[t[i_s - 1], t[i_s]]
        ce = D[t[j_s], t[j_s + 1]]
        with np.errstate(invalid="ignore"):
            ac = D[t[i_s - 1][:, None], t[j_s][None, :]]
            be = D[t[i_s][:, None], t[j_s + 1][None, :]]
            X = ac + be - ab[:, None] - ce[None, :]
            ok = (X < -1e-9) & (j_s[None, :] > i_s[:, None])
        st = None
        if exact:  # run legs back cost what they cost forth (exact integers), if in reach
            gone = np.concatenate([[0], np.cumsum(~np.isfinite(D[t[1:], t[:-1]]))])
            back = tours._back_is_reverse
            st = np.fromiter((_STATE[back.get(q)] for q in pairwise(tour)), np.int8, count=k - 1)
        for r, s in np.argwhere(ok):
            i, j = int(i_s[r]), int(j_s[s])
            if exact:
                nc = cost + float(X[r, s]) if gone[j] == gone[i] else math.inf
            else:
                nc = tours.cost(tour[:i] + tour[i : j + 1][::-1] + tour[j + 1 :])
            if nc >= cost - 1e-9:
                continue
            g = reversal_change(tours, counts, tour, i, j, st)
            if val + g >= val - 1e-9:
                tour = tour[:i] + tour[i : j + 1][::-1] + tour[j + 1 :]
                cost, val = nc, val + g if exact else tours.value(tour)
                break
        else:
            return tour


def reversal_change(
    tours: Any,
    counts: Counter,
    tour: list[Node],
    i: int,
    j: int,
    st: np.ndarray | None = None,
) -> float:
    """The value change of reversing ``tour[i : j + 1]`` (``tours.changed`` of its legs).

    The legs that change are the two ends and every leg of the reversed
    run. With exact sums (integer importances: ``LexLegs``), a leg ``x -> y``
    of the run whose way back ``y -> x`` is its reverse visits the same
    nodes but ``x`` instead of ``y``: those visits stand for it (the nodes
    that both the lost and the made visits hold change nothing). When every
    leg of the run is such a leg (``st``, per leg of ``tour``: 1 if it is, 0
    if not, 2 not known yet; updated here), the run's visits come to one
    lost visit of ``tour[j]`` and one made of ``tour[i]``: the targets
    between are visited once less and once more, and every target is on the
    walk, so none of them is gained or lost.
    """
    leg = tours.leg
    if not tours._lex:
        old = list(pairwise(tour[i - 1 : j + 2]))
        new = tour[:i] + tour[i : j + 1][::-1] + tour[j + 1 :]
        return tours.changed(counts, old, list(pairwise(new[i - 1 : j + 2])))
    a, x, y, b = tour[i - 1], tour[i], tour[j], tour[j + 1]
    lost = [leg(a, x)[1:], leg(y, b)[1:]]
    made = [leg(a, y)[1:], leg(x, b)[1:]]
    if st is not None and st[i:j].min() == 1:
        lost.append((y,))
        made.append((x,))
        return tours._changed(counts, lost, made)
    back = tours._back_is_reverse
    for u, w in pairwise(tour[i : j + 1]):
        same = back.get((u, w))
        if same is None:
            f, r = leg(u, w), leg(w, u)
            same = back[(u, w)] = len(f) == len(r) and f == r[::-1]
        if same:
            lost.append((w,))
            made.append((u,))
        else:
            lost.append(leg(u, w)[1:])
            made.append(leg(w, u)[1:])
    if st is not None:
        st[i:j] = [_STATE[back[q]] for q in pairwise(tour[i : j + 1])]
    return tours._changed(counts, lost, made)
