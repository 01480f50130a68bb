"""Rows of a battery sweep taken by an earlier row's proof of optimality, checked independently.

A row taken by proof (``plan.info["sizing"] == "proof <capacity> Wh"``) carries no
search of its own: its walk is a walk of another row. Each is checked here on
its own graph, against the exact optimum of that row computed alone.
"""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
import pytest
from _walks import check_walk, reward_of

from covplan import (
    FixedWing,
    Multirotor,
    apply_energy,
    grid_from_dims,
    plan_coverage,
    set_importance,
    size_battery,
)
from covplan._sizing_proof import count_bound, move_class, move_times, moves_bound


def _grid(rows: int, cols: int, seed: int):
    imp = np.random.default_rng(seed).choice([0.0, 1.0, 10.0, 100.0], size=(rows, cols))
    return set_importance(grid_from_dims(rows, cols, cell_size=1_000.0), imp)


def _seconds(uav, battery, budget_wh: float) -> float:
    return budget_wh * 3600.0 / uav.power_w(uav.total_mass_kg(battery))


#: the exact solver's cap (wall-clock seconds) for ``auto`` here: far above what these
#: small grids need, so that a loaded machine cannot turn a proof into a heuristic row
LIMIT = {"time_limit": 600.0}


def _check_rows(s, G, base, wind, method):
    """Every row: a valid flight on its own graph; a proof row as good as the row's optimum."""
    params = LIMIT if method == "auto" else {}
    proofs = 0
    for i, plan in enumerate(s.plans):
        row = s.table.iloc[i]
        battery = s.battery_of(i)
        H = apply_energy(G, s.uav, battery, wind=wind)
        check_walk(H, plan.walk, base, row["budget_wh"])
        assert row["reward"] == reward_of(H, plan.walk) == plan.metrics.reward
        alone = plan_coverage(H, base, row["budget_wh"], method=method, **params)
        assert row["reward"] >= alone.metrics.reward
        if plan.info["sizing"].startswith("proof"):
            proofs += 1
            exact = plan_coverage(H, base, row["budget_wh"], method="optimal", solver="highs")
            assert exact.info["status"] == "optimal"
            assert row["reward"] == exact.metrics.reward == alone.metrics.reward
            assert plan.info["status"] == "optimal" and plan.info["bound"] >= row["reward"]
            by = float(plan.info["sizing"].split()[1])
            assert by in s.table["capacity_wh"].tolist()
            if plan.info["sizing_bound"] == "solver":
                assert by != row["capacity_wh"]
            else:  # the row's own bound of moves, collected by a walk (extended) of another row
                assert plan.info["sizing_bound"] == "moves"
                assert float(plan.info["sizing_walk"].split()[0]) != row["capacity_wh"]
    return proofs


def _same_moves(G, base, method):
    """Still air: every move takes 100 s; 838 s and 983 s both allow closed flights of 8 moves."""
    uav, caps = Multirotor(), [100, 125, 175, 200, 225, 250]
    params = LIMIT if method == "auto" else {}
    s = size_battery(G, base, uav, caps, method=method, refine=False, **params)
    moves = []
    for i in range(len(caps)):
        t = _seconds(uav, s.battery_of(i), s.table["budget_wh"].iloc[i])
        moves.append(2 * math.floor(t / 100.0 / 2))
    assert moves == [8, 8, 12, 12, 14, 14]
    # planned: the shortest flight of each number of moves; the others by its proof
    sizing = [p.info["sizing"] for p in s.plans]
    assert sizing[:4] == ["cold", "proof 100 Wh", "cold", "proof 175 Wh"]
    # 225 Wh: 12 moves of 200 Wh's walk and two of detours collect its bound of 14 moves
    assert sizing[4:] == ["proof 225 Wh", "proof 225 Wh"]
    assert s.plans[4].info["sizing_bound"] == "moves"
    assert s.plans[4].info["sizing_walk"] == "175 Wh, extended"
    assert s.plans[5].info["sizing_bound"] == "moves"
    assert _check_rows(s, G, base, None, method) == 4


def test_rows_of_the_same_even_number_of_moves_are_taken_by_proof():
    _same_moves(_grid(4, 5, 3), (2, 2), "auto")


