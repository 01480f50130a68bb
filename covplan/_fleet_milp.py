"""The exact MILP of ``plan_fleet(..., method="optimal")``: one walk per vehicle, shared cover.

Interface (used by :mod:`covplan.fleet`): :func:`solve_fleet` ``(G, starts,
ends, budgets, *, solver, time_limit, mip_gap)`` returns one walk per vehicle
(from its start to its end) and the solve's diagnostics; :func:`model_size`
gives the size of the model without building it (the ``auto`` rule);
:func:`chained_bound` bounds a team of closed flights by one long flight per
base (the benchmark's upper bound).

The model, per vehicle ``k`` (start ``s_k``, end ``e_k``, budget ``B_k =
battery - reserve``), on the nodes ``v`` with ``d(s_k, v) + d(v, e_k) <= B_k``
and the edges some such walk can use (the single-flight MILP of
:mod:`covplan.planners._milp` written once per vehicle, with its flow
connectivity):

* ``x_ke`` — how many times walk ``k`` uses edge ``e`` (integer; at most 2 on
  an undirected graph, since removing two copies of an edge keeps the degrees'
  parity and the walk's nodes; on a DiGraph at most the number of nodes);
* ``z_kv`` — on an undirected graph, half of ``deg_k(v) - [v = s_k] - [v =
  e_k]`` (integer), so that every degree is even except at the two ends of an
  open walk; on a DiGraph ``out - in`` is 1 at ``s_k``, -1 at ``e_k`` and 0
  elsewhere (a closed walk when ``s_k = e_k``);
* ``w_kv`` — walk ``k`` visits ``v`` (binary; fixed to 1 at ``s_k`` and
  ``e_k``; fixed to 0 at nodes of no importance, which a walk may still pass
  through), with ``deg_k(v) >= 2 w_kv`` (a DiGraph: ``in_k(v) >= w_kv``);
* ``f_ka`` — a single-commodity flow from ``s_k`` along used edges
  (``f <= cap_k · x``) that delivers ``w_kv`` to every node: every visited
  node is connected to the start, so the used edges form one walk from
  ``s_k`` to ``e_k`` (Euler);
* ``Σ_e energy_e x_ke <= B_k``;
* ``y_v`` — the team covers ``v`` (binary), ``y_v <= Σ_k w_kv``: a cell seen
  by several walks counts once;
* identical vehicles (same start, end and budget) are ordered by energy
  (each at least the next identical one's), which removes their permutations;
* a walk of ``M`` moves (``M = floor(B_k / least edge energy)``) sees at most
  ``M`` cells (``M + 1`` when open): ``Σ_v w_kv <= M``.

The objective is **lexicographic**: first the most ``Σ importance_v y_v``
(the team reward; its dual bound is the proven bound), then, with the reward
held at that optimum, the least total energy ``Σ_k Σ_e energy_e x_ke``. The
second stage has :data:`ENERGY_SHARE` times the first's time (at least
:data:`ENERGY_MIN_SECONDS`, within ``time_limit``); its walks replace the
first stage's only when their least energy is proven, so that the plan does
not depend on how far a time-limited search got (``energy_status`` says
whether the energy is proven least).
Both are solved by HiGHS (:func:`scipy.optimize.milp`) or SCIP (PySCIPOpt)
on the same matrix. The walks are rebuilt from ``x`` by
:func:`covplan.planners._tour.euler_walk` (a used edge cut off from the start
— a cycle of no value the solver left in — is dropped).
"""

from __future__ import annotations

import math
import time
from typing import Any

import networkx as nx
import numpy as np
from scipy.optimize import Bounds, LinearConstraint, milp
from scipy.sparse import coo_array

from covplan._errors import InfeasibleError
from covplan._paths import TOL, distances_from, distances_to
from covplan._types import Node
from covplan.planners import _scip
from covplan.planners._tour import euler_walk, node_rank
from covplan.planners.optimal import _check_params as _check_optimal
from covplan.planners.optimal import plan_optimal

__all__ = [
    "ENERGY_MIN_SECONDS",
    "ENERGY_SHARE",
    "chained_bound",
    "check_params",
    "model_size",
    "solve_fleet",
]

#: The least-energy stage runs for at most ``ENERGY_SHARE`` times the reward
#: stage's seconds (at least :data:`ENERGY_MIN_SECONDS`), within the time limit.
ENERGY_SHARE = 2.0
#: See :data:`ENERGY_SHARE`.
ENERGY_MIN_SECONDS = 2.0


