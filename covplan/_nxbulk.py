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

from collections.abc import Sequence
from typing import Any

import networkx as nx

from covplan._types import Node

__all__ = [
    "cache_dict",
    "fill",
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
