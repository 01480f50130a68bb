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

A one-way flight (``end=``) is a flow from ``base`` to ``end``: the same model
on the graph with a virtual edge ``end -> base`` of no energy used exactly
once (see :mod:`covplan.planners._milp`), on the nodes with ``dist(base, v) +
dist(v, end)`` within the budget; the walk is the Euler trail of the real
edges from ``base``, which ends at ``end``. With ``objective="paper_score"``
the model counts one revisit more than :func:`covplan.evaluate` for a walk
that passes through ``end`` before it lands there (exact for every walk that
reaches ``end`` only to land).

The objective is ``reward`` (default: Σ importance of visited nodes) or
``paper_score`` (``reward − revisit_penalty·revisits − unspent_penalty·unspent``,
linear in ``x`` and ``y`` because ``revisits = moves − distinct cells``).
The walk is rebuilt from ``x`` by :func:`covplan.planners._tour.euler_walk`
and scored by :func:`covplan.evaluate`; the solver's value is only recorded.

``solver="scip"`` (PySCIPOpt, a dependency of covplan) solves the same
model by branch-and-cut in SCIP, with the cuts separated at every node of the
tree instead of only at the root (:mod:`covplan.planners._scip`).

The model and its cut separators are :mod:`covplan.planners._milp`; this
module is the HiGHS driver (root cut loop, then MILP rounds until the walk is
connected) and the planner around both drivers.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import Any

import networkx as nx
import numpy as np
from scipy.optimize import Bounds, LinearConstraint, milp
from scipy.sparse import coo_array, hstack, vstack

from covplan._errors import CovplanInputError
from covplan._paths import path_from_distances
from covplan._types import Node
from covplan._validate import check_number
from covplan.metrics import Metrics
from covplan.plan import Plan, make_plan
from covplan.planners import _scip
from covplan.planners._milp import Model, reduced_edges
from covplan.planners._reach import check_end, reachable_nodes
from covplan.planners._tour import euler_walk
from covplan.planners.lookahead import plan_lookahead

__all__ = ["plan_optimal", "reachable_nodes"]


_OBJECTIVES = ("reward", "paper_score")
_SOLVERS = ("auto", "highs", "scip")


def _check_params(
    objective: Any, time_limit: Any, mip_gap: Any, solver: Any = "highs"
) -> tuple[str, float | None, float, str]:
    if solver not in _SOLVERS:
        msg = f"solver={solver!r} is not known; choose one of {list(_SOLVERS)}"
        raise CovplanInputError(msg)
    if solver == "auto":  # the fastest exact solver that imports
        solver = "scip" if _scip.available() else "highs"
    if solver == "scip":
        _scip.require()
    if objective not in _OBJECTIVES:
        msg = f"objective={objective!r} is not known; choose one of {list(_OBJECTIVES)}"
        raise CovplanInputError(msg)
    if time_limit is not None:
        time_limit = check_number(
            time_limit, "time_limit", above=True, meaning="seconds; None for no limit"
        )
    gap_meaning = "a relative gap below 1, e.g. 1e-6"
    gap = check_number(mip_gap, "mip_gap", meaning=gap_meaning)
    if gap >= 1.0:
        msg = f"mip_gap={mip_gap!r} must be a finite number >= 0 and < 1 ({gap_meaning})"
        raise CovplanInputError(msg)
    return objective, time_limit, gap, solver


def _score(m: Metrics, objective: str) -> float:
    return m.reward if objective == "reward" else m.paper_score


def _run(model: Model, integral: bool, time_left: float | None, gap: float) -> Any:
    """One HiGHS solve of the model: its LP relaxation, or the MILP with the flow rows."""
    cons = model.constraints()
    c, bounds = model.c, model.bounds
    nvar = model.nvar
    if integral:
        Af, lof, hif, capa = model.flow_block()
        nf = Af.shape[1] - nvar
        A = vstack([hstack([cons.A, coo_array((cons.A.shape[0], nf))]), Af]).tocsr()
        cons = LinearConstraint(A, np.concatenate([cons.lb, lof]), np.concatenate([cons.ub, hif]))
        c = np.concatenate([c, np.zeros(nf)])
        bounds = Bounds(
            np.concatenate([bounds.lb, np.zeros(nf)]),
            np.concatenate([bounds.ub, capa]),
        )
        nvar += nf
    integrality = np.zeros(nvar)
    if integral:
        integrality[: model.nvar] = 1
    opts: dict[str, Any] = {"disp": False, "presolve": True}
    if integral:
        opts["mip_rel_gap"] = gap
    if time_left is not None:
        opts["time_limit"] = max(time_left, 0.05)
    return milp(c, integrality=integrality, bounds=bounds, constraints=cons, options=opts)


