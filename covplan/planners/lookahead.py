"""``method="lookahead"``: an orienteering heuristic that plans the whole tour, not one step.

The paper's planner picks one target at a time. This one plans the sequence
of targets of the whole flight on the shortest-path closure of the valuable
nodes, then improves it:

1. **Candidates**: the nodes with importance > 0 that a closed walk within
   ``battery - reserve`` can visit (``dist(base, v) + dist(v, base)`` fits;
   ``dist(v, end)`` for a one-way flight, whose tours are paths ``base ->
   targets -> end`` throughout the steps below),
   at most ``max_candidates`` of them, the most important first (ties: closer
   to the base, then node order).
2. **Legs**: the leg between two consecutive targets is a shortest path
   (exact energy, via :mod:`covplan._paths`) — among the shortest paths, the
   one that collects the most importance on the way (on an undirected graph;
   on a DiGraph the tie-break path of :mod:`covplan._paths`). On an
   undirected graph a candidate's distances are searched only among the
   nodes in reach (step 1) and only as far as a tour through it can fly
   (``budget`` minus its distance from the base or to the end), which every
   leg of a tour within the budget satisfies.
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
   greedy insertion, drop-add and a seeded perturbation loop. On grid-like
   graphs the matrix run from the starts also gets a *prize-first* tour
   (:mod:`covplan.planners._starts`: the most important candidate that fits,
   at its cheapest position, until none fits) when its walk is worth more
   than every start's and the tour from scratch's: where every start stays
   among nodes of little importance near the base and the important ones
   are far (the island at 250 m: land cells of 1 round Hilo, the rift zone's
   cells of 10 at 129 moves), insertion by value per energy never takes the
   first far node; this tour flies there.
6. **Detours and re-routing**: leftover battery is spent on short detours
   from the walk (out-and-back to a neighbour, or replacing a move
   ``u -> v`` by ``u -> w -> x -> v`` / ``u -> w -> v``) that collect
   unvisited nodes; on grid-like graphs every stretch of up to 7 moves is
   then replaced by the walk between its ends (within its energy plus the
   leftover, at most two moves more) that collects the most not collected
   elsewhere, e.g. a loop instead of an out-and-back; then detours again.
7. **Never worse than paper**: the result is compared with
   ``method="paper"`` (when that planner is installed) and the better walk by
   (reward, -energy) is returned; ``plan.info["source"]`` says which. On
   undirected grid-like graphs (not "large") the paper walk is returned at once,
   before step 2, when it collects the bound (the base and the ``moves - 1``
   most important nodes in reach, for a flight of at most ``moves`` moves;
   on a bipartite reach, such as a 4-connected grid's, a closed walk
   alternates colours, so at most ``moves // 2 - 1`` of the base's colour and
   ``moves // 2`` of the other): no walk collects more. In "large" mode a
   second, far-sighted paper walk (``distance_weight=0.25``: a quarter of a
   point of importance lost per cheapest move) competes too
   (``"paper-far"``): on maps where every cell is worth something the
   default paper walk stays near the base, this one flies out to the
   valuable cells (at 250 m with 3,000 moves it collects 65 % more than the
   search's own walk).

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

import heapq
import math
from collections import deque
from collections.abc import Callable, Collection, Sequence
from typing import Any

import networkx as nx
import numpy as np

from covplan._csgraph import array_view
from covplan._paths import AUTO_MIN_NODES, get_backend, path_from_distances
from covplan._types import Node
from covplan._validate import check_int
from covplan.metrics import evaluate
from covplan.plan import Plan, make_plan
from covplan.planners._beam import beam_walk
from covplan.planners._clock import Clock, check_deadline
from covplan.planners._detours import detours, reroute
from covplan.planners._labels import improve_walk, short_flight
from covplan.planners._legs import Tours, better
from covplan.planners._op import solve as solve_op
from covplan.planners._reach import check_end, reachable_nodes
from covplan.planners._starts import prize_first
from covplan.planners._tour import node_rank
from covplan.planners.paper import paper_walk

__all__ = ["plan_lookahead"]

#: The perturbation loop stops after max(_PATIENCE, iterations // 3) rounds without a better tour.
_PATIENCE = 150
#: Graphs with more nodes than this within reach run in "large" mode: distance maps are
#: arrays over sorted(G), at most _LARGE_CANDIDATES candidates and _LARGE_ITERATIONS rounds.
_LARGE = 50_000
_LARGE_CANDIDATES = 40
_LARGE_ITERATIONS = 30
#: "Large" mode also compares a paper walk with this ``distance_weight`` (importance lost
#: per cheapest move; the default's is 1.0): on maps where every cell is worth something
#: the default paper walk stays near the base, this one flies out to the valuable cells.
_FAR_WEIGHT: float | None = 0.25
#: Candidates of the matrix search on sparse (grid-like) graphs (the most important first;
#: the search with real legs refines its tour).
_GRID_CANDIDATES = 200
#: ... and its rounds: ``iterations * min(1, _GRID_MOVES / moves)`` for flights of ``moves`` moves.
_GRID_MOVES = 50
#: ... and it stops after this many rounds without a better tour.
_GRID_PATIENCE = 300
#: ... and its run from scratch stops once its rounds' squared tour lengths (what a round's
#: 2-opt and or-opt passes cost) add up to this; flights of <= 100 moves never reach it
#: (at most 250 rounds of 102 ** 2), longer ones get fewer rounds: a round costs about the
#: square of the tour, so the run costs about its length, not the cube of it.
_GRID_WORK = 4_500_000
#: ... the run from the starts (beam, paper walk), which improves them less on long flights.
_GRID_WORK_STARTS = 3_000_000
#: ... both times ``min(1, _GRID_WORK_MOVES / moves)``: at 800 moves (1 km, 2.5 km) their
#: later rounds found nothing the search with real legs kept.
_GRID_WORK_MOVES = 400
#: ... then the search with real legs: at most this many rounds (without greedy starts),
_GRID_CLASSIC_ITERATIONS = 200
#: ... its drop-add pass and its rounds each until the repaired tours' targets add up to this.
_GRID_CLASSIC_WORK = 4_000
#: ... which shrinks as ``(_GRID_CLASSIC_MOVES / moves) ** 2`` for flights of more moves (a
#: repair's trials grow with the walk's legs too), and is 0 there once the matrix search's
#: tours hold every one of its candidates (the rest of the flight is the detours').
_GRID_CLASSIC_MOVES = 400
#: Directed graphs: at most this many candidates and rounds (the search with real leg values).
_CLASSIC_CANDIDATES = 120
_CLASSIC_ITERATIONS = 400
#: Walks of at most this many nodes are re-routed (:func:`covplan.planners._detours.reroute`).
_REROUTE_MAX_WALK = 200


def _bound(
    base: Node,
    reach: dict[Node, float],
    imp: dict[Node, float],
    moves: float,
    free: bool,
    end: Node | None = None,
    colour: dict[Node, int] | None = None,
) -> float:
    """What no closed walk can beat: the base and the ``moves - 1`` most important in reach.

    Each move collects at most one new node, the last one comes back to the
    base, and a walk has at most ``floor(budget / least energy)`` moves
    (``moves``); infinite with moves
    of no energy or on very large graphs (``moves`` not computed). A one-way
    walk to ``end``: the base, ``end`` and the ``moves - 1`` most important others.
    With ``colour`` (:func:`_two_colours` of the reach) a closed walk
    alternates colours: at most ``moves // 2 - 1`` others of the base's colour
    (0) and ``moves // 2`` of the other (1).
    """
    if free or not math.isfinite(moves):
        return math.inf
    m = max(0, math.floor(moves + 1e-9) - 1)  # the last move comes home to the base
    if end is None and colour is not None:
        # a closed walk alternates colours: it makes an even number of moves, half of
        # its positions (the base's among them) of the base's colour
        half = (m + 1) // 2
        same = (imp[v] for v in reach if v != base and colour[v] == 0)
        other = (imp[v] for v in reach if colour[v] == 1)
        top = heapq.nlargest(max(0, half - 1), same) + heapq.nlargest(half, other)
        return imp[base] + float(sum(top))
    if end is None:
        return imp[base] + float(sum(heapq.nlargest(m, (imp[v] for v in reach if v != base))))
    others = (imp[v] for v in reach if v not in (base, end))
    return imp[base] + imp[end] + float(sum(heapq.nlargest(m, others)))


def _two_colours(G: nx.Graph, base: Node, reach: dict[Node, float]) -> dict[Node, int] | None:
    """Colours 0 (the base's) and 1 of the reach such that every arc in it joins two colours.

    ``None`` when the reach has an arc between two nodes of one colour (an odd
    cycle: not bipartite). Breadth first from the base over the arcs within
    the reach, then every arc checked.
    """
    colour = {base: 0}
    queue = deque([base])
    adj = G.adj
    while queue:
        u = queue.popleft()
        c = 1 - colour[u]
        for v in adj[u]:
            if v in reach and v not in colour:
                colour[v] = c
                queue.append(v)
    if len(colour) < len(reach):  # a node reached only against its arcs: no colour proven
        return None
    for u in reach:
        c = colour[u]
        for v in adj[u]:
            if colour.get(v, 1 - c) == c:
                return None
    return colour


def _classic_work(moves: float, pool: int, ops: Sequence[Sequence[Node]]) -> float:
    """The work cap of the search with real legs on a grid-like graph (see its constants).

    ``pool`` is the number of the matrix search's candidates and ``ops`` its
    tours (base, targets, end); flights of at most ``_GRID_CLASSIC_MOVES``
    moves keep ``_GRID_CLASSIC_WORK``.
    """
    if moves <= _GRID_CLASSIC_MOVES:
        return float(_GRID_CLASSIC_WORK)
    if any(len(t) - 2 >= pool for t in ops):
        return 0.0
    return _GRID_CLASSIC_WORK * (_GRID_CLASSIC_MOVES / moves) ** 2


def _energies(G: nx.Graph, within: Collection[Node]) -> tuple[float, bool, int]:
    """The least energy > 0 of an edge between nodes of ``within`` (inf: none), whether one
    has energy 0, and their largest degree in ``G``.

    On an undirected graph without self-loops that has the compiled backend's
    array view (large graphs), from its CSR between those nodes; else from networkx.
    """
    view = None
    if not G.is_directed() and len(G) >= AUTO_MIN_NODES and get_backend() != "networkx":
        view = array_view(G)
    if view is not None and within:
        csr = view.csr
        rows = np.repeat(np.arange(csr.shape[0]), np.diff(csr.indptr))
        if not (rows == csr.indices).any():  # no self-loop: a row's length is the degree
            at = np.fromiter(map(view.index.__getitem__, within), np.int64, count=len(within))
            e = csr[at][:, at].data
            positive = e[e > 0]
            least = float(positive.min()) if positive.size else math.inf
            return least, bool(positive.size < e.size), int(np.diff(csr.indptr)[at].max())
    energies = [float(e) for _, _, e in G.subgraph(within).edges(data="energy")]
    positive_ = [e for e in energies if e > 0]
    degree = max((d for _, d in G.degree(within)), default=0)
    return min(positive_, default=math.inf), len(positive_) < len(energies), degree


def _rank(G: nx.Graph) -> dict[Node, int]:
    """:func:`node_rank` of ``G``: on large graphs the compiled backend's cached index.

    That index is ``sorted(G)``'s, built once per graph (and rebuilt after a
    change, see :mod:`covplan._csgraph`), so a plan does not sort the graph again.
    """
    if len(G) >= AUTO_MIN_NODES and get_backend() != "networkx":
        view = array_view(G)
        if view is not None:
            return view.index
    return node_rank(G.nodes)


def _op_tour(
    tours: Tours,
    cands: list[Node],
    starts: list[list[Node]],
    iterations: int,
    seed: int,
    patience: int | None = None,
    stop: Callable[[], bool] | None = None,
    work: float = math.inf,
) -> list[Node]:
    """The tour of :func:`covplan.planners._op.solve` on the closure of the candidates."""
    ends = list(dict.fromkeys([tours.base, tours.end]))  # index 1 is the end of a one-way flight
    nodes = [*ends, *dict.fromkeys(c for c in cands if c not in ends)]
    big = 2.0 * tours.lim + 1.0
    rows, legs = tours.matrix()  # the leg energies between the nodes with a map (inf: none)
    at = np.array([rows[v] for v in nodes], dtype=np.int64)
    D = legs.take(at, axis=0).take(at, axis=1)
    D = np.where(np.isfinite(D), D, big)
    D = np.minimum(D, D.T)
    np.fill_diagonal(D, 0.0)
    prize = np.array([tours.imp[v] for v in nodes], dtype=float)
    index = {v: i for i, v in enumerate(nodes)}
    idx_starts = [[index[v] for v in t] for t in starts if all(v in index for v in t)]
    best = solve_op(
        D,
        prize,
        tours.lim,
        starts=idx_starts,
        iterations=iterations,
        seed=seed,
        patience=patience,
        stop=stop,
        end=len(ends) - 1,
        work=work,
    )
    return [nodes[i] for i in best]


def _classic(
    tours: Tours,
    cands: list[Node],
    starts: list[list[Node]],
    iterations: int,
    seed: int,
    greedy: bool = True,
    stop: Callable[[], bool] | None = None,
    bound: float = math.inf,
    work: float = math.inf,
) -> list[Node]:
    """The search with real leg values (directed, very large and grid-like graphs).

    ``stop`` (a deadline) is called between moves; once it returns True the
    best tour so far is returned. The search also ends once a tour is worth
    ``bound`` (what no walk can beat). ``work`` caps the drop-add pass and,
    separately, the perturbation rounds: each stops once the targets of the
    tours it repaired add up to more (a repair costs about the square of the
    tour's targets, so long tours get fewer trials).
    """
    stop = stop or (lambda: False)
    base = tours.base
    start = [base, tours.end]
    starts = list(starts)
    for power in (1.0, 0.5, 2.0, 0.0) if greedy else ():
        starts.append(tours.insert_greedy(start, cands, power))

    def improve(t: list[Node]) -> list[Node]:
        for _ in range(4):
            if stop():
                break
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
    i, spent = 1, 0.0
    while i < len(tour) - 1 and not stop() and key[0] < bound - 1e-9 and spent <= work:
        spent += len(tour) - 2
        trial = improve(tour[:i] + tour[i + 1 :])
        tkey = (tours.value(trial), tours.cost(trial))
        if better(tkey, key):
            tour, key = trial, tkey
        else:
            i += 1
    rng = np.random.default_rng(seed)
    cur, cur_key = tour, key
    stale, spent = 0, 0.0
    for _ in range(iterations):
        k = len(cur) - 2
        if k < 1 or stale >= max(_PATIENCE, iterations // 3) or stop() or key[0] >= bound - 1e-9:
            break
        if spent > work:
            break
        spent += k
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
    end: Node | None = None,
    max_candidates: int = 400,
    iterations: int = 1000,
    seed: int = 0,
    beam_width: int = 300,
    compare_paper: bool = True,
    deadline: float | None = None,
    progress: bool = False,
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
        Start node (and end node of a closed flight).
    battery
        Starting battery (units of ``energy``).
    reserve
        Energy that must remain at landing.
    end
        The landing node of a one-way flight (``None``: back at ``base``):
        the tour is a path ``base -> targets -> end``, and the candidates are
        the nodes ``v`` with ``dist(base, v) + dist(v, end)`` within the
        budget (distances to ``end`` along the arcs on a DiGraph).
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
        runs, each stopping after 300 rounds without progress or once the
        squared lengths of its rounds' tours add up to 4.5 million (from
        scratch) or 3 million (from the starts), which only flights of more
        than 100 moves reach (both times ``400 / moves`` beyond 400 moves).
        The search with real legs runs at most
        ``min(iterations, 200)`` rounds on grid-like graphs (there, its
        drop-add pass and its rounds also each stop once the targets of the
        tours they repaired add up to 4,000, times ``(400 / moves) ** 2``
        beyond 400 moves, and 0 there once a matrix-search tour holds all of
        its candidates), ``min(iterations, 400)`` on
        directed ones and 30 on very large ones, stopping after ``max(150,
        rounds // 3)`` without improvement.
    seed
        Seed of the perturbation loops.
    beam_width
        Width of the beam search over walks used as one more starting tour on
        graphs of degree <= 8 with flights of <= 400 moves (0: off).
    compare_paper
        Also run ``method="paper"`` (when installed) and return the better.
    deadline
        Seconds of wall clock: the search stops then and returns the best
        plan found so far (never worse than ``paper``'s, which always runs
        to the end). What is found by then depends on the machine and its
        load, so a plan with a deadline is not reproducible; without one
        (``None``, the default) the same inputs give the same plan.
    progress
        Show a :mod:`tqdm` progress bar of the search's stages on stderr
        (only once the plan has run for two seconds). It does not change the
        plan.
    alpha, revisit_penalty, unspent_penalty
        The scoring of :func:`covplan.evaluate` used for ``Plan.metrics``
        (they do not change the walk).

    Returns
    -------
    Plan
        ``plan.targets`` is the target sequence; ``plan.info["source"]`` is
        ``"lookahead"``, ``"paper"`` or, in "large" mode, ``"paper-far"``
        (whichever walk was better), with their rewards in ``plan.info``
        (``"far_reward"``: the far-sighted paper walk's).

    Raises
    ------
    CovplanInputError
        ``max_candidates`` < 1, ``iterations`` < 0, a non-integer ``seed`` or
        a ``deadline`` that is not a number > 0.
    InfeasibleError
        ``end`` cannot be reached within ``battery - reserve``.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> from covplan.importance import set_importance
    >>> G = set_importance(grid_from_dims(1, 7), [[100, 0, 0, 0, 1, 9, 0]])
    >>> p = plan_lookahead(G, (0, 3), 6)  # the paper planner takes 1 and 9 first: 10
    >>> p.metrics.reward, p.targets
    (100.0, ((0, 0),))
    >>> H = set_importance(grid_from_dims(1, 7), [[0, 1, 0, 0, 9, 100, 0]])
    >>> plan_lookahead(H, (0, 0), 6, end=(0, 6)).metrics.reward  # one way
    110.0
    """
    max_candidates = check_int(max_candidates, "max_candidates", minimum=1)
    iterations = check_int(iterations, "iterations", minimum=0)
    seed = check_int(seed, "seed", minimum=0)
    beam_width = check_int(beam_width, "beam_width", minimum=0)
    deadline = check_deadline(deadline)
    end = check_end(G, base, end, float(battery) - float(reserve))
    params: dict[str, Any] = {
        "max_candidates": max_candidates,
        "iterations": iterations,
        "seed": seed,
        "beam_width": beam_width,
        "compare_paper": bool(compare_paper),
    }
    if deadline is not None:
        params["deadline"] = deadline
    clock = Clock(deadline, bool(progress), total=len(_STAGES) + 1)
    try:
        walk, targets, info = _search(
            G,
            base,
            battery,
            reserve,
            max_candidates,
            iterations,
            seed,
            beam_width,
            bool(compare_paper),
            clock,
            end,
        )
    finally:
        clock.close()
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
        end=end,
    )


