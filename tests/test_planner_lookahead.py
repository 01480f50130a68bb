"""The whole-tour heuristic (``method="lookahead"``) and the OPLib reader of the benchmarks."""

from __future__ import annotations

import copy
import importlib.util
import itertools
import math
import sys
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from _walks import check_walk, reward_of
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from covplan import CovplanInputError, grid_from_dims, plan_coverage, set_importance
from covplan.importance import importance_from_random
from covplan.planners.lookahead import plan_lookahead


def snapshot(G: nx.Graph):
    return (
        copy.deepcopy(G.graph),
        [(n, copy.deepcopy(d)) for n, d in G.nodes(data=True)],
        [(u, v, copy.deepcopy(d)) for u, v, d in G.edges(data=True)],
    )


# --------------------------------------------------------------------------- properties
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    rows=st.integers(1, 5),
    cols=st.integers(2, 6),
    seed=st.integers(0, 10_000),
    battery=st.integers(0, 24),
    reserve=st.integers(0, 4),
    data=st.data(),
)
def test_never_below_paper_and_valid(rows, cols, seed, battery, reserve, data):
    G = importance_from_random(grid_from_dims(rows, cols), seed=seed)
    base = (data.draw(st.integers(0, rows - 1)), data.draw(st.integers(0, cols - 1)))
    reserve = min(reserve, battery)
    before = snapshot(G)
    plan = plan_coverage(G, base, battery, method="lookahead", reserve=reserve)
    paper = plan_coverage(G, base, battery, method="paper", reserve=reserve)
    assert snapshot(G) == before
    energy = check_walk(G, plan.walk, base, battery - reserve)
    assert plan.metrics.energy == pytest.approx(energy)
    assert plan.metrics.reward == pytest.approx(reward_of(G, plan.walk))
    assert plan.metrics.distinct_cells == len(set(plan.walk))
    assert plan.metrics.reward >= paper.metrics.reward - 1e-9
    again = plan_coverage(G, base, battery, method="lookahead", reserve=reserve)
    assert again.walk == plan.walk


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 10_000), battery=st.floats(0, 30))
def test_complete_graph_between_paper_and_optimum(seed, battery):
    rng = np.random.default_rng(seed)
    n = 6
    pts = rng.uniform(0, 10, size=(n, 2))
    G = nx.Graph()
    for i in range(n):
        G.add_node(i, importance=float(rng.integers(0, 10)))
    for i, j in itertools.combinations(range(n), 2):
        G.add_edge(i, j, energy=float(np.hypot(*(pts[i] - pts[j]))))
    plan = plan_lookahead(G, 0, battery)
    check_walk(G, plan.walk, 0, battery)
    paper = plan_coverage(G, 0, battery, method="paper")
    best = plan_coverage(G, 0, battery, method="optimal")
    assert best.info["status"] in {"optimal", "trivial"}
    assert paper.metrics.reward - 1e-9 <= plan.metrics.reward <= best.metrics.reward + 1e-9


# --------------------------------------------------------------------------- known answers
def test_corridor_takes_the_far_prize():
    G = set_importance(grid_from_dims(1, 7), [[0, 1, 0, 0, 9, 100, 0]])
    plan = plan_lookahead(G, (0, 0), 10)
    assert plan.walk == tuple([(0, c) for c in range(6)] + [(0, c) for c in range(4, -1, -1)])
    assert plan.metrics.reward == 110.0
    # the paper walk collects the bound (all three prizes): it is returned as it is
    assert plan.info["source"] == "paper"
    assert plan.targets == plan_coverage(G, (0, 0), 10, method="paper").targets


def test_far_prize_behind_the_base():
    # the paper planner takes 1 and 9 first (10); the whole-tour search turns back for 100
    G = set_importance(grid_from_dims(1, 7), [[100, 0, 0, 0, 1, 9, 0]])
    plan = plan_lookahead(G, (0, 3), 6)
    assert plan.walk == tuple([(0, c) for c in (3, 2, 1, 0, 1, 2, 3)])
    assert plan.metrics.reward == 100.0
    assert plan.targets == ((0, 0),)
    assert plan.info["source"] == "lookahead"
    assert plan.info["paper_reward"] == 10.0


