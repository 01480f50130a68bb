"""Anytime planning (``deadline=``) and the progress bar (``progress=``) of lookahead and auto."""

from __future__ import annotations

import pytest
from _walks import check_walk, reward_of

from covplan import CovplanInputError, grid_from_dims, plan_coverage
from covplan.importance import importance_from_random
from covplan.planners._clock import Clock
from covplan.planners.lookahead import plan_lookahead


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
