"""The compiled backend of :mod:`covplan._paths`: Dijkstra on an array view of the graph.

An :class:`ArrayView` is built once per graph (and edge-weight attribute) and
cached with it: the sorted node list, the node -> index dict and a CSR matrix
(:mod:`scipy.sparse`) whose entry ``[i, j]`` is the weight of the edge
``nodes[i] -> nodes[j]`` (both directions for an undirected graph). Searches
run :func:`scipy.sparse.csgraph.dijkstra` on it, bounded by ``limit=cutoff``;
a per-node entry cost ``node_cost[v]`` is added to every entry of column
``v``, exactly the weight ``energy + node_cost[v]`` that the networkx backend
uses. Paths are rebuilt on the arrays by the same tie-break rule as
:func:`covplan._paths.path_from_distances`: index order is Python sort order
because the index is built from ``sorted(G)``.

Cache and invalidation rule
---------------------------
The view is kept in a :class:`weakref.WeakKeyDictionary` keyed by the graph
object (it goes away with the graph and is never pickled with it). It is
reused while

* a token stored in the graph's ``G.__networkx_cache__`` (of the root graph
  for a view such as ``G.reverse(copy=False)``) is still there — networkx
  clears that dict on every structural change made through its API
  (``add_*``, ``remove_*``, ``clear``, ``update``) and in
  ``nx.set_node_attributes`` / ``nx.set_edge_attributes``; and
* the number of nodes is unchanged.

Assigning an edge attribute in place (``G.edges[u, v]["energy"] = 2.0``) is
invisible to both checks: users call :func:`covplan.refresh` after such an
edit (which calls :func:`invalidate`), or use ``nx.set_edge_attributes``,
which clears the cache. A copy (``G.copy()``,
pickling) is a new graph with no view.

Supported graphs: :class:`networkx.Graph` and :class:`networkx.DiGraph` (and
their views) whose nodes sort, whose weights are finite numbers >= 0, with
fewer than 2**31 edges. Multigraphs and anything else are left to networkx by
:mod:`covplan._paths`.
"""

from __future__ import annotations

import threading
import weakref
from collections.abc import Callable, Mapping
from itertools import chain, repeat
from operator import methodcaller
from typing import Any

import networkx as nx
import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from covplan import _nxbulk
from covplan._types import Node

__all__ = ["ArrayView", "NodeCostError", "array_view", "invalidate"]


_TOKEN_KEY = "covplan._csgraph"

#: graph -> its _Entry (token, node count, sorted nodes, index, {weight: ArrayView | None})
_CACHE: weakref.WeakKeyDictionary[Any, _Entry] = weakref.WeakKeyDictionary()
_CACHE_LOCK = threading.Lock()


class NodeCostError(ValueError):
    """A node cost is negative or not finite (:mod:`covplan._paths` then uses networkx)."""


def _check_costs(values: np.ndarray) -> None:
    if not (np.isfinite(values).all() and (values >= 0).all()):
        msg = "node costs must be finite numbers >= 0"
        raise NodeCostError(msg)


def backtrack(source: Any, target: Any, tight: Callable[[Any], list]) -> list | None:
    """The tie-break rebuild shared by both backends of :mod:`covplan._paths`.

    Depth-first from ``target`` towards ``source``: at each node take the
    first (smallest) node of ``tight(node)`` — its predecessors on a shortest
    path, in ascending order — not yet tried; a dead end (only possible on
    zero-cost moves) backs up to the next one. Returns the path
    ``source -> target``, or ``None`` when the distances do not lead back.

    Examples
    --------
    >>> preds = {3: [1, 2], 2: [0], 1: []}
    >>> backtrack(0, 3, preds.__getitem__)
    [0, 2, 3]
    """
    path = [target]
    seen = {target}
    todo = [iter(tight(target))] if target != source else []
    while todo:
        best = next((u for u in todo[-1] if u not in seen), None)
        if best is None:
            todo.pop()
            path.pop()
            continue
        seen.add(best)
        path.append(best)
        if best == source:
            break
        todo.append(iter(tight(best)))
    if not path or path[-1] != source:
        return None
    path.reverse()
    return path


