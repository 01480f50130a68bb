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

Every tie is broken by the node order of :mod:`covplan.planners._tour` (or,
in the matrix search, by the smallest position / candidate index, candidates
ranked as in 1.); every random draw comes from
``numpy.random.default_rng(seed)`` (the matrix search from scratch uses
``seed``, from the starts ``seed + 1``), so the same inputs give the same
plan.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Hashable, Sequence
from itertools import pairwise
from typing import Any

import networkx as nx
import numpy as np

from covplan._errors import CovplanInputError
from covplan._paths import (
    TOL,
    backend,
    distance_array,
    distances_from,
    distances_to,
    get_backend,
    path_from_distances,
)
from covplan.metrics import evaluate
from covplan.plan import Plan, make_plan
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
#: ... then the search with real legs: at most this many rounds, greedy starts or not.
_GRID_CLASSIC_ITERATIONS = 200
_GRID_GREEDY = False
#: Directed graphs: at most this many candidates and rounds (the search with real leg values).
_CLASSIC_CANDIDATES = 120
_CLASSIC_ITERATIONS = 400
#: Legs whose shortest-path DAG has more nodes than this take the tie-break path.
_MAX_DAG = 20_000
#: Longest stretch (in moves) of the walk that :func:`_reroute` replaces.
_REROUTE_MOVES = 7
#: ... on walks of at most this many nodes.
_REROUTE_MAX_WALK = 200
_MAX_DAG_LARGE = 20_000

Node = Hashable


