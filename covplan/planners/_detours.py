"""Spending the leftover battery of a ``lookahead`` walk: detours and re-routing.

Interface (walks are node lists from the base back to it; ``rank`` the node
order of :func:`covplan.planners._tour.node_rank`, ``imp`` the importance by
node; every tie broken by ``rank``):

* :func:`detours` ``(G, walk, budget, rank, imp, batch=, pairs=, stop=) -> walk``:
  short detours from the walk that collect unvisited nodes, while the
  energy fits ``budget``;
* :func:`reroute` ``(G, walk, budget, rank, imp, max_moves=, stop=) -> walk``:
  every stretch of up to ``max_moves`` moves replaced by the walk between
  its ends (within its energy plus the leftover, at most two moves' energy
  and two moves more) that collects the most not collected elsewhere.

Both follow the arcs on a DiGraph and never lower the walk's reward.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable
from itertools import pairwise
from typing import Any

import networkx as nx

from covplan._paths import TOL
from covplan._types import Node

__all__ = ["REROUTE_MOVES", "detours", "reroute"]


#: Longest stretch (in moves) of the walk that :func:`reroute` replaces.
REROUTE_MOVES = 7


def _best_stretch(
    adj: Any,
    rev: nx.Graph,
    nbrs: dict[Node, list[Node]],
    start: Node,
    end: Node,
    room: float,
    fresh: Any,
    e0: float,
    top: float,
    floor: tuple[float, float],
    most: int,
) -> tuple[float, float, list[Node] | None]:
    """The walk start -> end within ``room`` energy and ``most`` moves collecting the most.

    Depth-first, neighbours in node order; a walk must beat ``floor`` =
    (gain, energy) strictly by (more gain, then less energy) in ``fresh``
    importance. The move cap keeps the search small where moves differ in
    energy (on a complete graph ``room / e0`` may allow dozens of short moves).
    """
    # fewest moves to ``end`` (rev: G reversed on a DiGraph, so its moves run into ``end``)
    hops = nx.single_source_shortest_path_length(rev, end, cutoff=int(room / e0 + 1e-9))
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
        left = most - (len(path) - 1)  # moves still allowed
        more = gain + min((room - used) / e0, left) * top > best[0] + 1e-9
        if not more and used + hops[u] * e0 >= best[1] - 1e-9:
            return  # can neither collect more nor end up shorter
        for w in nbrs[u]:
            ew = float(adj[u][w].get("energy", 1.0))
            h = hops.get(w)
            if ew <= 0 or h is None or used + ew + h * e0 > room + 1e-9 or 1 + h > left:
                continue
            path.append(w)
            got = fresh(w) if on[w] == 0 else 0.0
            on[w] += 1
            dfs(w, used + ew, gain + got)
            on[w] -= 1
            path.pop()

    dfs(start, 0.0, 0.0)
    return best[0], best[1], best[2]


def reroute(
    G: nx.Graph,
    walk: list[Node],
    budget: float,
    rank: dict[Node, int],
    imp: dict[Node, float],
    max_moves: int = REROUTE_MOVES,
    stop: Callable[[], bool] | None = None,
) -> list[Node]:
    """Replace short stretches of the walk by walks between the same ends that collect more.

    For every stretch ``walk[i..j]`` of 2 to ``max_moves`` moves, a
    depth-first search over the walks from ``walk[i]`` to ``walk[j]`` whose
    energy fits the stretch's own energy plus the leftover battery (at most
    two extra moves' worth, ``2 * e0`` with ``e0`` the cheapest move at the
    walk's nodes) and that has at most two moves more than the stretch takes
    the one that collects the most importance not collected by the rest of
    the walk (ties: less energy, then the first found, neighbours in node
    order). A change is made only when it collects
    strictly more, or as much for less energy; passes repeat until none is
    made. Positive energies only (on a DiGraph the stretches follow the arcs).
    ``stop`` (a deadline) is called before each stretch; once it returns True
    the walk so far is returned.
    """
    adj = G.adj
    rev = G.reverse(copy=False) if G.is_directed() else G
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
            if stop is not None and stop():
                return walk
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
                    rev,
                    nbrs,
                    walk[i],
                    walk[j],
                    room,
                    lambda w: imp[w] if count[w] == 0 else 0.0,  # noqa: B023 (used at once)
                    e0,
                    top,
                    (lost, seg),
                    k + 2,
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


def detours(
    G: nx.Graph,
    walk: list[Node],
    budget: float,
    rank: dict[Node, int],
    imp: dict[Node, float],
    batch: bool = False,
    pairs: bool = True,
    stop: Callable[[], bool] | None = None,
) -> list[Node]:
    """Spend leftover battery on short detours that collect unvisited nodes.

    Each round scans the walk for detours and applies the best (value per
    extra energy); with ``batch`` (large graphs) it applies every detour of the
    round that still fits and shares no position or node with
    one already taken, among those with the best value per energy. ``stop``
    (a deadline) is called before each round; once it returns True the walk
    so far is returned.
    """
    adj = G.adj
    directed = G.is_directed()

    def e(u: Node, v: Node) -> float:
        d = adj[u].get(v)
        return math.inf if d is None else float(d.get("energy", 1.0))

    walk = list(walk)
    energy = float(sum(e(u, v) for u, v in pairwise(walk)))
    lim = budget + TOL * max(1.0, budget)
    seen = set(walk)

    def scan(i: int, energy: float) -> list[tuple[Any, ...]]:
        """The detours at position ``i``: (key without the position, inserted, extra, new).

        Those that fit on a walk of ``energy`` (one-by-one rounds re-check the
        energy they add to, which only grows).
        """
        got: list[tuple[Any, ...]] = []
        u = walk[i]
        nxt = walk[i + 1] if i + 1 < len(walk) else None
        for w in adj[u]:
            if w in seen or imp[w] <= 0:
                continue
            back = e(w, u)
            if not (directed and not math.isfinite(back)):
                extra = e(u, w) + back
                if energy + extra <= lim:
                    got.append(((imp[w] / max(extra, 1e-9), imp[w], -rank[w]), (w, u), extra, (w,)))
            if nxt is None:
                continue
            if nxt in adj[w]:
                extra = e(u, w) + e(w, nxt) - e(u, nxt)
                if energy + extra <= lim:
                    got.append(((imp[w] / max(extra, 1e-9), imp[w], -rank[w]), (w,), extra, (w,)))
            for x in adj[w] if pairs else ():
                if x in (u, nxt) or x in seen or nxt not in adj[x]:
                    continue
                extra = e(u, w) + e(w, x) + e(x, nxt) - e(u, nxt)
                if energy + extra <= lim:
                    g = imp[w] + imp[x]
                    got.append(((g / max(extra, 1e-9), g, -rank[w]), (w, x), extra, (w, x)))
        return got

    if not batch:
        return _one_by_one(walk, scan, lim, energy, seen, stop)
    return _batch(walk, scan, lim, energy, seen, stop)


def _batch(
    walk: list[Node],
    scan: Callable[[int, float], list[tuple[Any, ...]]],
    lim: float,
    energy: float,
    seen: set[Node],
    stop: Callable[[], bool] | None,
) -> list[Node]:
    """:func:`detours` with ``batch``: each round every detour as good as the best that fits.

    Those of the best value per energy, by (key, position), that share no
    position or node with one taken before them and still fit. As in
    :func:`_one_by_one` the detours of every position are kept: a round
    re-scans only the positions its detours changed and drops elsewhere
    the kept ones that no longer fit or visit a node the walk now collects,
    so every round sees the detours a full scan of the walk finds, in the
    same order.
    """
    opts: list[list[tuple[Any, ...]] | None] = [scan(i, energy) for i in range(len(walk))]
    while stop is None or not stop():
        top = -math.inf
        for i, got in enumerate(opts):
            if not got:
                continue
            keep = [o for o in got if energy + o[2] <= lim and seen.isdisjoint(o[3])]
            if len(keep) < len(got):
                opts[i] = keep
            for o in keep:
                if o[0][0] > top:
                    top = o[0][0]
        if top == -math.inf:
            return walk
        # the scan's order (position, then its own), sorted by key: the same ties
        options: list[tuple[Any, ...]] = [
            ((*k, -i), i, ins, extra)
            for i, got in enumerate(opts)
            for k, ins, extra, _ in got or ()
            if k[0] >= top - 1e-12
        ]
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
            walk[i + 1 : i + 1] = ins
            energy += extra
            seen.update(ins)
            opts[i : i + 1] = [None] * (len(ins) + 1)  # position i and the inserted ones
        for at, got in enumerate(opts):
            if got is None:
                opts[at] = scan(at, energy)
    return walk


def _one_by_one(
    walk: list[Node],
    scan: Callable[[int, float], list[tuple[Any, ...]]],
    lim: float,
    energy: float,
    seen: set[Node],
    stop: Callable[[], bool] | None,
) -> list[Node]:
    """:func:`detours` without ``batch``: each round the best detour, by (key, position).

    The detours of every position are scanned once and kept: a round only
    re-scans the positions its detour changed (the one it left from and
    those it inserted); elsewhere a kept detour is dropped once it no
    longer fits or visits a node the walk now collects (the energy and
    the walk's nodes only grow, so the kept ones that pass are exactly
    those a full scan would find, in the same order).
    """
    opts = [scan(i, energy) for i in range(len(walk))]
    while stop is None or not stop():
        best = None
        for i, got in enumerate(opts):
            keep = [o for o in got if energy + o[2] <= lim and seen.isdisjoint(o[3])]
            if len(keep) < len(got):
                opts[i] = keep
            for o in keep:  # the first of equal keys, as max() takes it
                key = (*o[0], -i)
                if best is None or key > best[0]:
                    best = (key, i, o)
        if best is None:
            return walk
        _, i, (_, ins, extra, _) = best
        walk[i + 1 : i + 1] = ins
        energy += extra
        seen.update(ins)
        opts[i + 1 : i + 1] = [[] for _ in ins]
        for at in range(i, i + len(ins) + 1):
            opts[at] = scan(at, energy)
    return walk
