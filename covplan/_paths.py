"""Shortest-path primitives every planner uses, with one stated tie-break rule.

All planners go through these functions so that the backend can be swapped
for a faster one (a compiled search on an array view of the same graph)
without changing any result.

Weights: the cost of moving ``u -> v`` is ``G.edges[u, v][weight]`` plus, when
``node_cost`` is given, ``node_cost[v]`` (the cost of entering ``v``; missing
nodes cost 0). Both must be >= 0. This form (edge energy plus a per-node
term) is what the planners need — e.g. the paper's reward-weighted legs — and
is what a compiled backend can evaluate on arrays. ``node_cost`` may be a
mapping node -> cost or a numpy array with one cost per node in ``sorted(G)``
order (the order of :func:`distance_array`'s nodes); the array form is what a
planner should pass on a large graph (a mapping is converted on every call).

Tie-break rule (the contract every backend reproduces): distances are exact
shortest distances; the path to ``t`` is rebuilt backwards from ``t`` by
choosing, among the predecessors ``u`` with ``dist[u] + w(u, t) == dist[t]``
(within ``TOL`` relative) that are not on the path yet, the smallest node in
Python sort order. With moves that cost 0 that choice can lead into a dead end
(a zero-cost pocket with no other way back); the rebuild then backs up and
takes the next smallest predecessor (a depth-first search, smallest first;
a node left behind is not tried again). With positive costs it never backs
up.

Backends
--------
``"networkx"`` runs :func:`networkx.single_source_dijkstra_path_length`;
``"csgraph"`` runs :func:`scipy.sparse.csgraph.dijkstra` on an array view of
the graph built once per graph and cached with it (see :mod:`covplan._csgraph`
for the cache and its invalidation rule); ``"auto"`` (the default) uses
csgraph for graphs of at least :data:`AUTO_MIN_NODES` nodes. Both give the
same distances (within ``TOL``), the same paths and the same set of nodes
within a ``cutoff`` (distance ``<= cutoff``). What csgraph does not support —
multigraphs, nodes that do not sort, weights or node costs that are not
finite numbers >= 0, a negative or NaN cutoff — always runs on networkx.
Choose the backend for a block of code with ``with backend("networkx"): ...``,
or for the whole process with :func:`set_backend` (or the environment
variable ``COVPLAN_PATHS_BACKEND`` at import).

The one difference: the *iteration order* of the dicts returned by
:func:`distances_from` / :func:`distances_to` is not part of the contract
(networkx gives settle order, csgraph sorted node order); break ties
explicitly (e.g. by node sort order), never by dict order.
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Iterator, Mapping
from contextvars import ContextVar
from numbers import Real
from typing import Any

import networkx as nx
import numpy as np

from covplan import _csgraph, _nxbulk
from covplan._errors import CovplanInputError
from covplan._types import Node

__all__ = [
    "AUTO_MIN_NODES",
    "BACKENDS",
    "TOL",
    "backend",
    "distance_array",
    "distances_from",
    "distances_to",
    "get_backend",
    "path_from_distances",
    "set_backend",
    "shortest_path",
]

TOL = 1e-9

NodeCost = Mapping[Node, float] | np.ndarray

#: The backends: ``"auto"``, ``"networkx"``, ``"csgraph"``.
BACKENDS = ("auto", "networkx", "csgraph")

#: With ``"auto"``, graphs of at least this many nodes use the compiled backend
#: (below it, building the array view costs more than the searches save).
AUTO_MIN_NODES = 1_000


def _check_backend(name: Any) -> str:
    if name not in BACKENDS:
        msg = f"backend {name!r} is not a shortest-path backend; choose one of {list(BACKENDS)}"
        raise CovplanInputError(msg)
    return str(name)


_default_backend = _check_backend(os.environ.get("COVPLAN_PATHS_BACKEND", "auto"))
_override: ContextVar[str | None] = ContextVar("covplan_paths_backend", default=None)


def get_backend() -> str:
    """The backend in force here: the innermost :func:`backend` block, else the default.

    Examples
    --------
    >>> get_backend()
    'auto'
    """
    return _override.get() or _default_backend


def set_backend(name: str) -> str:
    """Set the process-wide default backend; returns the previous one.

    Examples
    --------
    >>> previous = set_backend("networkx")
    >>> get_backend(), previous
    ('networkx', 'auto')
    >>> _ = set_backend(previous)
    """
    global _default_backend
    previous = _default_backend
    _default_backend = _check_backend(name)
    return previous


@contextlib.contextmanager
def backend(name: str) -> Iterator[str]:
    """Use backend ``name`` inside a ``with`` block (this thread / async context only).

    Raises
    ------
    CovplanInputError
        ``name`` is not one of :data:`BACKENDS`.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> G = grid_from_dims(3, 3)
    >>> with backend("csgraph"):
    ...     fast = distances_from(G, (0, 0))
    >>> with backend("networkx"):
    ...     slow = distances_from(G, (0, 0))
    >>> fast == slow
    True
    """
    token = _override.set(_check_backend(name))
    try:
        yield name
    finally:
        _override.reset(token)


# --------------------------------------------------------------------------- dispatch
def _compiled(G: nx.Graph, weight: str, cutoff: Any) -> _csgraph.ArrayView | None:
    """The array view to search on, or ``None`` for the networkx backend."""
    mode = get_backend()
    if mode == "networkx" or (mode == "auto" and len(G) < AUTO_MIN_NODES):
        return None
    if cutoff is not None and (
        isinstance(cutoff, bool) or not isinstance(cutoff, Real) or not float(cutoff) >= 0
    ):
        return None
    return _csgraph.array_view(G, weight)


def _cost_array(view: _csgraph.ArrayView, node_cost: NodeCost | None) -> tuple[bool, Any]:
    """``(usable, cost array or None)`` for a compiled search (values checked by the view)."""
    if node_cost is None:
        return True, None
    try:
        return True, view.node_cost_array(node_cost)
    except (TypeError, ValueError):
        if isinstance(node_cost, np.ndarray):
            raise
        return False, None


def _enter_cost(view: _csgraph.ArrayView, node_cost: NodeCost | None) -> Any:
    """Node index -> cost of entering it, read only for the nodes a rebuild visits."""
    if node_cost is None:
        return None
    if isinstance(node_cost, np.ndarray):
        arr = view.node_cost_array(node_cost)  # checks the shape
        return arr.item
    get, nodes = node_cost.get, view.nodes
    return lambda i: get(nodes[i], 0.0)


def _searched(view: _csgraph.ArrayView, source: Node, node_cost: NodeCost | None, **kw: Any):
    """The compiled search's distance array, or ``None`` when networkx must do it."""
    ok, cost = _cost_array(view, node_cost)
    if not ok:
        return None
    s = _source_index(view, source)
    try:
        return view.distances(s, cost=cost, **kw)
    except _csgraph.NodeCostError:
        return None