def test_prize_just_beyond_reach_is_skipped():
    G = set_importance(grid_from_dims(1, 7), [[0, 1, 0, 0, 9, 100, 0]])
    plan = plan_lookahead(G, (0, 0), 9)
    assert plan.metrics.reward == 10.0
    assert max(c for _, c in plan.walk) == 4


def test_ring_is_flown_once_round():
    G = nx.cycle_graph(8)
    nx.set_edge_attributes(G, 1.0, "energy")
    nx.set_node_attributes(G, 1.0, "importance")
    plan = plan_lookahead(G, 0, 8)
    assert plan.metrics.reward == 8.0
    assert plan.metrics.revisits == 0


def test_detours_spend_the_leftover():
    # 3 x 3 of ones: 8 moves round the ring cover 8 cells; the centre needs a detour
    G = set_importance(grid_from_dims(3, 3), np.ones((3, 3)))
    plan = plan_lookahead(G, (0, 0), 10)
    assert plan.metrics.reward == 9.0


def test_beats_paper_on_a_seeded_grid():
    G = importance_from_random(grid_from_dims(15, 15), seed=1)
    la = plan_lookahead(G, (7, 7), 20)
    paper = plan_coverage(G, (7, 7), 20, method="paper")
    assert la.metrics.reward > paper.metrics.reward
    assert la.info["source"] == "lookahead"
    assert la.info["paper_reward"] == paper.metrics.reward


def test_zero_battery_stays_home():
    G = importance_from_random(grid_from_dims(3, 3), seed=0)
    plan = plan_lookahead(G, (1, 1), 0)
    assert plan.walk == ((1, 1),)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"max_candidates": 0}, "max_candidates=0 must be a whole number >= 1"),
        ({"iterations": -1}, "iterations=-1 must be a whole number >= 0"),
        ({"seed": 1.5}, "seed=1.5 must be a whole number >= 0"),
        ({"beam_width": -2}, "beam_width=-2 must be a whole number >= 0"),
    ],
)
def test_bad_parameters(kwargs, match):
    G = importance_from_random(grid_from_dims(2, 2), seed=0)
    with pytest.raises(CovplanInputError, match=match):
        plan_coverage(G, (0, 0), 4, method="lookahead", **kwargs)


@pytest.mark.slow
@pytest.mark.parametrize("battery", [20, 30, 40])
def test_close_to_optimum_on_paper_maps(battery):
    from covplan.datasets import paper_base, paper_hawaii_map

    G = paper_hawaii_map()
    base = paper_base(7, 6)
    la = plan_lookahead(G, base, battery)
    opt = plan_coverage(G, base, battery, method="optimal", time_limit=120)
    ref = opt.info["bound"]
    assert la.metrics.reward >= 0.93 * ref