def _solve_highs(model: Model, deadline: float | None, gap: float) -> tuple:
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
        res = _run(model, False, left, gap)
        rounds += 1
        if res.status == 2 and model.cutoff is not None:
            return "cutoff", None, None, None, rounds
        if res.x is None or res.status != 0:
            break
        lp_bound = -float(res.fun) + model.K
        history.append(lp_bound)
        if len(history) > 8:  # stalled: little progress in 8 rounds (vs the gap to close)
            left_gap = abs(lp_bound) if model.cutoff is None else lp_bound - model.cutoff
            if history[-9] - lp_bound <= max(1e-6 * abs(lp_bound), 0.01 * left_gap):
                break
        x_last = res.x
        xs, ys = res.x[: model.m], res.x[model.m : model.m + model.n]
        added = model.separate(xs, ys, eps)
        if not added:
            break
        if len(model.cuts) > 4 * model.n:  # keep the LP small: drop long-slack cuts
            model.prune(res.x, keep_age=5)
    if x_last is not None:  # the MILP gets the cuts that bind (or were just added)
        model.prune(x_last, keep_age=None)
    best_val, best_mult = -math.inf, None
    bound = lp_bound
    if bound is None and model.objective == "reward":  # at most cap + 1 distinct nodes
        bound = float(np.sort(model.imp)[::-1][: model.cap + 1].sum())
    status = "time_limit"
    solver_value = None
    while True:
        left = None if deadline is None else deadline - time.perf_counter()
        res = _run(model, True, left, gap)
        rounds += 1
        db = getattr(res, "mip_dual_bound", None)
        if db is not None and np.isfinite(db):
            bound = -float(db) + model.K if bound is None else min(bound, -float(db) + model.K)
        if res.status == 2 and model.cutoff is not None:
            status = "cutoff" if best_mult is None else "optimal"
            break
        if res.x is None:
            status = "time_limit" if res.status == 1 else f"solver_status_{res.status}"
            break
        value, mult = model.incumbent(res.x)
        if value > best_val:
            best_val, best_mult = value, mult
        xs, ys = res.x[: model.m], np.rint(res.x[model.m : model.m + model.n])
        added = model.separate_subtours(np.rint(xs), ys, 0.5)
        if res.status != 0:
            status = "time_limit" if res.status == 1 else f"solver_status_{res.status}"
            break
        if not added:
            status = "optimal"
            solver_value = -float(res.fun) + model.K
            bound = solver_value if bound is None else min(bound, max(solver_value, best_val))
            break
        if deadline is not None and time.perf_counter() >= deadline:
            status = "time_limit"
            break
    return status, bound, solver_value, best_mult, rounds


