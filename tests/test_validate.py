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