# --------------------------------------------------------------------------- OPLib reader
def _oplib_module():
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "oplib.py"
    spec = importlib.util.spec_from_file_location("bench_oplib_reader", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


ATT_TEXT = """NAME : tiny-att
COMMENT : handmade
TYPE : OP
DIMENSION: 4
COST_LIMIT :  40
EDGE_WEIGHT_TYPE:ATT
NODE_COORD_SECTION
1 0 0
2 10 0
3 30 40
4 0 100
NODE_SCORE_SECTION
1 0
2 5
3 7
4 20
DEPOT_SECTION
1
-1
EOF
"""


def test_oplib_reader_att(tmp_path):
    oplib = _oplib_module()
    f = tmp_path / "tiny-att.oplib"
    f.write_text(ATT_TEXT)
    inst = oplib.read_oplib(f)
    G = inst.G
    assert (inst.base, inst.battery, inst.edge_weight_type) == (1, 40.0, "ATT")
    assert sorted(G) == [1, 2, 3, 4]
    assert G.number_of_edges() == 6
    assert [G.nodes[i]["importance"] for i in range(1, 5)] == [0.0, 5.0, 7.0, 20.0]

    def att(a, b):  # independent recomputation of the TSPLIB ATT rule
        r = math.sqrt(((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2) / 10.0)
        t = int(r + 0.5)
        return float(t + 1 if t < r else t)

    xy = {1: (0, 0), 2: (10, 0), 3: (30, 40), 4: (0, 100)}
    for u, v in itertools.combinations(xy, 2):
        assert G.edges[u, v]["energy"] == att(xy[u], xy[v])
    assert G.edges[1, 2]["energy"] == 4.0  # r = 3.16 -> t = 3 < r -> 4
    assert G.edges[1, 3]["energy"] == 16.0  # r = 15.81 -> t = 16 >= r -> 16
    plan = plan_coverage(G, inst.base, inst.battery, method="optimal")
    assert plan.metrics.reward == 12.0  # 1 -> 2 -> 3 -> 1 costs 4 + 13 + 16 = 33


def test_oplib_reader_euc_2d_and_best_known(tmp_path):
    oplib = _oplib_module()
    text = ATT_TEXT.replace("EDGE_WEIGHT_TYPE:ATT", "EDGE_WEIGHT_TYPE : EUC_2D").replace(
        "DIMENSION: 4", "DIMENSION : 4"
    )
    (tmp_path / "instances").mkdir()
    (tmp_path / "instances" / "tiny-euc.oplib").write_text(text)
    (tmp_path / "best_known.csv").write_text(
        "instance,family,n_nodes,cost_limit,best_known_value,optimal_proven,source_file\n"
        "tiny-euc,gen1,4,40,12,yes,instances/tiny-euc.oplib\n"
    )
    inst = oplib.read_oplib(tmp_path / "instances" / "tiny-euc.oplib")
    assert inst.G.edges[1, 3]["energy"] == 50.0
    assert inst.G.edges[2, 3]["energy"] == float(round(math.hypot(20, 40)))
    assert oplib.read_best_known(tmp_path) == {"tiny-euc": 12.0}


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (("COST_LIMIT :  40\n", ""), "no COST_LIMIT"),
        (("EDGE_WEIGHT_TYPE:ATT", "EDGE_WEIGHT_TYPE: GEO"), "EDGE_WEIGHT_TYPE 'GEO'"),
        (("DIMENSION: 4", "DIMENSION: 5"), "DIMENSION 5 but 4 coordinates"),
    ],
)
def test_oplib_reader_errors(tmp_path, change, match):
    oplib = _oplib_module()
    f = tmp_path / "bad.oplib"
    f.write_text(ATT_TEXT.replace(*change))
    with pytest.raises(ValueError, match=match):
        oplib.read_oplib(f)


def test_large_mode_arrays_give_a_valid_plan_not_below_paper(monkeypatch):
    import covplan.planners.lookahead as la

    monkeypatch.setattr(la, "_LARGE", 10)  # force the array/batch path on a small grid
    G = importance_from_random(grid_from_dims(12, 12), seed=3)
    plan = plan_lookahead(G, (6, 6), 30)
    assert plan.info["large"] is True
    assert plan.info["candidates"] <= la._LARGE_CANDIDATES
    check_walk(G, plan.walk, (6, 6), 30)
    assert plan.metrics.reward == pytest.approx(reward_of(G, plan.walk))
    paper = plan_coverage(G, (6, 6), 30, method="paper")
    assert plan.metrics.reward >= paper.metrics.reward


def _summits(rows, cols):
    """Importance 1 everywhere and 10 on a far corner: the default paper walk stays near."""
    G = grid_from_dims(rows, cols)
    for (r, c), d in G.nodes(data=True):
        d["importance"] = 10.0 if r >= rows - 3 and c >= cols - 3 else 1.0
    return G


@pytest.mark.parametrize(
    ("battery", "far", "source"), [(80, True, "paper-far"), (60, False, "paper")]
)
def test_large_mode_compares_a_far_sighted_paper_walk(monkeypatch, battery, far, source):
    # 20 x 20, summits 34 moves away: at 0.25 per move the paper walk flies out to them
    # with 80 moves (149 against 78), with 60 neither paper walk reaches them (58 both)
    import covplan.planners.lookahead as la

    monkeypatch.setattr(la, "_LARGE", 10)  # force "large" mode on a small grid
    G = _summits(20, 20)
    base = (0, 0)
    near = plan_coverage(G, base, battery, method="paper")
    seen = plan_coverage(G, base, battery, method="paper", distance_weight=la._FAR_WEIGHT)
    assert (seen.metrics.reward > near.metrics.reward) is far
    assert any(G.nodes[v]["importance"] == 10 for v in seen.walk) is far
    plan = plan_lookahead(G, base, battery)
    assert plan.info["large"] is True
    assert plan.info["far_reward"] == seen.metrics.reward
    assert plan.metrics.reward >= max(near.metrics.reward, seen.metrics.reward)
    check_walk(G, plan.walk, base, battery)
    assert plan.info["source"] == source
    if plan.info["source"] == "paper-far":
        assert plan.walk == seen.walk
        assert plan.metrics.reward > plan.info["lookahead_reward"]
    # off: no far-sighted walk, and the plan of the search and the default paper walk
    monkeypatch.setattr(la, "_FAR_WEIGHT", None)
    off = plan_lookahead(G, base, battery)
    assert "far_reward" not in off.info
    assert off.info["source"] in ("lookahead", "paper")
    if plan.info["source"] != "paper-far":
        assert off.walk == plan.walk


