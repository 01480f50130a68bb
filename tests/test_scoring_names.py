"""One spelling of the scoring (evaluate's keywords) for every method, and ``n_candidates``."""

from __future__ import annotations

import pytest

from covplan import CovplanInputError, grid_from_dims, plan_coverage, set_importance
from covplan.planners.auto import AUTO_MAX_MOVES
from covplan.plot import plot_candidates
from tests._walks import check_walk, reward_of

SCORING = {"revisit_penalty": 7.0, "unspent_penalty": 3.0, "alpha": (2.0, 0.5, 0.25)}


def corridor():
    return set_importance(grid_from_dims(1, 6), [[0, 1, 0, 5, 0, 9]])


def by_hand(G, walk, battery, revisit_penalty, unspent_penalty, alpha):
    """paper_score and J_total of a walk, recomputed without covplan."""
    energy = check_walk(G, list(walk), walk[0], battery)
    distinct = set(walk)
    revisits = max(0, len(walk) - 1 - len(distinct))  # every position but the landing
    unspent = battery - energy
    reward = reward_of(G, walk)
    j_total = -alpha[0] * len(distinct) + alpha[1] * unspent - alpha[2] * reward
    return reward - revisit_penalty * revisits - unspent_penalty * unspent, j_total


@pytest.mark.parametrize("method", ["paper", "lookahead", "optimal", "auto"])
@pytest.mark.parametrize("battery", [7, 2 * AUTO_MAX_MOVES + 2])  # auto: optimal, then lookahead
def test_every_method_scores_with_the_keywords(method, battery):
    G = corridor()
    plan = plan_coverage(G, (0, 0), battery, method=method, **SCORING)
    score, j_total = by_hand(G, plan.walk, battery, **SCORING)
    assert plan.metrics.paper_score == pytest.approx(score)
    assert plan.metrics.J_total == pytest.approx(j_total)
    default = plan_coverage(G, (0, 0), battery, method=method)
    assert default.walk == plan.walk  # the scoring changes no walk here
    assert default.metrics.paper_score == pytest.approx(
        by_hand(G, plan.walk, battery, 100.0, 1.0, (1, 1, 1))[0]
    )


def test_auto_keeps_the_scoring_whichever_planner_it_runs():
    G = corridor()
    for battery, used in ((7, "optimal"), (2 * AUTO_MAX_MOVES + 2, "lookahead")):
        plan = plan_coverage(G, (0, 0), battery, **SCORING)
        assert plan.info["auto"] == used
        assert plan.params["revisit_penalty"] == 7.0
        assert plan.metrics.paper_score == pytest.approx(
            by_hand(G, plan.walk, battery, **SCORING)[0]
        )


def test_optimal_optimises_the_penalties_it_is_given():
    G = corridor()
    plan = plan_coverage(
        G, (0, 0), 7, method="optimal", objective="paper_score", revisit_penalty=0.0
    )
    assert plan.info["value"] == pytest.approx(plan.metrics.paper_score)
    assert plan.metrics.paper_score == pytest.approx(
        by_hand(G, plan.walk, 7, 0.0, 1.0, (1, 1, 1))[0]
    )


@pytest.mark.parametrize("method", ["paper", "lookahead", "optimal", "auto"])
def test_the_old_scoring_mapping_is_gone(method):
    with pytest.raises(CovplanInputError, match=r"unknown parameter\(s\) \['scoring'\]"):
        plan_coverage(corridor(), (0, 0), 7, method=method, scoring={"revisit_penalty": 1.0})


def test_n_candidates_is_the_one_name():
    G = corridor()
    plan = plan_coverage(G, (0, 0), 7, method="paper", n_candidates=2)
    assert plan.params["n_candidates"] == 2
    assert all(len(s.candidates) <= 2 for s in plan.steps)
    with pytest.raises(
        CovplanInputError, match=r"unknown parameter\(s\) \['k'\] for method='paper'"
    ):
        plan_coverage(G, (0, 0), 7, method="paper", k=2)
    with pytest.raises(TypeError, match="unexpected keyword argument 'n'"):
        plot_candidates(G, plan, n=2)
