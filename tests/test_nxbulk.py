"""covplan._nxbulk (networkx's private storage) against networkx's public API.

Every function must give what the public API gives on the installed
networkx; a release that changes the storage fails here first.
"""

from __future__ import annotations

import networkx as nx
import numpy as np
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


# --------------------------------------------------------------------------- bulk builders
def assert_same_graph(H, ref):
    """H and ref agree in class, attributes, node order, neighbour order and every dict."""
    assert type(H) is type(ref)
    assert H.graph == ref.graph
    assert list(H.nodes(data=True)) == list(ref.nodes(data=True))
    assert list(H.edges(data=True)) == list(ref.edges(data=True))
    # the attribute dicts' keys in the same order too
    assert [list(d) for _, d in H.nodes(data=True)] == [list(d) for _, d in ref.nodes(data=True)]
    assert [list(d) for *_, d in H.edges(data=True)] == [list(d) for *_, d in ref.edges(data=True)]
    for n in ref:
        assert list(H.adj[n].items()) == list(ref.adj[n].items())
        if ref.is_directed():
            assert list(H.pred[n].items()) == list(ref.pred[n].items())
    assert nx.utils.graphs_equal(H, ref)
    # networkx's own consistency: both ends of an edge (or tail and head of an arc) share
    # one attribute dict, as add_edge makes them
    pred = H.pred if H.is_directed() else H.adj
    for u, v, d in H.edges(data=True):
        assert pred[v][u] is d


def _random_arcs(seed, n, m, *, directed):
    """m distinct pairs (some self-loops) over n nodes, in random (unsorted) order."""
    rng = np.random.default_rng(seed)
    pairs, seen = [], set()
    while len(pairs) < m:
        t, h = (int(x) for x in rng.integers(0, n, size=2))
        key = (t, h) if directed else frozenset((t, h))
        if key not in seen:
            seen.add(key)
            pairs.append((t, h))
    return pairs