# --------------------------------------------------------------------------- matrix search
def _points_instance(seed: int, n: int):
    """A small OPLib-like instance: n points, integer Euclidean distances, node 0 the depot."""
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 100, size=(n, 2))
    G = nx.Graph()
    for i in range(n):
        G.add_node(i, importance=0.0 if i == 0 else float(rng.integers(1, 20)))
    for i, j in itertools.combinations(range(n), 2):
        G.add_edge(i, j, energy=float(round(np.hypot(*(pts[i] - pts[j])))))
    return G


def _brute_force(D: np.ndarray, prize: np.ndarray, lim: float) -> float:
    """Best prize of a tour from 0 within lim: every subset, every order (independent code)."""
    n = len(prize)
    best = 0.0
    for k in range(1, n):
        for subset in itertools.combinations(range(1, n), k):
            value = float(sum(prize[i] for i in subset))
            if value <= best:
                continue
            for order in itertools.permutations(subset):
                tour = (0, *order, 0)
                if sum(D[a, b] for a, b in itertools.pairwise(tour)) <= lim + 1e-9:
                    best = value
                    break
    return best


@pytest.mark.parametrize("seed", range(6))
def test_matrix_search_finds_the_brute_force_optimum(seed):
    from covplan.planners._op import solve

    G = _points_instance(seed, 8)
    D = np.array(nx.floyd_warshall_numpy(G, nodelist=range(8), weight="energy"))
    prize = np.array([G.nodes[i]["importance"] for i in range(8)])
    lim = 0.3 * float(D.sum(axis=1).max())  # not every prize fits
    tour = solve(D, prize, lim, iterations=50, seed=seed)
    assert tour[0] == 0 and tour[-1] == 0
    assert len(set(tour[1:-1])) == len(tour) - 2  # distinct targets
    assert sum(D[a, b] for a, b in itertools.pairwise(tour)) <= lim + 1e-9
    assert sum(prize[i] for i in tour[1:-1]) == _brute_force(D, prize, lim)


@pytest.mark.parametrize("seed", range(4))
def test_complete_graph_optimum_is_found(seed):
    G = _points_instance(100 + seed, 8)
    D = np.array(nx.floyd_warshall_numpy(G, nodelist=range(8), weight="energy"))
    prize = np.array([G.nodes[i]["importance"] for i in range(8)])
    battery = float(np.sort(D[0])[-1])  # the farthest node is just reachable one way
    plan = plan_lookahead(G, 0, battery)
    check_walk(G, plan.walk, 0, battery)
    assert plan.metrics.reward == pytest.approx(reward_of(G, plan.walk))
    assert plan.metrics.reward == _brute_force(D, prize, battery)
    # seeds 2 and 3: the paper walk already collects the bound and is returned at once;
    # without it the search finds the optimum on its own
    assert plan.info["source"] == ("paper" if seed in (2, 3) else "lookahead")
    own = plan_lookahead(G, 0, battery, compare_paper=False)
    check_walk(G, own.walk, 0, battery)
    assert own.metrics.reward == _brute_force(D, prize, battery)
    assert own.info["source"] == "lookahead"


def test_same_seed_same_walk_other_seed_still_valid():
    G = _points_instance(7, 30)
    a = plan_lookahead(G, 0, 200, seed=3)
    b = plan_lookahead(G, 0, 200, seed=3)
    c = plan_lookahead(G, 0, 200, seed=4, iterations=50)
    assert a.walk == b.walk and a.metrics == b.metrics
    for p in (a, c):
        check_walk(G, p.walk, 0, 200)
        assert p.metrics.reward == pytest.approx(reward_of(G, p.walk))
    assert a.params["seed"] == 3 and c.params["iterations"] == 50


