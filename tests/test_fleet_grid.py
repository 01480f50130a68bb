"""The team search of ``plan_fleet(method="lookahead")`` on grids (covplan._fleet_grid).

Every walk is checked step by step with no covplan code (arcs exist, from
the base to the end, within the battery less the reserve) and with
:func:`covplan.evaluate`; the team reward is recomputed from the walks.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from covplan import Vehicle, evaluate, grid_from_dims, plan_fleet, set_importance
from covplan._fleet_grid import _candidates, grid_team_walks

TOL = 1e-9
FAST = {"iterations": 50, "beam_width": 30}


def check_walks(G, walks, vehicles, reserve: float = 0.0) -> float:
    """Each walk a valid flight (independently and by evaluate); the team reward recomputed."""
    seen = set()
    for w, v in zip(walks, vehicles, strict=True):
        end = v.base if v.end is None else v.end
        assert w[0] == v.base and w[-1] == end
        energy = 0.0
        for a, b in itertools.pairwise(w):
            assert G.has_edge(a, b), (a, b)
            energy += float(G.edges[a, b]["energy"])
        assert energy <= v.battery - reserve + TOL
        m = evaluate(G, w, v.battery, end=v.end)
        assert m.energy == pytest.approx(energy)
        seen |= set(w)
    return float(sum(G.nodes[n]["importance"] for n in seen))


def random_grid(rows: int, cols: int, seed: int):
    rng = np.random.default_rng(seed)
    M = rng.choice([0.0, 1.0, 3.0, 10.0], size=(rows, cols), p=[0.5, 0.3, 0.15, 0.05])
    return set_importance(grid_from_dims(rows, cols), M)


# 4 x 6, three vehicles of 7 moves (the last one way from (0, 3) to (3, 3)): the
# re-planning moves stop at 28; the team search finds 29, the optimum that the fleet
# MILP (method="optimal") proves for this instance.
SPLIT = [
    [1, 0, 0, 0, 0, 3],
    [1, 0, 0, 3, 1, 3],
    [0, 1, 1, 1, 3, 10],
    [0, 0, 0, 0, 0, 1],
]
SPLIT_VEHICLES = [Vehicle((0, 0), 7), Vehicle((3, 5), 7), Vehicle((0, 3), 7, end=(3, 3))]


def test_team_search_beats_the_replanning_moves():
    G = set_importance(grid_from_dims(4, 6), SPLIT)
    fleet = plan_fleet(G, SPLIT_VEHICLES, method="lookahead", iterations=50)
    info = fleet.info
    assert info["team_search"] == "grid" and info["team_kept"] is True
    assert info["moves_reward"] == 28.0  # the re-planning moves' team
    assert info["team_search_reward"] == 29.0
    assert fleet.metrics.reward == 29.0
    assert check_walks(G, [p.walk for p in fleet.plans], SPLIT_VEHICLES) == 29.0
    assert [p.walk for p in fleet.plans] == [
        ((0, 0), (1, 0), (1, 1), (2, 1), (1, 1), (1, 0), (0, 0)),
        ((3, 5), (2, 5), (1, 5), (0, 5), (1, 5), (2, 5), (3, 5)),
        ((0, 3), (1, 3), (1, 4), (2, 4), (2, 3), (2, 2), (2, 3), (3, 3)),
    ]
    assert all(p.info["source"] == "team" for p in fleet.plans)


def test_the_team_search_alone_from_given_walks():
    G = set_importance(grid_from_dims(4, 6), SPLIT)
    vs = SPLIT_VEHICLES
    bases, ends = [v.base for v in vs], [v.base if v.end is None else v.end for v in vs]
    starts = [[(0, 0)], [(3, 5)], [(0, 3), (1, 3), (2, 3), (3, 3)]]  # a poor start
    start = check_walks(G, starts, vs)
    walks = grid_team_walks(G, bases, ends, [7, 7, 7], starts)
    got = check_walks(G, walks, vs)
    assert got >= start and got == 29.0
    assert grid_team_walks(G, bases, ends, [7, 7, 7], starts) == walks  # deterministic


def test_candidates_walks_first_then_most_important_closer_first():
    G = set_importance(grid_from_dims(1, 7), [[0, 5, 1, 0, 5, 5, 9]])
    rank = {v: i for i, v in enumerate(sorted(G))}
    imp = dict(G.nodes(data="importance"))
    # base (0, 0), closed, 8 moves: (0, 6) is out of reach (12 moves there and back)
    got = _candidates(G, [(0, 0)], [(0, 0)], [8], [[(0, 0), (0, 1), (0, 2), (0, 1), (0, 0)]],
                      rank, imp, {(0, 0)}, 3)  # fmt: skip
    assert got == [(0, 1), (0, 2), (0, 4)]  # the walk's, then 5 at span 8 (before 5 at 10)
    got = _candidates(G, [(0, 0)], [(0, 0)], [10], [[(0, 0)]], rank, imp, {(0, 0)}, 9)
    assert got == [(0, 1), (0, 4), (0, 5), (0, 2)]


@settings(max_examples=5, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 10_000),
    batteries=st.lists(st.integers(0, 8), min_size=2, max_size=3),
    reserve=st.floats(0, 1),
    one_way=st.booleans(),
)
def test_grid_team_invariants(seed, batteries, reserve, one_way):
    G = random_grid(4, 4, seed)
    vs = []
    for i, b in enumerate(batteries):
        base = [(0, 0), (3, 3), (0, 3)][i]
        end = (3, 0) if one_way and i == 0 else None
        need = 3.0 if end is not None else 0.0  # (0, 0) -> (3, 0): 3 moves
        vs.append(Vehicle(base, b + reserve + need, end=end, name=f"v{i}"))
    seq = plan_fleet(G, vs, method="sequential", reserve=reserve)
    look = plan_fleet(G, vs, method="lookahead", reserve=reserve, **FAST)
    assert look.info["team_search"] == "grid"
    got = check_walks(G, [p.walk for p in look.plans], vs, reserve)
    assert look.metrics.reward == pytest.approx(got)
    assert got >= seq.metrics.reward - TOL
    assert got >= look.info["moves_reward"] - TOL  # never below the re-planning moves
    if look.info["team_kept"]:  # then a round of re-planning moves, never worse
        assert got >= look.info["team_search_reward"] - TOL
    again = plan_fleet(G, vs, method="lookahead", reserve=reserve, **FAST)
    assert [p.walk for p in again.plans] == [p.walk for p in look.plans]


def test_grid_team_search_never_below_its_start():
    for seed in range(3):
        G = random_grid(5, 6, seed)
        vs = [Vehicle((0, 0), 10), Vehicle((4, 5), 9), Vehicle((0, 0), 8, end=(4, 0))]
        starts = plan_fleet(G, vs, method="sequential")
        walks = [p.walk for p in starts.plans]
        start = check_walks(G, walks, vs)
        out = grid_team_walks(G, [(0, 0), (4, 5), (0, 0)], [(0, 0), (4, 5), (4, 0)], [10, 9, 8],
                              walks, iterations=100)  # fmt: skip
        assert check_walks(G, out, vs) >= start


def test_directed_graphs_and_one_vehicle_keep_the_replanning_moves():
    G = random_grid(3, 4, 1)
    one = plan_fleet(G, [Vehicle((0, 0), 6)], method="lookahead", **FAST)
    assert "team_search" not in one.info
    D = G.to_directed()
    two = plan_fleet(D, [Vehicle((0, 0), 6), Vehicle((2, 3), 6)], method="lookahead", **FAST)
    assert "team_search" not in two.info


def test_a_walk_over_its_budget_gives_back_the_start(monkeypatch):
    import covplan._fleet_grid as fg

    G = set_importance(grid_from_dims(1, 5), [[5, 1, 0, 1, 5]])
    starts = [[(0, 2), (0, 1), (0, 2)], [(0, 2)]]
    over = lambda G, w, *a, **k: [*w, w[-2], w[-1]] if len(w) > 1 else w  # noqa: E731
    monkeypatch.setattr(fg, "detours", over)  # two moves more than the search planned
    monkeypatch.setattr(fg, "reroute", lambda G, w, *a, **k: w)
    assert grid_team_walks(G, [(0, 2)] * 2, [(0, 2)] * 2, [4, 4], starts) == starts