@pytest.mark.parametrize("directed", [False, True], ids=["graph", "digraph"])
@pytest.mark.parametrize("seed", range(4))
def test_build_from_arcs_equals_add_nodes_and_edges(directed, seed):
    keys = [(i // 4, i % 4) for i in range(12)] + ["depot", 7]  # mixed keys, 2 isolated
    pairs = _random_arcs(seed, 12, 30, directed=directed)
    if seed % 2:
        pairs.sort()  # tails in order (the fast path for successors)
    node_data = [{"importance": float(i), "inside": i % 3 == 0} for i in range(len(keys))]
    arc_data = [{"length": float(k), "energy": 1.0 + k, "tag": f"a{k}"} for k in range(30)]
    cls = nx.DiGraph if directed else nx.Graph
    ref = cls(name="ref", crs=None)
    ref.add_nodes_from((k, dict(d)) for k, d in zip(keys, node_data, strict=True))
    arcs = zip(pairs, arc_data, strict=True)
    ref.add_edges_from((keys[t], keys[h], dict(d)) for (t, h), d in arcs)
    H = cls(name="ref", crs=None)
    tails, heads = zip(*pairs, strict=True)
    _nxbulk.build_from_arcs(H, keys, node_data, np.array(tails), list(heads), arc_data)
    assert_same_graph(H, ref)
    assert H.nodes["depot"] is node_data[-2]  # stored, not copied
    assert H.edges[keys[pairs[0][0]], keys[pairs[0][1]]] is arc_data[0]
    H.add_edge("depot", 7, energy=3.0)  # and it is an ordinary graph after
    assert H.has_edge("depot", 7) and ("depot" in H.pred[7] if directed else True)


def test_build_from_arcs_empty_and_mismatched():
    H = nx.DiGraph()
    _nxbulk.build_from_arcs(H, [], [], [], [], [])
    assert H.number_of_nodes() == 0
    G = nx.Graph()
    _nxbulk.build_from_arcs(G, ["a"], [{}], [], [], [])
    assert list(G.nodes(data=True)) == [("a", {})] and G.number_of_edges() == 0
    with pytest.raises(ValueError, match="1 tails and 1 heads for 0 arc dicts"):
        _nxbulk.build_from_arcs(nx.Graph(), ["a"], [{}], [0], [0], [])


@pytest.mark.parametrize("name", list(_graphs()))
def test_arcs_are_the_adjacency(name):
    G = _graphs()[name]
    nodes, tails, heads, data = _nxbulk.arcs(G)
    assert nodes == list(G)
    want = [(u, v, d) for u, nbrs in G.adjacency() for v, d in nbrs.items()]
    got = [(nodes[t], v, d) for t, v, d in zip(tails.tolist(), heads, data, strict=True)]
    assert got == want
    assert all(a[2] is b[2] for a, b in zip(got, want, strict=True))  # G's own dicts
    assert _nxbulk.head_indices(nodes, heads).tolist() == [nodes.index(v) for v in heads]


def _copy_cases():
    from covplan.datasets import hawaii_grid

    G = grid_from_dims(4, 5, connectivity=8)  # the neighbour order of the bulk build
    G.add_edge((0, 0), (0, 0), length=0.0, energy=0.0)  # a self-loop
    G.edges[(1, 1), (1, 2)]["road"] = "A1"
    G.graph["no_fly"] = [{"name": "old"}]
    D = G.to_directed()
    D.remove_edge((1, 1), (1, 2))
    D.edges[(2, 2), (1, 2)]["energy"] = 7.0
    H = hawaii_grid(20_000)  # the neighbour order of G.copy()
    rng = np.random.default_rng(5)
    return {
        "graph": (G, rng.random(len(G)) < 0.3),
        "digraph": (D, rng.random(len(D)) < 0.3),
        "hawaii": (H, rng.random(len(H)) < 0.5),
        "none dropped": (G, np.zeros(len(G), dtype=bool)),
        "all dropped": (D, np.ones(len(D), dtype=bool)),
    }


@pytest.mark.parametrize("case", list(_copy_cases()))
def test_copy_without_equals_copy_then_remove_nodes(case):
    G, drop = _copy_cases()[case]
    before = (list(G.nodes(data=True)), list(G.edges(data=True)), dict(G.graph))
    ref = G.copy()
    ref.remove_nodes_from([n for n, d in zip(list(G), drop.tolist(), strict=True) if d])
    H = _nxbulk.copy_without(G, drop)
    assert_same_graph(H, ref)
    # fresh dicts: changing H leaves G as it was
    for n, d in H.nodes(data=True):
        assert d is not G.nodes[n]
        d["importance"] = -1.0
    for _, _, d in H.edges(data=True):
        d["energy"] = -1.0
    H.graph["name"] = "changed"
    if H.number_of_nodes():
        H.remove_node(next(iter(H)))
    assert (list(G.nodes(data=True)), list(G.edges(data=True)), dict(G.graph)) == before
    assert all(d["importance"] != -1.0 for _, d in G.nodes(data=True))


def test_copy_without_other_graph_classes_use_the_public_api():
    class Grid(nx.Graph):
        pass

    G = Grid(grid_from_dims(2, 3))
    drop = np.array([False, True, False, False, False, True])
    H = _nxbulk.copy_without(G, drop)
    ref = G.copy()
    ref.remove_nodes_from([(0, 1), (1, 2)])
    assert_same_graph(H, ref)
    with pytest.raises(ValueError, match="drop has 2 entries for 6 nodes"):
        _nxbulk.copy_without(G, [True, False])


def test_head_indices_finds_equal_keys_that_are_other_objects():
    # the nodes themselves (found by id), equal tuples made afresh (found by the dict
    # fallback), a key of another type equal to a node's, and repeats, in any order
    nodes = [(r, c) for r in range(3) for c in range(4)] + ["depot", 7]
    heads = [nodes[5], (0, 1), "depot", 7.0, nodes[0], (2, 3), nodes[5], tuple([1, 2])]
    want = [nodes.index(h) for h in heads]
    got = _nxbulk.head_indices(nodes, heads)
    assert got.dtype == np.int64 and got.tolist() == want
    assert _nxbulk.head_indices(nodes, []).tolist() == []
    assert _nxbulk.head_indices(nodes, nodes).tolist() == list(range(len(nodes)))
    with pytest.raises(KeyError):
        _nxbulk.head_indices(nodes, [(9, 9)])


def test_arcs_of_a_graph_built_with_fresh_key_objects():
    # add_edge with new tuples each time: the adjacency keys are not the node objects
    G = nx.Graph()
    G.add_nodes_from([(0, 0), (0, 1), (1, 0), (1, 1)])
    for u, v in [((0, 0), (0, 1)), ((1, 1), (0, 1)), ((1, 0), (0, 0))]:
        G.add_edge(tuple(list(u)), tuple(list(v)), length=1.0)
    nodes, _, heads, _ = _nxbulk.arcs(G)
    assert any(h is not nodes[nodes.index(h)] for h in heads)
    assert _nxbulk.head_indices(nodes, heads).tolist() == [nodes.index(v) for v in heads]
    drop = np.array([False, True, False, False])
    ref = G.copy()
    ref.remove_node((0, 1))
    assert_same_graph(_nxbulk.copy_without(G, drop), ref)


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
