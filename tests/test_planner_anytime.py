"""Anytime planning (``deadline=``) and the progress bar (``progress=``) of lookahead and auto."""

from __future__ import annotations

import pytest
from _walks import check_walk, reward_of

from covplan import CovplanInputError, grid_from_dims, plan_coverage
from covplan.importance import importance_from_random
from covplan.planners._clock import Clock
from covplan.planners.lookahead import plan_lookahead
from covplan.planners.paper import paper_walk


@pytest.fixture(scope="module")
def grid():
    return importance_from_random(grid_from_dims(16, 16), seed=3)


@pytest.mark.parametrize("deadline", [1e-6, 0.3])
@pytest.mark.parametrize("method", ["lookahead", "auto"])
def test_deadline_gives_a_valid_plan_never_below_paper(grid, deadline, method):
    base, battery = (8, 8), 44
    plan = plan_coverage(grid, base, battery, method=method, deadline=deadline)
    check_walk(grid, plan.walk, base, battery)
    paper = plan_coverage(grid, base, battery, method="paper")
    assert reward_of(grid, plan.walk) == plan.metrics.reward
    assert plan.metrics.reward >= paper.metrics.reward - 1e-9
    assert plan.params["deadline"] == deadline


def test_tiny_deadline_stops_the_search_and_says_so(grid):
    plan = plan_lookahead(grid, (0, 0), 50, deadline=1e-6)
    check_walk(grid, plan.walk, (0, 0), 50)
    assert plan.info["deadline_hit"] is True
    without = plan_lookahead(grid, (0, 0), 50, compare_paper=False, deadline=1e-6)
    check_walk(grid, without.walk, (0, 0), 50)


def test_deadline_skips_the_far_sighted_walk_of_large_mode(monkeypatch):
    # the default paper walk always runs (never below paper); the far-sighted one of
    # "large" mode is one more contender and is left out once the deadline has passed
    import covplan.planners.lookahead as la

    monkeypatch.setattr(la, "_LARGE", 10)  # "large" mode on a small grid
    weights = []  # the distance_weight of every paper walk lookahead runs

    def walk(*args, distance_weight=1.0, **kw):
        weights.append(distance_weight)
        return paper_walk(*args, distance_weight=distance_weight, **kw)

    monkeypatch.setattr(la, "paper_walk", walk)
    G = importance_from_random(grid_from_dims(12, 12), seed=4)
    free = plan_lookahead(G, (0, 0), 40)
    assert free.info["large"] is True and "far_reward" in free.info
    assert weights == [1.0, la._FAR_WEIGHT]
    weights.clear()
    timed = plan_lookahead(G, (0, 0), 40, deadline=1e-9)
    assert timed.info["deadline_hit"] is True
    assert weights == [1.0]
    assert "far_reward" not in timed.info
    check_walk(G, timed.walk, (0, 0), 40)
    paper = plan_coverage(G, (0, 0), 40, method="paper")
    assert timed.metrics.reward >= paper.metrics.reward - 1e-9
    assert reward_of(G, timed.walk) == timed.metrics.reward


def test_generous_deadline_gives_the_deterministic_plan():
    G = importance_from_random(grid_from_dims(8, 8), seed=5)
    free = plan_lookahead(G, (0, 0), 30, iterations=50)
    timed = plan_lookahead(G, (0, 0), 30, iterations=50, deadline=3600.0)
    assert timed.walk == free.walk
    assert free.info["deadline_hit"] is False
    assert "deadline" not in free.params


@pytest.mark.parametrize("method", ["lookahead", "auto", "paper", "optimal"])
def test_progress_does_not_change_the_plan(grid, method):
    small = method in ("optimal", "paper")
    G = importance_from_random(grid_from_dims(5, 5), seed=2) if small else grid
    base, battery = ((2, 2), 12) if small else ((8, 8), 44)
    kw = {"iterations": 50} if not small else {}
    quiet = plan_coverage(G, base, battery, method=method, **kw)
    shown = plan_coverage(G, base, battery, method=method, progress=True, **kw)
    assert shown.walk == quiet.walk
    check_walk(G, shown.walk, base, battery)


def test_progress_bar_counts_the_stages(capsys):
    clock = Clock(None, True, total=3)
    clock.bar.delay = 0  # show it at once
    for stage in ("a", "b", "c"):
        clock.step(stage)
    assert clock.bar.n == 3
    assert not clock.expired()
    clock.close()
    assert clock.bar is None


@pytest.mark.parametrize("bad", [0, -1.0, float("nan"), "5", True])
def test_bad_deadline_names_the_value(bad):
    G = importance_from_random(grid_from_dims(4, 4), seed=0)
    with pytest.raises(CovplanInputError, match=r"deadline=.* must be a number of seconds > 0"):
        plan_lookahead(G, (0, 0), 10, deadline=bad)