def _reach(
    G: nx.Graph, s: Node, e: Node, budget: float
) -> tuple[list[Node], list[tuple[Node, Node]], list[float]]:
    """Nodes and edges of the walks ``s -> e`` within ``budget`` (in a stable order)."""
    d_from = distances_from(G, s, cutoff=budget)
    if G.is_directed():
        d_to = distances_to(G, e, cutoff=budget)
    else:
        d_to = d_from if e == s else distances_from(G, e, cutoff=budget)
    lim = budget + TOL * max(1.0, budget)
    keep = {v for v in d_from if v in d_to and d_from[v] + d_to[v] <= lim}
    rank = node_rank(keep)
    nodes = sorted(keep, key=rank.__getitem__)
    edges, energy = [], []
    for u, v, en in G.edges(nodes, data="energy"):
        if u == v or u not in keep or v not in keep:
            continue
        en = float(en)
        if G.is_directed():
            fits = d_from[u] + en + d_to[v] <= lim
        else:
            fits = min(d_from[u] + d_to[v], d_from[v] + d_to[u]) + en <= lim
        if fits:
            if not G.is_directed() and rank[u] > rank[v]:
                u, v = v, u
            edges.append((u, v))
            energy.append(en)
    order = sorted(range(len(edges)), key=lambda i: (rank[edges[i][0]], rank[edges[i][1]]))
    return nodes, [edges[i] for i in order], [energy[i] for i in order]


def model_size(
    G: nx.Graph,
    starts: list[Node],
    ends: list[Node],
    budgets: list[float],
    *,
    most: int | None = None,
) -> dict[str, int]:
    """Nodes and edges within reach, summed over the vehicles (the model's size).

    With ``most``, the count stops at the first vehicle that takes the edges past it.
    """
    nodes = edges = 0
    for s, e, b in zip(starts, ends, budgets, strict=True):
        n, m, _ = _reach(G, s, e, b)
        nodes += len(n)
        edges += len(m)
        if most is not None and edges > most:
            break
    return {"vehicles": len(starts), "nodes": nodes, "edges": edges}


def check_params(solver: Any, time_limit: Any, mip_gap: Any) -> tuple[str, float | None, float]:
    """The solver (``"auto"`` resolved), time limit and gap, checked as ``optimal`` checks them."""
    _, time_limit, gap, solver = _check_optimal("reward", time_limit, mip_gap, solver)
    return solver, time_limit, gap


class _Rows:
    """Sparse rows ``lo <= a·v <= hi`` collected one at a time."""

    def __init__(self) -> None:
        self.r: list[int] = []
        self.c: list[int] = []
        self.v: list[float] = []
        self.lo: list[float] = []
        self.hi: list[float] = []

    def add(self, cols: list[int], vals: list[float], lo: float, hi: float) -> None:
        i = len(self.lo)
        self.r += [i] * len(cols)
        self.c += cols
        self.v += vals
        self.lo.append(lo)
        self.hi.append(hi)

    def matrix(self, nvar: int) -> tuple[Any, np.ndarray, np.ndarray]:
        A = coo_array((self.v, (self.r, self.c)), shape=(len(self.lo), nvar)).tocsr()
        return A, np.array(self.lo, dtype=float), np.array(self.hi, dtype=float)


