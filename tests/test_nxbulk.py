"""covplan._nxbulk (networkx's private storage) against networkx's public API.

Every function must give what the public API gives on the installed
networkx; a release that changes the storage fails here first.
"""

from __future__ import annotations

import networkx as nx
import pytest

from covplan import _nxbulk
from covplan.grid import grid_from_dims


def _graphs():
    G = grid_from_dims(3, 4)
    D = G.to_directed()
    D.remove_edge((0, 0), (0, 1))
    D.edges[(1, 1), (1, 2)]["energy"] = 2.5
    return {
        "graph": G,
        "digraph": D,
        "reverse view": D.reverse(copy=False),
        "subgraph view": G.subgraph([(0, 0), (0, 1), (1, 1)]),
    }


@pytest.mark.parametrize("name", list(_graphs()))
def test_reads_equal_the_public_views(name):
    G = _graphs()[name]
    nodes = _nxbulk.node_dicts(G)
    assert list(nodes) == list(G.nodes)
    assert all(nodes[n] is G.nodes[n] for n in G)  # the same dicts, not copies
    succ = _nxbulk.successors(G)
    pred = _nxbulk.predecessors(G)
    public_pred = G.pred if G.is_directed() else G.adj
    for n in G:
        assert list(succ[n]) == list(G.adj[n])
        assert all(succ[n][v] is G.adj[n][v] for v in G.adj[n])
        assert list(pred[n]) == list(public_pred[n])
        assert all(pred[n][u] is public_pred[n][u] for u in public_pred[n])


def test_root_and_cache_dict_of_views():
    G = grid_from_dims(2, 2)
    D = G.to_directed()
    assert _nxbulk.root(G) is G
    assert _nxbulk.root(G.subgraph([(0, 0)])) is G
    assert _nxbulk.root(D.reverse(copy=False)) is D
    cache = _nxbulk.cache_dict(D.reverse(copy=False))
    assert cache is _nxbulk.cache_dict(D) and isinstance(cache, dict)
    cache["probe"] = 1
    D.add_edge((0, 0), (1, 1))  # the public API empties it...
    assert "probe" not in _nxbulk.cache_dict(D)
    cache = _nxbulk.cache_dict(D)
    cache["probe"] = 1
    _nxbulk.touched(D)  # ...and so does touched()
    assert "probe" not in _nxbulk.cache_dict(D)


def test_fill_equals_add_nodes_and_edges():
    keys = [(0, 0), (0, 1), (1, 0)]
    attrs = [{"importance": float(i)} for i in range(3)]
    edges = [((0, 0), (0, 1), {"energy": 1.0}), ((0, 0), (1, 0), {"energy": 2.0})]
    ref = nx.Graph()
    ref.add_nodes_from(zip(keys, [dict(a) for a in attrs], strict=True))
    ref.add_edges_from((u, v, dict(d)) for u, v, d in edges)
    G = nx.Graph()
    nbrs: list[dict] = [{} for _ in keys]
    _nxbulk.fill(G, keys, attrs, nbrs)
    where = {k: i for i, k in enumerate(keys)}
    for u, v, d in edges:
        d = dict(d)
        nbrs[where[u]][v] = d
        nbrs[where[v]][u] = d
    _nxbulk.touched(G)
    assert list(G.nodes(data=True)) == list(ref.nodes(data=True))
    assert list(G.edges(data=True)) == list(ref.edges(data=True))
    for n in G:
        assert list(G.adj[n].items()) == list(ref.adj[n].items())
    G.add_edge((0, 1), (1, 0), energy=3.0)  # and it stays an ordinary graph
    assert G.number_of_edges() == 3 and G.degree((1, 0)) == 2


@pytest.mark.parametrize("directed", [False, True])
def test_overlay_equals_a_copy_and_leaves_G_alone(directed):
    G = nx.DiGraph() if directed else nx.Graph()
    G.graph["cell_size"] = 5.0
    G.add_nodes_from([(0, {"importance": 1.0}), (1, {"importance": 2.0}), (2, {"importance": 3.0})])
    G.add_edges_from([(0, 1, {"energy": 1.0}), (1, 2, {"energy": 2.0}), (2, 0, {"energy": 4.0})])
    H = _nxbulk.overlay(G)
    ref = G.copy()
    assert type(H) is type(G) and H.graph == ref.graph
    assert list(H.nodes(data=True)) == list(ref.nodes(data=True))
    assert list(H.edges(data=True)) == list(ref.edges(data=True))
    if directed:
        assert {n: dict(H.pred[n]) for n in H} == {n: dict(ref.pred[n]) for n in ref}
    assert nx.shortest_path_length(H, 0, 2, weight="energy") == 3.0
    _nxbulk.set_node_dict(H, 1, {**G.nodes[1], "importance": 0.0})
    assert H.nodes[1]["importance"] == 0.0 and G.nodes[1]["importance"] == 2.0
    assert [d for _, d in H.nodes(data="importance")] == [1.0, 0.0, 3.0]
    _nxbulk.set_node_dict(H, 1, _nxbulk.node_dicts(G)[1])
    assert H.nodes[1] is G.nodes[1]
