"""The greedy insertion of ``lookahead``'s search with real legs.

Interface: :func:`insert_greedy` ``(tours, tour, cands, power)`` — ``tours``
a :class:`covplan.planners._legs.Tours` — inserts candidates by (value
gained / extra energy ** power) while the battery allows: the move
``Tours.insert_greedy`` makes; :func:`cheapest` ``(D, t, C)`` each
candidate's first cheapest edge of a tour and its extra energy there.
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any

import numpy as np

from covplan._types import Node

__all__ = ["cheapest", "insert_greedy"]

#: The candidates whose real gain is valued per insertion (the best by estimate).
_OPTIONS = 25


def insert_greedy(tours: Any, tour: list[Node], cands: list[Node], power: float) -> list[Node]:
    """Insert candidates by (gain / extra energy ** power) while the battery allows.

    Each step takes the free candidates (not on the walk) whose cheapest
    insertion (the first cheapest position) fits, keeps the ``_OPTIONS``
    best by ``importance / extra ** power`` (ties: node order) and values
    each by what its two new legs change (``tours.gain``); the best by
    (gain / extra ** power, gain, less extra, node order) with a gain > 0 is
    inserted. The walk's node counts and the free candidates are updated
    from the changed legs, and a gain valued at one step is reused at the
    next while none of its legs' nodes changed count (the same value).
    """
    tour = list(tour)
    cost = tours.cost(tour)
    rank = tours.rank
    index, D = tours.matrix()
    lim = tours.lim
    leg = tours.leg
    cidx = np.array([index[c] for c in cands], dtype=np.int64)
    cimp = np.array([tours.imp[c] for c in cands], dtype=float)
    crank = np.array([rank[c] for c in cands], dtype=np.int64)
    at_of: dict[Node, list[int]] = {}  # candidate -> its positions in ``cands``
    for j, c in enumerate(cands):
        at_of.setdefault(c, []).append(j)
    counts: Counter = tours.counts(tour)
    free = np.fromiter((c not in counts for c in cands), dtype=bool, count=len(cands))
    known: dict[tuple[Node, Node, Node], tuple[float, frozenset]] = {}  # (c, a, b) -> gain, nodes
    while True:
        C = cidx[free]
        if not C.size:
            return tour
        t = np.fromiter((index[v] for v in tour), dtype=np.int64, count=len(tour))
        at, delta = cheapest(D, t, C)
        ok = np.flatnonzero(cost + delta <= lim)
        if not ok.size:
            return tour
        free_at = np.flatnonzero(free)
        est = cimp[free_at[ok]] / np.maximum(delta[ok], 1e-9) ** power
        first = np.lexsort((crank[free_at[ok]], -est))[:_OPTIONS]  # by (-estimate, node order)
        best = None
        for j in ok[first].tolist():
            c = cands[int(free_at[j])]
            i, d = int(at[j]), float(delta[j])
            key3 = (c, tour[i], tour[i + 1])
            got = known.get(key3)
            if got is None:
                g = tours.gain(counts, tour[i], tour[i + 1], c)
                nodes = frozenset(leg(tour[i], c)[1:]).union(
                    leg(c, tour[i + 1])[1:], leg(tour[i], tour[i + 1])[1:]
                )
                known[key3] = (g, nodes)
            else:
                g = got[0]
            if g <= 0:
                continue
            ratio = g / max(d, 1e-9) ** power
            key = (ratio, g, -d, -rank[c])
            if best is None or key > best[0]:
                best = (key, c, i, d)
        if best is None:
            return tour
        _, c, i, d = best
        u, w = tour[i], tour[i + 1]
        gone, made = leg(u, w)[1:], (*leg(u, c)[1:], *leg(c, w)[1:])
        tour.insert(i + 1, c)
        cost += d
        counts.subtract(gone)
        counts.update(made)
        changed = set(gone).union(made)
        for v in changed:
            if not counts.get(v, 1):
                del counts[v]
            for j in at_of.get(v, ()):
                free[j] = v not in counts
        for k in [k for k, (_, nodes) in known.items() if not changed.isdisjoint(nodes)]:
            del known[k]
        known.pop((c, u, w), None)


def cheapest(D: np.ndarray, t: Any, C: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each candidate's first cheapest edge of tour ``t`` and its extra energy there.

    ``t`` and ``C`` are rows of the matrix of leg energies ``D``; the extra
    energy of ``c`` on edge ``(a, b)`` is ``D[a, c] + D[c, b] - D[a, b]``
    (``inf`` where a leg is unknown). Returns the positions (edge ``i`` runs
    ``t[i] -> t[i + 1]``; ties: the first) and the extra energies.
    """
    t = np.asarray(t, dtype=np.int64)
    a, b = t[:-1], t[1:]
    with np.errstate(invalid="ignore"):
        ins = D[a[:, None], C[None, :]] + D[C[None, :], b[:, None]] - D[a, b][:, None]
    ins[np.isnan(ins)] = math.inf
    at = np.argmin(ins, axis=0)
    return at, ins[at, np.arange(C.size)]