def _check_int(value: Any, name: str, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < minimum:
        msg = f"{name}={value!r} must be a whole number >= {minimum}"
        raise CovplanInputError(msg)
    return int(value)


def _sortable(G: nx.Graph) -> bool:
    try:
        sorted(G)
    except TypeError:
        return False
    return True


class _ArrayDist:
    """A distance array over sorted(G) that reads like a dict (unreached = missing)."""

    __slots__ = ("arr", "index")

    def __init__(self, index: dict[Node, int], arr: np.ndarray) -> None:
        self.index, self.arr = index, arr

    def get(self, v: Node, default: Any = None) -> Any:
        i = self.index.get(v)
        if i is None:
            return default
        x = self.arr[i]
        return float(x) if x != math.inf else default

    def __getitem__(self, v: Node) -> float:
        x = self.get(v)
        if x is None:
            raise KeyError(v)
        return x

    def __contains__(self, v: Node) -> bool:
        return self.get(v) is not None


class _Tours:
    """Shortest-path closure of the candidates, leg routing and tour scoring."""

    def __init__(
        self,
        G: nx.Graph,
        base: Node,
        budget: float,
        cands: list[Node],
        rank: dict[Node, int],
        imp: dict[Node, float],
        large: bool = False,
    ) -> None:
        self.G, self.base, self.budget, self.rank = G, base, budget, rank
        self.directed = G.is_directed()
        self.lim = budget + TOL * max(1.0, budget)
        self.imp = imp
        self.large = large
        self.arrays = not large and get_backend() == "auto" and _sortable(G)
        self.dist: dict[Node, Any] = {}
        self.dist_to: dict[Node, Any] = {} if self.directed else self.dist
        self._mat: tuple[dict[Node, int], np.ndarray] | None = None
        self.add([base, *cands])
        self._legs: dict[tuple[Node, Node], tuple[Node, ...]] = {}

    def _map(self, t: Node, reverse: bool) -> Any:
        if self.large:  # rank is the index over sorted(G), as distance_array's nodes
            _, arr = distance_array(self.G, t, cutoff=self.budget, reverse=reverse)
            return _ArrayDist(self.rank, arr)
        if self.arrays:  # small graph: the compiled search unless networkx was asked for
            with backend("csgraph"):
                nodes, arr = distance_array(self.G, t, cutoff=self.budget, reverse=reverse)
            reached = np.flatnonzero(np.isfinite(arr))
            return dict(zip([nodes[i] for i in reached], arr[reached].tolist(), strict=True))
        if reverse:
            return distances_to(self.G, t, cutoff=self.budget)
        return distances_from(self.G, t, cutoff=self.budget)

    def add(self, nodes: list[Node]) -> None:
        """Add candidates (their distance maps)."""
        for t in nodes:
            if t in self.dist:
                continue
            self.dist[t] = self._map(t, False)
            if self.directed:
                self.dist_to[t] = self._map(t, True)

    def d(self, a: Node, b: Node) -> float:
        return self.dist[a].get(b, math.inf)

    def leg(self, a: Node, b: Node) -> tuple[Node, ...]:
        key = (a, b)
        got = self._legs.get(key)
        if got is None:
            got = self._route(a, b) if not self.directed else None
            if got is None:
                da = self.dist[a]
                da = da.arr if isinstance(da, _ArrayDist) else da
                got = tuple(path_from_distances(self.G, da, a, b))
            self._legs[key] = got
        return got

    def _route(self, a: Node, b: Node) -> tuple[Node, ...] | None:
        """The shortest a -> b path collecting the most importance (ties: node order)."""
        if a == b:
            return (a,)
        da, db = self.dist[a], self.dist_to[b]
        total = da.get(b)
        if total is None:
            return None
        tol = TOL * max(1.0, total)
        adj = self.G.adj
        member = {a}
        frontier = [a]
        while frontier:
            nxt = []
            for u in frontier:
                du = da[u]
                for v, data in adj[u].items():
                    if v in member:
                        continue
                    dv = da.get(v)
                    if dv is None or abs(du + data.get("energy", 1.0) - dv) > tol:
                        continue
                    bv = db.get(v)
                    if bv is None or dv + bv > total + tol or dv <= du - tol:
                        continue
                    member.add(v)
                    nxt.append(v)
            if len(member) > (_MAX_DAG_LARGE if self.large else _MAX_DAG):  # tie-break path
                return None
            frontier = nxt
        if b not in member:
            return None
        rank = self.rank
        order = sorted(member, key=lambda v: (da[v], rank[v]))
        pos = {v: i for i, v in enumerate(order)}
        best: dict[Node, float] = {}
        pred: dict[Node, Node | None] = {}
        for v in order:
            if v == a:
                best[v], pred[v] = self.imp[v], None
                continue
            dv = da[v]
            bp, bval = None, -math.inf
            for p, data in adj[v].items():
                if p not in best or pos[p] >= pos[v]:
                    continue
                if abs(da[p] + data.get("energy", 1.0) - dv) > tol:
                    continue
                val = best[p]
                if val > bval + 1e-12 or (abs(val - bval) <= 1e-12 and rank[p] < rank[bp]):
                    bp, bval = p, val
            if bp is None:
                continue
            best[v], pred[v] = bval + self.imp[v], bp
        if b not in best:
            return None
        path = [b]
        while path[-1] != a:
            path.append(pred[path[-1]])
        path.reverse()
        return tuple(path)

    # -------------------------------------------------------------- tours
    def cost(self, tour: Sequence[Node]) -> float:
        return float(sum(self.d(a, b) for a, b in pairwise(tour)))

    def counts(self, tour: Sequence[Node]) -> Counter:
        c: Counter = Counter([tour[0]])
        for a, b in pairwise(tour):
            c.update(self.leg(a, b)[1:])
        return c

    def value(self, tour: Sequence[Node]) -> float:
        imp = self.imp
        return float(sum(imp[v] for v in self.counts(tour)))

    def walk(self, tour: Sequence[Node]) -> list[Node]:
        w = [tour[0]]
        for a, b in pairwise(tour):
            w.extend(self.leg(a, b)[1:])
        return w

    def gain(self, counts: Counter, a: Node, b: Node, c: Node) -> float:
        """Value change of replacing leg a->b by a->c->b in a tour with node ``counts``."""
        imp = self.imp
        removed = Counter(self.leg(a, b)[1:])
        added = Counter(self.leg(a, c)[1:])
        added.update(self.leg(c, b)[1:])
        g = 0.0
        for v in added:
            if counts.get(v, 0) == 0:
                g += imp[v]
        for v, k in removed.items():
            if counts.get(v, 0) - k <= 0 and v not in added:
                g -= imp[v]
        return g

    # -------------------------------------------------------------- moves
    def insert_greedy(self, tour: list[Node], cands: list[Node], power: float) -> list[Node]:
        """Insert candidates by (gain / extra energy ** power) while the battery allows."""
        tour = list(tour)
        cost = self.cost(tour)
        rank = self.rank
        index, D = self.matrix()
        cidx = np.array([index[c] for c in cands], dtype=np.int64)
        cimp = np.array([self.imp[c] for c in cands], dtype=float)
        while True:
            counts = self.counts(tour)
            free = np.fromiter((c not in counts for c in cands), dtype=bool, count=len(cands))
            C = cidx[free]
            if not C.size:
                return tour
            t = np.array([index[v] for v in tour], dtype=np.int64)
            a, b = t[:-1], t[1:]
            with np.errstate(invalid="ignore"):
                ins = D[a[:, None], C[None, :]] + D[C[None, :], b[:, None]] - D[a, b][:, None]
            ins[np.isnan(ins)] = math.inf
            at = np.argmin(ins, axis=0)  # the first cheapest position
            delta = ins[at, np.arange(C.size)]
            ok = np.flatnonzero(cost + delta <= self.lim)
            free_nodes = [c for c, f in zip(cands, free, strict=True) if f]
            est = cimp[free][ok] / np.maximum(delta[ok], 1e-9) ** power
            options = [
                (-float(e), rank[free_nodes[j]], free_nodes[j], int(at[j]), float(delta[j]))
                for e, j in zip(est, ok, strict=True)
            ]
            if not options:
                return tour
            options.sort(key=lambda o: (o[0], o[1]))
            best = None
            for _, rc, c, i, delta in options[:25]:
                g = self.gain(counts, tour[i], tour[i + 1], c)
                if g <= 0:
                    continue
                ratio = g / max(delta, 1e-9) ** power
                key = (ratio, g, -delta, -rc)
                if best is None or key > best[0]:
                    best = (key, c, i, delta)
            if best is None:
                return tour
            _, c, i, delta = best
            tour.insert(i + 1, c)
            cost += delta

    def matrix(self) -> tuple[dict[Node, int], np.ndarray]:
        """Leg energies between every node with a distance map (``inf``: out of reach)."""
        nodes = list(self.dist)
        if self._mat is None or len(self._mat[0]) != len(nodes):
            index = {v: i for i, v in enumerate(nodes)}
            D = np.array([[self.d(u, v) for v in nodes] for u in nodes], dtype=float)
            self._mat = (index, D.reshape(len(nodes), len(nodes)))
        return self._mat

    def two_opt(self, tour: list[Node]) -> list[Node]:
        """Reverse segments while that shortens the tour without losing value."""
        improved = True
        val = self.value(tour)
        cost = self.cost(tour)
        while improved:
            improved = False
            k = len(tour)
            for i in range(1, k - 2):
                for j in range(i + 1, k - 1):
                    a, b, c, e = tour[i - 1], tour[i], tour[j], tour[j + 1]
                    if not self.directed:
                        delta = self.d(a, c) + self.d(b, e) - self.d(a, b) - self.d(c, e)
                        if delta >= -1e-9:
                            continue
                    new = tour[:i] + tour[i : j + 1][::-1] + tour[j + 1 :]
                    nc = self.cost(new)
                    if nc >= cost - 1e-9:
                        continue
                    nv = self.value(new)
                    if nv >= val - 1e-9:
                        tour, cost, val, improved = new, nc, nv, True
                        break
                if improved:
                    break
        return tour

    def or_opt(self, tour: list[Node]) -> list[Node]:
        """Move one target to another position while that shortens the tour."""
        improved = True
        val = self.value(tour)
        while improved:
            improved = False
            for i in range(1, len(tour) - 1):
                t = tour[i]
                rest = tour[:i] + tour[i + 1 :]
                save = (
                    self.d(tour[i - 1], t)
                    + self.d(t, tour[i + 1])
                    - self.d(tour[i - 1], tour[i + 1])
                )
                for j in range(len(rest) - 1):
                    if j == i - 1:
                        continue
                    add = self.d(rest[j], t) + self.d(t, rest[j + 1]) - self.d(rest[j], rest[j + 1])
                    if add >= save - 1e-9:
                        continue
                    new = [*rest[: j + 1], t, *rest[j + 1 :]]
                    nv = self.value(new)
                    if nv >= val - 1e-9:
                        tour, val, improved = new, nv, True
                        break
                if improved:
                    break
        return tour

    def swap(self, tour: list[Node], cands: list[Node]) -> list[Node]:
        """Replace a target by an unvisited candidate: more value, or as much for less energy."""
        val, cost = self.value(tour), self.cost(tour)
        rank = self.rank
        improved = True
        while improved:
            improved = False
            counts = self.counts(tour)
            free = [c for c in cands if c not in counts]
            for i in range(1, len(tour) - 1):
                a, t, b = tour[i - 1], tour[i], tour[i + 1]
                old = self.d(a, t) + self.d(t, b)
                best = None
                for c in free:
                    if self.imp[c] < self.imp[t] - 1e-9:
                        continue
                    delta = self.d(a, c) + self.d(c, b) - old
                    if cost + delta > self.lim:
                        continue
                    if self.imp[c] <= self.imp[t] + 1e-9 and delta >= -1e-9:
                        continue
                    key = (self.imp[c] - self.imp[t], -delta, -rank[c])
                    if best is None or key > best[0]:
                        best = (key, c, delta)
                if best is None:
                    continue
                new = [*tour[:i], best[1], *tour[i + 1 :]]
                nv, nc = self.value(new), cost + best[2]
                if _better((nv, nc), (val, cost)):
                    tour, val, cost, improved = new, nv, nc, True
                    break
        return tour

    def prune(self, tour: list[Node]) -> list[Node]:
        """Drop targets that add nothing (their legs' nodes are collected anyway)."""
        i = 1
        val = self.value(tour)
        while i < len(tour) - 1:
            new = tour[:i] + tour[i + 1 :]
            if self.value(new) >= val - 1e-9 and self.cost(new) <= self.cost(tour) + 1e-9:
                tour = new
            else:
                i += 1
        return tour


def _op_tour(
    tours: _Tours,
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
        if isinstance(da, _ArrayDist):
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


def _better(a: tuple[float, float], b: tuple[float, float]) -> bool:
    """(value, cost): higher value, then lower cost."""
    return a[0] > b[0] + 1e-9 or (abs(a[0] - b[0]) <= 1e-9 and a[1] < b[1] - 1e-9)


def _hops_to(pred: Any, end: Node, radius: int) -> dict[Node, int]:
    """Fewest moves from each node within ``radius`` moves to ``end``.

    ``pred[v]`` lists the nodes with a move into ``v`` (``G.pred`` of a
    DiGraph, ``G.adj`` of a Graph).
    """
    hops = {end: 0}
    frontier = [end]
    for h in range(1, radius + 1):
        nxt = []
        for u in frontier:
            for w in pred[u]:
                if w not in hops:
                    hops[w] = h
                    nxt.append(w)
        frontier = nxt
    return hops


def _best_stretch(
    adj: Any,
    pred: Any,
    nbrs: dict[Node, list[Node]],
    start: Node,
    end: Node,
    room: float,
    fresh: Any,
    e0: float,
    top: float,
    floor: tuple[float, float],
) -> tuple[float, float, list[Node] | None]:
    """The walk start -> end within ``room`` energy collecting the most ``fresh`` importance.

    Depth-first, neighbours in node order; a walk must beat ``floor`` =
    (gain, energy) strictly by (more gain, then less energy).
    """
    hops = _hops_to(pred, end, int(room / e0 + 1e-9))
    top = min(top, max((fresh(w) for w in hops), default=0.0))  # the most one move can add
    best: list[Any] = [floor[0], floor[1], None]
    path = [start]
    on: Counter = Counter()

    def dfs(u: Node, used: float, gain: float) -> None:
        if (
            u == end
            and len(path) > 1
            and (gain > best[0] + 1e-9 or (gain > best[0] - 1e-9 and used < best[1] - 1e-9))
        ):
            best[0], best[1], best[2] = gain, used, list(path)
        more = gain + ((room - used) / e0) * top > best[0] + 1e-9
        if not more and used + hops[u] * e0 >= best[1] - 1e-9:
            return  # can neither collect more nor end up shorter
        for w in nbrs[u]:
            ew = float(adj[u][w].get("energy", 1.0))
            h = hops.get(w)
            if ew <= 0 or h is None or used + ew + h * e0 > room + 1e-9:
                continue
            path.append(w)
            got = fresh(w) if on[w] == 0 else 0.0
            on[w] += 1
            dfs(w, used + ew, gain + got)
            on[w] -= 1
            path.pop()

    dfs(start, 0.0, 0.0)
    return best[0], best[1], best[2]


def _reroute(
    G: nx.Graph,
    walk: list[Node],
    budget: float,
    rank: dict[Node, int],
    imp: dict[Node, float],
    max_moves: int = _REROUTE_MOVES,
) -> list[Node]:
    """Replace short stretches of the walk by walks between the same ends that collect more.

    For every stretch ``walk[i..j]`` of 2 to ``max_moves`` moves, a
    depth-first search over the walks from ``walk[i]`` to ``walk[j]`` whose
    energy fits the stretch's own energy plus the leftover battery (at most
    two extra moves' worth) takes the one that collects the most importance
    not collected by the rest of the walk (ties: less energy, then the first
    found, neighbours in node order). A change is made only when it collects
    strictly more, or as much for less energy; passes repeat until none is
    made. Positive energies only (on a DiGraph the stretches follow the arcs).
    """
    adj = G.adj
    pred = G.pred if G.is_directed() else adj
    lim = budget + TOL * max(1.0, budget)
    energies = [float(adj[u][v].get("energy", 1.0)) for u, v in pairwise(walk)]
    if not energies or min(energies) <= 0:
        return walk
    e0 = min(float(d.get("energy", 1.0)) for u in walk for d in adj[u].values())
    if e0 <= 0:
        return walk

    class _Nbrs(dict):
        def __missing__(self, v: Node) -> list[Node]:
            got = sorted(adj[v], key=rank.__getitem__)
            self[v] = got
            return got

    nbrs = _Nbrs()
    top = max(imp.values(), default=0.0)
    energy = float(sum(energies))
    changed = True
    while changed:
        changed = False
        count = Counter(walk)
        i = 0
        while i < len(walk) - 2:
            for k in range(min(max_moves, len(walk) - 1 - i), 1, -1):
                j = i + k
                inner = walk[i + 1 : j]
                seg = float(sum(adj[u][v].get("energy", 1.0) for u, v in pairwise(walk[i : j + 1])))
                for v in inner:
                    count[v] -= 1
                lost = float(sum(imp[v] for v in set(inner) if count[v] == 0))
                room = min(seg + (lim - energy), seg + 2 * e0)
                _, used, new = _best_stretch(
                    adj,
                    pred,
                    nbrs,
                    walk[i],
                    walk[j],
                    room,
                    lambda w: imp[w] if count[w] == 0 else 0.0,  # noqa: B023 (used at once)
                    e0,
                    top,
                    (lost, seg),
                )
                if new is not None:
                    walk = walk[:i] + new + walk[j + 1 :]
                    energy += used - seg
                    count.update(new[1:-1])
                    changed = True
                    break
                count.update(inner)
            i += 1
    return walk


def _detours(
    G: nx.Graph,
    walk: list[Node],
    budget: float,
    rank: dict[Node, int],
    imp: dict[Node, float],
    batch: bool = False,
    pairs: bool = True,
) -> list[Node]:
    """Spend leftover battery on short detours that collect unvisited nodes.

    Each round scans the walk for detours and applies the best (value per
    extra energy); with ``batch`` (large graphs) it applies every detour of the
    round that still fits and shares no position or node with
    one already taken, among those with the best value per energy.
    """
    adj = G.adj
    directed = G.is_directed()

    def e(u: Node, v: Node) -> float:
        d = adj[u].get(v)
        return math.inf if d is None else float(d.get("energy", 1.0))

    energy = float(sum(e(u, v) for u, v in pairwise(walk)))
    lim = budget + TOL * max(1.0, budget)
    seen = set(walk)
    while True:
        options: list[tuple[Any, ...]] = []
        for i in range(len(walk)):
            u = walk[i]
            nxt = walk[i + 1] if i + 1 < len(walk) else None
            for w in adj[u]:
                if w in seen or imp[w] <= 0:
                    continue
                back = e(w, u)
                if not (directed and not math.isfinite(back)):
                    extra = e(u, w) + back
                    if energy + extra <= lim:
                        key = (imp[w] / max(extra, 1e-9), imp[w], -rank[w], -i)
                        options.append((key, i, (w, u), extra))
                if nxt is None:
                    continue
                if nxt in adj[w]:
                    extra = e(u, w) + e(w, nxt) - e(u, nxt)
                    if energy + extra <= lim:
                        key = (imp[w] / max(extra, 1e-9), imp[w], -rank[w], -i)
                        options.append((key, i, (w,), extra))
                for x in adj[w] if pairs else ():
                    if x in (u, nxt) or x in seen or nxt not in adj[x]:
                        continue
                    extra = e(u, w) + e(w, x) + e(x, nxt) - e(u, nxt)
                    if energy + extra <= lim:
                        g = imp[w] + imp[x]
                        key = (g / max(extra, 1e-9), g, -rank[w], -i)
                        options.append((key, i, (w, x), extra))
        if not options:
            return walk
        if not batch:
            chosen = [max(options, key=lambda o: o[0])]
        else:
            options.sort(key=lambda o: o[0], reverse=True)
            chosen = []
            pos: set[Any] = set()
            nodes: set[Any] = set()
            spent = 0.0
            top = options[0][0][0]
            for opt in options:
                _, i, ins, extra = opt
                if opt[0][0] < top - 1e-12:  # only the detours as good as the best
                    break
                if i in pos or nodes.intersection(ins) or energy + spent + extra > lim:
                    continue
                chosen.append(opt)
                pos.add(i)
                nodes.update(ins)
                spent += extra
        for _, i, ins, extra in sorted(chosen, key=lambda o: o[1], reverse=True):
            walk = walk[: i + 1] + list(ins) + walk[i + 1 :]
            energy += extra
            seen.update(ins)


def _beam(
    G: nx.Graph,
    base: Node,
    budget: float,
    d_to: dict[Node, float],
    rank: dict[Node, int],
    width: int,
    imp: dict[Node, float],
    free_moves: bool = False,
) -> list[Node]:
    """Beam search over walks that can always get home; the best closed walk found.

    States are (node, visited set); from every state of a depth each move to a
    neighbour that still leaves the energy home is expanded, states are
    deduplicated, and the ``width`` best by (collected importance, node order)
    are kept. A state at the base is a closed walk.
    """
    bit = {v: 1 << i for i, v in enumerate(sorted(d_to, key=rank.__getitem__))}
    lim = budget + TOL * max(1.0, budget)
    adj = G.adj
    start: Any = (0.0, base, bit[base], imp[base], None)  # (energy, node, mask, value, parent)
    beam = [start]
    best = start
    # with moves of no energy (``free_moves``) a walk can go on for ever: then a (node,
    # visited set) already expanded with no more energy is not expanded again, so it ends
    expanded: dict[tuple[Node, int], float] = {}
    while beam:
        nxt: dict[tuple[Node, int], tuple] = {}
        for st in beam:
            e0, u, mask, val, _ = st
            if free_moves:
                expanded[(u, mask)] = e0
            for v, data in adj[u].items():
                dv = d_to.get(v)
                if dv is None:
                    continue
                e1 = e0 + float(data.get("energy", 1.0))
                if e1 + dv > lim:
                    continue
                b = bit[v]
                nval = val if mask & b else val + imp[v]
                key = (v, mask | b)
                if free_moves and expanded.get(key, math.inf) <= e1:
                    continue
                old = nxt.get(key)
                if old is None or (nval, -e1) > (old[3], -old[0]):
                    nxt[key] = (e1, v, mask | b, nval, st)
        states = sorted(nxt.values(), key=lambda t: (-t[3], t[0], rank[t[1]], t[2]))
        beam = states[:width]
        for st in beam:
            if st[1] == base and (st[3] > best[3] + 1e-9):
                best = st
    walk = []
    st = best
    while st is not None:
        walk.append(st[1])
        st = st[4]
    walk.reverse()
    return walk


def _classic(
    tours: _Tours,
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
            if not _better((tours.value(t), tours.cost(t)), before):
                break
        return t

    tour, key = start, (tours.value(start), 0.0)
    for t in starts:
        t = improve(t)
        tkey = (tours.value(t), tours.cost(t))
        if _better(tkey, key):
            tour, key = t, tkey
    # drop-add: remove each target once, repair
    i = 1
    while i < len(tour) - 1:
        trial = improve(tour[:i] + tour[i + 1 :])
        tkey = (tours.value(trial), tours.cost(trial))
        if _better(tkey, key):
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
        if _better(tkey, key):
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
    >>> from covplan.grid import grid_from_shape
    >>> from covplan.importance import set_importance
    >>> G = set_importance(grid_from_shape(1, 7), [[0, 1, 0, 0, 9, 100, 0]])
    >>> p = plan_lookahead(G, (0, 0), 10)
    >>> p.metrics.reward, p.targets
    (110.0, ((0, 5),))
    """
    max_candidates = _check_int(max_candidates, "max_candidates", 1)
    iterations = _check_int(iterations, "iterations", 0)
    seed = _check_int(seed, "seed", 0)
    beam_width = _check_int(beam_width, "beam_width", 0)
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
    tours = _Tours(G, base, budget, cands, rank, imp, large)
    starts: list[list[Node]] = []
    moves, max_deg, free_moves = math.inf, 0, False
    if not large:
        energies = [float(e) for _, _, e in G.subgraph(d_from).edges(data="energy")]
        positive = [e for e in energies if e > 0]
        free_moves = len(positive) < len(energies)
        moves = budget / min(positive) if positive else math.inf
        max_deg = max((d for _, d in G.degree(d_from)), default=0)
    if beam_width > 0 and max_deg <= 8 and moves <= 400:
        beam_walk = _beam(G, base, budget, d_to, rank, beam_width, imp, free_moves)
        firsts = [v for v in dict.fromkeys(beam_walk) if v != base and imp[v] > 0]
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
        tour = _classic(tours, keep, starts, rounds, seed, greedy=_GRID_GREEDY)
    else:
        starts = [tours.prune(t) for t in starts]
        tour = _classic(tours, cands, starts, iterations, seed)
    walk = _detours(G, tours.walk(tour), budget, rank, imp, batch=large, pairs=max_deg <= 8)
    if not large and max_deg <= 8 and len(walk) <= _REROUTE_MAX_WALK:
        walk = _detours(G, _reroute(G, walk, budget, rank, imp), budget, rank, imp)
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
        if _better((paper_m.reward, paper_m.energy), (own.reward, own.energy)):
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
    )
