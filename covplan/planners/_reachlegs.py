"""A DiGraph's leg maps of ``lookahead`` on the arcs of its reach, and the legs they give.

Interface: :class:`ReachMaps` ``(view, within, ends, budget)`` — ``view``
the graph's :class:`~covplan._csgraph.ArrayView`, ``within`` the nodes in
reach, ``ends`` ``(d_from, d_to)`` (their least energies from the base and
to the end) or ``None`` — then :meth:`ReachMaps.search` (the distances from,
or with ``reverse`` to, one node of the reach, as an array over
:attr:`ReachMaps.nodes`) and :meth:`ReachMaps.leg` (the tie-break path of
:func:`covplan._paths.path_from_distances` from such an array, as node
positions, or ``None`` where this module cannot give the same path). Used by
:class:`covplan.planners._legs.Tours` on DiGraphs below the large size.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Collection, Mapping, Sequence
from itertools import chain
from typing import Any

import numpy as np
from scipy.sparse.csgraph import dijkstra

from covplan._paths import TOL
from covplan._types import Node

__all__ = ["ReachMaps", "exact_change", "visits", "whole"]


class ReachMaps:
    """The arcs between the nodes in reach of a DiGraph, searched from one node at a time.

    Every node of a walk ``base -> ... -> end`` within the budget is in the
    reach (``d_from + d_to`` fits), so every leg of a tour that fits runs in
    it with the same energy; a leg that leaves it belongs to no tour that
    fits. With ``ends`` a search from ``t`` keeps only the nodes ``v`` a tour
    that fits can reach from ``t``: ``d_from[t] + d(t, v) + d_to[v]`` within
    the budget (to ``t``: ``d_from[v] + d(v, t) + d_to[t]``), plus a margin
    of ``1e-6 × budget`` over rounding. A leg ``a -> b`` of a tour that fits
    has ``d_from[a] + d(a, b) + d_to[b]`` within its cost, and so has every
    node of its shortest paths (with each tie-break predecessor), so its
    energy and path are the same.

    Attributes
    ----------
    nodes : list
        The nodes in reach in sorted order (``sorted(G)``'s); position ``i``
        of a search's array is ``nodes[i]``.
    index : dict
        node -> position.
    """

    __slots__ = ("budget", "ends", "exact", "fwd", "index", "lim", "nodes", "rev", "rows")

    def __init__(
        self,
        view: Any,
        within: Collection[Node],
        ends: tuple[Mapping[Node, float], Mapping[Node, float]] | None,
        budget: float,
    ) -> None:
        ids = np.sort(np.fromiter(map(view.index.__getitem__, within), np.int64))
        fwd = view.csr[ids][:, ids].tocsr()
        fwd.sort_indices()
        rev = fwd.transpose().tocsr()
        rev.sort_indices()
        self.fwd, self.rev = fwd, rev
        self.nodes: list[Node] = [view.nodes[i] for i in ids.tolist()]
        self.index: dict[Node, int] = {v: i for i, v in enumerate(self.nodes)}
        self.budget = budget
        self.lim = budget + TOL * max(1.0, budget)
        self.ends: tuple[np.ndarray, ...] = ()
        if ends is not None:  # (d_from, d_to) over the reach, in its order
            n = len(self.nodes)
            self.ends = tuple(
                np.fromiter((m.get(v, math.inf) for v in self.nodes), float, n) for m in ends
            )
        # the head of each entry of ``rev`` (its row): the arc ``rev.indices[k] -> rows[k]``
        self.rows = np.repeat(np.arange(len(self.nodes), dtype=np.int64), np.diff(rev.indptr))
        # every arc costs more than twice the tolerance at the budget: along a chain of tight
        # predecessors the distance falls at every step (see :meth:`preds`)
        self.exact = bool(rev.nnz == 0 or rev.data.min() > 2.0 * TOL * max(1.0, self.lim))

    def search(self, at: int, reverse: bool = False) -> np.ndarray:
        """Distances from ``nodes[at]`` (``reverse``: to it) in the budget (inf: not kept)."""
        m = self.rev if reverse else self.fwd
        if not self.ends:
            return dijkstra(m, directed=True, indices=at, limit=self.budget)
        d_from, d_to = self.ends
        slack = 1e-6 * max(1.0, self.budget)
        left = self.lim - (d_to[at] if reverse else d_from[at]) + slack
        limit = max(0.0, min(self.budget, left))
        arr = dijkstra(m, directed=True, indices=at, limit=limit)
        arr[arr + (d_from if reverse else d_to) > left] = math.inf
        return arr

    def preds(self, dist: np.ndarray) -> list[int] | None:
        """Each node's smallest tight predecessor under ``dist`` (-1: none); ``None``: not exact.

        ``u`` is a tight predecessor of ``v`` when the arc ``u -> v`` exists
        and ``|dist[u] + w(u, v) - dist[v]| <= TOL * max(1, dist[v])``, the
        test of :func:`covplan._paths.path_from_distances` in the same float
        operations; the smallest is the first in node order, which that
        rebuild tries first. When every arc costs more than twice the
        tolerance, a tight predecessor is strictly nearer to the source, so
        the depth-first rebuild never meets a node already on its path:
        while every node has a tight predecessor it takes the smallest one
        each time, the chain this array gives.
        """
        if not self.exact:
            return None
        u, v = self.rev.indices, self.rows
        dv = dist[v]
        with np.errstate(invalid="ignore"):
            tight = np.abs(dist[u] + self.rev.data - dv) <= TOL * np.maximum(1.0, dv)
        tight &= np.isfinite(dv)
        k = np.flatnonzero(tight)
        heads = v[k]
        first = np.ones(len(k), dtype=bool)  # the first tight entry of each row: smallest tail
        first[1:] = heads[1:] != heads[:-1]
        pred = np.full(len(self.nodes), -1, dtype=np.int64)
        pred[heads[first]] = u[k[first]]
        return pred.tolist()

    @staticmethod
    def leg(pred: list[int], source: int, target: int) -> list[int] | None:
        """The positions of the path ``source -> target`` along ``pred``; ``None``: it breaks off.

        ``None`` when a node on the way has no tight predecessor (the
        depth-first rebuild would back up there), for the caller's own rebuild.
        """
        path = [target]
        at = target
        for _ in range(len(pred)):
            if at == source:
                path.reverse()
                return path
            at = pred[at]
            if at < 0:
                return None
            path.append(at)
        return None  # pragma: no cover - the distances fall along the chain


def whole(imp: Mapping[Node, float]) -> bool:
    """Whether every importance is a whole number and their sum is exact in floats.

    Then every sum of importances is exact whatever the order of its terms,
    so :func:`exact_change` gives the same float as any other order.

    Examples
    --------
    >>> whole({"a": 1.0, "b": 3}), whole({"a": 0.5})
    (True, False)
    """
    arr = np.fromiter(imp.values(), dtype=float, count=len(imp))
    total = float(np.abs(arr).sum())
    return bool(np.all(arr == np.floor(arr))) and total < 2.0**52


def visits(leg: Sequence[Node]) -> Collection[Node]:
    """The nodes a leg visits after its first: a frozenset when each is visited once.

    Examples
    --------
    >>> sorted(visits(("a", "b", "c"))), visits(("a", "b", "a", "b"))
    (['b', 'c'], ('b', 'a', 'b'))
    """
    after = leg[1:]
    once = frozenset(after)
    return once if len(once) == len(after) else tuple(after)


def exact_change(
    imp: Mapping[Node, float],
    counts: Mapping[Node, int],
    removed: list[Collection[Node]],
    added: list[Collection[Node]],
) -> float:
    """The value change of a tour whose visits ``removed`` become ``added`` (exact sums only).

    ``removed`` and ``added`` hold the visits of legs (:func:`visits`). A node
    is gained when ``added`` visits it and ``counts`` (the old walk's visits,
    with no count of 0) does not hold it, and lost when all its visits are
    in ``removed`` and ``added`` does not visit it: what
    :meth:`covplan.planners._legs.Tours.changed` sums, here by set
    operations and C loops. Only for importances where :func:`whole` holds:
    the terms are then summed in another order with the same result.

    Examples
    --------
    >>> imp = {"a": 1.0, "b": 2.0, "c": 4.0}
    >>> exact_change(imp, {"a": 1, "b": 1}, [("b",)], [("c",)])
    2.0
    """
    made = set().union(*added)
    get = imp.__getitem__
    g = float(sum(map(get, [v for v in made if v not in counts])))
    gone = set().union(*removed)
    gone -= made
    seen = counts.get
    # visited once (or not at all) before: every visit was a removed one
    lost = [v for v in gone if seen(v, 0) <= 1]
    if len(lost) < len(gone):  # visited more often: lost when every visit is a removed one
        dec = Counter(chain.from_iterable(removed))
        lost += [v for v in gone if 1 < seen(v, 0) <= dec[v]]
    return g - float(sum(map(get, lost)))