#: The stages of the search, as the progress bar names them.
_STAGES = ("reach", "paper", "legs", "beam", "matrix", "real legs", "detours", "reroute")


def _search(
    G: nx.Graph,
    base: Node,
    battery: float,
    reserve: float,
    max_candidates: int,
    iterations: int,
    seed: int,
    beam_width: int,
    compare_paper: bool,
    clock: Clock,
    end: Node | None = None,
) -> tuple[list[Node], Sequence[Node], dict[str, Any]]:
    """The steps of :func:`plan_lookahead`: (walk, targets, info)."""
    stop = clock.expired
    clock.step("reach")
    budget = battery - reserve
    home = base if end is None else end  # where the tours end
    d_from, d_to = reachable_nodes(G, base, budget, end)
    rank = _rank(G)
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
    cands = [v for v in d_from if v not in (base, home) and imp[v] > 0]
    cands.sort(key=lambda v: (-imp[v], d_from[v] + d_to[v], rank[v]))
    cands = cands[:max_candidates]
    paper_plan = None
    seed_tour: list[Node] | None = None
    clock.step("paper")
    far_plan = None
    if compare_paper:
        # only the walk is used: the paper planner's walk without its records (same walk)
        paper_plan = paper_walk(G, base, battery, reserve=reserve, end=end)
        if large and _FAR_WEIGHT is not None and not stop():
            # a far-sighted paper walk (less importance lost per move) as one more contender;
            # optional, so not once the deadline has passed (the default walk always runs)
            far_plan = paper_walk(
                G, base, battery, reserve=reserve, end=end, distance_weight=_FAR_WEIGHT
            )
        firsts = list(
            dict.fromkeys(v for v in paper_plan.walk if v not in (base, home) and imp[v] > 0)
        )
        if len(firsts) <= 2 * max_candidates and not large:
            have = set(cands)
            cands = cands + [v for v in firsts if v not in have]
            seed_tour = [base, *firsts, home]
    moves, max_deg, free_moves = math.inf, 0, False
    if not large:
        least, free_moves, max_deg = _energies(G, d_from)
        moves = budget / least if math.isfinite(least) else math.inf
    colour = None
    if end is None and not large and math.isfinite(moves) and not free_moves:
        colour = _two_colours(G, base, d_from)
    bound = _bound(base, d_from, imp, moves, free_moves, end, colour)
    grid = matrix and max_deg <= 8
    if grid and paper_plan is not None and paper_plan.metrics.reward >= bound - 1e-9:
        # the paper walk collects all that any walk of this many moves can: it is optimal
        walk, targets = list(paper_plan.walk), paper_plan.targets
        got = _finish(G, walk, targets, battery, paper_plan, len(cands), large, clock, end)
        got[2]["source"] = "paper"
        return got
    clock.step("legs")
    if stop():  # the deadline has passed: the paper plans (or staying at the base)
        # a one-way flight without a paper plan flies the least-energy path to its end
        least = [base] if end is None else path_from_distances(G, d_from, base, end)
        return _finish(G, least, [], battery, paper_plan, len(cands), large, clock, end, far_plan)
    # every tour through v flies to v and from v home: its map needs no more than the rest
    # (undirected graphs below the large size only: Tours uses it there alone)
    spent = None if large or directed else {v: min(d, d_to[v]) for v, d in d_from.items()}
    ends = (d_from, d_to)  # a DiGraph's maps: the reach, only what a tour that fits can use
    # on a grid the searches use only the first _GRID_CANDIDATES and the starts' targets: the
    # maps of the others are never read (the same tours without them)
    deferred = set(cands[_GRID_CANDIDATES:]).difference(seed_tour or ()) if grid else set()
    mapped = [c for c in cands if c not in deferred]
    tours = Tours(
        G, base, budget, mapped, rank, imp, large, stop=stop, end=end, spent=spent, within=ends
    )
    if stop():  # the deadline cut the closure short: only the candidates it reached
        cands = [c for c in cands if c in tours.dist or c in deferred]
        if seed_tour is not None and not all(v in tours.dist for v in seed_tour):
            seed_tour = None
    starts: list[list[Node]] = []
    clock.step("beam")
    if beam_width > 0 and max_deg <= 8 and moves <= 400 and not stop():
        beamed = beam_walk(G, base, budget, d_to, rank, beam_width, imp, free_moves, stop, end)
        firsts = [v for v in dict.fromkeys(beamed) if v not in (base, home) and imp[v] > 0]
        extra = [v for v in firsts if v not in tours.dist and v not in deferred]
        if len(extra) <= 2 * max_candidates:
            tours.add([v for v in firsts if v in deferred])  # the beam's targets need maps
            tours.add(extra)
            cands = cands + extra
            starts.append([base, *firsts, home])
    if seed_tour is not None and tours.cost(seed_tour) <= tours.lim:
        starts.append(seed_tour)
    clock.step("matrix")
    done = [t for t in starts if tours.value(t) >= bound - 1e-9]
    if done:  # a start collects all that any walk of this many moves can: it is optimal
        tour = tours.prune(done[0])
    elif matrix and max_deg > 8:  # dense graph: legs are (mostly) single edges
        tour = tours.prune(_op_tour(tours, cands, starts, iterations, seed, stop=stop))
    elif matrix:  # sparse graph: legs collect nodes on the way; refine with their real value
        on_walks = [v for t in starts for v in t[1:-1]]
        mine = list(dict.fromkeys([*cands[:_GRID_CANDIDATES], *on_walks]))
        # rounds cost about the square of the tour's length: fewer on long flights
        half = (int(iterations * min(1.0, _GRID_MOVES / max(moves, 1.0))) + 1) // 2
        wait = _GRID_PATIENCE
        scale = min(1.0, _GRID_WORK_MOVES / max(moves, 1.0))
        scratch = _op_tour(tours, mine, [], half, seed, wait, stop, _GRID_WORK * scale)
        # the most important targets first: a start where the others stay among lesser ones
        first = prize_first(tours, mine)
        others = max(tours.value(t) for t in (*starts, scratch))
        if tours.value(first) > others + 1e-9:
            starts.append(first)
        ops = [
            scratch,
            _op_tour(tours, mine, starts, half, seed + 1, wait, stop, _GRID_WORK_STARTS * scale),
        ]
        clock.step("real legs")
        on_walks += [v for t in ops for v in t[1:-1]]
        keep = list(dict.fromkeys([*cands[:_CLASSIC_CANDIDATES], *on_walks]))
        # a start met twice improves to the same tour twice: once is enough
        starts = list({tuple(tours.prune(t)): None for t in (*starts, *ops)})
        starts = [list(t) for t in starts]
        rounds = min(iterations, _GRID_CLASSIC_ITERATIONS)
        work = _classic_work(moves, len(mine), ops)
        tour = _classic(tours, keep, starts, rounds, seed, False, stop, bound, work)
    else:
        clock.step("real legs")
        starts = [tours.prune(t) for t in starts]
        tour = _classic(tours, cands, starts, iterations, seed, stop=stop, bound=bound)
    clock.step("detours")
    walk = tours.walk(tour)
    walk = detours(G, walk, budget, rank, imp, batch=large, pairs=max_deg <= 8, stop=stop)
    clock.step("reroute")
    if not large and max_deg <= 8 and len(walk) <= _REROUTE_MAX_WALK:
        walk = reroute(G, walk, budget, rank, imp, stop=stop)
        walk = detours(G, walk, budget, rank, imp, stop=stop)
    if not large and not stop() and short_flight(G, base, budget, d_to):
        # exact labels
        walk, tour = improve_walk(G, base, budget, d_to, imp, rank, walk, tour, end)
    return _finish(
        G, walk, tour[1:-1], battery, paper_plan, len(cands), large, clock, end, far_plan
    )


def _finish(
    G: nx.Graph,
    walk: list[Node],
    targets: Sequence[Node],
    battery: float,
    paper_plan: Plan | None,
    candidates: int,
    large: bool,
    clock: Clock,
    end: Node | None = None,
    far_plan: Plan | None = None,
) -> tuple[list[Node], Sequence[Node], dict[str, Any]]:
    """The best of the search's walk, the paper plan's and the far-sighted one's, with the info.

    Ties keep the earlier (the search's, then the paper plan's).
    """
    clock.step("done")
    own = evaluate(G, walk, battery, end=end)
    info: dict[str, Any] = {
        "source": "lookahead",
        "lookahead_reward": own.reward,
        "candidates": candidates,
        "large": large,
        "paper_reward": None,
    }
    best = own  # the metrics of the walk kept so far
    for plan, source, key in (
        (paper_plan, "paper", "paper_reward"),
        (far_plan, "paper-far", "far_reward"),
    ):
        if plan is None:
            continue
        m = plan.metrics
        info[key] = m.reward
        if better((m.reward, m.energy), (best.reward, best.energy)):
            info["source"] = source
            walk, targets = list(plan.walk), plan.targets
            best = m
    info["deadline_hit"] = clock.expired()
    return walk, targets, info
