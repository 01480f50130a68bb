"""Scoring any closed walk: covplan.evaluate and Metrics, values worked out by hand."""

from __future__ import annotations

import dataclasses
import math

import networkx as nx
import pytest

from covplan import GraphSchemaError, Metrics, WalkError, evaluate, grid_from_dims, set_importance
from covplan.metrics import walk_energy


@pytest.fixture
def G():
    # 2 x 3 grid, cells of side 2 (area 4):
    #   (0,0)=0  (0,1)=10  (0,2)=100
    #   (1,0)=1  (1,1)=0   (1,2)=1
    return set_importance(grid_from_dims(2, 3, cell_size=2.0), [[0, 10, 100], [1, 0, 1]])


def test_out_and_back(G):
    walk = [(0, 0), (0, 1), (0, 2), (0, 1), (0, 0)]
    m = evaluate(G, walk, 5)
    # 4 moves of energy 1; cells {(0,0),(0,1),(0,2)}; (0,1) repeats once, the
    # final (0,0) is the return and does not count
    assert m.moves == 4 and m.energy == 4.0 and m.unspent == 1.0
    assert m.distinct_cells == 3 and m.coverage_area == 12.0
    assert m.reward == 110.0 and m.importance_gain == 440.0
    assert m.revisits == 1
    assert m.J_total == -12.0 + 1.0 - 440.0
    assert m.paper_score == 110.0 - 100.0 - 1.0
    assert m.battery == 5.0


def test_loop_without_revisits_and_custom_weights(G):
    walk = [(0, 0), (0, 1), (0, 2), (1, 2), (1, 1), (1, 0), (0, 0)]
    m = evaluate(G, walk, 10, alpha=(2.0, 0.5, 0.1), revisit_penalty=7.0, unspent_penalty=3.0)
    assert m.moves == 6 and m.energy == 6.0 and m.unspent == 4.0
    assert m.distinct_cells == 6 and m.coverage_area == 24.0
    assert m.reward == 112.0 and m.importance_gain == 448.0
    assert m.revisits == 0
    assert math.isclose(m.J_total, -2.0 * 24.0 + 0.5 * 4.0 - 0.1 * 448.0)
    assert m.paper_score == 112.0 - 0.0 - 3.0 * 4.0


def test_many_revisits_counted_per_position(G):
    # (0,0) (0,1) (0,0) (0,1) (0,0): positions 2 and 3 repeat; the last is the return
    m = evaluate(G, [(0, 0), (0, 1), (0, 0), (0, 1), (0, 0)], 4)
    assert m.revisits == 2 and m.reward == 10.0 and m.unspent == 0.0
    assert m.paper_score == 10.0 - 200.0
    # passing through the base mid-flight is a revisit
    m = evaluate(G, [(0, 1), (0, 0), (0, 1), (0, 2), (0, 1)], 4)
    assert m.revisits == 1 and m.reward == 110.0


def test_stay_at_base(G):
    m = evaluate(G, [(0, 2)], 3.5)
    assert (m.moves, m.energy, m.unspent, m.distinct_cells, m.revisits) == (0, 0.0, 3.5, 1, 0)
    assert m.reward == 100.0 and m.coverage_area == 4.0 and m.importance_gain == 400.0
    assert m.paper_score == 100.0 - 3.5
    assert m.J_total == -4.0 + 3.5 - 400.0


def test_nonuniform_energy_and_no_cell_size():
    H = nx.Graph()
    H.add_edge("a", "b", energy=2.5)
    H.add_edge("b", "c", energy=0.5)
    H.add_edge("c", "a", energy=1.0)
    nx.set_node_attributes(H, {"a": 1.0, "b": 2.0, "c": 4.0}, "importance")
    m = evaluate(H, ["a", "b", "c", "a"], 4.0)
    assert m.energy == 4.0 and m.unspent == 0.0
    assert m.coverage_area == 3.0 and m.importance_gain == 7.0  # cell area 1
    assert walk_energy(H, ["a", "b", "c", "a"]) == 4.0


def test_directed_walk_uses_direction():
    D = nx.DiGraph()
    D.add_edge(0, 1, energy=1.0)
    D.add_edge(1, 0, energy=3.0)
    nx.set_node_attributes(D, 1.0, "importance")
    assert evaluate(D, [0, 1, 0], 4).energy == 4.0
    with pytest.raises(WalkError, match=r"more than the battery 3"):
        evaluate(D, [0, 1, 0], 3)


def test_battery_exactly_spent_is_valid(G):
    assert evaluate(G, [(0, 0), (0, 1), (0, 0)], 2).unspent == 0.0


def test_metrics_frozen_and_as_dict(G):
    m = evaluate(G, [(0, 0), (0, 1), (0, 0)], 2)
    assert isinstance(m, Metrics)
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.moves = 3  # type: ignore[misc]
    d = m.as_dict()
    assert (
        d["moves"] == 2
        and d["reward"] == 10.0
        and set(d) == {f.name for f in dataclasses.fields(Metrics)}
    )


# --------------------------------------------------------------------------- invalid walks
def test_empty_walk(G):
    with pytest.raises(WalkError, match=r"the walk is empty"):
        evaluate(G, [], 5)


def test_node_not_in_graph(G):
    with pytest.raises(WalkError, match=r"walk position 1, \(5, 5\), is not a node"):
        evaluate(G, [(0, 0), (5, 5), (0, 0)], 5)


def test_step_not_an_edge(G):
    with pytest.raises(
        WalkError, match=r"step 0 of the walk, \(0, 0\) -> \(1, 1\), is not an edge"
    ):
        evaluate(G, [(0, 0), (1, 1), (0, 1), (0, 0)], 5)


def test_not_closed(G):
    with pytest.raises(WalkError, match=r"starts at \(0, 0\) but ends at \(0, 1\)"):
        evaluate(G, [(0, 0), (0, 1)], 5)


def test_energy_over_battery(G):
    with pytest.raises(WalkError, match=r"uses energy 4, more than the battery 3"):
        evaluate(G, [(0, 0), (0, 1), (0, 2), (0, 1), (0, 0)], 3)


@pytest.mark.parametrize("battery", [-1, float("nan"), float("inf")])
def test_bad_battery(G, battery):
    with pytest.raises(WalkError, match=r"battery=.* must be a finite number >= 0"):
        evaluate(G, [(0, 0)], battery)


def test_missing_attributes(G):
    del G.edges[(0, 0), (0, 1)]["energy"]
    with pytest.raises(GraphSchemaError, match=r"has no 'energy' attribute"):
        evaluate(G, [(0, 0), (0, 1), (0, 0)], 5)
    H = grid_from_dims(1, 2)
    del H.nodes[(0, 1)]["importance"]
    with pytest.raises(GraphSchemaError, match=r"has no 'importance' attribute"):
        evaluate(H, [(0, 0), (0, 1), (0, 0)], 5)