class _FleetModel:
    """The variables and rows of the fleet MILP (see the module docstring)."""

    def __init__(
        self, G: nx.Graph, starts: list[Node], ends: list[Node], budgets: list[float]
    ) -> None:
        self.G, self.starts, self.ends = G, starts, ends
        directed = G.is_directed()
        self.lb: list[float] = []
        self.ub: list[float] = []
        self.integer: list[int] = []
        rows = _Rows()
        self.veh: list[dict[str, Any]] = []
        imp = {v: float(d) for v, d in G.nodes(data="importance")}
        cover: dict[Node, list[int]] = {}  # node -> the w columns of the vehicles reaching it
        energy_cols: list[tuple[list[int], list[float]]] = []
        for s, e, budget in zip(starts, ends, budgets, strict=True):
            nodes, edges, en = _reach(G, s, e, budget)
            if s not in nodes or e not in nodes:
                msg = (
                    f"no walk from {s!r} to {e!r} fits the battery minus reserve ({budget:g}); "
                    "give that vehicle more battery or an end closer to its base"
                )
                raise InfeasibleError(msg)
            idx = {v: i for i, v in enumerate(nodes)}
            n, m = len(nodes), len(edges)
            positive = [x for x in en if x > 0]
            moves = math.floor(budget / min(positive) + 1e-9) if positive else None
            ub_x = float(n) if directed else 2.0
            if moves is not None:
                ub_x = min(ub_x, float(max(1, moves)))
            xc = self._vars(m, 0.0, ub_x, True)
            zc = [] if directed else self._vars(n, 0.0, math.inf, True)
            wc = self._vars(n, 0.0, 1.0, True)
            ends_k = {s, e}
            for v, j in zip(nodes, wc, strict=True):
                if v in ends_k:
                    self.lb[j] = 1.0
                elif imp[v] <= 0:
                    self.ub[j] = 0.0
            eu = [idx[u] for u, _ in edges]
            ev = [idx[v] for _, v in edges]
            inc: list[list[tuple[int, float]]] = [[] for _ in range(n)]  # deg (Graph) / out-in
            into: list[list[int]] = [[] for _ in range(n)]
            for k, (a, b) in enumerate(zip(eu, ev, strict=True)):
                inc[a].append((xc[k], 1.0))
                inc[b].append((xc[k], 1.0 if not directed else -1.0))
                into[b].append(xc[k])
                if not directed:
                    into[a].append(xc[k])
            for i, v in enumerate(nodes):
                odd = float((v == s) + (v == e)) if s != e else 0.0
                cols = [c for c, _ in inc[i]]
                vals = [x for _, x in inc[i]]
                if directed:
                    rhs = float(v == s) - float(v == e) if s != e else 0.0
                    rows.add(cols, vals, rhs, rhs)
                else:
                    rows.add([*cols, zc[i]], [*vals, -2.0], odd, odd)
                if v not in ends_k and self.ub[wc[i]] > 0:  # entered when visited
                    k2 = 1.0 if directed else 2.0
                    rows.add([*into[i], wc[i]], [1.0] * len(into[i]) + [-k2], 0.0, math.inf)
            rows.add(xc, en, -math.inf, budget)
            if moves is not None:  # M moves see at most M cells (M + 1 when the walk is open)
                most = max(1, moves) + (1 if s != e else 0)
                live = [j for j in wc if self.ub[j] > 0]
                if most < len(live):
                    rows.add(live, [1.0] * len(live), -math.inf, float(most))
            energy_cols.append((xc, en))
            # the flow from s: in - out = w at every other node; f <= cap x
            valued = sum(1 for j in wc if self.ub[j] > 0) - 1
            cap = float(max(1, valued))
            if directed:
                arcs = [(eu[k], ev[k], xc[k]) for k in range(m)]
            else:
                arcs = [(eu[k], ev[k], xc[k]) for k in range(m)]
                arcs += [(ev[k], eu[k], xc[k]) for k in range(m)]
            fc = self._vars(len(arcs), 0.0, cap, False)
            flow_in: list[list[tuple[int, float]]] = [[] for _ in range(n)]
            for f, (a, b, x) in zip(fc, arcs, strict=True):
                flow_in[b].append((f, 1.0))
                flow_in[a].append((f, -1.0))
                rows.add([f, x], [1.0, -cap], -math.inf, 0.0)
            b0 = idx[s]
            for i in range(n):
                if i == b0:
                    continue
                cols = [c for c, _ in flow_in[i]] + [wc[i]]
                vals = [x for _, x in flow_in[i]] + [-1.0]
                rows.add(cols, vals, 0.0, 0.0)
            for v, j in zip(nodes, wc, strict=True):
                if self.ub[j] > 0:
                    cover.setdefault(v, []).append(j)
            self.veh.append({"nodes": nodes, "edges": edges, "x": xc, "w": wc, "en": en})
        # identical vehicles (same start, end, budget): each at least the next one's energy
        last: dict[tuple[Any, Any, float], int] = {}
        for k, key in enumerate(zip(starts, ends, budgets, strict=True)):
            if key in last:
                (x1, e1), (x2, e2) = energy_cols[last[key]], energy_cols[k]
                rows.add(x1 + x2, list(e1) + [-x for x in e2], 0.0, math.inf)
            last[key] = k
        self.cover = sorted(cover, key=node_rank(cover).__getitem__)
        self.yc = self._vars(len(self.cover), 0.0, 1.0, True)
        self.imp = np.array([imp[v] for v in self.cover], dtype=float)
        for v, j in zip(self.cover, self.yc, strict=True):
            if imp[v] <= 0:
                self.ub[j] = 0.0
            cols = cover[v]
            rows.add([j, *cols], [1.0] + [-1.0] * len(cols), -math.inf, 0.0)
        self.nvar = len(self.lb)
        self.A, self.lo, self.hi = rows.matrix(self.nvar)
        self.reward_c = np.zeros(self.nvar)
        self.reward_c[self.yc] = self.imp
        self.energy_c = np.zeros(self.nvar)
        for xc, en in energy_cols:
            self.energy_c[xc] = en

    def _vars(self, count: int, lo: float, hi: float, integer: bool) -> list[int]:
        first = len(self.lb)
        self.lb += [lo] * count
        self.ub += [hi] * count
        self.integer += [int(integer)] * count
        return list(range(first, first + count))

    def sizes(self) -> dict[str, int]:
        return {
            "vehicles": len(self.veh),
            "nodes": sum(len(v["nodes"]) for v in self.veh),
            "edges": sum(len(v["edges"]) for v in self.veh),
            "variables": self.nvar,
            "rows": int(self.A.shape[0]),
        }

    def walks(self, sol: np.ndarray) -> list[list[Node]]:
        """Each vehicle's walk from the integral solution ``sol``."""
        out = []
        for s, veh in zip(self.starts, self.veh, strict=True):
            mult = {}
            for k, c in enumerate(veh["x"]):
                t = int(np.rint(sol[c]))
                if t > 0:
                    mult[veh["edges"][k]] = t
            mult = _component_of(s, mult)
            out.append(euler_walk(self.G, s, mult, node_rank(veh["nodes"])))
        return out