def test_matrix_search_ignores_starts_that_do_not_fit_and_shortens_a_crossed_tour():
    from covplan.planners._op import solve

    # a unit square, base at a corner: the crossed order 0-2-1-3-0 costs 2 + 2 sqrt 2
    pts = np.array([(0, 0), (1, 1), (0, 1), (1, 0)], float)
    D = np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1))
    prize = np.array([0.0, 1, 1, 1])
    tour = solve(D, prize, 4.0, starts=[[0, 2, 1, 3, 0], [0, 1, 1, 0, 5]], iterations=0)
    assert sorted(tour[1:-1]) == [1, 2, 3]
    assert sum(D[a, b] for a, b in itertools.pairwise(tour)) == pytest.approx(4.0)
    assert solve(D, prize, 0.5, iterations=10) == [0, 0]  # nothing fits


def test_grid_walk_not_below_paper_and_checked_step_by_step():
    G = importance_from_random(grid_from_dims(9, 9), seed=11)
    plan = plan_lookahead(G, (4, 4), 24, iterations=200)
    paper = plan_coverage(G, (4, 4), 24, method="paper")
    energy = check_walk(G, plan.walk, (4, 4), 24)
    assert plan.metrics.energy == pytest.approx(energy)
    assert plan.metrics.reward == pytest.approx(reward_of(G, plan.walk))
    assert plan.metrics.reward >= paper.metrics.reward


def test_reroute_turns_an_out_and_back_into_a_loop():
    from covplan.planners._detours import reroute as _reroute
    from covplan.planners._tour import node_rank

    G = set_importance(grid_from_dims(2, 3), [[0, 1, 1], [5, 5, 0]])
    imp = {v: float(d) for v, d in G.nodes(data="importance")}
    walk = [(0, 0), (0, 1), (0, 2), (0, 1), (0, 0)]  # collects 2 of the 12
    new = _reroute(G, walk, 4.0, node_rank(G), imp)
    check_walk(G, new, (0, 0), 4.0)
    assert reward_of(G, new) == 11.0  # the square through both fives and (0, 1)
    assert set(new) == {(0, 0), (0, 1), (1, 1), (1, 0)}
    assert _reroute(G, new, 4.0, node_rank(G), imp) == new  # nothing better left


@pytest.mark.parametrize("inner", [3, 5])
def test_reroute_stretch_search_adds_at_most_two_moves(inner):
    """A stretch of 2 moves is replaced by a walk of at most 4, however cheap its moves."""
    from covplan.planners._detours import _best_stretch

    G = nx.Graph()
    G.add_nodes_from([0, 1, 2], importance=0.0)
    G.add_edges_from([(0, 2), (2, 1), (1, 0)], energy=1.0)
    chain = [0, *range(10, 10 + inner), 1]  # cheap moves through cells worth 5
    G.add_nodes_from(chain[1:-1], importance=5.0)
    G.add_edges_from(itertools.pairwise(chain), energy=0.1)
    nbrs = {v: sorted(G[v]) for v in G}

    def fresh(v):
        return G.nodes[v]["importance"]

    def search(most):  # the stretch 0 -> 2 -> 1 (energy 2, gain 0) within energy 2.2
        return _best_stretch(G.adj, G, nbrs, 0, 1, 2.2, fresh, 0.1, 5.0, (0.0, 2.0), most)

    gain, used, walk = search(4)  # reroute's cap for a stretch of 2 moves
    if inner == 3:  # 4 moves: two more than the stretch
        assert walk == chain and gain == 15.0 and used == pytest.approx(0.4)
    else:  # 6 moves: past the cap; the best of 4 moves reaches one cell worth 5
        assert walk == [0, 1, 14, 1] and gain == 5.0 and used == pytest.approx(1.2)
    gain, used, walk = search(inner + 1)  # a cap that allows the chain
    assert walk == chain and gain == 5.0 * inner


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 10_000),
    n=st.integers(1, 12),
    share=st.floats(0.0, 1.5),
    iterations=st.integers(0, 30),
)
def test_matrix_search_tours_fit_and_never_lose_to_their_start(seed, n, share, iterations):
    from covplan.planners._op import solve

    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 10, size=(n, 2))
    D = np.round(np.hypot(*(pts[:, None, :] - pts[None, :, :]).transpose(2, 0, 1)))
    D = np.array(nx.floyd_warshall_numpy(nx.from_numpy_array(D)))  # the shortest-path closure
    prize = rng.integers(0, 5, size=n).astype(float)
    lim = share * float(D[0].sum())
    start = [0, *rng.permutation(np.arange(1, n)).tolist(), 0]
    while len(start) > 2 and sum(D[a, b] for a, b in itertools.pairwise(start)) > lim:
        start.pop(-2)  # drop targets until the start fits
    tour = solve(D, prize, lim, starts=[start], iterations=iterations, seed=seed)
    assert tour[0] == 0 and tour[-1] == 0
    assert len(set(tour[1:-1])) == len(tour) - 2 and 0 not in tour[1:-1]
    assert sum(D[a, b] for a, b in itertools.pairwise(tour)) <= lim + 1e-9
    assert sum(prize[i] for i in tour[1:-1]) >= sum(prize[i] for i in start[1:-1]) - 1e-9
    assert tour == solve(D, prize, lim, starts=[start], iterations=iterations, seed=seed)


