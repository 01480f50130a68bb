"""The Plan record and make_plan: legs, split, metrics from evaluate, immutability."""

from __future__ import annotations

import dataclasses

import pytest

from covplan import Plan, WalkError, evaluate, grid_from_dims, set_importance
from covplan.plan import Candidate, Step, make_plan


@pytest.fixture
def G():
    return set_importance(grid_from_dims(1, 4), [[0, 1, 10, 100]])


WALK = [(0, 0), (0, 1), (0, 2), (0, 3), (0, 2), (0, 1), (0, 0)]


def test_split_at_last_target(G):
    p = make_plan(G, WALK, battery=7, method="manual", targets=[(0, 2), (0, 3)])
    assert p.outbound == ((0, 0), (0, 1), (0, 2), (0, 3))
    assert p.return_leg == ((0, 3), (0, 2), (0, 1), (0, 0))
    assert p.outbound + p.return_leg[1:] == p.walk == tuple(WALK)
    assert p.base == (0, 0) and p.targets == ((0, 2), (0, 3))


def test_split_uses_last_visit_of_the_last_target(G):
    # the last target (0, 1) is visited twice: the return leg starts at its last visit
    p = make_plan(G, WALK, battery=7, method="manual", targets=[(0, 1)])
    assert p.outbound == tuple(WALK[:6]) and p.return_leg == ((0, 1), (0, 0))


def test_explicit_split_and_no_targets(G):
    p = make_plan(G, WALK, battery=7, method="manual", split=2)
    assert p.outbound == tuple(WALK[:3]) and p.return_leg == tuple(WALK[2:])
    q = make_plan(G, WALK, battery=7, method="manual")
    assert q.outbound == ((0, 0),) and q.return_leg == tuple(WALK)


def test_metrics_come_from_evaluate(G):
    p = make_plan(G, WALK, battery=8, reserve=1, method="manual")
    assert p.metrics == evaluate(G, WALK, 8)
    assert p.metrics.reward == 111.0 and p.metrics.unspent == 2.0 and p.metrics.revisits == 2
    assert p.battery == 8.0 and p.reserve == 1.0 and isinstance(p.battery, float)
    s = make_plan(G, WALK, battery=8, method="m", revisit_penalty=0.0)
    assert s.metrics.paper_score == 111.0 - 2.0


def test_invalid_walk_is_rejected(G):
    with pytest.raises(WalkError, match=r"more than the battery 5"):
        make_plan(G, WALK, battery=5, method="manual")


def test_plan_is_frozen_and_params_read_only(G):
    params = {"k": 5}
    p = make_plan(G, WALK, battery=7, method="manual", params=params, info={"why": "test"})
    assert isinstance(p, Plan)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.walk = ()  # type: ignore[misc]
    with pytest.raises(TypeError):
        p.params["k"] = 3  # type: ignore[index]
    params["k"] = 9  # the plan kept its own copy
    assert p.params["k"] == 5 and p.info["why"] == "test"
    assert make_plan(G, [(0, 0)], battery=0, method="m").info == {}


def test_steps_and_candidates_kept(G):
    c = Candidate((0, 3), 97.0, ((0, 0), (0, 1), (0, 2), (0, 3)), ((0, 3), (0, 2)), True)
    s = Step((0, 0), 7.0, (0, 3), c.outbound, c.return_path, (c,))
    p = make_plan(G, WALK, battery=7, method="manual", targets=[(0, 3)], steps=[s])
    assert p.steps == (s,) and p.steps[0].candidates[0].value == 97.0
    assert Step((0, 0), 1.0, (0, 1), (), ()).candidates == ()