def plan_optimal(
    G: nx.Graph,
    base: Node,
    battery: float,
    *,
    reserve: float = 0.0,
    end: Node | None = None,
    objective: str = "reward",
    time_limit: float | None = 60.0,
    mip_gap: float = 1e-6,
    revisit_penalty: float = 100.0,
    unspent_penalty: float = 1.0,
    alpha: Sequence[float] = (1.0, 1.0, 1.0),
    solver: str = "highs",
) -> Plan:
    """The optimal walk from ``base`` (MILP, HiGHS or SCIP), or the best found in time.

    Parameters
    ----------
    G
        Graph with node ``importance`` and edge ``energy`` (any networkx
        Graph or DiGraph; validated by :func:`covplan.plan_coverage`).
    base
        Start node (and end node of a closed flight).
    battery
        Starting battery (units of ``energy``).
    reserve
        Energy that must remain at landing.
    end
        The landing node of a one-way flight (``None``: back at ``base``):
        the optimal walk ``base -> ... -> end`` (a flow from ``base`` to
        ``end``, see the module docstring).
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
    alpha
        The weights of ``J_total`` in ``plan.metrics`` (see
        :func:`covplan.evaluate`).
    solver
        ``"highs"`` (default: HiGHS through :func:`scipy.optimize.milp`;
        the cuts are found at the root, then HiGHS branches on a fixed
        model), ``"scip"`` (SCIP through PySCIPOpt, which covplan installs:
        the same cuts are separated at every
        node of the search tree, which proves instances with a loose LP bound
        many times faster; see ``docs/benchmarks.md``) or ``"auto"`` (SCIP
        when PySCIPOpt imports, else HiGHS; ``plan.params["solver"]`` says
        which). Both return the same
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
    InfeasibleError
        ``end`` cannot be reached within ``battery - reserve``.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> from covplan.importance import set_importance
    >>> G = set_importance(grid_from_dims(2, 3), [[0, 5, 1], [1, 0, 9]])
    >>> p = plan_optimal(G, (0, 0), 6)
    >>> p.metrics.reward, p.info["status"]
    (16.0, 'optimal')
    >>> p.walk
    ((0, 0), (0, 1), (0, 2), (1, 2), (1, 1), (1, 0), (0, 0))
    >>> plan_optimal(G, (0, 0), 3, end=(1, 2)).walk  # one way
    ((0, 0), (0, 1), (0, 2), (1, 2))
    """
    return optimal_with_heuristic(
        G,
        base,
        battery,
        reserve=reserve,
        end=end,
        objective=objective,
        time_limit=time_limit,
        mip_gap=mip_gap,
        revisit_penalty=revisit_penalty,
        unspent_penalty=unspent_penalty,
        alpha=alpha,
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
    alpha: Sequence[float] = (1.0, 1.0, 1.0),
    solver: str = "highs",
    heuristic: Callable[[], Plan] | None = None,
    end: Node | None = None,
) -> Plan:
    """:func:`plan_optimal`, with the ``lookahead`` plan that gives the cutoff from ``heuristic``.

    ``heuristic()`` must return ``plan_lookahead(G, base, battery,
    reserve=reserve, end=end)`` (default parameters); it is called at most once, when
    the model is not trivial. ``method="auto"`` passes a memoised call so that
    its fallback reuses the same plan instead of computing it again.
    """
    objective, time_limit, mip_gap, solver = _check_params(objective, time_limit, mip_gap, solver)
    t0 = time.perf_counter()
    params = {
        "objective": objective,
        "time_limit": time_limit,
        "mip_gap": mip_gap,
        "revisit_penalty": revisit_penalty,
        "unspent_penalty": unspent_penalty,
        "alpha": alpha,
        "solver": solver,
    }
    budget = battery - reserve
    end = check_end(G, base, end, budget)
    d_from, d_to, rank, nodes, edges, energy = reduced_edges(G, base, budget, end)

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
            alpha=alpha,
            revisit_penalty=revisit_penalty,
            unspent_penalty=unspent_penalty,
            end=end,
        )

    # the least flight: staying at the base, or the least-energy path to the end
    least = [base] if end is None else path_from_distances(G, d_from, base, end)
    trivial = scored(least)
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
        return scored(least, info=info)

    model = Model(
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
        end=end,
    )
    heur = heuristic() if heuristic else plan_lookahead(G, base, battery, reserve=reserve, end=end)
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
        status, bound_val, solver_value, mult, rounds = _solve_highs(model, deadline, mip_gap)
    if status == "cutoff":  # nothing beats the heuristic by delta: it is optimal
        status = "optimal"
        bound_val = h_val if integral else h_val + delta
    seconds = time.perf_counter() - t0
    plan = None
    if mult is not None:
        walk = euler_walk(G, base, mult, rank, end=end)
        # targets: the valuable nodes in visiting order (so outbound/return legs mean something)
        ends = (base, base if end is None else end)
        valuable = [
            v for v in dict.fromkeys(walk) if v not in ends and G.nodes[v]["importance"] > 0
        ]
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
