"""The legs of ``lookahead`` from one source to every node by one exact search.

Interface: :meth:`LexLegs.build` ``(nodes, csr, imp, rank, lim)`` (``None``
where the search would not be exact), then for a source index ``at``:
:meth:`LexLegs.search` (least energies and the importance their best paths
collect) and :meth:`LexLegs.preds` (each node's predecessor on its best
path), which :class:`covplan.planners._legs.Tours` walks back to route a leg;
:meth:`LexLegs.lazy_preds` the same predecessors node by node on first use
(:class:`LazyPreds`: a leg walks back through few of the nodes, above all
on the whole graph of "large" mode).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from scipy.sparse.csgraph import dijkstra

from covplan._types import Node

__all__ = ["LazyPreds", "LexLegs"]

#: A source's predecessors are found node by node (:class:`LazyPreds`) up to this many nodes.
_LAZY = 1_000


class LexLegs:
    """The best leg from one source to every node, by one search on exact integers.

    On the nodes in reach (``csr``) of an undirected graph whose energies are
    integers >= 1 and whose importances are integers >= 0, the arc ``u ->
    v`` weighs ``M * energy - imp[v]``, ``M`` more than a walk of ``lim + 1``
    energy can collect: a walk of more energy always weighs more, so one
    Dijkstra from ``a`` gives ``M * d(a, v) - c(v)``, ``d`` the least energy
    and ``c`` the most importance a least-energy ``a -> v`` path collects
    after ``a`` (exact integers below 2**52). The predecessor of ``v`` is
    its tight neighbour ``p`` (``d(a, p) + energy = d(a, v)``) of the
    largest ``c(p)``, ties the first in node order: what ``Tours._route``
    (:mod:`covplan.planners._legs`) picks in the leg's shortest-path DAG,
    for every leg from ``a`` at once.
    """

    __slots__ = ("M", "R", "csr", "lexcsr", "lists", "pos", "rows")

    def __init__(self, csr: Any, lexcsr: Any, M: float, pos: np.ndarray) -> None:
        self.csr, self.lexcsr, self.M, self.pos = csr, lexcsr, M, pos
        self.R = float(len(pos) + 1)
        self.rows = np.repeat(np.arange(len(pos)), np.diff(csr.indptr))
        self.lists: tuple[list, list, list, list] | None = None  # see :meth:`pred_of`

    @classmethod
    def build(cls, nodes: list[Node], csr: Any, imp: Mapping, rank: Mapping, lim: float) -> Any:
        """The search on ``nodes`` (with CSR ``csr``), or None where it would not be exact."""
        e = csr.data
        if not e.size or not (np.isfinite(e).all() and (e >= 1).all() and (e == np.floor(e)).all()):
            return None
        w = np.array([imp[v] for v in nodes], dtype=float)
        if not (np.isfinite(w).all() and (w >= 0).all() and (w == np.floor(w)).all()):
            return None
        M = float(w.max()) * (math.floor(lim) + 2) + 1.0
        if M * (max(lim, len(nodes)) + 2) >= 2.0**52 or M >= 2.0**31:
            return None
        lexcsr = csr.copy()
        lexcsr.data = M * e - w[csr.indices]
        pos = np.empty(len(nodes))  # node order, as positions
        pos[np.argsort(np.array([rank[v] for v in nodes]), kind="stable")] = np.arange(len(nodes))
        return cls(csr, lexcsr, M, pos)

    def search(self, at: int, cutoff: float) -> tuple[np.ndarray, np.ndarray]:
        """Least energies from node ``at`` up to ``cutoff`` (``inf`` beyond), and ``c``."""
        M = self.M
        got = dijkstra(self.lexcsr, directed=True, indices=at, limit=M * math.floor(cutoff) + 0.5)
        d = np.ceil(got / M)
        reached = np.isfinite(got)
        c = np.zeros(len(got), dtype=np.int32)
        c[reached] = M * d[reached] - got[reached]
        return d, c

    def preds(self, at: int, d: np.ndarray, c: np.ndarray) -> np.ndarray:
        """Each node's predecessor on the best path from ``at`` (-1: none)."""
        n, csr, rows = len(self.pos), self.csr, self.rows
        pred = np.full(n, -1, dtype=np.int32)
        if not rows.size:
            return pred
        cols = csr.indices
        dr = d[rows]
        ok = np.isfinite(dr) & (d[cols] + csr.data == dr)
        score = np.where(ok, c[cols] * self.R - self.pos[cols], -np.inf)
        starts = csr.indptr[:-1]
        full = starts < csr.indptr[1:]
        top = np.full(n, -np.inf)
        top[full] = np.maximum.reduceat(score, starts[full])
        hit = np.flatnonzero(ok & (score == top[rows]))
        pred[rows[hit]] = cols[hit]
        pred[at] = -1
        return pred

    def lazy_preds(self, at: int, d: np.ndarray, c: np.ndarray, whole: bool = False) -> LazyPreds:
        """:meth:`preds` of ``at`` as an array read node by node, each found when first read.

        ``whole``: the search ran on the whole graph ("large" mode): never build the
        full array, and read each node's arcs as slices (no lists of every arc).
        """
        return LazyPreds(self, at, d, c, whole)

    def pred_of(self, at: int, d: np.ndarray, c: np.ndarray, v: int, sliced: bool = False) -> int:
        """Node ``v``'s entry of :meth:`preds` ``(at, d, c)``, from its own arcs only.

        The same test and score in the same float operations: a tight
        neighbour ``p`` (``d[p] + energy == d[v]``) of the largest ``c[p] * R
        - pos[p]`` (no two neighbours score the same: ``pos`` are distinct
        integers below ``R``). ``sliced``: read ``v``'s arcs as slices of the
        arrays, not from lists of every arc (the whole graph of "large" mode).
        """
        if v == at:
            return -1
        dv = float(d[v])
        if dv == math.inf:
            return -1
        if sliced:
            return self._sliced(d, c, v, dv)
        if self.lists is None:
            csr = self.csr
            self.lists = (
                csr.indptr.tolist(),
                csr.indices.tolist(),
                csr.data.tolist(),
                self.pos.tolist(),
            )
        indptr, cols, data, pos = self.lists
        R = self.R
        best, top = -1, -math.inf
        for k in range(indptr[v], indptr[v + 1]):
            p = cols[k]
            if float(d[p]) + data[k] == dv:
                score = int(c[p]) * R - pos[p]
                if score > top:
                    best, top = p, score
        return best

    def _sliced(self, d: np.ndarray, c: np.ndarray, v: int, dv: float) -> int:
        """:meth:`pred_of` from slices of ``v``'s arcs (graphs too large for lists of every arc)."""
        csr, R = self.csr, self.R
        lo, hi = int(csr.indptr[v]), int(csr.indptr[v + 1])
        ps = csr.indices[lo:hi]
        rows = zip(
            ps.tolist(),
            d[ps].tolist(),
            csr.data[lo:hi].tolist(),
            self.pos[ps].tolist(),
            strict=True,
        )
        best, top = -1, -math.inf
        for p, dp, e, pp in rows:
            if dp + e == dv:
                score = int(c[p]) * R - pp
                if score > top:
                    best, top = p, score
        return best


