"""``method="optimal"`` with ``solver="scip"``: branch-and-cut in SCIP (PySCIPOpt)."""

from __future__ import annotations

import sys

import pytest
from _walks import check_walk, reward_of
from test_planner_optimal import (
    brute_force,
    paper_score_7,
    random_grid,
    small_digraph,
    weighted_complete_graph,
)

from covplan import CovplanInputError, evaluate, grid_from_dims, plan_coverage, set_importance
from covplan.datasets import paper_base, paper_gaussian_map
from covplan.importance import importance_from_random
from covplan.planners import _scip
from covplan.planners._milp import Model, reduced_edges
from covplan.planners._tour import euler_walk
from covplan.planners.optimal import plan_optimal

pytest.importorskip("pyscipopt")  # in the dev extra: CI always runs these


def _model(G, base, budget, objective="reward"):
    d_from, d_to, rank, nodes, edges, energy = reduced_edges(G, base, budget)
    model = Model(
        G, base, nodes, edges, energy, budget, budget, objective, 100.0, 1.0, d_from, d_to
    )
    return model, rank


def _graphs():
    yield "grid 3x3", random_grid(3, 3, 1), (0, 0), 6.0
    yield "grid 3x4", random_grid(3, 4, 2), (1, 1), 8.0
    yield "grid 2x4", random_grid(2, 4, 3), (0, 0), 7.0
    yield "complete", weighted_complete_graph(), 0, 18.0
    yield "digraph", small_digraph(), 0, 6.0


@pytest.mark.parametrize(("name", "G", "base", "budget"), list(_graphs()), ids=lambda p: p)
def test_scip_alone_finds_the_brute_force_optimum(name, G, base, budget):
    # no cutoff: SCIP itself must find the best walk, and its walk is rebuilt and checked
    model, rank = _model(G, base, budget)
    status, bound, value, mult, _ = _scip.solve(model, None, 1e-9)
    best = brute_force(G, base, budget)
    assert status == "optimal"
    assert value == pytest.approx(best)
    assert bound == pytest.approx(best)
    walk = euler_walk(G, base, mult, rank)
    check_walk(G, walk, base, budget)
    assert reward_of(G, walk) == pytest.approx(best)


@pytest.mark.parametrize(("name", "G", "base", "budget"), list(_graphs()), ids=lambda p: p)
def test_scip_plan_equals_brute_force(name, G, base, budget):
    plan = plan_optimal(G, base, budget, solver="scip")
    assert plan.info["status"] == "optimal"
    assert plan.params["solver"] == "scip"
    check_walk(G, plan.walk, base, budget)
    assert plan.metrics == evaluate(G, plan.walk, budget)  # the plan's score is evaluate's
    assert plan.metrics.reward == pytest.approx(brute_force(G, base, budget))
    assert plan.info["gap"] == pytest.approx(0.0, abs=1e-6)


def test_scip_cutoff_above_the_optimum_is_reported_as_cutoff():
    G = random_grid(3, 3, 1)
    model, _ = _model(G, (0, 0), 6.0)
    model.cutoff = brute_force(G, (0, 0), 6.0) + 0.5
    assert _scip.solve(model, None, 1e-9)[0] == "cutoff"


def test_scip_paper_score_equals_brute_force():
    G = set_importance(grid_from_dims(2, 3), [[0, 100, 1], [10, 0, 100]])
    best = brute_force(G, (0, 0), 7, paper_score_7)
    model, rank = _model(G, (0, 0), 7.0, objective="paper_score")
    status, _, value, mult, _ = _scip.solve(model, None, 1e-9)
    assert status == "optimal"
    assert value == pytest.approx(best)
    assert paper_score_7(G, euler_walk(G, (0, 0), mult, rank)) == pytest.approx(best)
    plan = plan_optimal(G, (0, 0), 7, objective="paper_score", solver="scip")
    assert plan.metrics.paper_score == pytest.approx(best)


