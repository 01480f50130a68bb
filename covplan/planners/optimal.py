"""``method="optimal"``: the exact optimum as a mixed-integer program (HiGHS via scipy).

The coverage problem — a closed walk from the base whose energy fits
``battery - reserve`` and that collects the importance of the distinct nodes it
visits — is solved exactly with :func:`scipy.optimize.milp`:

* ``x_e`` — how many times the walk uses edge ``e`` (integer, 0..2 on an
  undirected graph, where an optimal walk never needs an edge three times;
  on a DiGraph ``x_a`` counts arc ``a`` and is bounded by the number of
  nodes, since an optimal walk is a chain of shortest paths between first
  visits);
* ``y_v`` — node ``v`` is visited (binary, ``y_base = 1``);
* ``z_v`` — half the degree of ``v`` (integer), so that every degree is even
  (on a DiGraph: in-degree = out-degree);
* ``f_a`` — a single-commodity flow from the base that delivers one unit to
  every visited node along used edges (connectivity);
* ``Σ energy_e · x_e <= battery - reserve``.

Preprocessing drops every node ``v`` with ``dist(base, v) + dist(v, base) >
battery - reserve`` and every edge that no fitting closed walk can use, which
shrinks the model to the area within reach.

The objective is ``reward`` (default: Σ importance of visited nodes) or
``paper_score`` (``reward − revisit_penalty·revisits − unspent_penalty·unspent``,
linear in ``x`` and ``y`` because ``revisits = moves − distinct cells``).
The walk is rebuilt from ``x`` by :func:`covplan.planners._tour.euler_walk`
and scored by :func:`covplan.evaluate`; the solver's value is only recorded.

``solver="scip"`` (optional, ``pip install 'covplan[scip]'``) solves the same
model by branch-and-cut in SCIP, with the cuts separated at every node of the
tree instead of only at the root (:mod:`covplan.planners._scip`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Hashable
from typing import Any

import networkx as nx
import numpy as np
from scipy.optimize import Bounds, LinearConstraint, milp
from scipy.sparse import coo_array, csr_array, hstack, vstack
from scipy.sparse.csgraph import breadth_first_order, maximum_flow, shortest_path

from covplan._errors import CovplanInputError
from covplan._paths import TOL
from covplan.metrics import Metrics
from covplan.plan import Plan, make_plan
from covplan.planners import _scip
from covplan.planners._reach import reachable_nodes
from covplan.planners._tour import euler_walk, node_rank
from covplan.planners.lookahead import plan_lookahead

__all__ = ["plan_optimal", "reachable_nodes"]

Node = Hashable

_OBJECTIVES = ("reward", "paper_score")
_SOLVERS = ("highs", "scip")


def _check_params(
    objective: Any, time_limit: Any, mip_gap: Any, solver: Any = "highs"
) -> tuple[str, float | None, float]:
    if solver not in _SOLVERS:
        msg = f"solver={solver!r} is not known; choose one of {list(_SOLVERS)}"
        raise CovplanInputError(msg)
    if solver == "scip":
        _scip.require()
    if objective not in _OBJECTIVES:
        msg = f"objective={objective!r} is not known; choose one of {list(_OBJECTIVES)}"
        raise CovplanInputError(msg)
    if time_limit is not None:
        ok = isinstance(time_limit, int | float) and not isinstance(time_limit, bool)
        if not ok or not math.isfinite(time_limit) or time_limit <= 0:
            msg = (
                f"time_limit={time_limit!r} must be a number of seconds > 0 (or None for no limit)"
            )
            raise CovplanInputError(msg)
        time_limit = float(time_limit)
    ok = isinstance(mip_gap, int | float) and not isinstance(mip_gap, bool)
    if not ok or not math.isfinite(mip_gap) or not 0 <= mip_gap < 1:
        msg = f"mip_gap={mip_gap!r} must be a relative gap in [0, 1), e.g. 1e-6"
        raise CovplanInputError(msg)
    return objective, time_limit, float(mip_gap)


def _score(m: Metrics, objective: str) -> float:
    return m.reward if objective == "reward" else m.paper_score


class _Model:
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
    ) -> None:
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
        positive = self.en[self.en > 0]
        e_min = float(positive.min()) if positive.size else 0.0
        max_moves = math.floor(budget / e_min + 1e-9) if e_min > 0 else None
        self.ub_x = float(n) if self.directed else 2.0
        self.cap = n - 1
        if max_moves is not None:
            self.cap = max(1, min(n - 1, max_moves - 1))
            self.ub_x = min(self.ub_x, float(max(1, max_moves)))
        self.nz = 0 if self.directed else n
        self.nvar = m + n + self.nz
        # a cut: (key, columns, values, lower, upper); keys of the cuts in the model
        self.cuts: list[tuple[Any, np.ndarray, np.ndarray, float, float]] = []
        self._cut_keys: set[Any] = set()
        self._age: list[int] = []
        self.cuts_added = 0  # every cut ever added (the model keeps only some)
        self.cutoff: float | None = None
        self.debug = False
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

    def _constraints(self) -> LinearConstraint:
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

    def _flow_block(self) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray]:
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
        positive = self.en[self.en > 0]
        if positive.size and not np.any(self.en <= 0):
            # after the tail, at most (budget - d_from) / e_min arrivals, the last one home
            left = np.floor((self.budget - self.dfrom[tails]) / positive.min() + 1e-9) - 1
            capa = np.minimum(capa, np.maximum(left, 0.0))
        return capa

    def _run(self, integral: bool, time_left: float | None, gap: float) -> Any:
        cons = self._constraints()
        c, bounds = self.c, self.bounds
        nvar = self.nvar
        if integral:
            Af, lof, hif, capa = self._flow_block()
            nf = Af.shape[1] - nvar
            A = vstack([hstack([cons.A, coo_array((cons.A.shape[0], nf))]), Af]).tocsr()
            cons = LinearConstraint(
                A, np.concatenate([cons.lb, lof]), np.concatenate([cons.ub, hif])
            )
            c = np.concatenate([c, np.zeros(nf)])
            bounds = Bounds(
                np.concatenate([bounds.lb, np.zeros(nf)]),
                np.concatenate([bounds.ub, capa]),
            )
            nvar += nf
        integrality = np.zeros(nvar)
        if integral:
            integrality[: self.nvar] = 1
        opts: dict[str, Any] = {"disp": False, "presolve": True}
        if integral:
            opts["mip_rel_gap"] = gap
        if time_left is not None:
            opts["time_limit"] = max(time_left, 0.05)
        return milp(c, integrality=integrality, bounds=bounds, constraints=cons, options=opts)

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
        W = csr_array((w, (self.eu, self.ev)), shape=(n, n))
        D = shortest_path(W, directed=self.directed)
        tour = self.dfrom[:, None] + D + self.dto[None, :]  # b -> u -> v -> b
        if self.directed:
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
        parent = np.arange(self.n)

        def find(a: int) -> int:
            while parent[a] != a:
                parent[a] = parent[parent[a]]
                a = parent[a]
            return a

        for k in np.flatnonzero(xs > eps):
            a, b = find(int(self.eu[k])), find(int(self.ev[k]))
            if a != b:
                parent[max(a, b)] = min(a, b)
        return np.array([find(i) for i in range(self.n)])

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

    def _prune(self, x: np.ndarray, keep_age: int | None) -> None:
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

    # ------------------------------------------------------------------ solve
    def _incumbent(self, xs: np.ndarray) -> tuple[float, dict[tuple[Node, Node], int]]:
        xi = np.rint(xs[: self.m]).astype(int)
        comp = self._components(xi.astype(float), 0.5)
        inb = comp == comp[self.b]
        ks = [k for k in np.flatnonzero(xi > 0) if inb[self.eu[k]]]
        mult = {self.edges[k]: int(xi[k]) for k in ks}
        visited = np.flatnonzero(inb)
        reward = float(self.imp[visited].sum())
        if self.objective == "reward":
            return reward, mult
        moves = float(sum(xi[k] for k in ks))
        energy = float(sum(xi[k] * self.en[k] for k in ks))
        revisits = moves - len(visited) if moves else 0.0
        value = reward - self.P * revisits - self.U * (self.battery - energy)
        return value, mult

    def solve(self, deadline: float | None, gap: float) -> tuple:
        """Cut loop: LP rounds at the root, then MILP rounds until connected."""
        eps = 1e-6
        rounds = 0
        lp_deadline = None
        if deadline is not None:
            lp_deadline = time.perf_counter() + 0.4 * (deadline - time.perf_counter())
        lp_bound = None
        history: list[float] = []
        x_last = None
        for _ in range(400):
            if rounds and lp_deadline is not None and time.perf_counter() > lp_deadline:
                break
            left = None if lp_deadline is None else lp_deadline - time.perf_counter()
            if not rounds and left is not None:
                left = max(left, 1.0)  # the root LP always runs: it gives the bound
            res = self._run(False, left, gap)
            rounds += 1
            if res.status == 2 and self.cutoff is not None:
                return "cutoff", None, None, None, rounds
            if res.x is None or res.status != 0:
                break
            lp_bound = -float(res.fun) + self.K
            history.append(lp_bound)
            if self.debug:
                print("LP", rounds, lp_bound, len(self.cuts))
            if len(history) > 8:  # stalled: little progress in 8 rounds (vs the gap to close)
                left_gap = abs(lp_bound) if self.cutoff is None else lp_bound - self.cutoff
                if history[-9] - lp_bound <= max(1e-6 * abs(lp_bound), 0.01 * left_gap):
                    break
            x_last = res.x
            xs, ys = res.x[: self.m], res.x[self.m : self.m + self.n]
            added = self._separate_components(xs, ys, eps)
            added += self._separate_flow(xs, ys, eps)
            added += self._separate_cliques(ys, eps)
            if not added:
                break
            if len(self.cuts) > 4 * self.n:  # keep the LP small: drop long-slack cuts
                self._prune(res.x, keep_age=5)
        if x_last is not None:  # the MILP gets the cuts that bind (or were just added)
            self._prune(x_last, keep_age=None)
        best_val, best_mult = -math.inf, None
        bound = lp_bound
        if bound is None and self.objective == "reward":  # at most cap + 1 distinct nodes
            bound = float(np.sort(self.imp)[::-1][: self.cap + 1].sum())
        status = "time_limit"
        solver_value = None
        while True:
            left = None if deadline is None else deadline - time.perf_counter()
            res = self._run(True, left, gap)
            rounds += 1
            db = getattr(res, "mip_dual_bound", None)
            if db is not None and np.isfinite(db):
                bound = -float(db) + self.K if bound is None else min(bound, -float(db) + self.K)
            if res.status == 2 and self.cutoff is not None:
                status = "cutoff" if best_mult is None else "optimal"
                break
            if res.x is None:
                status = "time_limit" if res.status == 1 else f"solver_status_{res.status}"
                break
            value, mult = self._incumbent(res.x)
            if value > best_val:
                best_val, best_mult = value, mult
            xs, ys = res.x[: self.m], np.rint(res.x[self.m : self.m + self.n])
            added = self._separate_components(np.rint(xs), ys, 0.5)
            if res.status != 0:
                status = "time_limit" if res.status == 1 else f"solver_status_{res.status}"
                break
            if not added:
                status = "optimal"
                solver_value = -float(res.fun) + self.K
                bound = solver_value if bound is None else min(bound, max(solver_value, best_val))
                break
            if deadline is not None and time.perf_counter() >= deadline:
                status = "time_limit"
                break
        return status, bound, solver_value, best_mult, rounds


def _reduced_edges(
    G: nx.Graph, base: Node, budget: float
) -> tuple[dict[Node, float], dict[Node, float], dict[Node, int], list[Node], list, list[float]]:
    """The nodes and edges some closed walk within ``budget`` can use, in node-rank order."""
    d_from, d_to = reachable_nodes(G, base, budget)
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


def plan_optimal(
    G: nx.Graph,
    base: Node,
    battery: float,
    *,
    reserve: float = 0.0,
    objective: str = "reward",
    time_limit: float | None = 60.0,
    mip_gap: float = 1e-6,
    revisit_penalty: float = 100.0,
    unspent_penalty: float = 1.0,
    solver: str = "highs",
) -> Plan:
    """The optimal closed walk from ``base`` (MILP, HiGHS or SCIP), or the best found in time.

    Parameters
    ----------
    G
        Graph with node ``importance`` and edge ``energy`` (any networkx
        Graph or DiGraph; validated by :func:`covplan.plan_coverage`).
    base
        Start and end node.
    battery
        Starting battery (units of ``energy``).
    reserve
        Energy that must remain at landing.
    objective
        ``"reward"`` (Σ importance of distinct visited nodes) or
        ``"paper_score"`` (the paper's Fig. 7 score with ``revisit_penalty``
        and ``unspent_penalty``).
    time_limit
        Wall-clock seconds for the whole solve (``None``: no limit), counted
        from the call: the ``lookahead`` run that gives the cutoff, then with
        HiGHS the root cut loop (at most 40 % of what is left) and the MILP,
        with SCIP its branch-and-cut. When it runs
        out, the best plan so far comes back with ``status="time_limit"`` and
        its gap. The ``lookahead`` run and the first LP always finish, so a
        limit shorter than they take is exceeded by their time.
    mip_gap
        Relative optimality gap at which the solver stops and reports "optimal".
    revisit_penalty, unspent_penalty
        Penalties of ``paper_score`` (also used to score the plan).
    solver
        ``"highs"`` (default: HiGHS through :func:`scipy.optimize.milp`,
        nothing to install; the cuts are found at the root, then HiGHS
        branches on a fixed model) or ``"scip"`` (SCIP through PySCIPOpt,
        ``pip install 'covplan[scip]'``: the same cuts are separated at every
        node of the search tree, which proves instances with a loose LP bound
        many times faster; see ``docs/benchmarks.md``). Both return the same
        optimum value; among equally good walks they may pick different ones.

    Returns
    -------
    Plan
        ``plan.targets`` are the valuable nodes of the walk in visiting order
        (or the heuristic's targets when its walk is returned); ``plan.info``
        holds ``status`` (``"optimal"``, ``"time_limit"`` or
        ``"trivial"`` when nothing is within reach), ``objective``, ``value``
        (the plan's evaluated objective), ``bound`` (the solver's best bound),
        ``gap`` (``(bound - value) / max(1, |bound|)``), ``solver_value``,
        ``model`` sizes, ``seconds``, and ``source`` (``"milp"``, or
        ``"lookahead"`` when the solver found no incumbent or a worse one
        than the heuristic within the time limit).

    Raises
    ------
    CovplanInputError
        Unknown ``objective`` or ``solver``, bad ``time_limit`` or
        ``mip_gap``; ``solver="scip"`` without PySCIPOpt installed.

    Examples
    --------
    >>> from covplan.grid import grid_from_shape
    >>> from covplan.importance import set_importance
    >>> G = set_importance(grid_from_shape(2, 3), [[0, 5, 1], [1, 0, 9]])
    >>> p = plan_optimal(G, (0, 0), 6)
    >>> p.metrics.reward, p.info["status"]
    (16.0, 'optimal')
    >>> p.walk
    ((0, 0), (1, 0), (1, 1), (1, 2), (0, 2), (0, 1), (0, 0))
    """
    return optimal_with_heuristic(
        G,
        base,
        battery,
        reserve=reserve,
        objective=objective,
        time_limit=time_limit,
        mip_gap=mip_gap,
        revisit_penalty=revisit_penalty,
        unspent_penalty=unspent_penalty,
        solver=solver,
    )


def optimal_with_heuristic(
    G: nx.Graph,
    base: Node,
    battery: float,
    *,
    reserve: float = 0.0,
    objective: str = "reward",
    time_limit: float | None = 60.0,
    mip_gap: float = 1e-6,
    revisit_penalty: float = 100.0,
    unspent_penalty: float = 1.0,
    solver: str = "highs",
    heuristic: Callable[[], Plan] | None = None,
) -> Plan:
    """:func:`plan_optimal`, with the ``lookahead`` plan that gives the cutoff from ``heuristic``.

    ``heuristic()`` must return ``plan_lookahead(G, base, battery,
    reserve=reserve)`` (default parameters); it is called at most once, when
    the model is not trivial. ``method="auto"`` passes a memoised call so that
    its fallback reuses the same plan instead of computing it again.
    """
    objective, time_limit, mip_gap = _check_params(objective, time_limit, mip_gap, solver)
    t0 = time.perf_counter()
    params = {
        "objective": objective,
        "time_limit": time_limit,
        "mip_gap": mip_gap,
        "revisit_penalty": revisit_penalty,
        "unspent_penalty": unspent_penalty,
        "solver": solver,
    }
    scoring = {"revisit_penalty": revisit_penalty, "unspent_penalty": unspent_penalty}
    budget = battery - reserve
    d_from, d_to, rank, nodes, edges, energy = _reduced_edges(G, base, budget)

    def scored(walk: list[Node], targets: Any = (), info: Any = None) -> Plan:
        """The walk as a plan of this call (its parameters, scored with its penalties)."""
        return make_plan(
            G,
            walk,
            battery=battery,
            reserve=reserve,
            method="optimal",
            params=params,
            targets=targets,
            info=info,
            scoring=scoring,
        )

    trivial = scored([base])
    if not edges:
        info = {
            "status": "trivial",
            "objective": objective,
            "value": _score(trivial.metrics, objective),
            "bound": _score(trivial.metrics, objective),
            "gap": 0.0,
            "solver_value": None,
            "model": {"nodes": len(nodes), "edges": 0},
            "seconds": time.perf_counter() - t0,
            "source": "trivial",
        }
        return scored([base], info=info)

    model = _Model(
        G,
        base,
        nodes,
        edges,
        energy,
        budget,
        battery,
        objective,
        float(revisit_penalty),
        float(unspent_penalty),
        d_from,
        d_to,
    )
    heur = heuristic() if heuristic else plan_lookahead(G, base, battery, reserve=reserve)
    heur = scored(list(heur.walk), heur.targets)
    h_val = _score(heur.metrics, objective)
    integral = bool(np.all(model.imp == np.rint(model.imp)))
    if objective == "paper_score":
        coef = np.concatenate(
            [[revisit_penalty, unspent_penalty * battery], model.en * unspent_penalty]
        )
        integral = integral and bool(np.all(coef == np.rint(coef)))
    delta = 1.0 - 1e-6 if integral else 1e-6 * max(1.0, abs(h_val))
    model.cutoff = h_val + delta
    deadline = None if time_limit is None else t0 + time_limit
    if solver == "scip":
        status, bound_val, solver_value, mult, rounds = _scip.solve(model, deadline, mip_gap)
    else:
        status, bound_val, solver_value, mult, rounds = model.solve(deadline, mip_gap)
    if status == "cutoff":  # nothing beats the heuristic by delta: it is optimal
        status = "optimal"
        bound_val = h_val if integral else h_val + delta
    seconds = time.perf_counter() - t0
    plan = None
    if mult is not None:
        walk = euler_walk(G, base, mult, rank)
        # targets: the valuable nodes in visiting order (so outbound/return legs mean something)
        valuable = [v for v in dict.fromkeys(walk) if v != base and G.nodes[v]["importance"] > 0]
        plan = scored(walk, valuable)
    model_info = model.sizes() | {"rounds": rounds}
    source = "milp"
    if plan is None or _score(heur.metrics, objective) >= _score(plan.metrics, objective):
        plan, source = heur, "lookahead"
    if _score(trivial.metrics, objective) > _score(plan.metrics, objective):
        plan, source = trivial, "trivial"
    value = _score(plan.metrics, objective)
    if status == "optimal" and bound_val is None:
        bound_val = solver_value
    if bound_val is not None:
        bound_val = max(bound_val, value)
    gap = None if bound_val is None else max(0.0, (bound_val - value) / max(1.0, abs(bound_val)))
    info = {
        "status": status,
        "objective": objective,
        "value": value,
        "bound": bound_val,
        "gap": gap,
        "solver_value": solver_value,
        "model": model_info,
        "seconds": seconds,
        "source": source,
    }
    return scored(list(plan.walk), plan.targets, info)