@pytest.mark.slow
def test_rows_of_the_same_even_number_of_moves_are_taken_by_proof_of_optimal():
    _same_moves(_grid(5, 6, 3), (2, 2), "optimal")


def test_in_wind_a_longer_proven_flight_covers_the_shorter_ones():
    """With wind the move times differ: a proof covers only rows of shorter flights."""
    G, base, uav, wind = _grid(4, 5, 4), (2, 2), Multirotor(), (4.0, 200.0)
    caps = [60, 80, 100, 125, 150, 175, 200]
    s = size_battery(G, base, uav, caps, wind=wind, refine=False, **LIMIT)
    t = [_seconds(uav, s.battery_of(i), s.table["budget_wh"].iloc[i]) for i in range(len(caps))]
    proofs = _check_rows(s, G, base, wind, "auto")
    assert proofs >= 1
    for i, plan in enumerate(s.plans):
        if plan.info["sizing"].startswith("proof") and plan.info["sizing_bound"] == "solver":
            by = caps.index(float(plan.info["sizing"].split()[1]))
            assert t[by] > t[i]  # only a longer flight's proof covers a row in wind


@pytest.mark.parametrize("method", ["lookahead", "paper"])
def test_heuristic_rows_are_never_taken_by_proof(method):
    G, base = _grid(4, 5, 3), (2, 2)
    s = size_battery(G, base, Multirotor(), [100, 125, 175, 200], method=method, refine=False)
    for i, plan in enumerate(s.plans):
        assert plan.info["sizing"] in ("cold",) or plan.info["sizing"].startswith("warm")
        H = apply_energy(G, s.uav, s.battery_of(i))
        alone = plan_coverage(H, base, s.table["budget_wh"].iloc[i], method=method)
        if plan.info["sizing"] == "cold":
            assert plan.walk == alone.walk


def test_no_proofs_without_sharing_or_with_a_visit_discount():
    G, base, caps = _grid(4, 5, 3), (2, 2), [100, 125]
    s = size_battery(G, base, Multirotor(), caps, method="optimal", refine=False, share=False)
    assert [p.info["sizing"] for p in s.plans] == ["cold"] * 2
    # a visit discount changes the importance the solver's bound is in: no proofs either
    first = plan_coverage(apply_energy(G, Multirotor(), s.battery_of(0)), base, 1.0)
    s = size_battery(G, base, Multirotor(), caps, method="optimal", refine=False, visited=first)
    assert [p.info["sizing"] for p in s.plans] == ["cold"] * 2


def test_move_times_needs_equal_times_on_a_bipartite_undirected_graph():
    G = grid_from_dims(3, 4, cell_size=1_000.0)
    H = apply_energy(G, FixedWing(), None)
    assert move_times(H) == pytest.approx((62.5, 62.5))
    assert move_times(apply_energy(G, FixedWing(), None, wind=(5.0, 90.0))) is None  # DiGraph
    odd = nx.cycle_graph(3)
    nx.set_edge_attributes(odd, 62.5, "time_s")
    assert move_times(odd) is None  # a triangle: a closed walk of 3 moves
    even = nx.cycle_graph(4)
    nx.set_edge_attributes(even, 62.5, "time_s")
    assert move_times(even) == (62.5, 62.5)
    even.edges[0, 1]["time_s"] = 70.0
    assert move_times(even) is None


def test_move_class_is_the_even_number_of_moves_unless_too_close_to_call():
    tau = (100.0, 100.0)
    assert move_class(1318.0, tau) == 12  # 13 moves fit, closed flights use 12
    assert move_class(1201.0, tau) == 12
    assert move_class(1200.0, tau) is None  # exactly 12 moves: rounding decides
    assert move_class(1199.0, tau) == 10
    assert move_class(1400.0 * (1 - 1e-7), tau) is None  # within 1e-6 of 14 moves
    assert move_class(1318.0, None) is None