def _source_index(view: _csgraph.ArrayView, source: Node) -> int:
    i = view.index.get(source)
    if i is None:
        msg = f"Node {source} not found in graph"
        raise nx.NodeNotFound(msg)
    return i


def _as_dict(view: _csgraph.ArrayView, dist: np.ndarray) -> dict[Node, float]:
    reached = np.flatnonzero(np.isfinite(dist))
    return dict(
        zip(map(view.nodes.__getitem__, reached.tolist()), dist[reached].tolist(), strict=True)
    )


def _mapping_cost(G: nx.Graph, node_cost: NodeCost | None) -> Mapping[Node, float] | None:
    """``node_cost`` as a mapping for the networkx backend."""
    if node_cost is None or not isinstance(node_cost, np.ndarray):
        return node_cost
    nodes = _sorted_nodes_for(G, node_cost, "node_cost")
    return dict(zip(nodes, node_cost.astype(float).tolist(), strict=True))


def _sorted_nodes_for(G: nx.Graph, arr: np.ndarray, what: str) -> list[Node]:
    """``sorted(G)``, after checking that ``arr`` has one value per node in that order."""
    nodes = sorted(G)
    if arr.shape != (len(nodes),):
        msg = (
            f"{what} array has shape {arr.shape}; it must have one value per node "
            f"in sorted(G) order, shape ({len(nodes)},)"
        )
        raise ValueError(msg)
    return nodes


# --------------------------------------------------------------------------- networkx
def _weight_fn(weight: str, node_cost: Mapping[Node, float] | None):
    if node_cost is None:
        return weight
    get = node_cost.get
    return lambda u, v, d: d.get(weight, 1.0) + get(v, 0.0)


def _nx_distances_from(
    G: nx.Graph,
    source: Node,
    weight: str,
    node_cost: Mapping[Node, float] | None,
    cutoff: float | None,
) -> dict[Node, float]:
    w = _weight_fn(weight, node_cost)
    return dict(nx.single_source_dijkstra_path_length(G, source, cutoff=cutoff, weight=w))


