"""The default method: which planner it picks, and that its plan does not depend on time."""

from __future__ import annotations

import pytest

from covplan import (
    CovplanInputError,
    grid_from_dims,
    importance_from_random,
    plan_coverage,
    set_importance,
)
from covplan.metrics import evaluate
from covplan.planners.auto import AUTO_MAX_MOVES, auto_choice


def test_default_method_is_auto():
    G = set_importance(grid_from_dims(1, 4), [[0, 1, 5, 0]])
    plan = plan_coverage(G, (0, 0), 4)
    assert plan.method == "auto" and plan.info["auto"] == "optimal"
    assert plan.info["status"] == "optimal"
    assert plan.walk == ((0, 0), (0, 1), (0, 2), (0, 1), (0, 0))
    assert plan.metrics == evaluate(G, plan.walk, 4)


def test_rule_picks_optimal_for_short_flights_and_lookahead_for_long():
    G = grid_from_dims(15, 15)
    assert auto_choice(G, (7, 7), AUTO_MAX_MOVES) == "optimal"
    assert auto_choice(G, (7, 7), AUTO_MAX_MOVES + 1) == "lookahead"
    assert auto_choice(G, (7, 7), 60, reserve=30) == "optimal"  # the budget is battery - reserve


@pytest.mark.parametrize("seed", [0, pytest.param(1, marks=pytest.mark.slow)])
def test_unproven_optimum_falls_back_to_the_deterministic_lookahead_plan(seed):
    G = importance_from_random(grid_from_dims(12, 12), seed=seed)
    assert auto_choice(G, (6, 6), 30) == "optimal"
    first = plan_coverage(G, (6, 6), 30, time_limit=0.02)  # far too short to prove anything
    look = plan_coverage(G, (6, 6), 30, method="lookahead")
    assert first.info["auto"] == "lookahead"
    assert first.info["optimal_status"] == "time_limit"
    # the fallback is the deterministic lookahead plan, whatever the solver reached
    assert first.walk == look.walk
    assert first.metrics == look.metrics == evaluate(G, first.walk, 30)


@pytest.mark.slow  # auto_choice's rule is tested above; this plans a 60-move flight twice
def test_long_flight_runs_lookahead():
    G = importance_from_random(grid_from_dims(20, 20), seed=3)
    plan = plan_coverage(G, (10, 10), 60)
    assert plan.info["auto"] == "lookahead"
    assert plan.walk == plan_coverage(G, (10, 10), 60, method="lookahead").walk


@pytest.mark.parametrize(
    ("method", "kwargs", "match"),
    [
        (
            "auto",
            {"kk": 3},
            r"unknown parameter\(s\) \['kk'\] for method='auto'; its parameters are \[.*'seed'.*"
            r"'time_limit'",
        ),
        ("auto", {"iteratons": 3}, r"method='auto'.*'iteratons' \(did you mean 'iterations'\?\)"),
        ("lookahead", {"seeds": 1}, r"\['seeds'\] for method='lookahead'.*did you mean 'seed'"),
        ("optimal", {"time_limt": 1}, r"method='optimal'.*did you mean 'time_limit'\?"),
        (
            "paper",
            {"n_candidate": 1},
            r"\['n_candidate'\] for method='paper'.*did you mean 'n_candidates'\?",
        ),
    ],
)
def test_unknown_keyword_names_the_method_called(method, kwargs, match):
    G = grid_from_dims(3, 3)
    with pytest.raises(CovplanInputError, match=match):
        plan_coverage(G, (0, 0), 4, method=method, **kwargs)
