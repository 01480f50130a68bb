"""Windowed Dijkstra on the compiled backend's array view (positive edge energies).

The paper planner's search engine. Interface:

* :class:`WindowedSearch` ``(view, e0)`` over an :class:`covplan._csgraph.ArrayView`
  whose edge energies are all positive (``e0`` the smallest):
  ``search(s, cost=, cutoff=, reverse=) -> Window``, the distances from node
  index ``s`` (``reverse``: on the reversed graph) with optional per-node
  entry costs, bounded by ``cutoff``; ``update_reverse(R, cost, before,
  changed, limit) -> bool``, an incremental update of a reversed search
  after cell costs rose; ``least_energy(s, ids)``, a lower bound on the
  energy from ``s`` to each of ``ids`` on covplan's grids.
* :class:`Window`: a search result, ``dist(g)``, ``reached()`` and
  ``path(s, t)`` (node indices over ``sorted(G)``; the tie-break rule of
  :mod:`covplan._paths`: the smallest tight predecessor).
* :func:`row_entries`: positions of rows' entries in a CSR matrix.

A search bounded by ``cutoff`` only reaches nodes within ``cutoff / e0``
moves, so it runs on the sub-matrix of those nodes (a box of rows and
columns on covplan's grids, else a move-bounded breadth-first search): its
cost follows the cells within reach, not the size of the graph, and its
distances are the same floats as a search of the whole matrix.
"""

from __future__ import annotations

import math
import weakref
from itertools import chain
from typing import Any

import networkx as nx
import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from covplan import _csgraph, _paths

__all__ = ["WINDOW_FRACTION", "WINDOW_MIN", "Window", "WindowedSearch", "row_entries"]

#: array view -> its grid keys (see ``WindowedSearch._grid_keys``); goes with the view,
#: which :mod:`covplan._csgraph` rebuilds after a change to the graph.
_GRIDS: weakref.WeakKeyDictionary[Any, Any] = weakref.WeakKeyDictionary()
_UNSET = object()

#: A windowed search is used while its window holds at most
#: max(WINDOW_MIN, nodes // WINDOW_FRACTION) nodes; larger ones search the whole matrix.
WINDOW_MIN = 2048
WINDOW_FRACTION = 4