def _rebuild(
    G: nx.Graph,
    dist: Any,
    source: Node,
    target: Node,
    weight: str,
    node_cost: Mapping[Node, float] | None,
) -> list[Node]:
    """The tie-break rebuild on the graph's own adjacency (any backend, any graph)."""
    if target not in dist:
        msg = f"node {target!r} is not reachable from {source!r}"
        raise nx.NetworkXNoPath(msg)
    get = node_cost.get if node_cost is not None else None
    pred = _nxbulk.predecessors(G)  # G.pred / G.adj without the read-only view layer

    def tight(node: Node) -> list[Node]:
        """The predecessors on a shortest path to ``node``, smallest first."""
        dn = dist[node]
        enter = get(node, 0.0) if get is not None else 0.0
        found = []
        for u, data in pred[node].items():
            du = dist.get(u)
            if du is None:
                continue
            wu = data.get(weight, 1.0) + enter
            if abs(du + wu - dn) <= TOL * max(1.0, dn):
                found.append(u)
        found.sort()
        return found

    # depth-first from the target, smallest predecessor first (shared with the compiled backend)
    path = _csgraph.backtrack(source, target, tight)
    if path is None:
        msg = f"the distances do not lead back from {target!r} to {source!r}"
        raise nx.NetworkXNoPath(msg)
    return path


class _ArrayDist(Mapping):
    """A distance array over ``sorted(G)`` seen as a mapping of the reached nodes."""

    def __init__(self, nodes: list[Node], dist: np.ndarray) -> None:
        self._index = {n: i for i, n in enumerate(nodes)}
        self._nodes = nodes
        self._dist = dist

    def __getitem__(self, node: Node) -> float:
        i = self._index[node]
        d = float(self._dist[i])
        if not math.isfinite(d):
            raise KeyError(node)
        return d

    def __iter__(self) -> Iterator[Node]:
        for i in np.flatnonzero(np.isfinite(self._dist)).tolist():
            yield self._nodes[i]

    def __len__(self) -> int:
        return int(np.isfinite(self._dist).sum())

    def __contains__(self, node: object) -> bool:
        i = self._index.get(node)
        return i is not None and bool(np.isfinite(self._dist[i]))


# --------------------------------------------------------------------------- public API
def distances_from(
    G: nx.Graph,
    source: Node,
    *,
    weight: str = "energy",
    node_cost: NodeCost | None = None,
    cutoff: float | None = None,
) -> dict[Node, float]:
    """Shortest distances from ``source`` (Dijkstra), optionally bounded by ``cutoff``.

    Parameters
    ----------
    G
        A Graph or DiGraph with non-negative edge weights.
    source
        The start node.
    weight
        The edge attribute holding the cost of a move (missing: 1.0).
    node_cost
        Extra cost of entering a node: a mapping (missing nodes cost 0) or an
        array over ``sorted(G)``.
    cutoff
        Keep only nodes at distance ``<= cutoff``.

    Returns
    -------
    dict
        node -> distance, for every node reached. Its iteration order is not
        part of the contract (see the module docstring).

    Raises
    ------
    networkx.NodeNotFound
        ``source`` is not in ``G``.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> d = distances_from(grid_from_dims(2, 2), (0, 0))
    >>> d[(1, 1)]
    2.0
    >>> distances_from(grid_from_dims(1, 3), (0, 0), node_cost={(0, 1): 5.0})[(0, 2)]
    7.0
    """
    view = _compiled(G, weight, cutoff)
    if view is not None:
        arr = _searched(view, source, node_cost, cutoff=cutoff)
        if arr is not None:
            return _as_dict(view, arr)
    return _nx_distances_from(G, source, weight, _mapping_cost(G, node_cost), cutoff)


def distances_to(
    G: nx.Graph,
    target: Node,
    *,
    weight: str = "energy",
    cutoff: float | None = None,
) -> dict[Node, float]:
    """Shortest distances from every node *to* ``target`` (the energy home).

    For an undirected graph this equals :func:`distances_from`; for a
    DiGraph it searches the reversed graph.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> distances_to(grid_from_dims(1, 3), (0, 0))[(0, 2)]
    2.0
    """
    view = _compiled(G, weight, cutoff)
    if view is not None:
        s = _source_index(view, target)
        return _as_dict(view, view.distances(s, cutoff=cutoff, reverse=True))
    H = G.reverse(copy=False) if G.is_directed() else G
    return _nx_distances_from(H, target, weight, None, cutoff)


