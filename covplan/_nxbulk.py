"""The one place covplan reads or writes networkx's private graph storage.

networkx keeps a graph as dicts: ``G._node`` (node -> attribute dict),
``G._adj`` (node -> neighbour -> edge attribute dict; the successors of a
DiGraph, also ``G._succ``), ``G._pred`` (a DiGraph's predecessors), a view's
``G._graph``, and ``G.__networkx_cache__`` (cleared by ``nx._clear_cache``
on every change made through the API). The public views over them
(``G.nodes``, ``G.adj``, ``G.edges(data=...)``, ``nx.set_node_attributes``)
give the same objects but build a view per lookup, which makes a pass over a
million-cell grid (the whole island at 100 m) two to nine times slower and
the grid's bulk build more than twice as slow (the measurements are in
``docs/benchmarks.md``, "networkx's storage"). So the bulk build, the array
view of the compiled backend and the per-node reads and writes of whole
graphs go through these few functions, and nothing else in covplan touches a
private attribute of a networkx graph.

Tested with networkx 3.6.1 (``tests/test_nxbulk.py`` compares every function
with its public-API equivalent, so a networkx release that changes the
storage fails there first).
"""

from __future__ import annotations

import contextlib
import gc
import itertools
from collections.abc import Iterable, Iterator, Sequence
from typing import Any

import networkx as nx
import numpy as np

from covplan._types import Node

__all__ = [
    "arcs",
    "build_from_arcs",
    "cache_dict",
    "copy_without",
    "fill",
    "gc_paused",
    "head_indices",
    "node_dicts",
    "overlay",
    "predecessors",
    "root",
    "set_node_dict",
    "successors",
    "touched",
]


def node_dicts(G: nx.Graph) -> Any:
    """Node -> its attribute dict (a mapping: the same dicts as ``G.nodes[n]``), in node order."""
    return G._node


def successors(G: nx.Graph) -> Any:
    """Node -> neighbour (successor on a DiGraph) -> the edge's attribute dict (``G.adj``)."""
    return getattr(G, "_adj", G.adj)


def predecessors(G: nx.Graph) -> Any:
    """Node -> predecessor -> the arc's attribute dict (``G.pred``; ``G.adj`` on a Graph)."""
    if G.is_directed():
        return getattr(G, "_pred", G.pred)
    return successors(G)


def fill(
    G: nx.Graph, keys: Sequence[Node], node_data: Sequence[dict], nbrs: Sequence[dict]
) -> None:
    """Insert the nodes ``keys`` with their attribute dicts and adjacency dicts into ``G``.

    ``G`` is an empty ``nx.Graph``; ``nbrs`` holds one dict per node, which
    the caller fills with ``neighbour -> edge attribute dict`` (one dict
    shared by both ends of an edge, as ``add_edge`` makes). Call
    :func:`touched` when done.
    """
    G._node.update(zip(keys, node_data, strict=True))
    G._adj.update(zip(keys, nbrs, strict=True))


def touched(G: nx.Graph) -> None:
    """Say that ``G``'s data was changed in place (clears networkx's cache of ``G``)."""
    nx._clear_cache(G)


def root(G: nx.Graph) -> nx.Graph:
    """The graph a view (``G.reverse(copy=False)``, ``G.subgraph(...)``) reads from."""
    depth = 0
    while hasattr(G, "_graph") and depth < 64:
        G = G._graph
        depth += 1
    return G


def cache_dict(G: nx.Graph) -> dict | None:
    """networkx's cache dict of ``G``'s root graph (emptied on every change made via the API)."""
    cache = getattr(root(G), "__networkx_cache__", None)
    return cache if isinstance(cache, dict) else None


def arcs(G: nx.Graph) -> tuple[list[Node], np.ndarray, list[Node], list[dict]]:
    """Every arc of ``G``, node by node, read straight from its dicts.

    Returns ``(nodes, tails, heads, data)``: ``list(G)``, and for each arc —
    those out of ``nodes[0]`` in its neighbour order (``G.adj``), then those
    of ``nodes[1]``..., as ``G.adjacency()`` gives them — the position of
    its tail in ``nodes`` (an int64 array, non-decreasing), its head and its
    attribute dict (``G``'s own dict, not a copy). On a Graph every edge
    gives two arcs, one from each end (a self-loop one).
    """
    nodes = list(node_dicts(G))
    adj = successors(G)
    # the two orders are the same for a graph changed through networkx's API only
    nbrs = list(adj.values()) if list(adj) == nodes else [adj[n] for n in nodes]
    degrees = np.fromiter(map(len, nbrs), dtype=np.int64, count=len(nbrs))
    heads = list(itertools.chain.from_iterable(nbrs))
    data = [d for nbr in nbrs for d in nbr.values()]
    return nodes, np.repeat(np.arange(len(nodes), dtype=np.int64), degrees), heads, data