def row_entries(indptr: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Positions in a CSR's ``indices``/``data`` of the entries of ``rows`` (in row order)."""
    starts = indptr[rows].astype(np.int64)
    lens = indptr[rows + 1].astype(np.int64) - starts
    total = int(lens.sum())
    shift = np.repeat(starts - (np.cumsum(lens) - lens), lens)
    return np.arange(total, dtype=np.int64) + shift, lens


class Window:
    """A search result on the compiled backend: distances over a window of node indices.

    ``ids`` are the window's node indices over ``sorted(G)`` in ascending order
    (``None``: every node), ``d`` their distances (``inf``: beyond the cutoff),
    ``back_csr`` the CSR arrays ``(indptr, indices, data)`` whose row ``v`` lists the
    predecessors ``u`` of ``v`` in the searched graph with the edge energy
    ``w(u, v)`` (window indices), ``enter`` the cell costs of the search (or
    ``None``). Paths are rebuilt by the tie-break rule of :mod:`covplan._paths`
    (smallest tight predecessor); every edge energy is positive here, so a
    tight predecessor is strictly closer, the rebuild never backs up, and the
    predecessor of a node is a function of the distances alone: it is
    memoised, so the candidates of a step share the rebuild of their common
    part (and the energy home's for the whole plan).
    """

    __slots__ = ("back_csr", "d", "enter", "ids", "parent")

    def __init__(self, ids: np.ndarray | None, d: np.ndarray, back: tuple, enter: Any) -> None:
        self.ids = ids
        self.d = d
        self.back_csr = back
        self.enter = enter
        self.parent: dict[int, int] = {}

    def local(self, g: int) -> int:
        """The window index of node index ``g`` (-1 when outside the window)."""
        ids = self.ids
        if ids is None:
            return g
        j = int(np.searchsorted(ids, g))
        return j if j < len(ids) and int(ids[j]) == g else -1

    def forget(self, nodes: np.ndarray) -> None:
        """Drop the memoised predecessors of ``nodes`` (window indices; their inputs changed)."""
        parent = self.parent
        if parent:
            pop = parent.pop
            for v in nodes.tolist():
                pop(v, None)

    def dist(self, g: int) -> float:
        j = self.local(g)
        return float(self.d[j]) if j >= 0 else math.inf

    def reached(self) -> tuple[np.ndarray, np.ndarray]:
        """Node indices (ascending) and distances of the nodes reached."""
        j = np.flatnonzero(np.isfinite(self.d))
        return (j if self.ids is None else self.ids[j]), self.d[j]

    def path(self, s: int, t: int) -> list[int]:
        """Node indices of the tie-break path ``s -> t`` (``t`` reached)."""
        ls, lt = self.local(s), self.local(t)
        d = self.d
        if ls < 0 or lt < 0 or not math.isfinite(d[lt]):
            msg = "the target is not reachable within the cutoff"
            raise nx.NetworkXNoPath(msg)
        out = self._back(ls, lt, None)
        out.reverse()
        if self.ids is not None:
            return self.ids[out].tolist()
        return out

    def back(self, s: int, t: int, join: dict[int, int]) -> list[int]:
        """The tie-break path from ``t`` back towards ``s`` until a node of ``join`` (or ``s``).

        Window ``ids`` must be ``None`` (node indices are window indices);
        ``t`` reached. The list runs ``t`` first and ends with the first node
        met that is in ``join`` (or with ``s``).
        """
        assert self.ids is None
        return self._back(s, t, join)

    def _back(self, ls: int, lt: int, join: dict[int, int] | None) -> list[int]:
        """Window indices ``lt``, its predecessor, ... up to ``ls`` (or a node of ``join``)."""
        indptr, indices, data = self.back_csr
        d = self.d
        enter, parent, tol = self.enter, self.parent, _paths.TOL
        out = [lt]
        v = lt
        while v != ls and (join is None or v not in join):
            u = parent.get(v)
            if u is None:
                # a node has a few predecessors: plain floats beat numpy calls on
                # arrays of four (the same IEEE arithmetic, in the same order)
                lo, hi = int(indptr[v]), int(indptr[v + 1])
                us = indices[lo:hi]
                dn = float(d[v])
                c = float(enter[v]) if enter is not None else 0.0
                lim = tol * max(1.0, dn)
                rows = zip(us.tolist(), d[us].tolist(), data[lo:hi].tolist(), strict=True)
                for uu, du, w in rows:
                    if abs(du + (w + c) - dn) <= lim:
                        u = parent[v] = uu  # ascending: the smallest node
                        break
                else:
                    msg = "the distances do not lead back to the source"
                    raise nx.NetworkXNoPath(msg)
            out.append(u)
            v = u
        return out


class WindowedSearch:
    """Windowed searches on the array view (positive edge energies only).

    A search bounded by ``cutoff`` from node ``s`` only reaches nodes within
    ``cutoff / e0`` moves (``e0`` the smallest edge energy); it runs on the
    sub-matrix of those nodes (found by a move-bounded breadth-first search),
    so its cost follows the cells within reach, not the million cells of the
    graph. The distances are the same floats as a search of the whole matrix
    (shortest paths to the nodes within the cutoff stay in the window, and
    Dijkstra's distances do not depend on the order of the search), so are
    the paths rebuilt from them. Windows larger than a quarter of the graph
    search the whole matrix.
    """

    def __init__(self, view: _csgraph.ArrayView, e0: float) -> None:
        self.view = view
        self.n = len(view.nodes)
        self.e0 = e0
        self.fwd = view.csr  # row u: u's successors
        self.rev = view.reverse()  # row v: v's predecessors
        self.directed = view.directed
        self.mark = np.zeros(self.n, dtype=bool)
        self.loc = np.full(self.n, -1, dtype=np.int64)
        self.cap = max(WINDOW_MIN, self.n // WINDOW_FRACTION)
        grid = _GRIDS.get(view, _UNSET)
        self.four = False
        #: a 4-connected grid's cheapest move up, down, left and right (rows, columns)
        self.cheapest = (e0, e0, e0, e0)
        if grid is _UNSET:  # depends only on the graph: once per array view
            grid = self._grid_keys(view)
            _GRIDS[view] = (grid, self.four, self.cheapest)
        else:
            grid, self.four, self.cheapest = grid
        self.grid = grid
        self._keys: np.ndarray | None = None

    def _grid_keys(self, view: _csgraph.ArrayView) -> tuple | None:
        """``(rows, cols, keys, width, min col)`` when every node is an integer ``(row, col)``
        and every move changes each by at most 1 (covplan's grids), else ``None``.

        Then the cells within ``h`` moves of ``(r, c)`` lie in the box
        ``[r - h, r + h] × [c - h, c + h]``, which in sorted node order is one
        index range per row: found by binary search instead of a search.
        """
        nodes = view.nodes
        n = len(nodes)
        if n == 0 or not all(
            type(v) is tuple and len(v) == 2 and type(v[0]) is int and type(v[1]) is int
            for v in nodes
        ):
            return None
        rc = np.fromiter(chain.from_iterable(nodes), dtype=np.int64, count=2 * n)  # type: ignore[arg-type]
        rows, cols = rc[0::2].copy(), rc[1::2].copy()
        m = view.csr
        src = np.repeat(np.arange(n, dtype=np.int32), np.diff(m.indptr))
        dst = m.indices
        dr, dc = rows[src] != rows[dst], cols[src] != cols[dst]
        if (np.abs(rows[src] - rows[dst]) > 1).any() or (np.abs(cols[src] - cols[dst]) > 1).any():
            return None
        # no move changes both (4-connected): a path needs at least |dr| moves along the
        # rows and |dc| along the columns, each direction costing at least its cheapest move
        self.four = not bool((dr & dc).any())
        if self.four:
            step_r, step_c = rows[dst] - rows[src], cols[dst] - cols[src]
            self.cheapest = tuple(
                float(m.data[sel].min()) if sel.any() else math.inf
                for sel in (step_r < 0, step_r > 0, step_c < 0, step_c > 0)
            )
            del step_r, step_c
        del src, dr, dc
        c0 = int(cols.min())
        width = int(cols.max()) - c0 + 1
        keys = (rows - int(rows[0])) * width + (cols - c0)
        return rows, cols, keys, width, c0

    def path_energy(self, path: list[int]) -> float:
        """The energy of a path of node indices: its edges' energies summed in order.

        The same float as summing ``G``'s edge attributes one by one (the CSR
        holds them as floats, and ``sum`` adds them left to right).
        """
        if len(path) < 2:
            return 0.0
        keys = self._keys
        if keys is None:  # entry keys row * n + column: sorted, as the CSR is
            m = self.fwd
            rows = np.repeat(np.arange(self.n, dtype=np.int64), np.diff(m.indptr))
            keys = self._keys = rows * self.n + m.indices
        p = np.asarray(path, dtype=np.int64)
        pos = np.searchsorted(keys, p[:-1] * self.n + p[1:])
        return float(sum(self.fwd.data[pos].tolist()))

    def successors(self, ids: np.ndarray, reverse: bool) -> np.ndarray:
        """The nodes one move after ``ids`` (``reverse``: in the reversed graph)."""
        m = self.rev if reverse else self.fwd
        pos, _ = row_entries(m.indptr, ids)
        return m.indices[pos].astype(np.int64)

    def least_energy(
        self, s: int, ids: np.ndarray, rc: tuple[np.ndarray, np.ndarray] | None = None
    ) -> np.ndarray | None:
        """A lower bound on the energy of any path from ``s`` to each of ``ids`` (or ``None``).

        On covplan's grids (see :meth:`_grid_keys`) a move changes the row and
        the column by at most 1 each. On a 4-connected grid a path from ``s``
        to ``v`` has at least ``|dr|`` moves the row's way and ``|dc|`` the
        column's, each costing at least the cheapest move that way (in wind,
        the cheapest move upwind costs more than ``e0``); on other grids at
        least ``max(|dr|, |dc|)`` moves of at least ``e0``. ``None`` on other
        graphs. The bound is exact arithmetic; callers leave a margin for the
        rounding of a path's sum. ``rc``: the rows and columns of ``ids``, if known.
        """
        if self.grid is None:
            return None
        rows, cols = self.grid[0], self.grid[1]
        r_ids, c_ids = (rows[ids], cols[ids]) if rc is None else rc
        dr = r_ids - rows[s]
        dc = c_ids - cols[s]
        if not self.four:
            return np.maximum(np.abs(dr), np.abs(dc)) * self.e0
        up, down, left, right = self.cheapest
        with np.errstate(invalid="ignore", over="ignore"):
            along_r = np.where(dr > 0, dr * down, np.where(dr < 0, -dr * up, 0.0))
            along_c = np.where(dc > 0, dc * right, np.where(dc < 0, -dc * left, 0.0))
        return along_r + along_c

    def _box(self, s: int, hops: int) -> np.ndarray | None:
        """Sorted indices of the grid cells within ``hops`` moves' box of ``s`` (or ``None``)."""
        assert self.grid is not None
        rows, cols, keys, width, c0 = self.grid
        r0 = int(rows[0])
        r, c = int(rows[s]), int(cols[s])
        rr = np.arange(max(r - hops, r0), min(r + hops, int(rows[-1])) + 1, dtype=np.int64)
        lo_c = max(c - hops, c0) - c0
        hi_c = min(c + hops - c0, width - 1)
        lo = np.searchsorted(keys, (rr - r0) * width + lo_c, side="left")
        hi = np.searchsorted(keys, (rr - r0) * width + hi_c, side="right")
        lens = hi - lo
        total = int(lens.sum())
        if total > self.cap:
            return None
        return np.arange(total, dtype=np.int64) + np.repeat(lo - (np.cumsum(lens) - lens), lens)

    def _ball(self, m: Any, s: int, hops: int) -> np.ndarray | None:
        """Sorted indices within ``hops`` moves of ``s`` along ``m``'s rows, or ``None`` if big."""
        mark, indptr, indices = self.mark, m.indptr, m.indices
        front = np.array([s], dtype=np.int64)
        mark[s] = True
        parts = [front]
        total, small = 1, True
        for _ in range(hops):
            pos, _ = row_entries(indptr, front)
            nb = indices[pos]
            nb = np.unique(nb[~mark[nb]])
            if not len(nb):
                break
            mark[nb] = True
            parts.append(nb)
            total += len(nb)
            if total > self.cap:
                small = False
                break
            front = nb
        ids = np.concatenate(parts)
        mark[ids] = False
        if not small:
            return None
        ids.sort()
        return ids

    def _sub(
        self, m: Any, ids: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``m`` restricted to ``ids``: (indptr, local columns, data, global columns)."""
        loc = self.loc
        k = len(ids)
        loc[ids] = np.arange(k)
        pos, lens = row_entries(m.indptr, ids)
        gcols = m.indices[pos]
        cols = loc[gcols]
        loc[ids] = -1
        keep = cols >= 0
        rows = np.repeat(np.arange(k), lens)[keep]
        indptr = np.zeros(k + 1, dtype=np.int32)
        np.cumsum(np.bincount(rows, minlength=k), out=indptr[1:])
        return indptr, cols[keep].astype(np.int32), m.data[pos[keep]], gcols[keep]

    def search(
        self, s: int, *, cost: np.ndarray | None, cutoff: float | None, reverse: bool
    ) -> Window:
        """Distances from ``s`` (``reverse``: on the reversed graph) bounded by ``cutoff``."""
        m, back = (self.rev, self.fwd) if reverse else (self.fwd, self.rev)
        ids = None
        if cutoff is not None and math.isfinite(cutoff):
            hops = int(cutoff / self.e0 * (1 + 1e-9)) + 1
            ids = self._box(s, hops) if self.grid is not None else self._ball(m, s, hops)
        if ids is None:
            d = self.view.distances(s, cost=cost, cutoff=cutoff, reverse=reverse)
            return Window(None, d, (back.indptr, back.indices, back.data), cost)
        k = len(ids)
        indptr, cols, data, gcols = self._sub(m, ids)
        w = data if cost is None else data + cost[gcols]
        M = sp.csr_matrix((w, cols, indptr), shape=(k, k))
        limit = np.inf if cutoff is None else float(cutoff)
        d = dijkstra(M, directed=True, indices=int(np.searchsorted(ids, s)), limit=limit)
        if self.directed:
            B = sp.csr_matrix((data, cols, indptr), shape=(k, k)).transpose().tocsr()
            B.sort_indices()
            bk = (B.indptr, B.indices, B.data)
        else:  # the window of a symmetric matrix is symmetric
            bk = (indptr, cols, data)
        return Window(ids, d, bk, None if cost is None else cost[ids])

    def update_reverse(
        self,
        R: np.ndarray,
        cost: np.ndarray,
        before: np.ndarray,
        changed: np.ndarray,
        limit: float,
    ) -> np.ndarray | None:
        """Update ``R`` in place after the cell costs of ``changed`` rose.

        ``R`` holds the distances of a search on the reversed graph with cell
        costs ``cost`` bounded by ``limit``, computed when the costs of
        ``changed`` were ``before[changed]`` (``cost`` now holds the raised
        ones). A node's distance can change only if it is a changed cell or
        every exactly tight move into it (old costs) comes from such a node
        (moves are positive, so this is well founded; with one tight move
        from a node that keeps its distance, the node keeps its own: costs
        only rose). Those nodes are found by spreading along tight moves from
        the changed cells and searched again from their unchanged neighbours,
        bounded by ``limit``, which gives the same floats as a fresh search.
        Returns the sorted indices of the nodes whose distance changed, or
        ``None`` (and leaves ``R`` unchanged) when too many nodes would be
        searched again: then a fresh search is cheaper.
        """
        f = self
        S, P = f.rev, f.fwd  # S row a: moves a -> b of the searched graph; P row v: into v
        changed = changed[np.isfinite(R[changed])]
        if not len(changed):
            return changed
        # descendants of the changed cells along exactly tight moves (old costs)
        saved = cost[changed].copy()
        cost[changed] = before[changed]
        mark = f.mark
        mark[changed] = True
        parts, total, front, small = [changed], len(changed), changed, True
        try:
            while len(front):
                pos, lens = row_entries(S.indptr, front)
                a = np.repeat(front, lens)
                b = S.indices[pos].astype(np.int64)
                ok = ~mark[b]
                a, b, pos = a[ok], b[ok], pos[ok]
                ok = R[a] + (S.data[pos] + cost[b]) == R[b]
                nb = np.unique(b[ok])
                if not len(nb):
                    break
                # of these, the nodes whose every tight move in comes from a marked node
                # (an unmarked one keeps its distance, and with it theirs)
                pos, lens = row_entries(P.indptr, nb)
                u = P.indices[pos]
                bb = np.repeat(nb, lens)
                kept = (R[u] + (P.data[pos] + cost[bb]) == R[bb]) & ~mark[u]
                nb = nb[
                    np.bincount(np.repeat(np.arange(len(nb)), lens)[kept], minlength=len(nb)) == 0
                ]
                if not len(nb):
                    break
                mark[nb] = True
                parts.append(nb)
                total += len(nb)
                if total > max(10 * WINDOW_MIN, f.n // (16 * WINDOW_FRACTION)):
                    small = False
                    break
                front = nb
        finally:
            cost[changed] = saved
            A = np.concatenate(parts)
            mark[A] = False
        if not small:
            return None
        A.sort()
        k = len(A)
        # seeds: the best move into each node of A from an unchanged node
        loc = f.loc
        loc[A] = np.arange(k)
        pos, lens = row_entries(P.indptr, A)
        v = np.repeat(np.arange(k), lens)
        u = P.indices[pos].astype(np.int64)
        outside = (loc[u] < 0) & np.isfinite(R[u])
        seed = np.full(k, np.inf)
        np.minimum.at(
            seed, v[outside], R[u[outside]] + (P.data[pos[outside]] + cost[A[v[outside]]])
        )
        loc[A] = -1
        indptr, cols, data, gcols = f._sub(S, A)
        w = data + cost[gcols]
        has = np.flatnonzero(np.isfinite(seed))
        # node k: a virtual source with a move of cost seed[v] into each seeded node
        indptr2 = np.concatenate([indptr, [indptr[-1] + len(has)]]).astype(np.int64)
        cols2 = np.concatenate([cols, has]).astype(np.int32)
        w2 = np.concatenate([w, seed[has]])
        M = sp.csr_matrix((w2, cols2, indptr2), shape=(k + 1, k + 1))
        d = dijkstra(M, directed=True, indices=k, limit=limit)[:k]
        moved = A[d != R[A]]
        R[A] = d
        return moved
