"""``method="lookahead"``: an orienteering heuristic that plans the whole tour, not one step.

The paper's planner picks one target at a time. This one plans the sequence
of targets of the whole flight on the shortest-path closure of the valuable
nodes, then improves it:

1. **Candidates**: the nodes with importance > 0 that a closed walk within
   ``battery - reserve`` can visit (``dist(base, v) + dist(v, base)`` fits),
   at most ``max_candidates`` of them, the most important first (ties: closer
   to the base, then node order).
2. **Legs**: the leg between two consecutive targets is a shortest path
   (exact energy, via :mod:`covplan._paths`) — among the shortest paths, the
   one that collects the most importance on the way (on an undirected graph;
   on a DiGraph the tie-break path of :mod:`covplan._paths`).
3. **Starts**: on grid-like graphs (degree <= 8, flights <= 400 moves) a
   beam search over walks that can always get home (states = position and
   visited set, the ``beam_width`` best by collected importance kept per
   move), and the paper planner's walk. A start's walk becomes the tour of
   its valuable nodes in visiting order.
4. **Matrix search** (undirected graphs; :mod:`covplan.planners._op`): an
   iterated local search on the matrix of leg energies between the
   candidates, where a tour's value is the importance of its targets. When
   every valuable node is a candidate this model is exact: the valuable
   nodes of any walk, in visiting order, make a tour that costs no more and
   is worth the same, and a tour's walk is worth at least its targets. Local
   search: 2-opt and or-opt shortening, insertion by value per extra energy
   (five exponents), 1-1 swaps; perturbation: seeded random removals; record-
   to-record acceptance. On dense graphs (degree > 8, e.g. the complete
   graphs of OPLib) its tour is the result.
5. **Search with real legs** (grid-like, directed and very large graphs): the
   starts and, on grid-like graphs, two matrix-search tours (one from
   scratch, one from the starts) are improved with the legs' real values
   (what a leg collects on the way counts): 2-opt, or-opt, pruning, swaps,
   greedy insertion, drop-add and a seeded perturbation loop.
6. **Detours and re-routing**: leftover battery is spent on short detours
   from the walk (out-and-back to a neighbour, or replacing a move
   ``u -> v`` by ``u -> w -> x -> v`` / ``u -> w -> v``) that collect
   unvisited nodes; on grid-like graphs every stretch of up to 7 moves is
   then replaced by the walk between its ends (within its energy plus the
   leftover, at most two moves more) that collects the most not collected
   elsewhere, e.g. a loop instead of an out-and-back; then detours again.
7. **Never worse than paper**: the result is compared with
   ``method="paper"`` (when that planner is installed) and the better walk by
   (reward, -energy) is returned; ``plan.info["source"]`` says which.

The engines live in their own modules: the leg closure and tour moves in
:mod:`covplan.planners._legs`, the beam in :mod:`covplan.planners._beam`, the
matrix search in :mod:`covplan.planners._op`, detours and re-routing in
:mod:`covplan.planners._detours`, the reach in :mod:`covplan.planners._reach`.

Every tie is broken by the node order of :mod:`covplan.planners._tour` (or,
in the matrix search, by the smallest position / candidate index, candidates
ranked as in 1.); every random draw comes from
``numpy.random.default_rng(seed)`` (the matrix search from scratch uses
``seed``, from the starts ``seed + 1``), so the same inputs give the same
plan.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import networkx as nx
import numpy as np

from covplan._types import Node
from covplan._validate import check_int
from covplan.metrics import evaluate
from covplan.plan import Plan, make_plan
from covplan.planners._beam import beam_walk
from covplan.planners._detours import detours, reroute
from covplan.planners._labels import improve_walk, short_flight
from covplan.planners._legs import ArrayDist, Tours, better
from covplan.planners._op import solve as solve_op
from covplan.planners._reach import reachable_nodes
from covplan.planners._tour import node_rank
from covplan.planners.paper import plan_paper

__all__ = ["plan_lookahead"]

#: The perturbation loop stops after max(_PATIENCE, iterations // 3) rounds without a better tour.
_PATIENCE = 150
#: Graphs with more nodes than this within reach run in "large" mode: distance maps are
#: arrays over sorted(G), at most _LARGE_CANDIDATES candidates and _LARGE_ITERATIONS rounds.
_LARGE = 50_000
_LARGE_CANDIDATES = 40
_LARGE_ITERATIONS = 30
#: Candidates of the matrix search on sparse (grid-like) graphs (the most important first;
#: the search with real legs refines its tour).
_GRID_CANDIDATES = 200
#: ... and its rounds: ``iterations * min(1, _GRID_MOVES / moves)`` for flights of ``moves`` moves.
_GRID_MOVES = 50
#: ... and it stops after this many rounds without a better tour.
_GRID_PATIENCE = 300
#: ... then the search with real legs: at most this many rounds (without greedy starts).
_GRID_CLASSIC_ITERATIONS = 200
#: Directed graphs: at most this many candidates and rounds (the search with real leg values).
_CLASSIC_CANDIDATES = 120
_CLASSIC_ITERATIONS = 400
#: Walks of at most this many nodes are re-routed (:func:`covplan.planners._detours.reroute`).
_REROUTE_MAX_WALK = 200


def _op_tour(
    tours: Tours,
    cands: list[Node],
    starts: list[list[Node]],
    iterations: int,
    seed: int,
    patience: int | None = None,
) -> list[Node]:
    """The tour of :func:`covplan.planners._op.solve` on the closure of the candidates."""
    nodes = [tours.base, *dict.fromkeys(c for c in cands if c != tours.base)]
    n = len(nodes)
    big = 2.0 * tours.lim + 1.0
    D = np.full((n, n), big)
    for i, a in enumerate(nodes):
        da = tours.dist[a]
        if isinstance(da, ArrayDist):
            row = da.arr[[da.index[b] for b in nodes]]
        else:
            row = np.array([da.get(b, math.inf) for b in nodes], dtype=float)
        D[i] = np.where(np.isfinite(row), row, big)
    D = np.minimum(D, D.T)
    np.fill_diagonal(D, 0.0)
    prize = np.array([tours.imp[v] for v in nodes], dtype=float)
    index = {v: i for i, v in enumerate(nodes)}
    idx_starts = [[index[v] for v in t] for t in starts if all(v in index for v in t)]
    best = solve_op(
        D, prize, tours.lim, starts=idx_starts, iterations=iterations, seed=seed, patience=patience
    )
    return [nodes[i] for i in best]


def _classic(
    tours: Tours,
    cands: list[Node],
    starts: list[list[Node]],
    iterations: int,
    seed: int,
    greedy: bool = True,
) -> list[Node]:
    """The search with real leg values (directed, very large and grid-like graphs)."""
    base = tours.base
    start = [base, base]
    starts = list(starts)
    for power in (1.0, 0.5, 2.0, 0.0) if greedy else ():
        starts.append(tours.insert_greedy(start, cands, power))

    def improve(t: list[Node]) -> list[Node]:
        for _ in range(4):
            before = (tours.value(t), tours.cost(t))
            t = tours.two_opt(t)
            t = tours.or_opt(t)
            t = tours.prune(t)
            t = tours.swap(t, cands)
            t = tours.insert_greedy(t, cands, 1.0)
            if not better((tours.value(t), tours.cost(t)), before):
                break
        return t

    tour, key = start, (tours.value(start), 0.0)
    for t in starts:
        t = improve(t)
        tkey = (tours.value(t), tours.cost(t))
        if better(tkey, key):
            tour, key = t, tkey
    # drop-add: remove each target once, repair
    i = 1
    while i < len(tour) - 1:
        trial = improve(tour[:i] + tour[i + 1 :])
        tkey = (tours.value(trial), tours.cost(trial))
        if better(tkey, key):
            tour, key = trial, tkey
        else:
            i += 1
    rng = np.random.default_rng(seed)
    cur, cur_key = tour, key
    stale = 0
    for _ in range(iterations):
        k = len(cur) - 2
        if k < 1 or stale >= max(_PATIENCE, iterations // 3):
            break
        stale += 1
        size = int(rng.integers(1, max(2, min(k, max(4, k // 3)) + 1)))
        at = int(rng.integers(1, k - size + 2))
        removed = set(cur[at : at + size])
        trial = cur[:at] + cur[at + size :]
        power = float(rng.choice([0.0, 0.5, 1.0, 2.0]))
        # repair without the removed targets first (else they come straight back)
        trial = tours.two_opt(trial)
        trial = tours.insert_greedy(trial, [c for c in cands if c not in removed], power)
        trial = improve(trial)
        tkey = (tours.value(trial), tours.cost(trial))
        if better(tkey, key):
            tour, key, stale = trial, tkey, 0
        # record-to-record acceptance: walk on among tours within 2 % of the best
        if tkey[0] >= key[0] - 0.02 * abs(key[0]) and tkey != cur_key:
            cur, cur_key = trial, tkey
    return tour


def plan_lookahead(
    G: nx.Graph,
    base: Node,
    battery: float,
    *,
    reserve: float = 0.0,
    max_candidates: int = 400,
    iterations: int = 1000,
    seed: int = 0,
    beam_width: int = 300,
    compare_paper: bool = True,
    alpha: Sequence[float] = (1.0, 1.0, 1.0),
    revisit_penalty: float = 100.0,
    unspent_penalty: float = 1.0,
) -> Plan:
    """Plan a whole tour of valuable targets, improve it by local search, spend the leftover.

    Parameters
    ----------
    G
        Graph with node ``importance`` and edge ``energy``.
    base
        Start and end node.
    battery
        Starting battery (units of ``energy``).
    reserve
        Energy that must remain at landing.
    max_candidates
        At most this many valuable nodes are targets (most important first);
        bounds the work on large grids (one bounded shortest-path search per
        candidate). The search with real legs uses at most the first 120 (plus
        the valuable nodes of the starting walks), the matrix search on
        grid-like graphs the first 200; very large graphs at most 40.
    iterations
        Perturbation rounds of the matrix search; it stops early after
        ``max(100, min(iterations, 15 * n))`` rounds without a better tour
        (``n`` candidates). On grid-like graphs ``iterations * min(1, 50 /
        moves)`` rounds for a flight of ``moves`` moves, split between its two
        runs, each stopping after 300 rounds without progress. The search with
        real legs runs at most ``min(iterations, 200)`` rounds on grid-like
        graphs, ``min(iterations, 400)`` on directed ones and 30 on very large
        ones, stopping after ``max(150, rounds // 3)`` without improvement.
    seed
        Seed of the perturbation loops.
    beam_width
        Width of the beam search over walks used as one more starting tour on
        graphs of degree <= 8 with flights of <= 400 moves (0: off).
    compare_paper
        Also run ``method="paper"`` (when installed) and return the better.
    alpha, revisit_penalty, unspent_penalty
        The scoring of :func:`covplan.evaluate` used for ``Plan.metrics``
        (they do not change the walk).

    Returns
    -------
    Plan
        ``plan.targets`` is the target sequence; ``plan.info["source"]`` is
        ``"lookahead"`` or ``"paper"`` (whichever walk was better), with both
        rewards in ``plan.info``.

    Raises
    ------
    CovplanInputError
        ``max_candidates`` < 1, ``iterations`` < 0 or a non-integer ``seed``.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> from covplan.importance import set_importance
    >>> G = set_importance(grid_from_dims(1, 7), [[0, 1, 0, 0, 9, 100, 0]])
    >>> p = plan_lookahead(G, (0, 0), 10)
    >>> p.metrics.reward, p.targets
    (110.0, ((0, 5),))
    """
    max_candidates = check_int(max_candidates, "max_candidates", minimum=1)
    iterations = check_int(iterations, "iterations", minimum=0)
    seed = check_int(seed, "seed", minimum=0)
    beam_width = check_int(beam_width, "beam_width", minimum=0)
    params = {
        "max_candidates": max_candidates,
        "iterations": iterations,
        "seed": seed,
        "beam_width": beam_width,
        "compare_paper": bool(compare_paper),
    }
    budget = battery - reserve
    d_from, d_to = reachable_nodes(G, base, budget)
    rank = node_rank(G.nodes)
    imp = {v: float(d) for v, d in G.nodes(data="importance")}
    large = len(d_from) > _LARGE
    directed = G.is_directed()
    matrix = not large and not directed  # the matrix search over every valuable node
    if large:
        max_candidates = min(max_candidates, _LARGE_CANDIDATES)
        iterations = min(iterations, _LARGE_ITERATIONS)
    elif directed:
        max_candidates = min(max_candidates, _CLASSIC_CANDIDATES)
        iterations = min(iterations, _CLASSIC_ITERATIONS)
    cands = [v for v in d_from if v != base and imp[v] > 0]
    cands.sort(key=lambda v: (-imp[v], d_from[v] + d_to[v], rank[v]))
    cands = cands[:max_candidates]
    paper_plan = None
    seed_tour: list[Node] | None = None
    if compare_paper:
        paper_plan = plan_paper(G, base, battery, reserve=reserve)
        firsts = list(dict.fromkeys(v for v in paper_plan.walk if v != base and imp[v] > 0))
        if len(firsts) <= 2 * max_candidates and not large:
            have = set(cands)
            cands = cands + [v for v in firsts if v not in have]
            seed_tour = [base, *firsts, base]
    tours = Tours(G, base, budget, cands, rank, imp, large)
    starts: list[list[Node]] = []
    moves, max_deg, free_moves = math.inf, 0, False
    if not large:
        energies = [float(e) for _, _, e in G.subgraph(d_from).edges(data="energy")]
        positive = [e for e in energies if e > 0]
        free_moves = len(positive) < len(energies)
        moves = budget / min(positive) if positive else math.inf
        max_deg = max((d for _, d in G.degree(d_from)), default=0)
    if beam_width > 0 and max_deg <= 8 and moves <= 400:
        beamed = beam_walk(G, base, budget, d_to, rank, beam_width, imp, free_moves)
        firsts = [v for v in dict.fromkeys(beamed) if v != base and imp[v] > 0]
        extra = [v for v in firsts if v not in tours.dist]
        if len(extra) <= 2 * max_candidates:
            tours.add(extra)
            cands = cands + extra
            starts.append([base, *firsts, base])
    if seed_tour is not None and tours.cost(seed_tour) <= tours.lim:
        starts.append(seed_tour)
    if matrix and max_deg > 8:  # dense graph: legs are (mostly) single edges
        tour = tours.prune(_op_tour(tours, cands, starts, iterations, seed))
    elif matrix:  # sparse graph: legs collect nodes on the way; refine with their real value
        on_walks = [v for t in starts for v in t[1:-1]]
        mine = list(dict.fromkeys([*cands[:_GRID_CANDIDATES], *on_walks]))
        # rounds cost about the square of the tour's length: fewer on long flights
        half = (int(iterations * min(1.0, _GRID_MOVES / max(moves, 1.0))) + 1) // 2
        wait = _GRID_PATIENCE
        ops = [
            _op_tour(tours, mine, [], half, seed, wait),
            _op_tour(tours, mine, starts, half, seed + 1, wait),
        ]
        on_walks += [v for t in ops for v in t[1:-1]]
        keep = list(dict.fromkeys([*cands[:_CLASSIC_CANDIDATES], *on_walks]))
        starts = [tours.prune(t) for t in (*starts, *ops)]
        rounds = min(iterations, _GRID_CLASSIC_ITERATIONS)
        tour = _classic(tours, keep, starts, rounds, seed, greedy=False)
    else:
        starts = [tours.prune(t) for t in starts]
        tour = _classic(tours, cands, starts, iterations, seed)
    walk = detours(G, tours.walk(tour), budget, rank, imp, batch=large, pairs=max_deg <= 8)
    if not large and max_deg <= 8 and len(walk) <= _REROUTE_MAX_WALK:
        walk = detours(G, reroute(G, walk, budget, rank, imp), budget, rank, imp)
    if not large and short_flight(G, base, budget, d_to):  # exact labels (covplan.planners._labels)
        walk, tour = improve_walk(G, base, budget, d_to, imp, rank, walk, tour)
    targets: Sequence[Node] = tour[1:-1]
    own = evaluate(G, walk, battery)
    info: dict[str, Any] = {
        "source": "lookahead",
        "lookahead_reward": own.reward,
        "candidates": len(cands),
        "large": large,
        "paper_reward": None,
    }
    if paper_plan is not None:
        paper_m = paper_plan.metrics
        info["paper_reward"] = paper_m.reward
        if better((paper_m.reward, paper_m.energy), (own.reward, own.energy)):
            info["source"] = "paper"
            walk, targets = list(paper_plan.walk), paper_plan.targets
    return make_plan(
        G,
        walk,
        battery=battery,
        reserve=reserve,
        method="lookahead",
        params=params,
        targets=targets,
        info=info,
        alpha=alpha,
        revisit_penalty=revisit_penalty,
        unspent_penalty=unspent_penalty,
    )
