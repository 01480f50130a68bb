"""Branch-and-cut for ``method="optimal"`` with SCIP (PySCIPOpt, a dependency of covplan).

:func:`scipy.optimize.milp` runs HiGHS's branch-and-bound on a fixed model, so
the subtour, conflict-clique and radius cuts of :class:`~covplan.planners._milp.Model`
can only be added at the root. SCIP (through PySCIPOpt) calls a *constraint
handler* at every node of its tree: there the same separators run on each
node's LP, and connectivity is enforced lazily on integral solutions instead of
with a flow. On instances whose LP bound is a few per cent loose this turns
minutes of HiGHS into seconds (see ``docs/benchmarks.md``).

The model is the one :class:`~covplan.planners._milp.Model` builds (degrees, budget, count and
radius cuts; HiGHS's root cut loop does not run) plus the cutoff row
``score >= cutoff``;
SCIP's answer is read back into the same ``(status, bound, solver_value,
multiplicities, rounds)`` that the HiGHS path returns.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from covplan._errors import CovplanInputError
from covplan.planners._milp import Model

__all__ = ["available", "require", "solve"]


def require() -> Any:
    """The ``pyscipopt`` module, or a :class:`CovplanInputError` that says how to install it."""
    try:
        import pyscipopt
    except ImportError as exc:
        msg = (
            "solver='scip' needs PySCIPOpt, which did not import: pip install pyscipopt "
            "(or use solver='highs', which needs nothing more)"
        )
        raise CovplanInputError(msg) from exc
    return pyscipopt


def available() -> bool:
    """Whether PySCIPOpt imports (``solver="auto"`` then means SCIP)."""
    try:
        require()
    except CovplanInputError:
        return False
    return True


#: Separation rounds after which the cuts handed to SCIP are forgotten (and may
#: be offered again, once SCIP has aged them out of its LP): a middle way between
#: never forgetting (long flights stay unproved) and forgetting every round
#: (short ones slow down); the measurements are in docs/benchmarks.md.
FORGET = 100


class _Seen:
    """A set of keys that stores only their hashes (a collision only skips a cut)."""

    def __init__(self) -> None:
        self._h: set[int] = set()

    def __contains__(self, key: object) -> bool:
        return hash(key) in self._h

    def add(self, key: object) -> None:
        self._h.add(hash(key))

    def clear(self) -> None:
        self._h.clear()


def solve(model: Model, deadline: float | None, gap: float) -> tuple:
    """Solve ``model`` (its cutoff set) by branch-and-cut in SCIP; as the HiGHS driver returns."""
    scip = require()
    cons = model.constraints()
    A = cons.A.tocsr()
    S = scip.Model()
    S.hideOutput()
    S.setParam("randomization/randomseedshift", 0)
    # the handler below holds no variable locks: dual reductions could fix away
    # a variable that only connectivity needs
    S.setParam("misc/allowstrongdualreds", False)
    S.setParam("misc/allowweakdualreds", False)
    if gap > 0:
        S.setParam("limits/gap", gap)
    nvar = model.nvar
    lb, ub = model.bounds.lb, model.bounds.ub
    ys_at = slice(model.m, model.m + model.n)
    V = []
    for j in range(nvar):
        vtype = "B" if model.m <= j < model.m + model.n else "I"
        V.append(S.addVar(vtype=vtype, lb=float(lb[j]), ub=float(ub[j]), obj=float(-model.c[j])))
    S.setMaximize()

    def add_row(cols: np.ndarray, vals: np.ndarray, lo: float, hi: float) -> None:
        expr = scip.quicksum(float(v) * V[int(c)] for c, v in zip(cols, vals, strict=True))
        lhs = float(lo) if np.isfinite(lo) else None
        rhs = float(hi) if np.isfinite(hi) else None
        if lhs is not None and rhs is not None and lhs == rhs:
            S.addCons(expr == lhs)
            return
        if lhs is not None:
            S.addCons(expr >= lhs)
        if rhs is not None:
            S.addCons(expr <= rhs)

    for i in range(A.shape[0]):
        s, t = A.indptr[i], A.indptr[i + 1]
        add_row(A.indices[s:t], A.data[s:t], cons.lb[i], cons.ub[i])

    # from here on the model's cut list only hands each round's new cuts to SCIP,
    # which keeps its own pool: holding all of them would grow without bound.
    # The cuts already handed over are remembered by the hash of their key for
    # FORGET rounds, so that SCIP is not offered the same cut again and again.
    model.stream_cuts(_Seen())
    rounds = [0]
    xy = V[: model.m + model.n]

    def values(sol: Any) -> np.ndarray:
        return np.array([S.getSolVal(sol, v) for v in xy])

    def disconnected(sol: Any) -> tuple[bool, np.ndarray]:
        """Whether the (integral) ``sol`` visits a node cut off from the base; its values."""
        v = np.rint(values(sol))
        return model.disconnected(v[: model.m], v[ys_at]), v

    def take_new() -> list:
        return model.take_cuts(forget=rounds[0] % FORGET == 0)

    def add_cuts(new: list, force: bool) -> None:
        for _, cols, vals, lo, hi in new:
            row = S.createEmptyRowUnspec(
                name="covplan",
                lhs=float(lo) if np.isfinite(lo) else None,
                rhs=float(hi) if np.isfinite(hi) else None,
                local=False,
                removable=True,
            )
            S.cacheRowExtensions(row)
            for c, v in zip(cols, vals, strict=True):
                S.addVarToRow(row, V[int(c)], float(v))
            S.flushRowExtensions(row)
            S.addCut(row, forcecut=force)

    class Connectivity(scip.Conshdlr):  # type: ignore[name-defined]
        """Subtour, conflict-clique cuts at every node; connected walks only."""

        def conssepalp(self, constraints: Any, nusefulconss: int) -> dict:
            rounds[0] += 1
            v = values(None)
            xs, ys = v[: model.m], v[ys_at]
            model.separate(xs, ys, 1e-6)
            new = take_new()
            if not new:
                return {"result": scip.SCIP_RESULT.DIDNOTFIND}
            add_cuts(new, force=False)
            return {"result": scip.SCIP_RESULT.SEPARATED}

        def consenfolp(self, constraints: Any, nusefulconss: int, solinfeasible: bool) -> dict:
            rounds[0] += 1
            bad, v = disconnected(None)
            if not bad:
                return {"result": scip.SCIP_RESULT.FEASIBLE}
            model.separate_subtours(v[: model.m], v[ys_at], 0.5)
            new = take_new()
            if not new:  # already in the LP: let SCIP branch
                return {"result": scip.SCIP_RESULT.INFEASIBLE}
            add_cuts(new, force=True)
            return {"result": scip.SCIP_RESULT.SEPARATED}

        def consenfops(
            self, constraints: Any, nusefulconss: int, solinfeasible: bool, objinfeasible: bool
        ) -> dict:
            bad, _ = disconnected(None)
            return {"result": scip.SCIP_RESULT.INFEASIBLE if bad else scip.SCIP_RESULT.FEASIBLE}

        def conscheck(
            self,
            constraints: Any,
            solution: Any,
            checkintegrality: bool,
            checklprows: bool,
            printreason: bool,
            completely: bool,
        ) -> dict:
            bad, _ = disconnected(solution)
            return {"result": scip.SCIP_RESULT.INFEASIBLE if bad else scip.SCIP_RESULT.FEASIBLE}

        def conslock(self, constraint: Any, locktype: Any, nlockspos: int, nlocksneg: int) -> None:
            return None

    S.includeConshdlr(
        Connectivity(),
        "covplan_connectivity",
        "closed walks connected to the base",
        sepapriority=100,
        enfopriority=-10,
        chckpriority=-10,
        sepafreq=1,
        propfreq=-1,
        eagerfreq=-1,
        maxprerounds=0,
        delaysepa=False,
        delayprop=False,
        needscons=False,
    )
    if deadline is not None:
        S.setParam("limits/time", max(deadline - time.perf_counter(), 0.05))
    S.optimize()
    st = S.getStatus()
    if st == "infeasible":  # nothing reaches the cutoff
        return "cutoff", None, None, None, rounds[0]
    mult = None
    solver_value = None
    if S.getNSols():
        best = S.getBestSol()
        full = np.zeros(nvar)
        full[: model.m + model.n] = values(best)
        _, mult = model.incumbent(full)
    bound = float(S.getDualbound()) + model.K
    if st in ("optimal", "gaplimit"):
        status = "optimal"
        solver_value = float(S.getObjVal()) + model.K
    elif st == "timelimit":
        status = "time_limit"
    else:
        status = f"solver_status_{st}"
    return status, bound, solver_value, mult, rounds[0]
