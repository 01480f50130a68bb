"""Battery sizing with planner parameters: visit state, one-way flights, scoring, objectives.

Every row is checked on its own graph against quantities recomputed here: the
discounted importance of the cells a first flight saw, the walk's end, the
paper score with the caller's penalties.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from _walks import TOL

from covplan import (
    Battery,
    CovplanInputError,
    FixedWing,
    Multirotor,
    apply_energy,
    evaluate,
    grid_from_dims,
    plan_coverage,
    set_importance,
    size_battery,
)


def _grid(rows: int = 4, cols: int = 5, seed: int = 3):
    rng = np.random.default_rng(seed)
    imp = rng.choice([0.0, 1.0, 10.0, 100.0], size=(rows, cols), p=[0.3, 0.5, 0.15, 0.05])
    return set_importance(grid_from_dims(rows, cols, cell_size=1_000.0), imp)


def _walk_energy(H, walk) -> float:
    return sum(float(H.edges[u, v]["energy"]) for u, v in itertools.pairwise(walk))


def _first_flight(G, base):
    H = apply_energy(G, FixedWing(), Battery(60.0))
    return plan_coverage(H, base, 0.5 * Battery(60.0).usable_wh, method="paper")


@pytest.mark.parametrize(
    ("uav", "wind", "method"),
    [
        (FixedWing(), None, "lookahead"),
        (FixedWing(), (6.0, 70.0), "paper"),
        (Multirotor(), None, "optimal"),
    ],
)
def test_with_visited_every_row_is_scored_on_the_discounted_importance(uav, wind, method):
    """A row's reward is that of its walk over the cells the first flight did not see."""
    G, base = _grid(), (2, 2)
    first = _first_flight(G, base)
    seen = set(first.walk)
    assert sum(G.nodes[v]["importance"] for v in seen) > 0  # the discount matters
    caps = [20, 60, 150] if isinstance(uav, FixedWing) else [100, 150, 250]
    s = size_battery(
        G, base, uav, caps, wind=wind, method=method, refine=False, visited=first, share=True
    )
    assert s.table["feasible"].all()
    for i, plan in enumerate(s.plans):
        row = s.table.iloc[i]
        H = apply_energy(G, uav, s.battery_of(i), wind=wind)
        assert plan.walk[0] == plan.walk[-1] == base
        assert _walk_energy(H, plan.walk) <= row["budget_wh"] + TOL
        fresh = sum(G.nodes[v]["importance"] for v in set(plan.walk) - seen)
        assert row["reward"] == fresh
        alone = plan_coverage(H, base, row["budget_wh"], method=method, visited=first)
        assert row["reward"] >= alone.metrics.reward
        if plan.info["sizing"] == "cold":
            assert plan.walk == alone.walk
            assert row["reward"] == alone.metrics.reward


def test_with_revisit_after_the_importance_returns_in_every_row():
    """``revisit_after`` and ``now`` pass through: a cell seen at t counts (now - t) / T of it."""
    G, base = _grid(), (2, 2)
    times = {(2, 1): 0.0, (2, 3): 2.0, (1, 2): 3.0}
    kw = {"visited": times, "revisit_after": 4.0, "now": 4.0}
    s = size_battery(G, base, FixedWing(), [30, 80], method="lookahead", refine=False, **kw)
    for i, plan in enumerate(s.plans):
        value = 0.0
        for v in set(plan.walk):
            factor = min(1.0, (4.0 - times[v]) / 4.0) if v in times else 1.0
            value += G.nodes[v]["importance"] * factor
        assert s.table["reward"].iloc[i] == pytest.approx(value, abs=1e-12)
        H = apply_energy(G, FixedWing(), s.battery_of(i))
        alone = plan_coverage(H, base, s.table["budget_wh"].iloc[i], method="lookahead", **kw)
        assert s.table["reward"].iloc[i] >= alone.metrics.reward


def test_one_way_rows_land_at_end():
    G, base, end = _grid(), (2, 2), (0, 0)
    s = size_battery(G, base, FixedWing(), [20, 60], method="lookahead", refine=False, end=end)
    for i, plan in enumerate(s.plans):
        H = apply_energy(G, FixedWing(), s.battery_of(i))
        assert plan.walk[0] == base and plan.walk[-1] == end and plan.end == end
        budget = s.table["budget_wh"].iloc[i]
        assert _walk_energy(H, plan.walk) <= budget + TOL
        alone = plan_coverage(H, base, budget, method="lookahead", end=end)
        assert s.table["reward"].iloc[i] >= alone.metrics.reward


def test_scoring_keywords_score_every_row():
    """``revisit_penalty`` / ``unspent_penalty`` reach the rows' paper score, recomputed here."""
    G, base = _grid(), (2, 2)
    kw = {"revisit_penalty": 7.0, "unspent_penalty": 3.0}
    s = size_battery(G, base, FixedWing(), [20, 60], method="lookahead", refine=False, **kw)
    for i, plan in enumerate(s.plans):
        H = apply_energy(G, FixedWing(), s.battery_of(i))
        usable = s.battery_of(i).usable_wh
        walk = plan.walk
        cells = set(walk)
        revisits = len(walk) - 1 - len(cells)  # moves onto a seen cell, the landing aside
        score = (
            sum(G.nodes[v]["importance"] for v in cells)
            - 7.0 * revisits
            - 3.0 * (usable - _walk_energy(H, walk))
        )
        assert s.table["paper_score"].iloc[i] == pytest.approx(score)
        m = evaluate(H, walk, usable, **kw)
        assert s.table["paper_score"].iloc[i] == pytest.approx(m.paper_score)


def test_the_sweeps_objective_does_not_shadow_the_planners():
    G, base = _grid(2, 3), (0, 0)
    with pytest.raises(CovplanInputError, match=r"for the planner's objective pass planner_obj"):
        size_battery(G, base, Multirotor(), [100], method="optimal", objective="paper_score")
    with pytest.raises(CovplanInputError, match=r"method='paper' takes none: use method='optim"):
        size_battery(G, base, Multirotor(), [100], method="paper", planner_objective="paper_score")


@pytest.mark.parametrize("method", ["optimal", "auto"])
def test_planner_objective_reaches_the_planner(method):
    """Every row optimises the paper score as its plan alone does, never worse by it."""
    G, base = _grid(3, 4, 5), (1, 1)
    caps = [100, 150, 250]
    s = size_battery(
        G, base, Multirotor(), caps, method=method, planner_objective="paper_score", refine=False
    )
    for i, plan in enumerate(s.plans):
        assert plan.info["objective"] == "paper_score"
        assert not plan.info["sizing"].startswith("proof")  # the bound is in reward
        H = apply_energy(G, Multirotor(), s.battery_of(i))
        budget = s.table["budget_wh"].iloc[i]
        alone = plan_coverage(H, base, budget, method=method, objective="paper_score")
        assert s.table["paper_score"].iloc[i] >= alone.metrics.paper_score - 1e-9
        if plan.info["sizing"] == "cold":
            assert plan.walk == alone.walk