def head_indices(nodes: Sequence[Node], heads: Sequence[Node]) -> np.ndarray:
    """The position in ``nodes`` of each of ``heads`` (int64; every head must be a node).

    networkx stores a neighbour under the key object it was given, which for
    a grid built in bulk (and any graph whose edges were added with its node
    objects) is the node's own key: those heads are found by their ``id``
    with one sorted search, about twice as fast as a dict look-up per head;
    the rest (equal keys that are other objects) by a dict of the nodes.
    """
    n, m = len(nodes), len(heads)
    if not n or not m:
        return np.zeros(m, dtype=np.int64)
    ids = np.fromiter(map(id, nodes), dtype=np.uint64, count=n)
    by_id = np.argsort(ids, kind="stable")
    sorted_ids = ids[by_id]
    head_ids = np.fromiter(map(id, heads), dtype=np.uint64, count=m)
    at = np.searchsorted(sorted_ids, head_ids)
    np.minimum(at, n - 1, out=at)
    found = sorted_ids[at] == head_ids  # the same live object: the node itself
    out = by_id[at]
    if not found.all():
        index = dict(zip(nodes, range(n), strict=True))
        miss = np.flatnonzero(~found)
        out[miss] = np.fromiter(
            map(index.__getitem__, map(heads.__getitem__, miss.tolist())),
            dtype=np.int64,
            count=len(miss),
        )
    return out


def _objects(items: Sequence[Any]) -> np.ndarray:
    """A 1-D object array holding ``items`` themselves (tuples are not unpacked)."""
    return np.fromiter(items, dtype=object, count=len(items))


def _grouped(counts: np.ndarray, keys: list, values: list) -> list[dict]:
    """``keys[i] -> values[i]`` cut into consecutive dicts of ``counts[0]``, ``counts[1]``..."""
    pairs = zip(keys, values, strict=True)
    return list(map(dict, map(itertools.islice, itertools.repeat(pairs), counts.tolist())))


def build_from_arcs(
    H: nx.Graph,
    keys: Sequence[Node],
    node_data: Iterable[dict],
    tails: Any,
    heads: Any,
    arc_data: Sequence[dict],
) -> None:
    """Fill the empty ``H`` with nodes and arcs, as the public API would.

    The result is exactly that of ``H.add_nodes_from(zip(keys, node_data))``
    then ``H.add_edges_from((keys[t], keys[h], d) for t, h, d in zip(tails,
    heads, arc_data))`` — the same nodes in the same order, the same
    neighbour order in ``H.adj`` (and ``H.pred`` for a DiGraph), the same
    attributes — provided no pair of nodes is given twice (on a Graph, in
    either direction). But the dicts are stored as given rather than copied
    (pass fresh ones: ``node_data[i]`` becomes ``H.nodes[keys[i]]`` and
    ``arc_data[k]`` the attribute dict of arc ``k``, shared by both ends of
    an edge of a Graph) and the adjacency dicts are made with one sort of
    the arcs, not arc by arc.

    ``H`` is an empty ``nx.Graph`` or ``nx.DiGraph`` (its ``H.graph`` may be
    set); ``tails`` and ``heads`` are integer positions in ``keys``.
    """
    n, m = len(keys), len(arc_data)
    tails = np.asarray(tails, dtype=np.int64).reshape(-1)
    heads = np.asarray(heads, dtype=np.int64).reshape(-1)
    if len(tails) != m or len(heads) != m:
        msg = f"{len(tails)} tails and {len(heads)} heads for {m} arc dicts"
        raise ValueError(msg)
    key_arr = _objects(keys)
    data_arr = _objects(arc_data)
    H._node.update(zip(keys, node_data, strict=True))
    if H.is_directed():
        # successors in arc order (the arcs of one tail keep their order), predecessors too
        out_deg, in_deg = np.bincount(tails, minlength=n), np.bincount(heads, minlength=n)
        if m and np.any(tails[1:] < tails[:-1]):
            order = np.argsort(tails, kind="stable")
            succ = _grouped(out_deg, key_arr[heads[order]].tolist(), data_arr[order].tolist())
        else:
            succ = _grouped(out_deg, key_arr[heads].tolist(), list(arc_data))
        order = np.argsort(heads, kind="stable")
        pred = _grouped(in_deg, key_arr[tails[order]].tolist(), data_arr[order].tolist())
        H._succ.update(zip(keys, succ, strict=True))
        H._pred.update(zip(keys, pred, strict=True))
    else:
        # edge k puts heads[k] in tails[k]'s dict and tails[k] in heads[k]'s (once for a
        # self-loop): the half-edges sorted by their first end, in edge order within one end
        src = np.column_stack((tails, heads)).reshape(-1)
        dst = np.column_stack((heads, tails)).reshape(-1)
        edge = np.repeat(np.arange(m, dtype=np.int64), 2)
        once = np.ones(2 * m, dtype=bool)
        once[1::2] = tails != heads
        src, dst, edge = src[once], dst[once], edge[once]
        order = np.argsort(src, kind="stable")
        degree = np.bincount(src, minlength=n)
        adj = _grouped(degree, key_arr[dst[order]].tolist(), data_arr[edge[order]].tolist())
        H._adj.update(zip(keys, adj, strict=True))
    touched(H)