def _component_of(s: Node, mult: dict[tuple[Node, Node], int]) -> dict[tuple[Node, Node], int]:
    """The used edges connected to ``s`` (a zero-value cycle elsewhere is dropped)."""
    H = nx.Graph()
    H.add_node(s)
    H.add_edges_from(mult)
    comp = nx.node_connected_component(H, s)
    return {e: t for e, t in mult.items() if e[0] in comp}


def _solve(
    model: _FleetModel,
    c: np.ndarray,
    extra: tuple[np.ndarray, float, float] | None,
    solver: str,
    time_left: float | None,
    gap: float,
) -> tuple[str, np.ndarray | None, float | None]:
    """Minimise ``c·v`` over the model (plus one ``extra`` row); status, solution, dual bound."""
    A, lo, hi = model.A, model.lo, model.hi
    if solver == "scip":
        return _solve_scip(model, c, extra, time_left, gap)
    if extra is not None:
        from scipy.sparse import vstack

        row, elo, ehi = extra
        A = vstack([A, coo_array(row.reshape(1, -1))]).tocsr()
        lo, hi = np.append(lo, elo), np.append(hi, ehi)
    opts: dict[str, Any] = {"disp": False, "presolve": True, "mip_rel_gap": gap}
    if time_left is not None:
        opts["time_limit"] = max(time_left, 0.05)
    res = milp(
        c,
        integrality=np.array(model.integer),
        bounds=Bounds(np.array(model.lb), np.array(model.ub)),
        constraints=LinearConstraint(A, lo, hi),
        options=opts,
    )
    db = getattr(res, "mip_dual_bound", None)
    bound = float(db) if db is not None and np.isfinite(db) else None
    if res.status == 0:
        return "optimal", res.x, float(res.fun) if bound is None else bound
    if res.status == 2:
        return "infeasible", None, None
    status = "time_limit" if res.status == 1 else f"solver_status_{res.status}"
    return status, res.x, bound


def _solve_scip(
    model: _FleetModel,
    c: np.ndarray,
    extra: tuple[np.ndarray, float, float] | None,
    time_left: float | None,
    gap: float,
) -> tuple[str, np.ndarray | None, float | None]:
    scip = _scip.require()
    S = scip.Model()
    S.hideOutput()
    S.setParam("randomization/randomseedshift", 0)
    if gap > 0:
        S.setParam("limits/gap", gap)
    V = [
        S.addVar(
            vtype="I" if model.integer[j] else "C",
            lb=model.lb[j],
            ub=None if math.isinf(model.ub[j]) else model.ub[j],
            obj=float(c[j]),
        )
        for j in range(model.nvar)
    ]
    A = model.A
    rows = [
        (A.indices[A.indptr[i] : A.indptr[i + 1]], A.data[A.indptr[i] : A.indptr[i + 1]], lo, hi)
        for i, (lo, hi) in enumerate(zip(model.lo, model.hi, strict=True))
    ]
    if extra is not None:
        row, elo, ehi = extra
        nz = np.flatnonzero(row)
        rows.append((nz, row[nz], elo, ehi))
    for cols, vals, lo, hi in rows:
        expr = scip.quicksum(float(v) * V[int(j)] for j, v in zip(cols, vals, strict=True))
        if lo == hi:
            S.addCons(expr == float(lo))
            continue
        if np.isfinite(lo):
            S.addCons(expr >= float(lo))
        if np.isfinite(hi):
            S.addCons(expr <= float(hi))
    S.setMinimize()
    if time_left is not None:
        S.setParam("limits/time", max(time_left, 0.05))
    S.optimize()
    st = S.getStatus()
    if st == "infeasible":
        return "infeasible", None, None
    sol = None
    if S.getNSols():
        best = S.getBestSol()
        sol = np.array([S.getSolVal(best, v) for v in V])
    bound = float(S.getDualbound())
    if st in ("optimal", "gaplimit"):
        return "optimal", sol, bound
    return ("time_limit" if st == "timelimit" else f"solver_status_{st}"), sol, bound


