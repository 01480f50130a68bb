"""The MILP of ``method="optimal"``: the model of one instance and its cut separators.

Interface (used by the HiGHS driver in :mod:`covplan.planners.optimal` and
the SCIP driver in :mod:`covplan.planners._scip`):

* :func:`reduced_edges` ``(G, base, budget, end=None)``: the nodes and edges
  some walk ``base -> end`` within ``budget`` can use, in node-rank order (the
  model's input);
* :class:`Model` ``(G, base, nodes, edges, energy, budget, battery,
  objective, P, U, d_from, d_to, end=None)``: variables ``[x_e (m), y_v (n), z_v (n on
  a Graph)]`` (see the attributes ``m``, ``n``, ``nvar``, ``b`` the base's
  index, ``c`` and ``K`` the objective ``score = K - c·v``, ``bounds``,
  ``en`` and ``imp``, ``cutoff`` (``score >= cutoff`` when set) and
  ``cuts``); :meth:`Model.constraints` (rows, cuts, cutoff row),
  :meth:`Model.flow_block` (the single-commodity flow rows that make an
  integral solution connected without cuts), :meth:`Model.separate` (all
  separators on an LP solution), :meth:`Model.separate_subtours`,
  :meth:`Model.disconnected`, :meth:`Model.prune`,
  :meth:`Model.incumbent` (value and edge multiplicities of an integral
  solution's component at the base), :meth:`Model.sizes`, and for a solver
  that keeps its own cut pool :meth:`Model.stream_cuts` /
  :meth:`Model.take_cuts`.

The formulation is described in :mod:`covplan.planners.optimal`.

A one-way flight to ``end`` is the closed walk of the same model on the graph
with one more edge, a *virtual* edge ``end -> base`` of no energy used
exactly once (``x`` fixed to 1, the last of the ``m`` edges, its index
``Model.virtual``): a walk ``base -> ... -> end`` plus that edge is a closed
walk, and conversely removing it from a connected Eulerian multigraph leaves
a connected walk from ``base`` to ``end`` (an edge on a cycle is never a
bridge), so the degree, connectivity and cut rows hold unchanged.
:meth:`Model.incumbent` leaves the virtual edge out of its multiplicities.
"""

from __future__ import annotations

import math
from typing import Any

import networkx as nx
import numpy as np
from scipy.optimize import Bounds, LinearConstraint
from scipy.sparse import coo_array, csr_array, vstack
from scipy.sparse.csgraph import (
    breadth_first_order,
    connected_components,
    maximum_flow,
    shortest_path,
)

from covplan._paths import TOL
from covplan._types import Node
from covplan.planners._reach import reachable_nodes
from covplan.planners._tour import node_rank

__all__ = ["Model", "reduced_edges"]