def _closed_walk_moves(H, base, budget):
    """The most moves of a closed walk from base within budget, by a search over (node, energy)."""
    best, stack = 0, [(base, 0.0, 0)]
    seen = set()
    while stack:
        u, spent, moves = stack.pop()
        if u == base and moves:
            best = max(best, moves)
        for v, d in H.adj[u].items():
            e = spent + float(d["energy"])
            key = (v, round(e, 9))
            if e <= budget + 1e-9 and key not in seen:
                seen.add(key)
                stack.append((v, e, moves + 1))
    return best


@pytest.mark.parametrize("wind", [None, (6.0, 90.0), (6.0, 200.0)])
def test_moves_bound_is_never_below_the_longest_closed_walk(wind):
    """On a small grid, the most moves of a closed walk within each budget, searched here."""
    G = grid_from_dims(2, 3, cell_size=1_000.0)
    H = apply_energy(G, FixedWing(), None, wind=wind)
    e_min = min(float(d) for _, _, d in H.edges(data="energy"))
    for k in (2, 3, 5, 8):
        budget = k * e_min * 1.7
        found = _closed_walk_moves(H, (0, 0), budget)
        bound = moves_bound(H, budget, bipartite=True)
        assert found <= bound and bound % 2 == 0
    if wind is not None:  # the potential evens out a head- and a tailwind: tighter than e_min
        assert moves_bound(H, 20 * e_min, True) < 20


def test_moves_bound_in_a_wind_along_a_corridor_is_that_of_pairs_of_moves():
    """Along a corridor, out and back cost e_E + e_W per pair: 2·floor(B / (e_E + e_W)) moves."""
    G = grid_from_dims(1, 6, cell_size=1_000.0)
    H = apply_energy(G, FixedWing(), None, wind=(5.0, 90.0))  # from the east
    east, west = H.edges[(0, 0), (0, 1)]["energy"], H.edges[(0, 1), (0, 0)]["energy"]
    assert east > west
    budget = 3.5 * (east + west)
    assert moves_bound(H, budget, bipartite=True) == 6  # three pairs; e_min alone allows more
    assert math.floor(budget / west) > 6


def test_count_bound_is_the_base_and_the_most_important_in_reach():
    G = set_importance(grid_from_dims(1, 5), [[1, 5, 2, 9, 100]])
    # budget 6: reach (0, 0)..(0, 3); 6 moves visit the base and at most 5 others
    assert count_bound(G, (0, 0), 6.0, 6) == 1 + 5 + 2 + 9
    assert count_bound(G, (0, 0), 6.0, 2) == 1 + 9  # two moves: one node besides the base
    assert count_bound(G, (0, 0), 6.0, 0) == 1


def test_rows_collecting_their_bound_of_moves_need_no_search(monkeypatch):
    """A ladder of equal cells: each row's shorter row's walk, extended, collects its bound.

    Its walk is optimal (no closed walk of its moves collects more), so it is
    never worse than its plan alone, and the row plans nothing: no call of the planner.
    """
    import covplan._sizing_sweep as sweep_module

    G = set_importance(grid_from_dims(2, 5, cell_size=1_000.0), np.ones((2, 5)))
    base, uav, caps = (0, 0), FixedWing(), [4, 8, 12, 16]
    calls = []
    plan = sweep_module.plan_coverage

    def counted(*args, **kwargs):
        calls.append(args[2])
        return plan(*args, **kwargs)

    monkeypatch.setattr(sweep_module, "plan_coverage", counted)
    s = size_battery(G, base, uav, caps, method="auto", refine=False)
    moves = []
    for i in range(len(caps)):
        t = _seconds(uav, s.battery_of(i), s.table["budget_wh"].iloc[i])
        moves.append(2 * math.floor(t / 62.5 / 2))  # 1 km at 16 m/s
    assert moves == [2, 4, 6, 8]  # four classes: no row's solver proof covers another
    assert [p.info["sizing"] for p in s.plans][1:] == ["proof 8 Wh", "proof 12 Wh", "proof 16 Wh"]
    assert len(calls) == 1  # only the first row was planned
    for i, p in enumerate(s.plans[1:], start=1):
        assert p.info["sizing_bound"] == "moves"
        assert s.table["reward"].iloc[i] == moves[i] == p.info["bound"]  # a new cell a move
    assert _check_rows(s, G, base, None, "auto") == 3