class ArrayView:
    """A graph as arrays: sorted nodes, their index and a CSR matrix of edge weights.

    Attributes
    ----------
    nodes : list
        ``sorted(G)``; position ``i`` is node index ``i``. Do not modify.
    index : dict
        node -> index.
    csr : scipy.sparse.csr_matrix
        ``csr[i, j]`` = weight of ``nodes[i] -> nodes[j]``; column indices of a
        row are sorted.
    directed : bool
        Whether the graph is a DiGraph.
    """

    def __init__(self, nodes: list[Node], index: dict[Node, int], csr: Any, directed: bool):
        self.nodes = nodes
        self.index = index
        self.csr = csr
        self.directed = directed
        self._rev: Any = None
        self._cols: dict[bool, tuple[np.ndarray, np.ndarray]] = {}
        self._costed: dict[bool, tuple[np.ndarray, Any]] = {}
        self._lock = threading.Lock()

    def __len__(self) -> int:
        return len(self.nodes)

    # ------------------------------------------------------------------ matrices
    def reverse(self) -> Any:
        """The CSR of the reversed graph (in-edges by row); the same matrix if undirected."""
        if not self.directed:
            return self.csr
        if self._rev is None:
            rev = self.csr.transpose().tocsr()
            rev.sort_indices()
            self._rev = rev
        return self._rev

    def _column_positions(self, m: Any) -> tuple[np.ndarray, np.ndarray]:
        """For matrix ``m``: entry positions grouped by column, and the column pointers."""
        order = np.argsort(m.indices, kind="stable")
        colptr = np.zeros(len(self.nodes) + 1, dtype=np.int64)
        np.cumsum(np.bincount(m.indices, minlength=len(self.nodes)), out=colptr[1:])
        return order, colptr

    def with_node_cost(self, cost: np.ndarray, *, reverse: bool = False) -> Any:
        """The matrix with ``cost[j]`` added to every entry of column ``j``.

        The last costed matrix is kept and updated in place when only a few
        costs changed since (a planner marks a few cells visited per step),
        so a call costs O(changed in-edges) instead of O(edges). The values
        are exactly ``weight + cost[j]`` either way.

        Raises
        ------
        NodeCostError
            A cost is negative or not finite (only the changed ones are
            checked on an update).
        """
        base = self.reverse() if reverse else self.csr
        prev = self._costed.get(reverse)
        if prev is not None:
            last, m = prev
            changed = np.flatnonzero(last != cost)
            if len(changed) <= max(64, len(cost) // 16):
                if len(changed):
                    _check_costs(cost[changed])  # the others were checked before
                    cols = self._cols.get(reverse)
                    if cols is None:
                        cols = self._cols[reverse] = self._column_positions(base)
                    order, colptr = cols
                    pos = np.concatenate([order[colptr[j] : colptr[j + 1]] for j in changed])
                    m.data[pos] = base.data[pos] + cost[base.indices[pos]]
                    last[changed] = cost[changed]
                return m
        _check_costs(cost)
        m = sp.csr_matrix(
            (base.data + cost[base.indices], base.indices, base.indptr), shape=base.shape
        )
        self._costed[reverse] = (cost.astype(float, copy=True), m)
        return m

    # ------------------------------------------------------------------ searches
    def distances(
        self,
        source: int,
        *,
        cost: np.ndarray | None = None,
        cutoff: float | None = None,
        reverse: bool = False,
    ) -> np.ndarray:
        """Distances from node index ``source`` (``inf`` where not reached within ``cutoff``)."""
        limit = np.inf if cutoff is None else float(cutoff)
        if cost is None:
            m = self.reverse() if reverse else self.csr
            return dijkstra(m, directed=True, indices=source, limit=limit)
        with self._lock:
            m = self.with_node_cost(cost, reverse=reverse)
            return dijkstra(m, directed=True, indices=source, limit=limit)

    def rebuild(
        self,
        dist: np.ndarray,
        source: int,
        target: int,
        *,
        enter: Callable[[int], float] | None = None,
        tol: float,
    ) -> list[int] | None:
        """The tie-break path ``source -> target`` as indices, or ``None`` if there is none.

        Backwards from ``target``: among the in-neighbours ``u`` not yet on the
        path with ``|dist[u] + w(u, v) + enter(v) - dist[v]| <= tol * max(1, dist[v])``
        take the smallest index (= the smallest node in sort order), backing
        up from a dead end (zero-cost moves only) as
        :func:`covplan._paths.path_from_distances` does.
        """
        if not np.isfinite(dist[target]):
            return None
        m = self.reverse()  # row v holds the in-neighbours u of v and w(u, v)
        indptr, indices, data = m.indptr, m.indices, m.data

        def tight(v: int) -> list[int]:
            lo, hi = int(indptr[v]), int(indptr[v + 1])
            us = indices[lo:hi]
            dn = float(dist[v])
            c = float(enter(v)) if enter is not None else 0.0
            ok = np.abs(dist[us] + (data[lo:hi] + c) - dn) <= tol * max(1.0, dn)
            return us[ok].tolist()  # ascending: the row's indices are sorted

        return backtrack(source, target, tight)

    def node_cost_array(self, node_cost: Mapping[Node, float] | np.ndarray) -> np.ndarray:
        """``node_cost`` as a float array over :attr:`nodes` (missing nodes cost 0)."""
        if isinstance(node_cost, np.ndarray):
            arr = np.asarray(node_cost, dtype=float)
            if arr.shape != (len(self.nodes),):
                msg = (
                    f"node_cost array has shape {arr.shape}; it must have one value per node "
                    f"in sorted(G) order, shape ({len(self.nodes)},)"
                )
                raise ValueError(msg)
            return arr
        n = len(self.nodes)
        if isinstance(node_cost, dict) and len(node_cost) == n and list(node_cost) == self.nodes:
            # keyed by every node in sorted order (a planner's dict(zip(nodes, costs)))
            return np.fromiter(node_cost.values(), dtype=float, count=n)
        if len(node_cost) >= n // 2:
            return np.fromiter(map(node_cost.get, self.nodes, repeat(0.0)), dtype=float, count=n)
        arr = np.zeros(n)
        index = self.index
        for node, c in node_cost.items():
            i = index.get(node)
            if i is not None:
                arr[i] = c
        return arr


def _token_dict(G: nx.Graph) -> dict | None:
    return _nxbulk.cache_dict(G)


class _Entry:
    __slots__ = ("edges", "index", "n", "nodes", "token", "views")

    def __init__(self, token: object, n: int, edges: int | None, nodes: list | None) -> None:
        self.token = token
        self.n = n
        self.edges = edges
        self.nodes = nodes
        self.index = None if nodes is None else {v: i for i, v in enumerate(nodes)}
        self.views: dict[str, ArrayView | None] = {}


def invalidate(G: nx.Graph) -> None:
    """Forget the cached array view of ``G`` (after editing edge weights in place).

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> G = grid_from_dims(2, 2)
    >>> float(array_view(G).csr[0, 1])
    1.0
    >>> G.edges[(0, 0), (0, 1)]["energy"] = 5.0  # invisible to the cache...
    >>> invalidate(G)  # ...so say so
    >>> float(array_view(G).csr[0, 1])
    5.0
    """
    with _CACHE_LOCK:
        _CACHE.pop(G, None)


def _build(G: nx.Graph, nodes: list[Node], index: dict[Node, int], weight: str) -> ArrayView | None:
    adj = _nxbulk.successors(G)  # successors for a DiGraph
    inner = list(map(adj.__getitem__, nodes))
    n = len(nodes)
    deg = np.fromiter(map(len, inner), dtype=np.int64, count=n)
    nnz = int(deg.sum())
    if nnz >= 2**31 - 1:
        return None
    indptr = np.zeros(n + 1, dtype=np.int32)
    np.cumsum(deg, out=indptr[1:])
    try:
        indices = np.fromiter(
            map(index.__getitem__, chain.from_iterable(inner)), dtype=np.int32, count=nnz
        )
        data = np.fromiter(
            map(
                methodcaller("get", weight, 1.0),
                chain.from_iterable(map(methodcaller("values"), inner)),
            ),
            dtype=float,
            count=nnz,
        )
    except (TypeError, ValueError, KeyError, AttributeError):
        return None
    if not (np.isfinite(data).all() and (data >= 0).all()):
        return None
    csr = sp.csr_matrix((data, indices, indptr), shape=(n, n))
    csr.sort_indices()
    return ArrayView(nodes, index, csr, G.is_directed())


def array_view(G: nx.Graph, weight: str = "energy") -> ArrayView | None:
    """The cached :class:`ArrayView` of ``G`` for edge attribute ``weight``.

    ``None`` when the graph is not supported (a multigraph, nodes that do not
    sort, weights that are not finite numbers >= 0). A missing weight
    attribute counts 1.0, as in the networkx backend. See the module
    docstring for when the cached view is rebuilt.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> G = grid_from_dims(1, 3)
    >>> view = array_view(G)
    >>> view.nodes, view.csr.toarray().tolist()
    ([(0, 0), (0, 1), (0, 2)], [[0.0, 1.0, 0.0], [1.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    >>> array_view(G) is view  # cached with the graph
    True
    >>> G.add_edge((0, 0), (0, 2), energy=1.5)  # a change through networkx's API...
    >>> array_view(G) is view  # ...rebuilds it
    False
    """
    if G.is_multigraph():
        return None
    tokens = _token_dict(G)
    n = len(G)
    edges = None if tokens is not None else G.number_of_edges()
    key = (_TOKEN_KEY, id(G))
    with _CACHE_LOCK:
        entry = _CACHE.get(G)
        if entry is not None and (
            entry.n != n
            or entry.edges != edges
            or (tokens is not None and tokens.get(key) is not entry.token)
        ):
            entry = None
        if entry is not None and weight in entry.views:
            return entry.views[weight]
    if entry is None:
        try:
            nodes: list | None = sorted(G)
        except TypeError:  # nodes that do not sort: no index order = sort order
            nodes = None
        entry = _Entry(object(), n, edges, nodes)
        if tokens is not None:
            tokens[key] = entry.token
    view = None
    if entry.nodes is not None and entry.index is not None:
        view = _build(G, entry.nodes, entry.index, weight)
    entry.views[weight] = view
    with _CACHE_LOCK:
        _CACHE[G] = entry
    return view