class Model:
    """The MILP of one instance, with subtour (GSEC) and conflict cuts added lazily."""

    def __init__(
        self,
        G: nx.Graph,
        base: Node,
        nodes: list[Node],
        edges: list[tuple[Node, Node]],
        energy: list[float],
        budget: float,
        battery: float,
        objective: str,
        P: float,
        U: float,
        d_from: dict[Node, float],
        d_to: dict[Node, float],
        end: Node | None = None,
    ) -> None:
        #: index of the virtual edge end -> base of a one-way flight (None: closed)
        self.virtual: int | None = None
        if end is not None and end != base:
            edges, energy = [*edges, (end, base)], [*energy, 0.0]
            self.virtual = len(edges) - 1
        self.G, self.nodes, self.edges, self.budget = G, nodes, edges, budget
        self.directed = G.is_directed()
        self.idx = {v: i for i, v in enumerate(nodes)}
        self.b = self.idx[base]
        n, m = len(nodes), len(edges)
        self.n, self.m = n, m
        self.eu = np.array([self.idx[u] for u, _ in edges], dtype=np.int64)
        self.ev = np.array([self.idx[v] for _, v in edges], dtype=np.int64)
        self.en = np.array(energy, dtype=float)
        self.imp = np.array([float(G.nodes[v]["importance"]) for v in nodes])
        self.objective, self.P, self.U, self.battery = objective, P, U, battery
        self.real = np.ones(m, dtype=bool)  # the edges of G (all but the virtual one)
        if self.virtual is not None:
            self.real[self.virtual] = False
        positive = self.en[self.real & (self.en > 0)]
        e_min = float(positive.min()) if positive.size else 0.0
        max_moves = math.floor(budget / e_min + 1e-9) if e_min > 0 else None
        self.ub_x = float(n) if self.directed else 2.0
        self.cap = n - 1
        if max_moves is not None:
            # a closed walk of k moves visits at most k nodes, a one-way walk k + 1
            last = 1 if self.virtual is None else 0
            self.cap = max(1, min(n - 1, max_moves - last))
            self.ub_x = min(self.ub_x, float(max(1, max_moves)))
        self.nz = 0 if self.directed else n
        self.nvar = m + n + self.nz
        # a cut: (key, columns, values, lower, upper); keys of the cuts in the model
        self.cuts: list[tuple[Any, np.ndarray, np.ndarray, float, float]] = []
        self._cut_keys: set[Any] = set()
        self._age: list[int] = []
        self.cuts_added = 0  # every cut ever added (the model keeps only some)
        self.cutoff: float | None = None
        self.dfrom = np.array([d_from[v] for v in nodes], dtype=float)
        self.dto = np.array([d_to[v] for v in nodes], dtype=float)
        self.nbr: list[list[int]] = [[] for _ in range(n)]
        for a, b in zip(self.eu.tolist(), self.ev.tolist(), strict=True):
            self.nbr[a].append(b)
            self.nbr[b].append(a)
        self._static()
        self.conflict = self._conflict_matrix()
        self._radius_cuts()

    # ------------------------------------------------------------------ model
    def _static(self) -> None:
        n, m, ox, oy, oz = self.n, self.m, 0, self.m, self.m + self.n
        ar, nr = np.arange(m), np.arange(n)
        ones = np.ones(m)
        R, C, V, lo, hi = [], [], [], [], []
        r0 = 0
        if self.directed:  # out - in = 0
            R += [self.eu, self.ev]
            C += [ox + ar, ox + ar]
            V += [ones, -ones]
        else:  # deg - 2 z = 0
            R += [self.eu, self.ev, nr]
            C += [ox + ar, ox + ar, oz + nr]
            V += [ones, ones, -2 * np.ones(n)]
        lo.append(np.zeros(n))
        hi.append(np.zeros(n))
        r0 += n
        # a visited node is entered: deg - 2 y >= 0 (out - y >= 0); not at the base
        k = 1.0 if self.directed else 2.0
        if self.directed:
            R += [r0 + self.eu, r0 + nr]
            C += [ox + ar, oy + nr]
            V += [ones, -k * np.ones(n)]
        else:
            R += [r0 + self.eu, r0 + self.ev, r0 + nr]
            C += [ox + ar, ox + ar, oy + nr]
            V += [ones, ones, -k * np.ones(n)]
        lo_deg = np.zeros(n)
        lo_deg[self.b] = -np.inf
        lo.append(lo_deg)
        hi.append(np.full(n, np.inf))
        r0 += n
        R.append(np.full(m, r0))
        C.append(ox + ar)
        V.append(self.en)
        lo.append(np.array([-np.inf]))
        hi.append(np.array([self.budget]))
        r0 += 1
        R.append(np.full(n, r0))
        C.append(oy + nr)
        V.append(np.ones(n))
        lo.append(np.array([-np.inf]))
        hi.append(np.array([self.cap + 1.0]))
        r0 += 1
        self.A0 = coo_array(
            (np.concatenate(V), (np.concatenate(R), np.concatenate(C))), shape=(r0, self.nvar)
        ).tocsr()
        self.lo0, self.hi0 = np.concatenate(lo), np.concatenate(hi)
        lbv = np.zeros(self.nvar)
        ubv = np.full(self.nvar, np.inf)
        ubv[:m] = self.ub_x
        ubv[oy : oy + n] = 1.0
        if self.objective == "reward":  # visiting a node of no importance earns nothing
            worthless = np.flatnonzero(self.imp <= 0)
            ubv[oy + worthless[worthless != self.b]] = 0.0
        lbv[oy + self.b] = 1.0
        if self.virtual is not None:  # the virtual edge closes the walk once
            lbv[self.virtual] = ubv[self.virtual] = 1.0
        self.bounds = Bounds(lbv, ubv)
        c = np.zeros(self.nvar)
        if self.objective == "reward":
            c[oy : oy + n] = -self.imp
            self.K = 0.0
        else:
            c[oy : oy + n] = -(self.imp + self.P)
            c[:m] = self.P - self.U * self.en
            self.K = -self.U * self.battery
        self.c = c

    def sizes(self) -> dict[str, int]:
        return {
            "nodes": self.n,
            "edges": self.m,
            "variables": self.nvar,
            "cuts": len(self.cuts),
            "cuts_added": self.cuts_added,
        }

    def constraints(self) -> LinearConstraint:
        cuts = [c[1:] for c in self.cuts]
        if self.cutoff is not None:  # score >= cutoff  <=>  c.v <= K - cutoff
            nzc = np.flatnonzero(self.c)
            cuts.append((nzc, self.c[nzc], -np.inf, self.K - self.cutoff))
        if not cuts:
            return LinearConstraint(self.A0, self.lo0, self.hi0)
        r = np.concatenate([np.full(len(cc), i) for i, (cc, _, _, _) in enumerate(cuts)])
        cc = np.concatenate([cc for cc, _, _, _ in cuts])
        vv = np.concatenate([vv for _, vv, _, _ in cuts])
        A1 = coo_array((vv, (r, cc)), shape=(len(cuts), self.nvar)).tocsr()
        A = vstack([self.A0, A1]).tocsr()
        lo = np.concatenate([self.lo0, [c[2] for c in cuts]])
        hi = np.concatenate([self.hi0, [c[3] for c in cuts]])
        return LinearConstraint(A, lo, hi)

    def flow_block(self) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray]:
        """Rows linking flow variables (appended after the others) to x and y."""
        n, m, nv = self.n, self.m, self.nvar
        if self.directed:
            tails, heads, fedge = self.eu, self.ev, np.arange(m)
        else:
            tails = np.concatenate([self.eu, self.ev])
            heads = np.concatenate([self.ev, self.eu])
            fedge = np.concatenate([np.arange(m), np.arange(m)])
        nf = len(tails)
        fa = np.arange(nf)
        # conservation at non-base nodes: in - out - y = 0
        R = [heads, tails, np.arange(n)]
        C = [nv + fa, nv + fa, m + np.arange(n)]
        V = [np.ones(nf), -np.ones(nf), -np.ones(n)]
        keep_rows = np.arange(n) != self.b
        Rc, Cc, Vc = np.concatenate(R), np.concatenate(C), np.concatenate(V)
        ok = Rc != self.b
        remap = np.cumsum(keep_rows) - 1
        Rc = remap[Rc[ok]]
        Cc, Vc = Cc[ok], Vc[ok]
        r1 = n - 1
        # capacity: f - cap x <= 0, where routing the flow along the walk needs no more
        # than the valued nodes left and the first arrivals the energy after the tail allows
        capa = self._flow_caps(tails)
        R2 = np.concatenate([r1 + fa, r1 + fa])
        C2 = np.concatenate([nv + fa, fedge])
        V2 = np.concatenate([np.ones(nf), -capa])
        A = coo_array(
            (np.concatenate([Vc, V2]), (np.concatenate([Rc, R2]), np.concatenate([Cc, C2]))),
            shape=(r1 + nf, nv + nf),
        )
        lo = np.concatenate([np.zeros(r1), np.full(nf, -np.inf)])
        hi = np.zeros(r1 + nf)
        return A, lo, hi, capa

    def _flow_caps(self, tails: np.ndarray) -> np.ndarray:
        """Most flow an arc needs: first visits to valued nodes after leaving its tail."""
        valued = int(np.count_nonzero(self.bounds.ub[self.m : self.m + self.n] > 0)) - 1
        capa = np.full(len(tails), float(max(1, min(self.cap, valued))))
        en = self.en[self.real]
        positive = en[en > 0]
        if positive.size and not np.any(en <= 0):
            # after the tail, at most (budget - d_from) / e_min arrivals, the last one home
            # (a one-way walk's last arrival is at its end, which may need the flow)
            last = 1 if self.virtual is None else 0
            left = np.floor((self.budget - self.dfrom[tails]) / positive.min() + 1e-9) - last
            capa = np.minimum(capa, np.maximum(left, 0.0))
        if self.virtual is not None:  # the real walk carries the flow: none on the virtual edge
            capa = np.where(np.concatenate([self.real] * (len(tails) // self.m)), capa, 0.0)
        return capa

    # ------------------------------------------------------------------ cuts
    def _add_cut(self, key: Any, cols: np.ndarray, vals: np.ndarray, lo: float, hi: float) -> bool:
        if key in self._cut_keys:
            return False
        self._cut_keys.add(key)
        self.cuts.append((key, cols, vals, lo, hi))
        self._age.append(0)
        self.cuts_added += 1
        return True

    def _add_gsec(self, S: np.ndarray, w: int) -> bool:
        """Subtour cut ``x(δ(S)) >= 2 y_w`` (DiGraph: arcs into S ``>= y_w``); base not in S."""
        inS = np.zeros(self.n, dtype=bool)
        inS[S] = True
        if self.directed:
            cross = np.flatnonzero(~inS[self.eu] & inS[self.ev])
            k = 1.0
        else:
            cross = np.flatnonzero(inS[self.eu] != inS[self.ev])
            k = 2.0
        cols = np.concatenate([cross, [self.m + w]])
        vals = np.concatenate([np.ones(len(cross)), [-k]])
        return self._add_cut(("g", w, tuple(cross.tolist())), cols, vals, 0.0, np.inf)

    def _conflict_matrix(self) -> np.ndarray | None:
        """``C[u, v]``: no closed walk within the budget visits both ``u`` and ``v``.

        From all-pairs distances in the reduced graph (every fitting walk lies in
        it); skipped on models of more than 2000 nodes.
        """
        n = self.n
        if n > 2000 or n < 3:
            return None
        lim = self.budget + TOL * max(1.0, self.budget)
        # zero-energy edges get a negligible weight so that the sparse graph keeps them
        w = np.where(self.en > 0, self.en, 1e-12 * lim / n)
        r = self.real
        W = csr_array((w[r], (self.eu[r], self.ev[r])), shape=(n, n))
        D = shortest_path(W, directed=self.directed)
        tour = self.dfrom[:, None] + D + self.dto[None, :]  # b -> u -> v -> b (or end)
        if self.directed or self.virtual is not None:
            tour = np.minimum(tour, tour.T)
        C = tour > lim
        np.fill_diagonal(C, False)
        C[self.b, :] = C[:, self.b] = False
        return C

    def _radius_cuts(self) -> None:
        """At most ``1 + (budget - κ) / ε`` distinct nodes of a far set ``R``.

        For ``R`` = the nodes at least ``ρ`` from the base (both ways), a walk
        visiting ``k >= 1`` nodes of ``R`` spends ``min_R d_from`` to arrive, at
        least ``ε`` (the least energy of an edge at ``R``) on each of the other
        ``k - 1`` first arrivals, and ``min_R d_to`` to get home. Unlike
        subtour cuts these bound the *count* of far visits, which the LP
        otherwise inflates by spreading a longer walk thinly (``x = y = 1/2``).
        """
        d = np.minimum(self.dfrom, self.dto)
        positive = self.en > 0
        for rho in np.unique(d[d > 0]):
            inR = d >= rho
            R = np.flatnonzero(inR)
            at_r = inR[self.eu] | inR[self.ev]
            if not at_r.any() or np.any(at_r & ~positive):
                continue  # no move into R, or a free one: no count bound
            eps = float(self.en[at_r].min())
            kappa = float(self.dfrom[R].min() + self.dto[R].min())
            rhs = 1.0 + math.floor((self.budget - kappa) / eps + 1e-9)
            if rhs < np.count_nonzero(self.bounds.ub[self.m + R] > 0):
                self._add_cut(("r", float(rho)), self.m + R, np.ones(len(R)), -np.inf, rhs)

    def _components(self, xs: np.ndarray, eps: float) -> np.ndarray:
        """Component of every node in the support ``xs > eps`` (labels from scipy)."""
        used = xs > eps
        adj = coo_array(
            (np.ones(int(used.sum())), (self.eu[used], self.ev[used])), shape=(self.n, self.n)
        )
        return connected_components(adj, directed=True, connection="weak")[1]

    def _separate_components(
        self, xs: np.ndarray, ys: np.ndarray, eps: float, shells: int = 3
    ) -> int:
        """Subtour cuts for each component of the support that misses the base.

        For every valued node of the component ``S``, and again for ``S`` grown
        by one to ``shells`` rings of neighbours (so that the next LP cannot just
        move the component one step or join it by a thin path).
        """
        comp = self._components(xs, eps)
        added = 0
        broot = comp[self.b]
        for root in np.unique(comp):
            if root == broot:
                continue
            inS = comp == root
            if ys[inS].max() <= eps:
                continue
            for _ in range(shells + 1):
                S = np.flatnonzero(inS)
                ws = S[ys[S] > eps]
                for w in ws[np.argsort(-ys[ws], kind="stable")]:
                    added += self._add_gsec(S, int(w))
                grown = inS.copy()
                for v in S:
                    grown[self.nbr[v]] = True
                if grown[self.b] or grown.all():
                    break
                inS = grown
        return added

    def _separate_flow(self, xs: np.ndarray, ys: np.ndarray, eps: float) -> int:
        """Subtour cuts from minimum cuts between the base and each valued node."""
        scale = 1e6
        used = np.flatnonzero(xs > eps)
        capv = np.rint(xs[used] * scale).astype(np.int64)
        if self.directed:
            rr, cc, vv = self.eu[used], self.ev[used], capv
        else:
            rr = np.concatenate([self.eu[used], self.ev[used]])
            cc = np.concatenate([self.ev[used], self.eu[used]])
            vv = np.concatenate([capv, capv])
        graph = csr_array((vv, (rr, cc)), shape=(self.n, self.n))
        graph.sum_duplicates()
        graph = csr_array(graph.astype(np.int32)) if vv.max(initial=0) < 2**31 else graph
        k = 1.0 if self.directed else 2.0
        done = np.zeros(self.n, dtype=bool)
        added = 0
        order = np.argsort(-ys, kind="stable")
        for v in order:
            if ys[v] <= 1e-3 or v == self.b or done[v] or added >= 60:
                continue
            res = maximum_flow(graph, self.b, int(v))
            if res.flow_value >= (k * ys[v] - 1e-4) * scale:
                continue
            resid = graph - res.flow
            resid.data[resid.data < 0] = 0
            resid.eliminate_zeros()
            reach = breadth_first_order(resid, self.b, directed=True, return_predecessors=False)
            inS = np.ones(self.n, dtype=bool)
            inS[reach] = False
            S = np.flatnonzero(inS)
            cut_val = res.flow_value / scale
            for w in S[k * ys[S] > cut_val + 1e-4]:
                done[w] = True
                added += self._add_gsec(S, int(w))
        return added

    def _separate_cliques(self, ys: np.ndarray, eps: float, most: int = 200) -> int:
        """``Σ_Q y <= 1`` for cliques ``Q`` of the conflict graph (pairwise unreachable together).

        Greedy from each positive node in decreasing ``y`` order, then lifted
        with every other node that conflicts with all of ``Q``. Cliques of three
        or more cut the LP's spread-out solutions (three nodes at ``y = 1/2``).
        """
        C = self.conflict
        if C is None:
            return 0
        order = [int(i) for i in np.argsort(-ys, kind="stable") if ys[i] > eps and i != self.b]
        added = 0
        for s in order:
            Q = [s]
            common = C[s].copy()
            total = ys[s]
            for v in order:
                if common[v]:
                    Q.append(v)
                    total += ys[v]
                    common &= C[v]
            if total <= 1 + 1e-4:
                continue
            Q.extend(np.flatnonzero(common).tolist())  # lifting (y = 0 now)
            Qa = np.array(sorted(Q))
            if self._add_cut(
                ("q", tuple(Qa.tolist())), self.m + Qa, np.ones(len(Qa)), -np.inf, 1.0
            ):
                added += 1
                if added >= most:
                    break
        return added

    def prune(self, x: np.ndarray, keep_age: int | None) -> None:
        """Drop cuts slack at ``x`` (for more than ``keep_age`` rounds; ``None``: now)."""
        kept, ages = [], []
        for cut, age in zip(self.cuts, self._age, strict=True):
            _, cols, vals, lo, hi = cut
            act = float(vals @ x[cols])
            tight = (np.isfinite(lo) and act - lo < 1e-6) or (np.isfinite(hi) and hi - act < 1e-6)
            age = 0 if tight else age + 1
            if tight or (keep_age is not None and age <= keep_age) or cut[0][0] == "r":
                kept.append(cut)
                ages.append(age)
        self.cuts, self._age = kept, ages
        self._cut_keys = {c[0] for c in kept}

    # ------------------------------------------------------------------ drivers' interface
    def separate(self, xs: np.ndarray, ys: np.ndarray, eps: float) -> int:
        """Add the cuts that ``(xs, ys)`` (an LP solution) violates; how many were new.

        Subtour cuts of the support's components that miss the base, subtour
        cuts from minimum cuts between the base and each valued node, then
        conflict cliques.
        """
        added = self._separate_components(xs, ys, eps)
        added += self._separate_flow(xs, ys, eps)
        added += self._separate_cliques(ys, eps)
        return added

    def separate_subtours(self, xs: np.ndarray, ys: np.ndarray, eps: float) -> int:
        """Add the subtour cuts of the components of ``xs > eps`` that miss the base."""
        return self._separate_components(xs, ys, eps)

    def disconnected(self, xs: np.ndarray, ys: np.ndarray) -> bool:
        """Whether the integral ``(xs, ys)`` visits a node cut off from the base."""
        comp = self._components(xs, 0.5)
        return bool(np.any((comp != comp[self.b]) & (ys > 0.5)))

    def stream_cuts(self, seen: Any) -> None:
        """Hand cuts over as they are found (an external pool): forget those held.

        From now on :meth:`take_cuts` returns each round's new cuts; ``seen``
        (a set-like of cut keys) remembers the keys of the cuts handed over.
        """
        self.cuts.clear()
        self._age.clear()
        self._cut_keys = seen

    def take_cuts(self, *, forget: bool) -> list[tuple[Any, np.ndarray, np.ndarray, float, float]]:
        """The cuts found since the last call, as ``(key, columns, values, lower, upper)``.

        With ``forget`` the keys of the cuts handed over are forgotten too, so
        that they may be found (and handed over) again.
        """
        new = list(self.cuts)
        self.cuts.clear()
        self._age.clear()
        if forget:
            self._cut_keys.clear()
        return new

    def incumbent(self, xs: np.ndarray) -> tuple[float, dict[tuple[Node, Node], int]]:
        xi = np.rint(xs[: self.m]).astype(int)
        comp = self._components(xi.astype(float), 0.5)
        inb = comp == comp[self.b]
        ks = [k for k in np.flatnonzero(xi > 0) if inb[self.eu[k]]]
        mult = {self.edges[k]: int(xi[k]) for k in ks if k != self.virtual}
        visited = np.flatnonzero(inb)
        reward = float(self.imp[visited].sum())
        if self.objective == "reward":
            return reward, mult
        moves = float(sum(xi[k] for k in ks))
        energy = float(sum(xi[k] * self.en[k] for k in ks))
        revisits = moves - len(visited) if moves else 0.0
        value = reward - self.P * revisits - self.U * (self.battery - energy)
        return value, mult


def reduced_edges(
    G: nx.Graph, base: Node, budget: float, end: Node | None = None
) -> tuple[dict[Node, float], dict[Node, float], dict[Node, int], list[Node], list, list[float]]:
    """The nodes and edges some walk ``base -> end`` within ``budget`` can use, in node-rank order.

    ``end=None``: a closed walk; ``d_to`` holds the distances to ``end``.
    """
    d_from, d_to = reachable_nodes(G, base, budget, end)
    rank = node_rank(d_from)
    nodes = sorted(d_from, key=rank.__getitem__)
    directed = G.is_directed()
    lim = budget + TOL * max(1.0, budget)
    edges: list[tuple[Node, Node]] = []
    energy: list[float] = []
    for u, v, e in G.edges(data="energy"):
        if u == v or u not in d_from or v not in d_from:
            continue
        e = float(e)
        if directed:
            fits = d_from[u] + e + d_to[v] <= lim
        else:
            fits = min(d_from[u] + d_to[v], d_from[v] + d_to[u]) + e <= lim
        if fits:
            if not directed and rank[u] > rank[v]:
                u, v = v, u
            edges.append((u, v))
            energy.append(e)
    order = sorted(range(len(edges)), key=lambda k: (rank[edges[k][0]], rank[edges[k][1]]))
    return (
        d_from,
        d_to,
        rank,
        nodes,
        [edges[k] for k in order],
        [energy[k] for k in order],
    )