class LazyPreds:
    """The predecessors of :meth:`LexLegs.preds`, each node's found when it is first read.

    A leg is walked back from its target, so it reads only its own nodes:
    :meth:`LexLegs.pred_of` per node (its arcs only) instead of one pass over
    every arc of the reach. Once ``_LAZY`` nodes have been read (a source
    with many legs) the whole array is built at once and read from then on,
    unless ``whole`` (a search of the whole graph, "large" mode: one pass over
    its arcs would cost more than the legs' nodes).
    """

    __slots__ = ("at", "c", "d", "full", "lex", "limit", "memo", "whole")

    def __init__(
        self, lex: LexLegs, at: int, d: np.ndarray, c: np.ndarray, whole: bool = False
    ) -> None:
        self.lex, self.at, self.d, self.c = lex, at, d, c
        self.memo: dict[int, int] = {}
        self.full: np.ndarray | None = None
        self.whole = whole
        self.limit = math.inf if whole else _LAZY

    def __getitem__(self, v: int) -> int:
        full = self.full
        if full is not None:
            return int(full[v])
        got = self.memo.get(v)
        if got is None:
            if len(self.memo) >= self.limit:
                self.full = self.lex.preds(self.at, self.d, self.c)
                self.memo.clear()
                return int(self.full[v])
            got = self.memo[v] = self.lex.pred_of(self.at, self.d, self.c, v, self.whole)
        return got
