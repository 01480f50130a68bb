"""Tests of the shared input checks (the vectorised check_graph and its messages)."""

from __future__ import annotations

import networkx as nx
import pytest

from covplan import GraphSchemaError, grid_from_dims
from covplan._validate import check_graph


@pytest.mark.parametrize(
    ("mutate", "match"),
    [
        (lambda G: G.nodes[(1, 1)].pop("importance"), r"node \(1, 1\) has no 'importance'"),
        (
            lambda G: G.nodes[(0, 2)].update(importance="high"),
            r"node \(0, 2\) has importance 'high'",
        ),
        (
            lambda G: G.nodes[(2, 0)].update(importance=float("nan")),
            r"node \(2, 0\) has importance nan",
        ),
        (
            lambda G: G.edges[(0, 0), (0, 1)].pop("energy"),
            r"edge \(0, 0\)-\(0, 1\) has no 'energy'",
        ),
        (
            lambda G: G.edges[(1, 1), (1, 2)].update(energy=-2.0),
            r"edge \(1, 1\)-\(1, 2\) has energy -2\.0",
        ),
        (lambda G: G.edges[(2, 1), (2, 2)].update(energy=float("inf")), r"has energy inf"),
    ],
)
def test_first_bad_attribute_is_named(mutate, match):
    G = grid_from_dims(3, 3)
    check_graph(G)
    mutate(G)
    with pytest.raises(GraphSchemaError, match=match):
        check_graph(G)


def test_directed_and_zero_energy_graphs_pass():
    D = nx.DiGraph()
    D.add_node("a", importance=0.0)
    D.add_node("b", importance=5)
    D.add_edge("a", "b", energy=0.0)
    check_graph(D)
    D.add_edge("b", "a", energy=-1)
    with pytest.raises(GraphSchemaError, match=r"edge 'b'-'a' has energy -1"):
        check_graph(D)


def _wind_digraph():
    from covplan import FixedWing, apply_energy

    return apply_energy(grid_from_dims(3, 3, cell_size=100.0), FixedWing(), wind=(5.0, 70.0))


@pytest.mark.parametrize(
    ("mutate", "match"),
    [
        (lambda G: G.nodes[(1, 1)].pop("importance"), r"node \(1, 1\) has no 'importance'"),
        (lambda G: G.nodes[(0, 2)].update(importance=-1), r"node \(0, 2\) has importance -1;"),
        (
            lambda G: G.edges[(1, 2), (1, 1)].pop("energy"),
            r"edge \(1, 2\)-\(1, 1\) has no 'energy'",
        ),
        (
            lambda G: G.edges[(2, 1), (2, 2)].update(energy="x"),
            r"edge \(2, 1\)-\(2, 2\) has energy 'x'; energies must be finite numbers >= 0",
        ),
        (lambda G: G.edges[(0, 1), (0, 0)].update(energy=float("nan")), r"has energy nan"),
    ],
)
def test_a_wind_digraph_names_its_bad_arc(mutate, match):
    # the arcs of a DiGraph each way: the arc that was changed, not its twin, is named
    D = _wind_digraph()
    check_graph(D)
    mutate(D)
    with pytest.raises(GraphSchemaError, match=match):
        check_graph(D)


def test_views_are_checked_like_graphs():
    # a subgraph view is no dict of dicts: the check reads it the other way, same messages
    G = grid_from_dims(3, 3)
    view = G.subgraph([(0, 0), (0, 1), (1, 0), (1, 1)])
    check_graph(view)
    check_graph(_wind_digraph().reverse(copy=False))
    G.edges[(0, 0), (0, 1)]["energy"] = -3.0
    with pytest.raises(GraphSchemaError, match=r"edge \(0, [01]\)-\(0, [01]\) has energy -3\.0"):
        check_graph(view)
    G.edges[(0, 0), (0, 1)]["energy"] = 1.0
    G.nodes[(1, 1)]["importance"] = float("inf")
    with pytest.raises(GraphSchemaError, match=r"node \(1, 1\) has importance inf"):
        check_graph(view)
    G.nodes[(1, 1)]["importance"] = 1.0
    G.nodes[(2, 2)]["importance"] = -1.0  # outside the view: not its problem
    check_graph(view)