@pytest.mark.parametrize("end", [None, (0, 13)])
def test_reach_restricted_legs_match_the_full_closure(end):
    # distance maps searched only in reach and only as far as a tour can fly: every leg a
    # tour within the budget can use has the same energy and the same path as before
    from covplan.planners._legs import Tours
    from covplan.planners._reach import reachable_nodes
    from covplan.planners._tour import node_rank

    G = importance_from_random(grid_from_dims(14, 14), seed=5)
    base, budget = (7, 7), 16.0
    imp = {v: float(d) for v, d in G.nodes(data="importance")}
    rank = node_rank(G.nodes)
    d_from, d_to = reachable_nodes(G, base, budget, end)
    cands = sorted(d_from)[::3]
    spent = {v: min(d, d_to[v]) for v, d in d_from.items()}
    full = Tours(G, base, budget, cands, rank, imp, end=end)
    cut = Tours(G, base, budget, cands, rank, imp, end=end, spent=spent)
    home = base if end is None else end
    used = 0
    for a in [base, *cands]:
        for b in [*cands, home]:
            if a == b or d_from[a] + full.d(a, b) + d_to[b] > budget + 1e-9:
                continue
            used += 1
            assert cut.d(a, b) == full.d(a, b)
            assert cut.leg(a, b) == full.leg(a, b)
    assert used > 100

    def reached(m):  # a map is a dict, or an ArrayDist over the nodes in reach
        return len(m) if isinstance(m, dict) else int(np.isfinite(m.arr).sum())

    assert sum(map(reached, cut.dist.values())) < sum(map(reached, full.dist.values()))


def test_changed_legs_give_the_value_of_the_new_tour():
    from covplan.planners._legs import Tours
    from covplan.planners._tour import node_rank

    G = importance_from_random(grid_from_dims(12, 12), seed=2)
    imp = {v: float(d) for v, d in G.nodes(data="importance")}
    cands = sorted(G)[::5]
    tours = Tours(G, (6, 6), 200.0, cands, node_rank(G.nodes), imp)
    rng = np.random.default_rng(0)
    for _ in range(60):
        pick = rng.choice(len(cands), size=7, replace=False)
        tour = [(6, 6), *(cands[int(k)] for k in pick), (6, 6)]
        i, j = sorted(int(k) for k in rng.choice(np.arange(1, 8), size=2, replace=False))
        new = tour[:i] + tour[i : j + 1][::-1] + tour[j + 1 :]  # a 2-opt reversal
        old_legs = list(itertools.pairwise(tour[i - 1 : j + 2]))
        new_legs = list(itertools.pairwise(new[i - 1 : j + 2]))
        got = tours.value(tour) + tours.changed(tours.counts(tour), old_legs, new_legs)
        assert got == pytest.approx(tours.value(new), abs=1e-9)
        cut = tour[:i] + tour[i + 1 :]  # a target dropped
        legs = [(tour[i - 1], tour[i]), (tour[i], tour[i + 1])]
        gain = tours.changed(tours.counts(tour), legs, [(tour[i - 1], tour[i + 1])])
        assert tours.value(tour) + gain == pytest.approx(tours.value(cut), abs=1e-9)