def test_scip_and_highs_agree_on_the_paper_map():
    G, base = paper_gaussian_map(), paper_base(7, 6)
    a = plan_optimal(G, base, 20, solver="highs")
    b = plan_optimal(G, base, 20, solver="scip")
    assert a.info["status"] == b.info["status"] == "optimal"
    for plan in (a, b):
        check_walk(G, plan.walk, base, 20)
        assert plan.metrics.reward == pytest.approx(reward_of(G, plan.walk))
    assert a.metrics.reward == b.metrics.reward == 1073.0  # docs/benchmarks.md
    assert a.info["bound"] == pytest.approx(b.info["bound"])


def test_scip_same_inputs_same_plan():
    G = random_grid(3, 4, 5)
    a = plan_optimal(G, (1, 1), 8, solver="scip")
    b = plan_optimal(G, (1, 1), 8, solver="scip")
    assert a.walk == b.walk


def test_scip_time_limit_returns_valid_plan_with_gap():
    G = importance_from_random(grid_from_dims(15, 15), p=(0.4, 0.3, 0.2, 0.1), seed=2)
    plan = plan_optimal(G, (3, 10), 40, time_limit=1.0, solver="scip")
    assert plan.info["status"] == "time_limit"
    check_walk(G, plan.walk, (3, 10), 40)
    assert plan.info["bound"] >= plan.metrics.reward - 1e-6
    assert plan.info["gap"] == pytest.approx(
        (plan.info["bound"] - plan.metrics.reward) / max(1.0, abs(plan.info["bound"]))
    )


def test_auto_passes_solver_to_optimal_only():
    G = random_grid(3, 3, 2)
    small = plan_coverage(G, (0, 0), 8, solver="scip")
    assert small.info["auto"] == "optimal"
    assert small.metrics.reward == pytest.approx(brute_force(G, (0, 0), 8))
    big = set_importance(grid_from_dims(1, 60), [[1.0] * 60])
    long = plan_coverage(big, (0, 0), 100, solver="scip")  # lookahead: no solver parameter
    assert long.info["auto"] == "lookahead"
    check_walk(big, long.walk, (0, 0), 100)


def test_auto_takes_the_parameters_of_either_planner():
    # seed/iterations belong to lookahead, solver/mip_gap to optimal: auto takes both
    G = random_grid(3, 3, 2)
    small = plan_coverage(G, (0, 0), 8, seed=3, iterations=50, solver="scip", mip_gap=0.0)
    assert small.info["auto"] == "optimal"
    assert small.metrics.reward == pytest.approx(brute_force(G, (0, 0), 8))
    big = set_importance(grid_from_dims(1, 60), [[1.0] * 60])
    long = plan_coverage(big, (0, 0), 100, seed=3, iterations=50, solver="scip", mip_gap=0.0)
    assert long.info["auto"] == "lookahead"
    direct = plan_coverage(big, (0, 0), 100, method="lookahead", seed=3, iterations=50)
    assert long.walk == direct.walk


def test_unknown_solver_is_refused():
    with pytest.raises(CovplanInputError, match=r"solver='cplex' is not known; choose one of"):
        plan_coverage(random_grid(2, 2, 0), (0, 0), 4, method="optimal", solver="cplex")


def test_scip_missing_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "pyscipopt", None)  # import pyscipopt -> ImportError
    with pytest.raises(
        CovplanInputError, match=r"needs PySCIPOpt, which did not import: pip install pyscipopt"
    ):
        plan_optimal(random_grid(2, 2, 0), (0, 0), 4, solver="scip")


@pytest.mark.slow
def test_scip_proves_the_hard_15x15_instance():
    # rand15-2, B = 40: HiGHS's bound stays near 1561 for 900 s; SCIP proves 1517
    G = importance_from_random(grid_from_dims(15, 15), p=(0.4, 0.3, 0.2, 0.1), seed=2)
    plan = plan_optimal(G, (3, 10), 40, time_limit=120, solver="scip")
    assert plan.info["status"] == "optimal"
    assert plan.metrics.reward == 1517.0
    check_walk(G, plan.walk, (3, 10), 40)
