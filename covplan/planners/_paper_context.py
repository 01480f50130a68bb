"""The paper planner's per-plan context: arrays over the nodes, its searches, the kept ones.

Interface: :class:`Context` ``(G, base, distance_weight=, visited_penalty=,
leg_weight=)`` holds what :mod:`covplan.planners.paper` computes once per plan
(the importance and the energy home over ``sorted(G)``, the unit move, the
cell costs of the rewarded legs, the visited cells) and runs its searches:
``search``, ``dist``, ``fresh_reached``, ``path``, ``home_path``, ``energy``;
on the compiled backend the windowed searches of
:mod:`covplan.planners._dijkstra`, the rewarded distances from the base kept
across steps (``rewarded_home_win``) with their paths home
(``rewarded_return``), and the bounds that limit the searches
(``rewarded_bound``, ``rewarded_home_bound``, ``ball_needed``). The method and
the exactness arguments are in :mod:`covplan.planners.paper`.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from typing import Any

import networkx as nx
import numpy as np

from covplan import _csgraph, _nxbulk, _paths
from covplan._paths import distances_from, distances_to, path_from_distances
from covplan._types import Node
from covplan.planners._dijkstra import Window, WindowedSearch

__all__ = ["Context"]


def _compiled_searches(G: nx.Graph) -> bool:
    """Whether covplan._paths will search ``G`` on its compiled backend."""
    mode = getattr(_paths, "get_backend", lambda: "networkx")()
    return mode == "csgraph" or (
        mode == "auto" and len(G) >= getattr(_paths, "AUTO_MIN_NODES", math.inf)
    )


class Context:
    """Arrays over the sorted nodes and the per-plan constants (built once).

    ``base`` is the node the flight lands at, its "home" (the end node of a
    one-way flight).
    """

    def __init__(
        self,
        G: nx.Graph,
        base: Node,
        *,
        distance_weight: float,
        visited_penalty: float | None,
        leg_weight: float,
    ) -> None:
        self.G = G
        self.H = G.reverse(copy=False) if G.is_directed() else G
        # successors for a DiGraph; networkx's own dicts, without the view layer
        self.adj = _nxbulk.successors(G)
        self.base = base
        # arrays over sorted(G) when the searches run on the compiled backend
        # (no million-entry dicts), dicts on networkx; same results either way
        view = _csgraph.array_view(G) if _compiled_searches(G) else None
        if view is not None:  # its node list is sorted(G), its index the positions
            nodes, sortable = view.nodes, True
            self.idx: dict[Node, int] = view.index
        else:
            try:
                nodes, sortable = sorted(G.nodes), True
            except TypeError:  # incomparable node keys: fall back to G's own node order
                nodes, sortable = list(G.nodes), False
            self.idx = {n: i for i, n in enumerate(nodes)}
        self.nodes: list[Node] = nodes
        node_data = _nxbulk.node_dicts(G)
        if isinstance(node_data, dict) and len(node_data) == len(nodes):
            attrs: Any = map(node_data.__getitem__, nodes)
        else:
            data = G.nodes
            attrs = (data[n] for n in nodes)
        self.imp = np.fromiter(
            (float(a["importance"]) for a in attrs), dtype=float, count=len(nodes)
        )
        self.arrays = sortable and _compiled_searches(G)
        self.home_dist: dict[Node, float] = {}
        if self.arrays:
            self.home = _paths.distance_array(G, base, reverse=True)[1]
        else:
            self.home = np.full(len(nodes), math.inf)
            self.home_dist = distances_to(G, base)
            for n, d in self.home_dist.items():
                self.home[self.idx[n]] = d
        if view is not None:  # the same edge energies, as an array
            energies = view.csr.data
            positive = energies[energies > 0]
            e_min = float(positive.min()) if len(positive) else math.inf
            self.zero_energy = bool(len(positive) < len(energies))
        else:
            e_min = math.inf
            self.zero_energy = False
            for _, _, e in G.edges(data="energy"):
                fe = float(e)
                if fe > 0:
                    e_min = min(e_min, fe)
                else:
                    self.zero_energy = True
        self.e0 = e_min if math.isfinite(e_min) else 1.0
        #: windowed array searches (compiled backend, positive energies), else None
        self.fast: WindowedSearch | None = None
        self.home_win: Window | None = None
        if view is not None and self.arrays and not self.zero_energy and math.isfinite(e_min):
            self.fast = WindowedSearch(view, self.e0)
            f = self.fast
            self.home_win = Window(None, self.home, (f.fwd.indptr, f.fwd.indices, f.fwd.data), None)
        #: rewarded distances from the base on the reversed graph, kept up to date
        #: as cells are visited (compiled backend), and the cells visited since
        self.rw_home: np.ndarray | None = None
        #: their window (kept with its memo of tie-break predecessors)
        self.rw_win: Window | None = None
        #: its paths home as (indices t ... base, update, nodes), the update at which
        #: each node's predecessor was last forgotten, the update count
        self.rw_paths: dict[int, tuple[np.ndarray, int, list[Node]]] = {}
        self.forgot_at = np.zeros(len(nodes), dtype=np.int64)
        self.epoch = 0
        #: the least-energy paths home (compiled backend), by node index
        self.home_cache: dict[int, np.ndarray] = {}
        self.rw_cut = math.inf
        self.rw_pending: list[int] = []
        self.gmax = float(self.imp.max()) if len(nodes) else 0.0
        #: the unit of d in W = r − distance_weight · d / unit: on covplan's grids the
        #: cheapest move (the same plan whatever the energy unit), else 1; λ per energy
        self.unit = self.e0 if "cell_size" in G.graph else 1.0
        self.dw = float(distance_weight)
        self.lam = self.dw / self.unit
        self.P = self.gmax if visited_penalty is None else float(visited_penalty)
        self.lw = float(leg_weight)
        denom = self.gmax + self.P
        if denom > 0:
            fresh = self.lw * self.e0 * (self.gmax - self.imp) / denom
            self.visited_cost = self.lw * self.e0
        else:
            fresh = np.zeros(len(nodes))
            self.visited_cost = 0.0
        self.fresh_cost = fresh
        #: cell costs of the rewarded legs, updated as cells are visited: an
        #: array over sorted(G) for the compiled backend, else a dict
        self.node_cost: dict[Node, float] = {}
        self.cost_array: np.ndarray | None = None
        if self.arrays:
            self.cost_array = fresh.copy()
        else:
            self.node_cost = dict(zip(nodes, fresh.tolist(), strict=True))
        self.visited = np.zeros(len(nodes), dtype=bool)
        #: the cells by importance (highest first) and minus their importance, on first use
        self.by_imp: np.ndarray | None = None
        self.neg_imp: np.ndarray | None = None
        self.by_rc: tuple[np.ndarray, np.ndarray] | None = None

    def ball_needed(self, pos: Node, thr: float, radius: float) -> float | None:
        """The radius beyond which no fresh cell has ``W >= thr``; ``None`` if ``radius`` is.

        The ball of ``radius`` around ``pos`` was searched and its ranking's
        threshold is ``thr``. A cell beyond it has ``W < imp − λ·max(radius,
        e)``, ``e`` a lower bound on its energy from ``pos``: on covplan's grids
        (compiled backend) from the least number of moves to it along the rows
        and the columns and the cheapest move each way, else 0, which gives
        the bound ``(γmax − thr) / λ`` for every cell. Of
        the fresh cells where that bound reaches ``thr``, a cell ``v`` ranks
        only within ``(imp[v] − thr) / λ``: the largest of these is the radius
        to search (``None``: no cell beyond the ball can rank).
        """
        tol = 1e-9 * max(1.0, abs(thr))
        lam = self.lam
        if self.gmax - lam * radius < thr - tol:
            return None
        f = self.fast
        if f is None or f.grid is None:
            return (self.gmax - thr) / lam * (1 + 1e-9) + 1e-12
        if self.by_imp is None or self.neg_imp is None:  # the cells, most important first
            self.by_imp = np.argsort(-self.imp, kind="stable")
            self.neg_imp = -self.imp[self.by_imp]
            self.by_rc = (f.grid[0][self.by_imp], f.grid[1][self.by_imp])  # their rows, cols
        # the cells important enough to beat thr beyond the ball (a prefix of by_imp: its
        # rows and columns are slices), of them the fresh ones where the bound reaches thr
        m = int(np.searchsorted(self.neg_imp, -(thr - tol + lam * radius), side="right"))
        ids = self.by_imp[:m]
        assert self.by_rc is not None
        lower = f.least_energy(self.idx[pos], ids, (self.by_rc[0][:m], self.by_rc[1][:m]))
        assert lower is not None
        # (less a margin for the rounding of a path's sum)
        least = np.maximum(radius, lower * (1 - 1e-7))
        imp = -self.neg_imp[:m]
        can = np.flatnonzero(imp - lam * least >= thr - tol)
        can = can[~self.visited[ids[can]]]
        if not len(can):
            return None
        return (float(imp[can].max()) - thr) / lam * (1 + 1e-9) + 1e-12

    def visit(self, n: Node) -> None:
        i = self.idx[n]
        if not self.visited[i]:
            self.visited[i] = True
            if self.cost_array is not None:
                self.cost_array[i] = self.visited_cost
                self.rw_pending.append(i)
            else:
                self.node_cost[n] = self.visited_cost

    def energy(self, path: Sequence[Node]) -> float:
        if self.fast is not None:
            return self.fast.path_energy(list(map(self.idx.__getitem__, path)))
        adj = self.adj
        return float(sum(float(adj[a][b]["energy"]) for a, b in itertools.pairwise(path)))

    def rw_cutoff(self, budget: float) -> float | None:
        """A bound on the rewarded cost of any path of energy <= budget."""
        if self.zero_energy:
            return None
        return budget * (1.0 + self.lw) * (1.0 + 1e-9) + 1e-12

    # searches: dicts on the networkx backend, arrays over sorted(G) on the
    # compiled one (no million-entry dicts); same distances and paths either way
    def search(self, G: nx.Graph, source: Node, *, rewarded: bool, cutoff: float | None) -> Any:
        """Distances from ``source`` (rewarded: with the cell costs), bounded by ``cutoff``."""
        if self.fast is not None:
            cost = self.cost_array if rewarded else None
            rev = G is not self.G
            return self.fast.search(self.idx[source], cost=cost, cutoff=cutoff, reverse=rev)
        if self.cost_array is not None:
            cost = self.cost_array if rewarded else None
            return _paths.distance_array(G, source, node_cost=cost, cutoff=cutoff)[1]
        cost_map = self.node_cost if rewarded else None
        return distances_from(G, source, node_cost=cost_map, cutoff=cutoff)

    def dist(self, D: Any, n: Node) -> float:
        """``D``'s distance of ``n`` (``inf`` when not reached)."""
        if isinstance(D, Window):
            return D.dist(self.idx[n])
        if isinstance(D, np.ndarray):
            return float(D[self.idx[n]])
        return float(D.get(n, math.inf))

    def fresh_reached(self, D: Any) -> tuple[np.ndarray, np.ndarray]:
        """Indices and distances of the unvisited cells ``D`` reached."""
        if isinstance(D, Window):
            ids, d = D.reached()
            fresh = ~self.visited[ids]
            return ids[fresh], d[fresh]
        if isinstance(D, np.ndarray):
            ids = np.flatnonzero(np.isfinite(D) & ~self.visited)
            return ids, D[ids]
        m = len(D)
        idx = self.idx
        ids = np.fromiter((idx[v] for v in D), dtype=np.int64, count=m)
        d = np.fromiter(D.values(), dtype=float, count=m)
        fresh = ~self.visited[ids]
        return ids[fresh], d[fresh]

    def path(self, G: nx.Graph, D: Any, source: Node, target: Node, *, rewarded: bool) -> list:
        """The path ``source -> target`` rebuilt from ``D`` by the tie-break rule."""
        if isinstance(D, Window):  # its cell costs are those of its search
            nodes = self.nodes
            return [nodes[i] for i in D.path(self.idx[source], self.idx[target])]
        cost: Any = None
        if rewarded:
            cost = self.cost_array if isinstance(D, np.ndarray) else self.node_cost
        return path_from_distances(G, D, source, target, node_cost=cost)

    def home_path(self, v: Node) -> list[Node]:
        """The least-energy path ``v -> base`` (tie-break rule of covplan._paths)."""
        if self.home_win is not None:
            nodes = self.nodes
            return [nodes[i] for i in self.home_ids(self.idx[v])[::-1].tolist()]
        D = self.home if self.cost_array is not None else self.home_dist
        p = self.path(self.H, D, self.base, v, rewarded=False)
        p.reverse()
        return p

    def home_ids(self, g: int) -> np.ndarray:
        """Node indices of the least-energy path base ... ``g`` of the reversed search.

        Compiled backend: ``home`` never changes, so neither do its paths;
        each is rebuilt once per plan.
        """
        ids = self.home_cache.get(g)
        if ids is None:
            assert self.home_win is not None
            ids = self.home_cache[g] = np.array(self.home_win.path(self.idx[self.base], g))
        return ids

    def rewarded_return(self, t: Node) -> list[Node]:
        """The rewarded path ``t -> base`` of the kept window (``t`` within its reach).

        Compiled backend. A path is kept with the update it was rebuilt at;
        it is the same path while no node on it has had its predecessor
        forgotten since (see :meth:`rewarded_home_win`), and the part of it
        after the last such node is still the path home of that part's
        first node: the new path is rebuilt from ``t`` until it meets that
        part, then follows it.
        """
        win = self.rw_win
        assert win is not None
        g, s = self.idx[t], self.idx[self.base]
        got = self.rw_paths.get(g)
        join: dict[int, int] = {}
        if got is not None:
            old, since, old_path = got
            bad = np.flatnonzero(self.forgot_at[old] >= since)
            if not len(bad):
                return old_path
            j = int(bad[-1]) + 1
            join = dict(zip(old[j:].tolist(), range(j, len(old)), strict=True))
        front = win.back(s, g, join)
        nodes = self.nodes
        at = join.get(front[-1]) if front[-1] != s or s in join else None
        if at is not None and got is not None:
            ids = np.concatenate([np.array(front[:-1], dtype=np.int64), got[0][at:]])
            path = [nodes[i] for i in front[:-1]] + got[2][at:]
        else:
            ids = np.array(front, dtype=np.int64)
            path = [nodes[i] for i in front]
        # forgotten at or before this update: already taken into account
        self.rw_paths[g] = (ids, self.epoch + 1, path)
        return path

    def rewarded_home_win(self, need: float) -> Window:
        """Rewarded distances from the base on the reversed graph, up to ``need`` at least.

        Compiled backend. Kept across steps and updated incrementally: visiting
        a cell only raises its cost, so a node's distance can change only if it
        is a descendant of a newly visited cell in the DAG of exactly tight
        moves (with no such move into it, one of its shortest paths avoids
        every changed cell); those are recomputed by Dijkstra from their
        unchanged neighbours, bounded by the same cutoff. Distances are the
        unique fixed point of Dijkstra's relaxation, so the floats equal a
        fresh bounded search's, and for every node up to ``need`` (all that a
        target's return path uses) those of the search bounded by ``need``. A
        larger ``need``, a big update or a cost that went down is a fresh
        search bounded by ``1.25 × need``.
        """
        f, cost = self.fast, self.cost_array
        assert f is not None and cost is not None
        s = self.idx[self.base]
        pending = np.unique(np.asarray(self.rw_pending, dtype=np.int64))
        self.rw_pending.clear()
        fresh_search = (
            self.rw_home is None
            or self.rw_win is None
            or need > self.rw_cut
            # a cost that went down (a negative importance): not an increase
            or bool((self.fresh_cost[pending] > self.visited_cost).any())
        )
        if not fresh_search and len(pending):
            assert self.rw_home is not None and self.rw_win is not None
            again = f.update_reverse(self.rw_home, cost, self.fresh_cost, pending, self.rw_cut)
            if again is None:
                fresh_search = True
            else:
                # a node's tie-break predecessor depends on its distance, its cost and
                # its predecessors' distances: forget it where one of these changed
                gone = np.concatenate([pending, again, f.successors(again, True)])
                self.rw_win.forget(gone)
                self.epoch += 1
                self.forgot_at[gone] = self.epoch
        if fresh_search:
            self.epoch += 1
            self.rw_paths.clear()
            self.rw_cut = need * 1.25 + 1e-9 if math.isfinite(need) else math.inf
            cut = self.rw_cut if math.isfinite(self.rw_cut) else None
            self.rw_home = f.view.distances(s, cost=cost, cutoff=cut, reverse=True)
            self.rw_win = Window(
                None, self.rw_home, (f.fwd.indptr, f.fwd.indices, f.fwd.data), cost
            )
        assert self.rw_win is not None
        return self.rw_win

    def rewarded_bound(self, D: Window, source: Node, t: Node) -> float:
        """An upper bound on the rewarded distance ``source -> t`` (compiled backend).

        The rewarded cost of the least-energy path rebuilt from ``D`` (energy
        ``D[t]`` plus the cell costs of every cell but ``source``), with a
        margin for rounding.
        """
        assert self.cost_array is not None
        g = self.idx[t]
        ids = D.path(self.idx[source], g)
        total = D.dist(g) + float(self.cost_array[ids[1:]].sum())
        return total * (1 + 1e-7) + 1e-9

    def rewarded_home_bound(self, t: Node) -> float:
        """An upper bound on the rewarded distance ``t -> base`` (compiled backend).

        The rewarded cost of ``t``'s least-energy path home (energy
        ``home[t]`` plus the cell costs of every cell but the base), with a
        margin for rounding.
        """
        assert self.home_win is not None and self.cost_array is not None
        g = self.idx[t]
        ids = self.home_ids(g)  # base ... t
        total = float(self.home[g]) + float(self.cost_array[ids[1:]].sum())
        return total * (1 + 1e-7) + 1e-9