def solve_fleet(
    G: nx.Graph,
    starts: list[Node],
    ends: list[Node],
    budgets: list[float],
    *,
    solver: str,
    time_limit: float | None,
    mip_gap: float,
) -> tuple[list[list[Node]] | None, dict[str, Any]]:
    """The team's walks (``None`` when the solver found none in time) and the diagnostics.

    ``solver`` is ``"highs"`` or ``"scip"`` (already resolved). The
    diagnostics: ``status`` (``"optimal"`` when the reward is proven
    optimal, else ``"time_limit"``...), ``bound`` (the proven upper bound on
    the team reward), ``solver_reward``, ``energy_status`` (the second,
    least-energy stage: ``"optimal"``, ``"time_limit"``, or ``"skipped"``
    when the first did not finish), ``model`` sizes and ``seconds``.
    """
    t0 = time.perf_counter()
    deadline = None if time_limit is None else t0 + time_limit
    model = _FleetModel(G, starts, ends, budgets)
    status, sol, bound = _solve(model, -model.reward_c, None, solver, time_limit, mip_gap)
    if status == "infeasible":  # cannot happen: every walk may stay at its start
        msg = "the fleet MILP is infeasible; every vehicle's end must be reachable"
        raise InfeasibleError(msg)
    info: dict[str, Any] = {"status": status, "model": model.sizes()}
    info["bound"] = None if bound is None else -bound
    reward = None if sol is None else float(model.reward_c @ np.rint(sol))
    info["solver_reward"] = reward
    info["energy_status"] = "skipped"
    if status == "optimal" and reward is not None:
        first = time.perf_counter() - t0
        left = ENERGY_SHARE * max(first, ENERGY_MIN_SECONDS)
        if deadline is not None:
            left = min(left, deadline - time.perf_counter())
        floor = reward - 1e-7 * max(1.0, abs(reward))
        st2, sol2, _ = _solve(
            model, model.energy_c, (model.reward_c, floor, math.inf), solver, left, 0.0
        )
        info["energy_status"] = st2
        if st2 == "optimal" and sol2 is not None:  # only a proven one: deterministic
            r2 = float(model.reward_c @ np.rint(sol2))
            e1 = float(model.energy_c @ np.rint(sol))
            e2 = float(model.energy_c @ np.rint(sol2))
            if r2 >= reward - 1e-9 * max(1.0, abs(reward)) and e2 < e1:
                sol = sol2
    info["seconds"] = time.perf_counter() - t0
    if sol is None:
        return None, info
    return model.walks(np.rint(sol)), info


def chained_bound(
    G: nx.Graph,
    starts: list[Node],
    budgets: list[float],
    *,
    solver: str = "auto",
    time_limit: float | None = 60.0,
    mip_gap: float = 1e-6,
) -> dict[str, Any]:
    """An upper bound on a team of closed flights: one closed flight per base of the summed budgets.

    ``k`` closed flights of budgets ``B_1..B_k`` (battery minus reserve) from
    one base chain, one after the other, into one closed flight of ``Σ B_i``
    from that base, which sees every cell they see; so the proven bound of
    single-flight ``optimal`` on that flight bounds their team reward, and the
    sum over the bases bounds the whole team (a cell seen from two bases
    counts twice in the sum: still a bound). A heuristic plan of the long
    flight is not a bound; its dual bound is, within ``time_limit`` per base.

    Returns ``{"bound": Σ of the bases' bounds, "bases": [(base, budget,
    bound, reward, status), ...]}`` (``reward``: the best long flight found).
    """
    groups: dict[Node, float] = {}
    for s, b in zip(starts, budgets, strict=True):
        groups[s] = groups.get(s, 0.0) + float(b)
    rows = []
    for s in sorted(groups, key=node_rank(groups).__getitem__):
        plan = plan_optimal(G, s, groups[s], solver=solver, time_limit=time_limit, mip_gap=mip_gap)
        rows.append((s, groups[s], plan.info["bound"], plan.metrics.reward, plan.info["status"]))
    return {"bound": float(sum(r[2] for r in rows)), "bases": rows}