def copy_without(G: nx.Graph, drop: Any) -> nx.Graph:
    """``G.copy()`` without the nodes where ``drop`` is true, and their edges.

    ``drop`` is a boolean array over ``list(G)``. The result equals
    ``H = G.copy(); H.remove_nodes_from(dropped nodes)`` — nodes, attributes
    (fresh dicts: changing ``H`` leaves ``G`` alone), node and neighbour
    order, graph attributes — but only the kept part is built, straight into
    networkx's dicts. Graph classes other than ``nx.Graph`` and
    ``nx.DiGraph`` (multigraphs, subclasses) take the public-API path.
    """
    nodes = list(node_dicts(G))
    drop = np.asarray(drop, dtype=bool).reshape(-1)
    if len(drop) != len(nodes):
        msg = f"drop has {len(drop)} entries for {len(nodes)} nodes"
        raise ValueError(msg)
    if type(G) not in (nx.Graph, nx.DiGraph):
        H = G.copy()
        H.remove_nodes_from(list(itertools.compress(nodes, drop.tolist())))
        return H
    with gc_paused():  # a million small dicts without cycles
        return _copy_without(G, drop)


def _copy_without(G: nx.Graph, drop: np.ndarray) -> nx.Graph:
    nodes, tails, heads, data = arcs(G)
    head_at = head_indices(nodes, heads)
    del heads
    keep = ~drop
    sel = keep[tails] & keep[head_at]
    if not G.is_directed():
        sel &= head_at >= tails  # each edge once, from its end met first (as G.copy() adds it)
    new_at = np.cumsum(keep) - 1  # old position -> position among the kept nodes
    keep_list = keep.tolist()
    H = G.__class__()
    H.graph.update(G.graph)
    build_from_arcs(
        H,
        list(itertools.compress(nodes, keep_list)),
        list(map(dict, itertools.compress(node_dicts(G).values(), keep_list))),
        new_at[tails[sel]],
        new_at[head_at[sel]],
        list(map(dict, itertools.compress(data, sel.tolist()))),
    )
    return H


@contextlib.contextmanager
def gc_paused() -> Iterator[None]:
    """Pause the cyclic garbage collector (restored to its previous state after)."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def overlay(G: nx.Graph) -> nx.Graph:
    """A graph of ``G``'s class with ``G``'s edges and nodes, built without copying them.

    It shares ``G``'s adjacency dicts (edges and their attribute dicts: read
    them only) and starts with ``G``'s node attribute dicts; replace a node's
    dict with :func:`set_node_dict` (never edit a shared one) to give it other
    attributes. ``G`` is not changed. A million-cell grid overlays in a
    fraction of a second, where ``G.copy()`` takes seconds and a gigabyte.
    """
    H = G.__class__()
    H.graph.update(G.graph)
    H._node = dict(G._node)
    H._adj = G._adj
    if G.is_directed():
        H._succ = G._succ
        H._pred = G._pred
    return H


def set_node_dict(H: nx.Graph, n: Node, data: dict) -> None:
    """Give node ``n`` of ``H`` the attribute dict ``data`` (networkx's cache is kept)."""
    H._node[n] = data
