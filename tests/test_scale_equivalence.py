"""The compiled path backend changes no plan: lookahead and auto give the same walk on both.

(The paper planner's own backend tests are in test_planner_paper.py; the path
primitives' in test_paths.py.)
"""

from __future__ import annotations

import networkx as nx
import pytest
from shapely.geometry import box

from covplan import (
    _paths,
    grid_from_boundary,
    grid_from_dims,
    importance_from_random,
    plan_coverage,
)
from covplan.planners import lookahead as lookahead_module


def holey_two_islands(connectivity: int) -> nx.Graph:
    """Two islands, one with a lake: several components and obstacles."""
    west = box(0, 0, 900, 700).difference(box(300, 200, 500, 400))
    east = box(1200, 0, 1600, 400)
    G = grid_from_boundary(west.union(east), 100, crs="EPSG:32605", connectivity=connectivity)
    importance_from_random(G, seed=connectivity)
    return G


CASES = [
    ("grid-4", lambda: importance_from_random(grid_from_dims(10, 12), seed=5), (5, 6), 30.0),
    (
        "grid-8",
        lambda: importance_from_random(grid_from_dims(9, 9, connectivity=8), seed=6),
        (4, 4),
        20.0,
    ),
    ("holes-4", lambda: holey_two_islands(4), (0, 0), 26.0),
    ("holes-8", lambda: holey_two_islands(8), (6, 8), 18.0),
]


#: (case, large mode) pairs: the 4-connected maps' normal mode (10-20 s each) runs with
#: -m slow; their large mode and both modes of the 8-connected maps run by default.
PAIRS = [
    pytest.param(
        *case,
        large,
        id=f"{case[0]}-{'large-mode' if large else 'normal'}",
        marks=[pytest.mark.slow] if case[0].endswith("-4") and not large else [],
    )
    for case in CASES
    for large in (False, True)
]


@pytest.mark.parametrize(("name", "make", "base", "battery", "large"), PAIRS)
def test_lookahead_same_walk_on_both_backends(name, make, base, battery, large, monkeypatch):
    if large:  # the array code path used on the island's 100 m grid, forced on a small grid
        monkeypatch.setattr(lookahead_module, "_LARGE", 10)
    G = make()
    plans = {}
    for backend in ("networkx", "csgraph"):
        with _paths.backend(backend):
            plans[backend] = plan_coverage(G, base, battery, method="lookahead", reserve=1.0)
    a, b = plans["networkx"], plans["csgraph"]
    assert a.walk == b.walk
    assert a.targets == b.targets and a.metrics == b.metrics
    assert a.metrics.energy <= battery - 1.0
    assert a.info.get("large") is large and b.info.get("large") is large
    if name.startswith("holes"):  # the east island is never reached from the west one
        comp = nx.node_connected_component(G, base)
        assert set(a.walk) <= comp


def test_auto_same_walk_on_both_backends():
    G = importance_from_random(grid_from_dims(8, 8), seed=11)
    walks = []
    for backend in ("networkx", "csgraph"):
        with _paths.backend(backend):
            walks.append(plan_coverage(G, (3, 3), 16).walk)
    assert walks[0] == walks[1]
