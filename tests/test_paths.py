"""The shortest-path primitives: the compiled (csgraph) backend gives what networkx gives.

Property tests on small random graphs, 4- and 8-connected grids with holes and
several components, DiGraphs, cutoffs and node costs: the same distances
(within TOL), the same reached sets, the same tie-break paths. Plus the array
view's cache rules, the backend switch, the fallbacks, and the bulk grid
build the array view relies on (node order = sorted order).
"""

from __future__ import annotations

import gc
import math
import weakref
from itertools import pairwise

import networkx as nx
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from covplan import _csgraph, _paths
from covplan._errors import CovplanInputError
from covplan._paths import (
    TOL,
    backend,
    distance_array,
    distances_from,
    distances_to,
    get_backend,
    path_from_distances,
    set_backend,
    shortest_path,
)
from covplan.grid import _build_grid, grid_from_dims
from covplan.importance import set_importance

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
# weights with many exact ties (0, 1, 2) and some irrational ones
WEIGHTS = (0.0, 0.5, 1.0, 1.0, 2.0, math.sqrt(2.0))
CUTOFFS = (None, 0.0, 1.0, 2.5, 3.0, 4.0, 7.5)


# --------------------------------------------------------------------------- graphs
@st.composite
def random_graphs(draw, directed: bool | None = None):
    """A gnm random graph (several components likely) with random energies."""
    n = draw(st.integers(1, 14))
    m = draw(st.integers(0, n * (n - 1) // 2))
    seed = draw(st.integers(0, 2**31 - 1))
    is_dir = draw(st.booleans()) if directed is None else directed
    G = nx.gnm_random_graph(n, m, seed=seed, directed=is_dir)
    rng = np.random.default_rng(seed)
    for u, v in G.edges:
        G.edges[u, v]["energy"] = float(rng.choice(WEIGHTS))
    if draw(st.booleans()):  # tuple keys like a grid's, in a shuffled insertion order
        order = rng.permutation(n).tolist()
        G = nx.relabel_nodes(G, {i: (order[i] % 4, order[i] // 4) for i in range(n)})
    return G


@st.composite
def grids_with_holes(draw):
    """A 4- or 8-connected grid with holes (often several components), random energies."""
    rows, cols = draw(st.integers(1, 7)), draw(st.integers(1, 7))
    conn = draw(st.sampled_from([4, 8]))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    G = grid_from_dims(rows, cols, connectivity=conn)
    holes = [n for n in sorted(G)[1:] if rng.random() < 0.25]  # (0, 0) always stays
    G.remove_nodes_from(holes)
    if draw(st.booleans()):
        nx.set_edge_attributes(G, {e: float(rng.choice(WEIGHTS)) for e in G.edges}, "energy")
    return G


def any_graph():
    return st.one_of(random_graphs(), grids_with_holes())


@st.composite
def node_costs(draw, G):
    """None, a mapping over some nodes (plus an unknown key), or an array over sorted(G)."""
    kind = draw(st.sampled_from(["none", "mapping", "array"]))
    if kind == "none" or len(G) == 0:
        return None
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    values = rng.choice([0.0, 0.25, 1.0, 3.0], size=len(G))
    if kind == "array":
        return values
    cost = {n: float(v) for n, v in zip(sorted(G), values, strict=True) if rng.random() < 0.7}
    cost["not a node"] = 99.0  # ignored, like any node not in G
    return cost


def both(fn, *args, **kwargs):
    with backend("networkx"):
        slow = fn(*args, **kwargs)
    with backend("csgraph"):
        fast = fn(*args, **kwargs)
    return slow, fast


def assert_same_distances(slow: dict, fast: dict) -> None:
    assert set(slow) == set(fast)
    for n, d in slow.items():
        assert abs(fast[n] - d) <= TOL * max(1.0, d), n


def assert_is_shortest(G, path, dist, source, target, node_cost) -> None:
    """Checked independently: a walk along edges whose cost is the distance."""
    assert path[0] == source and path[-1] == target
    cost = node_cost
    if isinstance(node_cost, np.ndarray):
        cost = dict(zip(sorted(G), node_cost.tolist(), strict=True))
    total = 0.0
    for a, b in pairwise(path):
        assert G.has_edge(a, b)
        total += G.edges[a, b].get("energy", 1.0) + (cost or {}).get(b, 0.0)
    assert total == pytest.approx(dist[target], rel=1e-9, abs=1e-9)
    assert len(set(path)) == len(path)


# --------------------------------------------------------------------------- properties
@SETTINGS
@given(data=st.data())
def test_distances_paths_and_reached_sets_agree(data):
    G = data.draw(any_graph())
    source = data.draw(st.sampled_from(sorted(G)))
    cost = data.draw(node_costs(G))
    cutoff = data.draw(st.sampled_from(CUTOFFS))
    slow, fast = both(distances_from, G, source, node_cost=cost, cutoff=cutoff)
    assert_same_distances(slow, fast)
    # the reached set is exactly what networkx itself reaches within the cutoff
    if cost is None:
        ref = nx.single_source_dijkstra_path_length(G, source, cutoff=cutoff, weight="energy")
        assert set(ref) == set(fast)
    (nodes_s, arr_s), (nodes_f, arr_f) = both(
        distance_array, G, source, node_cost=cost, cutoff=cutoff
    )
    assert nodes_s == nodes_f == sorted(G)
    assert np.array_equal(np.isfinite(arr_s), np.isfinite(arr_f))
    assert {n for n, d in zip(nodes_f, arr_f, strict=True) if np.isfinite(d)} == set(slow)
    for target in sorted(slow):
        p_ref = path_from_distances(G, slow, source, target, node_cost=cost)
        assert_is_shortest(G, p_ref, slow, source, target, cost)
        p_dict = path_from_distances(G, fast, source, target, node_cost=cost)
        p_slow_arr, p_fast_arr = both(path_from_distances, G, arr_f, source, target, node_cost=cost)
        assert p_dict == p_slow_arr == p_fast_arr == p_ref
        if cutoff is None:
            assert both(shortest_path, G, source, target, node_cost=cost) == (p_ref, p_ref)
    for target in sorted(set(G) - set(slow)):
        for b in ("networkx", "csgraph"):
            with backend(b), pytest.raises(nx.NetworkXNoPath, match="is not reachable from"):
                path_from_distances(G, arr_f, source, target, node_cost=cost)


@SETTINGS
@given(G=random_graphs(directed=True), data=st.data())
def test_directed_graphs_agree_both_ways(G, data):
    target = data.draw(st.sampled_from(sorted(G)))
    cutoff = data.draw(st.sampled_from(CUTOFFS))
    slow, fast = both(distances_to, G, target, cutoff=cutoff)
    assert_same_distances(slow, fast)
    ref = nx.single_source_dijkstra_path_length(
        G.reverse(copy=True), target, cutoff=cutoff, weight="energy"
    )
    assert set(ref) == set(fast)
    _, arr = distance_array(G, target, cutoff=cutoff, reverse=True)
    assert {n for n, d in zip(sorted(G), arr, strict=True) if np.isfinite(d)} == set(slow)
    # the reversed view, as a planner passes it for the way home
    H = G.reverse(copy=False)
    cost = data.draw(node_costs(G))
    s2, f2 = both(distances_from, H, target, node_cost=cost, cutoff=cutoff)
    assert_same_distances(s2, f2)
    _, arr2 = distance_array(H, target, node_cost=cost, cutoff=cutoff)
    for v in sorted(s2):
        p = path_from_distances(H, s2, target, v, node_cost=cost)
        assert both(path_from_distances, H, arr2, target, v, node_cost=cost) == (p, p)
        assert p[0] == target and p[-1] == v


@SETTINGS
@given(G=grids_with_holes(), data=st.data())
def test_node_cost_updates_between_calls_agree(G, data):
    """The compiled backend updates its costed matrix in place: check a sequence of calls."""
    source = data.draw(st.sampled_from(sorted(G)))
    rng = np.random.default_rng(data.draw(st.integers(0, 2**31 - 1)))
    cost = rng.choice([0.0, 1.0, 2.0], size=len(G))
    for _ in range(4):
        slow, fast = both(distances_from, G, source, node_cost=cost)
        assert_same_distances(slow, fast)
        _, arr = distance_array(G, source, node_cost=cost)
        for t in sorted(slow)[:5]:
            p = path_from_distances(G, slow, source, t, node_cost=cost)
            assert both(path_from_distances, G, arr, source, t, node_cost=cost) == (p, p)
        cost = cost.copy()
        changed = rng.random(len(G)) < 0.2  # a few cells change, like visited cells
        cost[changed] = rng.choice([0.0, 5.0], size=int(changed.sum()))


def test_large_grid_with_holes_agrees_and_ties_break_to_the_smaller_node():
    G = grid_from_dims(40, 40, connectivity=8)
    G.remove_nodes_from([(r, c) for r in range(5, 35) for c in (20, 21) if r != 30])
    G.remove_nodes_from([(r, c) for r in range(36, 40) for c in range(36, 40)])  # an island
    G.add_node((39, 39), importance=0.0)
    source = (20, 3)
    slow, fast = both(distances_from, G, source)
    assert_same_distances(slow, fast)
    assert (39, 39) not in fast  # another component
    _, arr = distance_array(G, source)
    with backend("csgraph"):
        p = path_from_distances(G, arr, source, (20, 38))
    assert p == path_from_distances(G, slow, source, (20, 38))
    assert (30, 20) in p and (30, 21) in p  # through the one gap in the wall
    # a straight row: the rook path along row 0 ties with none; on a 4-grid the tie
    # between "right first" and "down first" goes to the smaller predecessor
    G4 = grid_from_dims(3, 3)
    with backend("csgraph"):
        assert shortest_path(G4, (0, 0), (2, 2)) == [(0, 0), (0, 1), (0, 2), (1, 2), (2, 2)]


# --------------------------------------------------------------------------- fallbacks
def test_unsupported_graphs_fall_back_to_networkx():
    M = nx.MultiGraph()
    M.add_edge(0, 1, energy=2.0)
    M.add_edge(0, 1, energy=1.0)
    assert _csgraph.array_view(M) is None
    with backend("csgraph"):
        assert distances_from(M, 0) == {0: 0, 1: 1.0}
    mixed = nx.path_graph(["a", 1, "b"])  # nodes that do not sort
    assert _csgraph.array_view(mixed) is None
    with backend("csgraph"):
        assert distances_from(mixed, "a") == {"a": 0, 1: 1, "b": 2}
    neg = nx.path_graph(3)
    nx.set_edge_attributes(neg, -1.0, "energy")
    assert _csgraph.array_view(neg) is None
    G = grid_from_dims(1, 3)
    with backend("csgraph"):  # a negative node cost or cutoff: networkx decides
        assert distances_from(G, (0, 0), cutoff=-1) == {(0, 0): 0}
        slow = distances_from(G, (0, 0), node_cost={(0, 1): -0.5})
    with backend("networkx"):
        assert slow == distances_from(G, (0, 0), node_cost={(0, 1): -0.5})
    # a cost array that turns negative between calls (the in-place update checks it)
    cost = np.zeros(3)
    with backend("csgraph"):
        assert distances_from(G, (0, 0), node_cost=cost)[(0, 2)] == 2.0
        cost[1] = -0.5
        assert distances_from(G, (0, 0), node_cost=cost) == slow
        cost[1] = 0.5
        assert distances_from(G, (0, 0), node_cost=cost)[(0, 2)] == 2.5


def test_missing_nodes_raise_the_same_errors():
    G = grid_from_dims(2, 2)
    for b in ("networkx", "csgraph"):
        with backend(b):
            with pytest.raises(nx.NodeNotFound, match=r"Node \(5, 5\) not found in graph"):
                distances_from(G, (5, 5))
            with pytest.raises(nx.NodeNotFound, match=r"Node \(5, 5\) not found in graph"):
                distance_array(G, (5, 5))
            with pytest.raises(nx.NetworkXNoPath, match=r"node \(5, 5\) is not reachable"):
                shortest_path(G, (0, 0), (5, 5))


def test_bad_node_cost_array_and_reverse_with_node_cost_are_refused():
    G = grid_from_dims(2, 2)
    for b in ("networkx", "csgraph"):
        with backend(b), pytest.raises(ValueError, match=r"shape \(3,\).*shape \(4,\)"):
            distances_from(G, (0, 0), node_cost=np.zeros(3))
    with pytest.raises(CovplanInputError, match="node_cost with reverse=True"):
        distance_array(G, (0, 0), node_cost=np.zeros(4), reverse=True)


# --------------------------------------------------------------------------- backend switch
def test_backend_switch_and_auto_threshold(monkeypatch):
    assert get_backend() == "auto"
    with backend("networkx"):
        assert get_backend() == "networkx"
        with backend("csgraph"):
            assert get_backend() == "csgraph"
        assert get_backend() == "networkx"
    assert get_backend() == "auto"
    previous = set_backend("csgraph")
    try:
        assert previous == "auto" and get_backend() == "csgraph"
    finally:
        set_backend(previous)
    with (
        pytest.raises(CovplanInputError, match=r"backend 'scipy' is not.*'csgraph'"),
        backend("scipy"),
    ):
        pass
    with pytest.raises(CovplanInputError, match="backend 'fast' is not"):
        set_backend("fast")
    # auto: small graphs stay on networkx (no array view is made), large ones use csgraph
    G = grid_from_dims(5, 5)
    monkeypatch.setattr(_paths, "AUTO_MIN_NODES", 26)
    distances_from(G, (0, 0))
    assert G not in _csgraph._CACHE
    monkeypatch.setattr(_paths, "AUTO_MIN_NODES", 25)
    distances_from(G, (0, 0))
    assert G in _csgraph._CACHE


# --------------------------------------------------------------------------- cache rules
def test_view_is_cached_and_rebuilt_on_changes():
    G = grid_from_dims(3, 3)
    view = _csgraph.array_view(G)
    assert view.nodes == sorted(G)
    assert all(view.index[n] == i for i, n in enumerate(view.nodes))
    assert _csgraph.array_view(G) is view
    assert _csgraph.array_view(G, "length") is not view  # one view per weight...
    assert _csgraph.array_view(G, "length").nodes is view.nodes  # ...sharing the nodes
    G.add_edge((0, 0), (2, 2), energy=0.5, length=1.0)  # networkx API: rebuilt
    v2 = _csgraph.array_view(G)
    assert v2 is not view
    with backend("csgraph"):
        assert distances_from(G, (0, 0))[(2, 2)] == 0.5
    nx.set_edge_attributes(G, {((0, 0), (2, 2)): 3.0}, "energy")  # clears the cache too
    with backend("csgraph"):
        assert distances_from(G, (0, 0))[(2, 2)] == 3.0
    G.edges[(0, 0), (2, 2)]["energy"] = 0.25  # in place: invisible until invalidate()
    with backend("csgraph"):
        assert distances_from(G, (0, 0))[(2, 2)] == 3.0
        _csgraph.invalidate(G)
        assert distances_from(G, (0, 0))[(2, 2)] == 0.25
    H = G.reverse(copy=False) if G.is_directed() else G.subgraph(list(G))
    hv = _csgraph.array_view(H)
    G.remove_edge((0, 0), (2, 2))  # a change to the root graph invalidates the view's view
    assert _csgraph.array_view(H) is not hv


def test_public_refresh_after_in_place_edits():
    import covplan

    G = set_importance(grid_from_dims(1, 3), [[0, 1, 5]])
    with backend("csgraph"):
        assert covplan.plan_coverage(G, (0, 0), 4, method="paper").metrics.reward == 6.0
        G.edges[(0, 1), (0, 2)]["energy"] = 3.0  # in place: the cached view is stale
        assert _csgraph.array_view(G).csr[1, 2] == 1.0
        assert covplan.refresh(G) is G
        assert _csgraph.array_view(G).csr[1, 2] == 3.0
        plan = covplan.plan_coverage(G, (0, 0), 4, method="paper")
    assert plan.walk == ((0, 0), (0, 1), (0, 0)) and plan.metrics.reward == 1.0


def test_view_goes_away_with_its_graph():
    G = grid_from_dims(4, 4)
    view = weakref.ref(_csgraph.array_view(G))
    graph = weakref.ref(G)
    assert view() is not None
    del G
    gc.collect()
    assert graph() is None  # the cache does not keep the graph alive...
    assert view() is None  # ...and its view goes with it


def test_unreachable_rebuild_message_is_the_same():
    G = grid_from_dims(1, 3)
    d = {(0, 0): 0.0, (0, 2): 2.0}  # (0, 1) missing: no way back
    with pytest.raises(nx.NetworkXNoPath, match="do not lead back"):
        path_from_distances(G, d, (0, 0), (0, 2))
    arr = np.array([0.0, math.inf, 2.0])
    for b in ("networkx", "csgraph"):
        with backend(b), pytest.raises(nx.NetworkXNoPath, match="do not lead back"):
            path_from_distances(G, arr, (0, 0), (0, 2))


# --------------------------------------------------------------------------- the bulk grid
def _reference_grid(mask, inside, size, *, origin, connectivity):
    """The straightforward build: add_nodes_from, then add_edges_from per direction."""
    rows, cols = mask.shape
    x0, y0 = origin
    G = nx.Graph(crs=None, cell_size=size, shape=(rows, cols), origin=origin,
                 connectivity=connectivity, name="t")  # fmt: skip
    rr, cc = np.nonzero(mask)
    G.add_nodes_from(
        ((r, c), {"x": x0 + (c + 0.5) * size, "y": y0 - (r + 0.5) * size,
                  "importance": 0.0, "inside": bool(inside[r, c])})
        for r, c in zip(rr.tolist(), cc.tolist(), strict=True)
    )  # fmt: skip
    steps = [(0, 1, 1.0), (1, 0, 1.0)]
    if connectivity == 8:
        steps += [(1, 1, math.sqrt(2.0)), (1, -1, math.sqrt(2.0))]
    for dr, dc, cost in steps:
        G.add_edges_from(
            ((r, c), (r + dr, c + dc), {"length": size * cost, "energy": cost})
            for r, c in zip(rr.tolist(), cc.tolist(), strict=True)
            if 0 <= r + dr < rows and 0 <= c + dc < cols and mask[r + dr, c + dc]
        )
    return G


def _same_structure(A, B):
    assert A.graph == B.graph
    assert list(A.nodes(data=True)) == list(B.nodes(data=True))
    for n in A:
        assert list(A.adj[n].items()) == list(B.adj[n].items())  # neighbour order too
        for v, d in A.adj[n].items():
            assert A.adj[v][n] is d  # one attribute dict per edge
    assert list(A.edges(data=True)) == list(B.edges(data=True))


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    rows=st.integers(1, 8),
    cols=st.integers(1, 8),
    connectivity=st.sampled_from([4, 8]),
)
def test_bulk_grid_build_equals_the_straightforward_one(seed, rows, cols, connectivity):
    rng = np.random.default_rng(seed)
    mask = rng.random((rows, cols)) < 0.7
    inside = mask & (rng.random((rows, cols)) < 0.8)
    kw = {"origin": (100.0, 250.0), "connectivity": connectivity}
    ref = _reference_grid(mask, inside, 10.0, **kw)
    fast = _build_grid(mask, inside, 10.0, crs=None, name="t", **kw)
    _same_structure(fast, ref)
    assert list(fast) == sorted(fast)  # node order is sorted order
    _same_structure(_build_grid(mask, inside, 10.0, crs=None, name="t", adjacency="copy", **kw),
                    ref.copy())  # fmt: skip


def test_node_cost_mapping_forms_agree():
    """A dict over every node in sorted order (a planner's), any other order, or an array."""
    G = grid_from_dims(6, 6, connectivity=8)
    G.remove_nodes_from([(2, 2), (2, 3), (3, 2)])
    rng = np.random.default_rng(7)
    nodes = sorted(G)
    values = rng.choice([0.0, 0.5, 2.0], size=len(nodes))
    in_order = dict(zip(nodes, values.tolist(), strict=True))
    shuffled = {n: in_order[n] for n in reversed(nodes)}
    ref = distances_from(G, (0, 0), node_cost=in_order)  # networkx: the graph is small
    for cost in (in_order, shuffled, values):
        with backend("csgraph"):
            assert_same_distances(ref, distances_from(G, (0, 0), node_cost=cost))
            p = path_from_distances(
                G, distance_array(G, (0, 0), node_cost=cost)[1], (0, 0), (5, 5), node_cost=cost
            )
        assert p == path_from_distances(G, ref, (0, 0), (5, 5), node_cost=in_order)
