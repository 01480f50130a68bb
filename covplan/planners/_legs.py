"""The leg closure of the ``lookahead`` planner and the tour moves on it.

Interface: :class:`Tours` ``(G, base, budget, cands, rank, imp, large)``
(optional ``spent``: on an undirected graph, node -> the least energy a tour
through it spends before or after it, e.g. ``min(d(base, v), d(v, end))``
over the nodes in reach; the distance maps are then searched on those nodes
only, as far as a tour within the budget can use them; optional ``within``:
on a DiGraph, the nodes in reach, the only ones its maps are searched on, or
``(d_from, d_to)``, their least energies from the base and to the end: the
maps then keep only the nodes a tour that fits can use)
holds a distance map from every candidate (and on a DiGraph, searched when
first asked for, to it) and routes
the leg between two targets — ``d(a, b)``, ``leg(a, b)`` (a shortest path;
among the shortest, the one collecting the most importance on an undirected
graph, else the tie-break path of :mod:`covplan._paths`), ``cost(tour)``,
``value(tour)`` (importance of the distinct nodes of the tour's walk),
``walk(tour)`` and ``changed(counts, removed, added)`` (the value change of
replacing some legs, from those legs only); a tour is ``[base, t1, ...,
base]``, or ``[base, t1, ..., end]`` for a one-way flight (``Tours(...,
end=end)``; the moves keep both ends in place). Its moves return a tour
never worse by (value, then lower cost): ``two_opt``, ``or_opt``,
``swap(tour, cands)``, ``prune``, ``insert_greedy(tour, cands, power)``.
On integer energies (>= 1) and importances (the grids of
:mod:`covplan.datasets`) the legs from one candidate all come from one
Dijkstra on lexicographic weights (:class:`LexLegs`: least energy, then most
importance; in "large" mode on the whole graph), the same legs the per-leg
search gives.
:class:`ArrayDist` is a distance array that reads like a dict;
:func:`better` compares ``(value, cost)`` keys.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Collection, Mapping, Sequence
from contextvars import ContextVar
from itertools import chain, pairwise
from typing import Any

import networkx as nx
import numpy as np
from scipy.sparse.csgraph import dijkstra

from covplan._csgraph import array_view
from covplan._paths import (
    AUTO_MIN_NODES,
    TOL,
    backend,
    distance_array,
    distances_from,
    distances_to,
    get_backend,
    path_from_distances,
)
from covplan._types import Node
from covplan.planners._insert import insert_greedy
from covplan.planners._lexlegs import LexLegs
from covplan.planners._reachlegs import ReachMaps, exact_change, visits, whole
from covplan.planners._twoopt import two_opt

__all__ = ["ArrayDist", "Tours", "better"]


#: Legs whose shortest-path DAG has more nodes than this take the tie-break path.
_MAX_DAG = 20_000
#: Closed tours' integer maps first reach twice the node's least energy from the base
#: (:meth:`Tours._expand`; False: every map to its full cutoff at once).
_SHORT_MAPS = True
#: Tour values kept (the cache is emptied when it holds this many).
_MAX_VALUES = 20_000
#: Private hook of :mod:`covplan.sizing`: ``(G, legs)`` while a battery sweep plans on ``G``,
#: ``legs`` the legs its earlier plans routed, on graphs whose energies are ``G``'s times a
#: constant (one aircraft and wind, other batteries). A leg ``a -> b`` is chosen on the
#: shortest-path DAG, built with a relative tolerance: the same DAG and leg on all of
#: them, whatever the budget (its nodes are within ``d(a, b)`` of both ends), so a Tours
#: on ``G`` reuses it whenever ``b`` is within its own reach of ``a``.
_SHARED_LEGS: ContextVar[tuple[nx.Graph, dict] | None] = ContextVar(
    "covplan_shared_legs", default=None
)


def better(a: tuple[float, float], b: tuple[float, float]) -> bool:
    """(value, cost): higher value, then lower cost."""
    return a[0] > b[0] + 1e-9 or (abs(a[0] - b[0]) <= 1e-9 and a[1] < b[1] - 1e-9)


def _sortable(G: nx.Graph) -> bool:
    if len(G) >= AUTO_MIN_NODES:  # the compiled backend's cached view sorted it already
        return array_view(G) is not None
    try:
        sorted(G)
    except TypeError:
        return False
    return True


class ArrayDist:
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


class _Neighbours(dict):
    """node -> ((neighbour, energy), ...) in adjacency order, filled on first use."""

    def __init__(self, G: nx.Graph) -> None:
        super().__init__()
        self.adj = G.adj

    def __missing__(self, u: Node) -> tuple[tuple[Node, float], ...]:
        got = tuple((v, d.get("energy", 1.0)) for v, d in self.adj[u].items())
        self[u] = got
        return got


class _MapsTo(dict):
    """Candidate -> its distance map on the reversed arcs, searched on first use."""

    def __init__(self, tours: Tours) -> None:
        super().__init__()
        self.tours = tours

    def __missing__(self, t: Node) -> Any:
        got = self.tours._map(t, True)
        self[t] = got
        return got


class Tours:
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
        stop: Callable[[], bool] | None = None,
        end: Node | None = None,
        spent: Mapping[Node, float] | None = None,
        within: Collection[Node] | tuple[Mapping[Node, float], Mapping[Node, float]] | None = None,
    ) -> None:
        self.G, self.base, self.budget, self.rank = G, base, budget, rank
        self.spent = None if G.is_directed() or large else spent
        self.end = base if end is None else end
        self.directed = G.is_directed()
        self.lim = budget + TOL * max(1.0, budget)
        self.imp = imp
        self.large = large
        self.arrays = not large and get_backend() == "auto" and _sortable(G)
        self.dist: dict[Node, Any] = {}
        # to a candidate, on a DiGraph: searched when a leg first needs it (no move does yet)
        self.dist_to: dict[Node, Any] = _MapsTo(self) if self.directed else self.dist
        self._mat: tuple[dict[Node, int], np.ndarray] | None = None
        self._reach: tuple[list[Node], dict[Node, int], Any] | None = None
        #: a DiGraph's least energy from the base and to the end of the nodes in reach
        #: (``within=(d_from, d_to)``): its maps keep what a tour that fits can use
        self._ends: tuple[Mapping[Node, float], Mapping[Node, float]] | None = None
        pair = isinstance(within, tuple) and len(within) == 2
        if pair and all(isinstance(m, Mapping) for m in within):
            self._ends = (within[0], within[1])
            within = within[0]
        self._within = within if self.directed and self.arrays else None
        if _SHARED_LEGS.get() is not None:  # a sweep's legs come from maps of the whole graph
            self._within = None
        if self._within is None:
            self._ends = None
        self._sub: ReachMaps | None = None
        self._whole_imp: bool | None = None  # see :meth:`_whole`
        self._visits: dict[tuple[Node, Node], Collection[Node]] = {}  # leg -> visits(leg)
        # the exact-integer search of :meth:`_lex_view` (None: not built yet, False: not used)
        self._lex: LexLegs | bool | None = None
        self._coll: dict[Node, np.ndarray] = {}  # source -> what its best paths collect
        self._arrs: dict[Node, tuple[np.ndarray, int]] = {}  # source -> its distances, reached
        self._back: dict[Node, Any] = {}  # source -> its best paths' predecessors
        self._cum: dict[Node, np.ndarray] = {}  # source -> how many nodes within each distance
        self._back_is_reverse: dict[tuple[Node, Node], bool] = {}  # leg(b, a) == leg(a, b)[::-1]
        #: closed tours' LexLegs maps first reach ``2 * spent`` (see :meth:`_expand`)
        self._shorten = _SHORT_MAPS and self.end == base and self.spent is not None
        self._shorten = self._shorten and _SHARED_LEGS.get() is None
        self._short: dict[Node, float] = {}  # node -> its map's full cutoff, until expanded
        self.add(list(dict.fromkeys([base, self.end])), None)
        self.add(cands, stop)
        self._legs: dict[tuple[Node, Node], tuple[Node, ...]] = {}
        shared = _SHARED_LEGS.get()
        self._shared = shared[1] if shared is not None and shared[0] is G else None
        self._values: dict[tuple[Node, ...], float] = {}
        self._nbrs = _Neighbours(G)

    def _cutoff(self, t: Node) -> float:
        """How far the distance map of ``t`` must reach: ``budget``, or less with ``spent``.

        A leg ``a -> b`` of a tour within the budget costs at most ``lim -
        spent[a]`` and at most ``lim - spent[b]`` when every tour through a
        node ``t`` spends ``spent[t]`` elsewhere (e.g. the least energy from
        the base or to the end), so the map of ``t`` (which an undirected
        graph reads both ways) needs no node farther (plus a tolerance); a
        longer leg is missing, as a leg beyond the budget is.
        """
        if self.spent is None:
            return self.budget
        slack = 2.0 * TOL * max(1.0, self.budget)
        return min(self.budget, self.lim - self.spent.get(t, 0.0) + slack)

    def _reach_view(self) -> tuple[list[Node], dict[Node, int], Any] | None:
        """The nodes of ``spent`` (sorted), their index and the CSR of the graph between them.

        Every node of a leg of a tour within the budget is one of them when
        ``spent`` holds the least energy from the base plus the least to the
        end of every node such a walk can visit (a node ``v`` on a shortest
        ``a -> b`` path has ``d(base, v) + d(v, end) <= d(base, a) + d(a, b) +
        d(b, end)``), so the legs' distances are the same on this subgraph;
        a search on it visits no node no walk can reach.
        """
        if self._reach is None and self.spent is not None:
            view = array_view(self.G)
            if view is None:
                return None
            at = np.array(sorted(view.index[v] for v in self.spent), dtype=np.int64)
            csr = view.csr[at][:, at].tocsr()
            csr.sort_indices()
            nodes = [view.nodes[i] for i in at.tolist()]
            self._reach = (nodes, {v: i for i, v in enumerate(nodes)}, csr)
        return self._reach

    def _map(self, t: Node, reverse: bool) -> Any:
        if self.large:  # rank is the index over sorted(G), as distance_array's nodes
            lex = None if self.directed else self._lex_view()
            if lex is not None:  # the same distances, and what the best paths collect
                return self._lex_map(t, self.rank, self.budget)
            _, arr = distance_array(self.G, t, cutoff=self.budget, reverse=reverse)
            return ArrayDist(self.rank, arr)
        if self._within is not None:
            return self._map_within(t, reverse)
        reach = self._reach_view() if self.arrays else None
        if reach is not None and t in reach[1]:  # a dict once a leg needs it (:meth:`_dict`)
            index, csr = reach[1], reach[2]
            lex = self._lex_view()
            if lex is not None:  # the same distances, and what the best paths collect
                cut = self._cutoff(t)
                if self._shorten and 2.0 * self.spent.get(t, 0.0) < cut:
                    self._short[t] = cut  # searched in full when a leg needs it
                    cut = 2.0 * self.spent.get(t, 0.0) + 2.0 * TOL * max(1.0, self.budget)
                return self._lex_map(t, index, cut)
            return ArrayDist(
                index, dijkstra(csr, directed=True, indices=index[t], limit=self._cutoff(t))
            )
        if self.arrays:  # small graph: the compiled search unless networkx was asked for
            with backend("csgraph"):
                nodes, arr = distance_array(self.G, t, cutoff=self._cutoff(t), reverse=reverse)
            reached = np.flatnonzero(np.isfinite(arr))
            return dict(zip([nodes[i] for i in reached], arr[reached].tolist(), strict=True))
        if reverse:
            return distances_to(self.G, t, cutoff=self.budget)
        return distances_from(self.G, t, cutoff=self._cutoff(t))

    def _lex_map(self, t: Node, index: dict[Node, int], cut: float) -> ArrayDist:
        """``t``'s map by the :class:`LexLegs` search to ``cut`` (over ``index``).

        What its best paths collect goes to ``_coll`` and the array, with how
        many nodes it reached, to ``_arrs`` (the legs walk back from them).
        """
        arr, self._coll[t] = self._lex.search(index[t], cut)
        self._arrs[t] = (arr, int(np.count_nonzero(np.isfinite(arr))))
        return ArrayDist(index, arr)

    def _lex_view(self) -> LexLegs | None:
        """The exact search of :class:`LexLegs` on the nodes in reach, where it applies."""
        if self._lex is None:
            reach = self._large_view() if self.large else self._reach_view()
            lex = (
                None
                if reach is None
                else LexLegs.build(reach[0], reach[2], self.imp, self.rank, self.lim)
            )
            self._lex = False if lex is None else lex
        return self._lex or None

    def _large_view(self) -> tuple[list[Node], dict[Node, int], Any] | None:
        """The "large" mode's :meth:`_reach_view`: the whole graph (``sorted(G)``, its CSR).

        Its maps are searched on the whole graph over ``rank``, the positions in
        ``sorted(G)`` (the array view's index); ``None`` on a DiGraph or with the
        networkx backend.
        """
        if self._reach is None and not self.directed and get_backend() != "networkx":
            view = array_view(self.G)
            if view is not None:
                self._reach = (view.nodes, view.index, view.csr)
        return self._reach

    def _lex_leg(self, a: Node, b: Node) -> tuple[Node, ...] | None:
        """:meth:`_route`'s leg from the predecessors of ``a``'s :class:`LexLegs` search.

        ``()``: the leg's shortest-path DAG is larger than ``_MAX_DAG`` (the
        tie-break path); None: not known here (``a`` or ``b`` was searched
        otherwise, or ``b``'s map does not reach ``a``, so :meth:`_route`'s
        DAG may lack nodes): :meth:`_route` decides.
        """
        got_a, got_b = self._arrs.get(a), self._arrs.get(b)
        if got_a is None or got_b is None:
            return None
        if a == b:
            return (a,)
        index = self._reach[1]
        ia, ib = index[a], index[b]
        for t, at in ((a, ib), (b, ia)):
            if t in self._short and self._arrs[t][0][at] == math.inf:
                self._expand(t)
        (da, size), db = self._arrs[a], self._arrs[b][0]
        total = da[ib]
        if total == math.inf or db[ia] == math.inf:
            return None
        big = size > _MAX_DAG and self._dag_may_exceed(a, b, total)
        if big and np.count_nonzero(da + db == total) > _MAX_DAG:
            return ()
        pred = self._back.get(a)
        if pred is None:
            # "large" mode searched the whole graph: never one pass over all its arcs
            pred = self._lex.lazy_preds(ia, da, self._coll.pop(a), whole=self.large)
            self._back[a] = pred
        path = [ib]
        at = ib
        while at != ia:
            at = int(pred[at])
            path.append(at)
        nodes = self._reach[0]
        return tuple(nodes[i] for i in reversed(path))

    def _expand(self, t: Node) -> None:
        """Search ``t``'s map to its full cutoff (it reached ``2 * spent[t]``).

        A closed tour through ``u`` and ``v`` costs at least ``2 d(u, v)`` and
        ``d(u, v) <= spent[u] + spent[v]``, so of every leg a tour that fits
        can fly, the map of the end farther from the base (the larger
        ``spent``) holds the energy: :meth:`matrix` reads it from there, and
        a leg whose own maps do not reach each other has them searched in
        full here (the same arrays up to ``2 * spent[t]``, so the same legs).
        """
        self.dist[t] = self._lex_map(t, self._reach[1], self._short.pop(t))
        self._back.pop(t, None)
        self._cum.pop(t, None)

    def _dag_may_exceed(self, a: Node, b: Node, total: float) -> bool:
        """Whether the shortest-path DAG of a leg ``a -> b`` of ``total`` may exceed ``_MAX_DAG``.

        Each node ``v`` of it has ``d(a, v) + d(v, b) = total``, so ``d(a, v)``
        or ``d(v, b)`` is at most ``floor(total / 2)`` (integer energies, as
        :class:`LexLegs` has): the DAG has at most as many nodes as the two maps
        within that distance, counted from each map's histogram of distances.
        """
        h = int(total // 2)
        n = 0
        for t in (a, b):
            cum = self._cum.get(t)
            if cum is None:
                arr = self._arrs[t][0]
                cum = np.cumsum(np.bincount(arr[np.isfinite(arr)].astype(np.int64)))
                self._cum[t] = cum
            n += int(cum[min(h, len(cum) - 1)])
        return n > _MAX_DAG

    def _map_within(self, t: Node, reverse: bool) -> Any:
        """``_map`` on the arcs between the nodes of ``within`` (a DiGraph's reach).

        An :class:`ArrayDist` over the reach's nodes from
        :meth:`ReachMaps.search <covplan.planners._reachlegs.ReachMaps.search>`,
        which says why it gives the same legs and tours as a search of the
        whole graph (tens of thousands of nodes instead of a million at 100
        m); a node outside the reach (no tour that fits visits it) gets a
        dict from a search of the whole graph.
        """
        if self._sub is None:
            view = array_view(self.G)
            assert view is not None  # self.arrays: the graph sorts
            self._sub = ReachMaps(view, self._within, self._ends, self.budget)
        at = self._sub.index.get(t)
        if at is not None:
            return ArrayDist(self._sub.index, self._sub.search(at, reverse))
        with backend("csgraph"):
            nodes, arr = distance_array(self.G, t, cutoff=self.budget, reverse=reverse)
        reached = np.flatnonzero(np.isfinite(arr))
        return dict(zip([nodes[i] for i in reached], arr[reached].tolist(), strict=True))

    def _sub_leg(self, a: Node, b: Node) -> tuple[Node, ...] | None:
        """The tie-break leg ``a -> b`` from the predecessors of ``a``'s map of the reach.

        The path :func:`covplan._paths.path_from_distances` rebuilds from that
        map (:meth:`ReachMaps.preds <covplan.planners._reachlegs.ReachMaps.preds>`);
        ``None`` where it cannot tell (then that rebuild runs).
        """
        sub, da = self._sub, self.dist[a]
        if sub is None or da.__class__ is not ArrayDist or da.index is not sub.index:
            return None
        ib = sub.index.get(b)
        if ib is None or da.arr[ib] == math.inf:
            return None
        pred = self._back.get(a)
        if pred is None:
            pred = self._back[a] = sub.preds(da.arr)
        path = None if pred is None else sub.leg(pred, sub.index[a], ib)
        return None if path is None else tuple(map(sub.nodes.__getitem__, path))

    def add(self, nodes: list[Node], stop: Callable[[], bool] | None = None) -> None:
        """Add candidates (their distance maps); once ``stop()`` is True, no more."""
        for t in nodes:
            if t in self.dist:
                continue
            if stop is not None and stop():
                return
            self.dist[t] = self._map(t, False)

    def _dict(self, t: Node) -> Any:
        """The distance map of ``t``, as a dict if it was an array of :meth:`_reach_view`."""
        if t in self._short:
            self._expand(t)
        dt = self.dist[t]
        if dt.__class__ is ArrayDist and not self.large:
            arr = dt.arr
            reached = np.flatnonzero(np.isfinite(arr))
            nodes = self._reach[0] if self._sub is None else self._sub.nodes
            dt = dict(zip([nodes[i] for i in reached], arr[reached].tolist(), strict=True))
            self.dist[t] = dt
        return dt

    def d(self, a: Node, b: Node) -> float:
        if a in self._short and b not in self.dist[a]:
            self._expand(a)
        da = self.dist[a]
        if da.__class__ is ArrayDist and not self.large and not self._lex:
            da = self._dict(a)
        return da.get(b, math.inf)

    def leg(self, a: Node, b: Node) -> tuple[Node, ...]:
        key = (a, b)
        got = self._legs.get(key)
        if got is None:
            shared = self._shared if b in self.dist[a] else None
            got = None if shared is None else shared.get(key)
            if got is None:
                got = self._lex_leg(a, b) if self._lex else self._sub_leg(a, b)
                if not got:
                    if not self.large:
                        self._dict(a)
                        self._dict(b)
                    if got is None:
                        got = self._route(a, b) if not self.directed else None
                if not got:
                    da = self.dist[a]
                    da = da.arr if isinstance(da, ArrayDist) else da
                    got = tuple(path_from_distances(self.G, da, a, b))
                if shared is not None:
                    shared[key] = got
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
        hi = total + tol
        nbrs = self._nbrs
        da_get, db_get = da.get, db.get
        member = {a}
        add = member.add
        frontier = [a]
        while frontier:
            nxt = []
            push = nxt.append
            for u in frontier:
                du = da[u]
                lo = du - tol
                for v, e in nbrs[u]:
                    if v in member:
                        continue
                    dv = da_get(v)
                    if dv is None or abs(du + e - dv) > tol:
                        continue
                    bv = db_get(v)
                    if bv is None or dv + bv > hi or dv <= lo:
                        continue
                    add(v)
                    push(v)
            if len(member) > _MAX_DAG:  # tie-break path
                return None
            frontier = nxt
        if b not in member:
            return None
        rank = self.rank
        imp = self.imp
        order = sorted(member, key=lambda v: (da[v], rank[v]))
        # a node of ``best`` comes before v in ``order``: only those can lead to v
        best: dict[Node, float] = {}
        best_get = best.get
        pred: dict[Node, Node | None] = {}
        for v in order:
            if v == a:
                best[v], pred[v] = imp[v], None
                continue
            dv = da[v]
            bp, bval = None, -math.inf
            for p, e in nbrs[v]:
                val = best_get(p)
                if val is None or abs(da[p] + e - dv) > tol:
                    continue
                if val > bval + 1e-12 or (abs(val - bval) <= 1e-12 and rank[p] < rank[bp]):
                    bp, bval = p, val
            if bp is None:
                continue
            best[v], pred[v] = bval + imp[v], bp
        if b not in best:
            return None
        path = [b]
        while path[-1] != a:
            path.append(pred[path[-1]])
        path.reverse()
        return tuple(path)

    # -------------------------------------------------------------- tours
    def cost(self, tour: Sequence[Node]) -> float:
        if self.large or len(tour) < 2 or (self.directed and not self._mapped(tour)):
            return float(sum(self.d(a, b) for a, b in pairwise(tour)))
        # the same legs' energies, read from the matrix, summed in the same order
        D, t = self.matrix()[1], self._at(tour)
        return float(sum(D[t[:-1], t[1:]].tolist()))

    def _mapped(self, tour: Sequence[Node]) -> bool:
        """Whether every node of ``tour`` has a distance map (a row of :meth:`matrix`)."""
        dist = self.dist
        return all(v in dist for v in tour)

    def counts(self, tour: Sequence[Node]) -> Counter:
        c: Counter = Counter([tour[0]])
        for a, b in pairwise(tour):
            c.update(self.leg(a, b)[1:])
        return c

    def value(self, tour: Sequence[Node]) -> float:
        """Importance of the distinct nodes of the tour's walk (summed in walk order)."""
        key = tuple(tour)
        got = self._values.get(key)
        if got is None:
            leg = self.leg
            seen = dict.fromkeys(chain([tour[0]], *(leg(a, b) for a, b in pairwise(tour))))
            got = float(sum(map(self.imp.__getitem__, seen)))
            if len(self._values) >= _MAX_VALUES:
                self._values.clear()
            self._values[key] = got
        return got

    def walk(self, tour: Sequence[Node]) -> list[Node]:
        w = [tour[0]]
        for a, b in pairwise(tour):
            w.extend(self.leg(a, b)[1:])
        return w

    def gain(self, counts: Counter, a: Node, b: Node, c: Node) -> float:
        """Value change of replacing leg a->b by a->c->b in a tour with node ``counts``."""
        return self.changed(counts, [(a, b)], [(a, c), (c, b)])

    def changed(
        self,
        counts: Counter,
        removed: Sequence[tuple[Node, Node]],
        added: Sequence[tuple[Node, Node]],
    ) -> float:
        """Value change when the legs ``removed`` of a tour with node ``counts`` become ``added``.

        What :meth:`value` of the new tour minus that of the old one gives
        (up to rounding), from the changed legs only: a node counts once it
        is on the new walk and was not on the old one, and is lost once all
        its visits were on removed legs and none is on an added one.
        """
        if self._lex or self._whole():  # whole importances: exact sums in any order
            sets = self._visits
            lost = [sets.get(k) or sets.setdefault(k, visits(self.leg(*k))) for k in removed]
            made = [sets.get(k) or sets.setdefault(k, visits(self.leg(*k))) for k in added]
            return exact_change(self.imp, counts, lost, made)
        leg = self.leg
        lost, made = [leg(a, b)[1:] for a, b in removed], [leg(a, b)[1:] for a, b in added]
        return self._changed(counts, lost, made)

    def _whole(self) -> bool:
        """On a DiGraph, whether :func:`~covplan.planners._reachlegs.whole` holds for ``imp``."""
        if self._whole_imp is None:
            self._whole_imp = self.directed and whole(self.imp)
        return self._whole_imp

    def _changed(
        self, counts: Counter, removed: list[Sequence[Node]], added: list[Sequence[Node]]
    ) -> float:
        """:meth:`changed` from the visits lost (``removed``) and made (``added``).

        With exact sums (integer importances, :class:`LexLegs`) the order of the
        terms does not matter, so the nodes are found by set operations
        (:func:`~covplan.planners._reachlegs.exact_change`; ``counts`` then
        holds no zero).
        """
        imp = self.imp
        if self._lex:
            return exact_change(imp, counts, removed, added)
        dec = Counter(chain.from_iterable(removed))
        inc = Counter(chain.from_iterable(added))
        g = 0.0
        for v in inc:
            if counts.get(v, 0) == 0:
                g += imp[v]
        for v, k in dec.items():
            if counts.get(v, 0) - k <= 0 and v not in inc:
                g -= imp[v]
        return g

    # -------------------------------------------------------------- moves
    def insert_greedy(self, tour: list[Node], cands: list[Node], power: float) -> list[Node]:
        """Insert candidates by (gain / extra energy ** power) while the battery allows.

        :func:`covplan.planners._insert.insert_greedy`.
        """
        return insert_greedy(self, tour, cands, power)

    def matrix(self) -> tuple[dict[Node, int], np.ndarray]:
        """Leg energies between every node with a distance map (``inf``: out of reach)."""
        nodes = list(self.dist)
        if self._mat is None or len(self._mat[0]) != len(nodes):
            index = {v: i for i, v in enumerate(nodes)}
            D = np.empty((len(nodes), len(nodes)))
            at = out = None
            for r, u in enumerate(nodes):
                du = self.dist[u]
                if isinstance(du, ArrayDist):  # every map has the same index
                    if at is None:  # (sorted(G), or the nodes in reach: -1 for any other)
                        at = np.array([du.index.get(v, -1) for v in nodes], dtype=np.int64)
                        out = at < 0
                    D[r] = np.where(out, math.inf, du.arr[at])
                else:
                    D[r] = np.fromiter((du.get(v, math.inf) for v in nodes), float, len(nodes))
            for u, cut in self._short.items():  # (:meth:`_expand`): from the farther end
                r = index[u]
                fill = np.isinf(D[r]) & (D[:, r] <= math.floor(cut))
                D[r, fill] = D[fill, r]
            self._mat = (index, D)
        return self._mat

    def _at(self, nodes: Sequence[Node]) -> np.ndarray:
        """Rows of :meth:`matrix` of ``nodes`` (each must have a distance map)."""
        index = self.matrix()[0]
        return np.fromiter((index[v] for v in nodes), dtype=np.int64, count=len(nodes))

    def two_opt(self, tour: list[Node]) -> list[Node]:
        """Reverse segments while that shortens the tour without losing value.

        First improvement in the order of (i, j); on an undirected graph
        :func:`covplan.planners._twoopt.two_opt`.
        """
        if self.directed:
            return self._two_opt_loop(tour)
        return two_opt(self, tour)

    def _two_opt_loop(self, tour: list[Node]) -> list[Node]:
        """:meth:`two_opt` on a DiGraph: a reversal changes every leg, so each is costed.

        The first reversal in the order of (i, j) that costs less (by the sum
        of its legs, in order) and loses no value. The energy change of every
        reversal comes first from prefix sums over :meth:`matrix` (the legs
        forwards and backwards), with a margin over their rounding; only the
        reversals it does not rule out are costed exactly and valued.
        """
        val = self.value(tour)
        cost = self.cost(tour)
        while len(tour) >= 4:
            ok = self._shorter_reversals(tour, cost)
            pairs = ok if ok is not None else self._all_reversals(len(tour))
            for i, j in pairs:
                new = tour[:i] + tour[i : j + 1][::-1] + tour[j + 1 :]
                nc = self.cost(new)
                if nc >= cost - 1e-9:
                    continue
                nv = self.value(new)
                if nv >= val - 1e-9:
                    tour, cost, val = new, nc, nv
                    break
            else:
                return tour
        return tour

    @staticmethod
    def _all_reversals(k: int) -> list[tuple[int, int]]:
        """Every reversal ``(i, j)`` of a tour of ``k`` nodes, in order."""
        return [(i, j) for i in range(1, k - 2) for j in range(i + 1, k - 1)]

    def _shorter_reversals(self, tour: list[Node], cost: float) -> list[tuple[int, int]] | None:
        """The reversals ``(i, j)`` of a DiGraph's tour that may cost less, in order.

        ``None`` when the tour has a node without a distance map or a leg out
        of reach (then every reversal is costed). Reversing ``tour[i..j]``
        replaces the legs ``i - 1 .. j`` by ``tour[i-1] -> tour[j]``, the run's
        legs backwards and ``tour[i] -> tour[j+1]``; a reversal is kept unless
        that change is at least ``-1e-9`` plus a margin far above the rounding
        of the sums (``1e-9 × max(1, cost)``), so no reversal that the exact
        sum finds shorter is left out.
        """
        index, D = self.matrix()
        if not math.isfinite(cost) or not all(v in index for v in tour):
            return None
        k = len(tour)
        t = self._at(tour)
        fwd = D[t[:-1], t[1:]]
        back = D[t[1:], t[:-1]]
        out = ~np.isfinite(back)
        F = np.concatenate(([0.0], np.cumsum(fwd)))
        B = np.concatenate(([0.0], np.cumsum(np.where(out, 0.0, back))))
        nout = np.concatenate(([0], np.cumsum(out)))
        i = np.arange(1, k - 2)[:, None]
        j = np.arange(2, k - 1)[None, :]
        with np.errstate(invalid="ignore"):
            run = np.where(nout[j] - nout[i] > 0, math.inf, B[j] - B[i])
            delta = D[t[i - 1], t[j]] + run + D[t[i], t[j + 1]] - (F[j + 1] - F[i - 1])
            ok = (j > i) & (delta < -1e-9 + 1e-9 * max(1.0, cost))
        return [(int(a) + 1, int(b) + 2) for a, b in np.argwhere(ok)]

    def or_opt(self, tour: list[Node]) -> list[Node]:
        """Move one target to another position while that shortens the tour.

        First improvement in the order of (target, new position); the energy
        changes of all moves come from array operations on :meth:`matrix`.
        """
        D = self.matrix()[1]
        val = self.value(tour)
        while True:
            k = len(tour)
            if k < 4:
                return tour
            counts = self.counts(tour)
            t = self._at(tour)
            i_s = np.arange(1, k - 1)
            x, p, q = t[i_s], t[i_s - 1], t[i_s + 1]
            with np.errstate(invalid="ignore"):
                save = D[p, x] + D[x, q] - D[p, q]
                edge = D[t[:-1], t[1:]]
                add = D[t[:-1][None, :], x[:, None]] + D[x[:, None], t[1:][None, :]]
                add = add - edge[None, :]
                e_s = np.arange(k - 1)
                ok = add < save[:, None] - 1e-9
            ok &= (e_s[None, :] != i_s[:, None] - 1) & (e_s[None, :] != i_s[:, None])
            for r, s in np.argwhere(ok):
                i, e = int(i_s[r]), int(e_s[s])
                j = e if e < i - 1 else e - 1  # the edge's position once target i is out
                x_, u, w = tour[i], tour[e], tour[e + 1]
                old = [(tour[i - 1], x_), (x_, tour[i + 1]), (u, w)]
                added = [(tour[i - 1], tour[i + 1]), (u, x_), (x_, w)]
                if val + self.changed(counts, old, added) >= val - 1e-9:
                    rest = tour[:i] + tour[i + 1 :]
                    new = [*rest[: j + 1], tour[i], *rest[j + 1 :]]
                    tour, val = new, self.value(new)
                    break
            else:
                return tour

    def swap(self, tour: list[Node], cands: list[Node]) -> list[Node]:
        """Replace a target by an unvisited candidate: more value, or as much for less energy.

        For each target (in tour order) the best candidate by (importance
        gained, energy saved, node order) is tried; the first that makes the
        tour better is taken, and the search starts again.
        """
        val, cost = self.value(tour), self.cost(tour)
        if not cands:
            return tour
        D = self.matrix()[1]
        cidx = self._at(cands)
        cimp = np.array([self.imp[c] for c in cands], dtype=float)
        crank = np.array([self.rank[c] for c in cands], dtype=np.int64)
        while len(tour) > 2:
            counts = self.counts(tour)
            free = np.fromiter((c not in counts for c in cands), dtype=bool, count=len(cands))
            if not free.any():
                return tour
            F, fimp, frank = cidx[free], cimp[free], crank[free]
            names = [c for c, f in zip(cands, free, strict=True) if f]
            t = self._at(tour)
            i_s = np.arange(1, len(tour) - 1)
            a, x, b = t[i_s - 1], t[i_s], t[i_s + 1]
            timp = np.array([self.imp[tour[i]] for i in i_s], dtype=float)[:, None]
            with np.errstate(invalid="ignore"):
                old = D[a, x] + D[x, b]
                delta = D[a[:, None], F[None, :]] + D[F[None, :], b[:, None]] - old[:, None]
                gain = fimp[None, :] - timp
                ok = ~(fimp[None, :] < timp - 1e-9)
                ok &= ~(cost + delta > self.lim)
                ok &= ~((fimp[None, :] <= timp + 1e-9) & (delta >= -1e-9))
                # the best per target by (gain, -delta, -rank), as a tuple comparison
                ok &= gain == np.where(ok, gain, -np.inf).max(axis=1, initial=-np.inf)[:, None]
                ok &= -delta == np.where(ok, -delta, -np.inf).max(axis=1, initial=-np.inf)[:, None]
            pick = np.where(ok, -frank[None, :], np.iinfo(np.int64).min).argmax(axis=1)
            for r in np.flatnonzero(ok.any(axis=1)):
                i, c = int(i_s[r]), int(pick[r])
                a_, x_, b_, c_ = tour[i - 1], tour[i], tour[i + 1], names[c]
                g = self.changed(counts, [(a_, x_), (x_, b_)], [(a_, c_), (c_, b_)])
                nc = cost + float(delta[r, c])
                if better((val + g, nc), (val, cost)):
                    tour = [*tour[:i], c_, *tour[i + 1 :]]
                    val, cost = self.value(tour), nc
                    break
            else:
                return tour
        return tour

    def prune(self, tour: list[Node]) -> list[Node]:
        """Drop targets that add nothing (their legs' nodes are collected anyway)."""
        i = 1
        val = self.value(tour)
        now = val  # the value of the current tour (``val`` is the first one's)
        cost = self.cost(tour)
        counts = self.counts(tour)
        exact = bool(self._lex) or self._whole()  # integer importances: exact changes
        leg = self.leg
        while i < len(tour) - 1:
            a, x, b = tour[i - 1], tour[i], tour[i + 1]
            g = self.changed(counts, [(a, x), (x, b)], [(a, b)])
            if now + g >= val - 1e-9:
                new = tour[:i] + tour[i + 1 :]
                nc = self.cost(new)
                if nc <= cost + 1e-9:
                    tour, cost = new, nc
                    if exact:  # the walk's counts and value, from the changed legs
                        gone = (*leg(a, x)[1:], *leg(x, b)[1:])
                        counts.subtract(gone)
                        counts.update(leg(a, b)[1:])
                        for v in gone:  # no zero counts (:meth:`_changed`)
                            if not counts.get(v, 1):
                                del counts[v]
                        now += g
                    else:
                        now, counts = self.value(tour), self.counts(tour)
                    continue
            i += 1
        return tour