def distance_array(
    G: nx.Graph,
    source: Node,
    *,
    weight: str = "energy",
    node_cost: NodeCost | None = None,
    cutoff: float | None = None,
    reverse: bool = False,
) -> tuple[list[Node], np.ndarray]:
    """Shortest distances from ``source`` as an array over the sorted nodes.

    The array form of :func:`distances_from` (``reverse=True``: of
    :func:`distances_to`) for planners that work on arrays: no dict of a
    million entries is built, and ``dist`` can go straight back to
    :func:`path_from_distances`.

    Parameters
    ----------
    G, source, weight, node_cost, cutoff
        As in :func:`distances_from`.
    reverse
        Distances from every node *to* ``source`` (``node_cost`` must then be
        ``None``; for entry costs on the reversed graph pass
        ``G.reverse(copy=False)``).

    Returns
    -------
    nodes : list
        ``sorted(G)``; with the csgraph backend it is the array view's own
        list, shared between calls: do not modify it.
    dist : numpy.ndarray
        ``dist[i]`` is the distance of ``nodes[i]``; ``inf`` where not reached
        (within ``cutoff``).

    Raises
    ------
    networkx.NodeNotFound
        ``source`` is not in ``G``.
    CovplanInputError
        ``node_cost`` together with ``reverse=True``.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> G = grid_from_dims(1, 4)
    >>> nodes, dist = distance_array(G, (0, 0), cutoff=2)
    >>> nodes[:2], dist.tolist()
    ([(0, 0), (0, 1)], [0.0, 1.0, 2.0, inf])
    >>> path_from_distances(G, dist, (0, 0), (0, 2))
    [(0, 0), (0, 1), (0, 2)]
    """
    if reverse and node_cost is not None:
        msg = (
            "distance_array: node_cost with reverse=True is ambiguous; "
            "pass G.reverse(copy=False) with reverse=False instead"
        )
        raise CovplanInputError(msg)
    view = _compiled(G, weight, cutoff)
    if view is not None:
        arr = _searched(view, source, node_cost, cutoff=cutoff, reverse=reverse)
        if arr is not None:
            return view.nodes, arr
    with backend("networkx"):
        if reverse:
            d = distances_to(G, source, weight=weight, cutoff=cutoff)
        else:
            d = distances_from(G, source, weight=weight, node_cost=node_cost, cutoff=cutoff)
    nodes = sorted(G)
    get = d.get
    dist = np.fromiter((get(n, math.inf) for n in nodes), dtype=float, count=len(nodes))
    return nodes, dist


def path_from_distances(
    G: nx.Graph,
    dist: Mapping[Node, float] | np.ndarray,
    source: Node,
    target: Node,
    *,
    weight: str = "energy",
    node_cost: NodeCost | None = None,
) -> list[Node]:
    """Rebuild the shortest path ``source -> target`` from distances, by the tie-break rule.

    ``dist`` must come from :func:`distances_from` (a dict) or
    :func:`distance_array` (an array over ``sorted(G)``) from ``source`` with
    the same ``weight`` and ``node_cost``. A dict is walked on G's adjacency;
    an array on the array view when the compiled backend is in force. Either
    way the rule is the same, so is the path.

    Raises
    ------
    networkx.NetworkXNoPath
        ``target`` is not in ``dist`` (not reachable within the cutoff).

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> G = grid_from_dims(2, 2)
    >>> path_from_distances(G, distances_from(G, (0, 0)), (0, 0), (1, 1))
    [(0, 0), (0, 1), (1, 1)]
    """
    if not isinstance(dist, np.ndarray):
        return _rebuild(G, dist, source, target, weight, _mapping_cost(G, node_cost))
    view = _compiled(G, weight, None)
    if view is not None and len(dist) == len(view.nodes):
        enter = _enter_cost(view, node_cost)
        s, t = view.index.get(source), view.index.get(target)
        path = None
        if s is not None and t is not None and math.isfinite(dist[t]):
            path = view.rebuild(dist, s, t, enter=enter, tol=TOL)
            if path is None:
                msg = f"the distances do not lead back from {target!r} to {source!r}"
                raise nx.NetworkXNoPath(msg)
        if path is None:
            msg = f"node {target!r} is not reachable from {source!r}"
            raise nx.NetworkXNoPath(msg)
        nodes = view.nodes
        return [nodes[i] for i in path]
    nodes = _sorted_nodes_for(G, dist, "dist")
    return _rebuild(G, _ArrayDist(nodes, dist), source, target, weight, _mapping_cost(G, node_cost))


def shortest_path(
    G: nx.Graph,
    source: Node,
    target: Node,
    *,
    weight: str = "energy",
    node_cost: NodeCost | None = None,
) -> list[Node]:
    """One shortest path by the tie-break rule (distances and rebuild in one call).

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> shortest_path(grid_from_dims(3, 3), (0, 0), (2, 2))
    [(0, 0), (0, 1), (0, 2), (1, 2), (2, 2)]
    """
    view = _compiled(G, weight, None)
    if view is not None:
        arr = _searched(view, source, node_cost)
        if arr is not None:
            return path_from_distances(G, arr, source, target, weight=weight, node_cost=node_cost)
    nc = _mapping_cost(G, node_cost)
    dist = _nx_distances_from(G, source, weight, nc, None)
    return _rebuild(G, dist, source, target, weight, nc)
