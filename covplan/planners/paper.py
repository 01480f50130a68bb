"""The seed paper's planner (``method="paper"``): one target ahead, always able to get home.

The method of Snyder, Shriwastav, Morrison-Fogel and Song, "Path Planning for
Optimal Coverage of Areas with Nonuniform Importance" (AIAA), step by step:

1. **Energy home.** One shortest-path search to the base gives
   ``home[v]``, the least energy from every cell back to the base
   (the paper's ``B_min``). It is computed once. For a one-way flight
   (``end=``) "home" is the landing node ``end`` throughout: ``home[v]`` is
   the least energy from ``v`` to ``end`` (on a DiGraph, along the arcs,
   searched on the reversed graph), the safe-return rule becomes "always
   able to reach ``end``" and the final return of step 5 flies to ``end``.
2. **Reward map.** Standing at ``u`` with battery ``left``, every cell ``v``
   within reach gets ``W[v] = r[v] − λ·d(u, v) / m₀``, where ``d`` is the least
   energy from ``u`` (a search bounded by the battery left), ``r[v]`` the
   importance ``γ[v]`` of an unvisited cell and ``−P`` (the visited penalty)
   for a visited one, ``λ`` the ``distance_weight`` and ``m₀`` the unit
   move: on covplan's grids (``"cell_size"`` in ``G.graph``) the cheapest
   move ``e₀`` (the smallest positive edge energy), so that ``d / m₀``
   counts moves whatever the unit of energy; on other graphs ``m₀ = 1``
   (``d`` in their own unit).
3. **Target.** Unvisited cells are ranked by ``W`` (ties: the smaller node in
   sort order). The first one that fits the paper's strict condition
   ``left > B_target + home[target] + reserve`` is the target.
4. **Leg.** The leg to the target is a Dijkstra shortest path whose weight of
   entering ``v`` is ``energy + c[v]`` with the non-negative cell cost
   ``c[v] = leg_weight · e₀ · (γmax − r[v]) / (γmax + P)`` (``e₀`` is the
   smallest positive edge energy): valuable unvisited cells are cheap to
   cross, visited ones dear, so the leg collects reward on the way.
   ``B_target`` is the energy of that leg; when the rewarded leg does not fit
   but the least-energy path to the same target does, the least-energy path
   is flown instead (so the planner never stops while some cell still fits).
5. **Return.** When no cell fits, the UAV flies the best-reward return path
   home that fits ``left − reserve`` (see :func:`best_return`), and the plan
   ends. At every step the instantaneous return path from each recorded
   candidate is the rewarded Dijkstra path home (the same cell costs) when it
   fits the battery that would be left there, else the least-energy path.

Why the walk is always safe: after a leg to ``t``, the battery left exceeds
``home[t] + reserve``; along the leg, the triangle inequality of ``home``
gives the same at every cell; the final return fits ``left − reserve`` by
construction. So at every prefix the battery left covers the energy home,
and the flight lands with at least ``reserve``.

Termination: every target is an unvisited cell, so there are at most as many
steps as cells.

Choices where the paper is silent (all stated, all deterministic):

* a visited cell is never a target (it would collect nothing; its ``W`` of
  ``−P − λ·d`` would also rank it below any unvisited cell at a similar
  distance), which also bounds the number of steps;
* ``W`` measures distance in cheapest moves on covplan's grids: the paper's
  moves on its unit grids (``e₀ = 1``, the same ``W = γ − distance``), and
  on a grid in watt-hours or joules (:func:`covplan.apply_energy`) the same
  ranking and the same plan in either unit; on other graphs (e.g. complete
  graphs of distances, where the shortest edge is no unit of a move) in
  their own unit of energy;
* the cell costs of the legs are normalised so that they stay within
  ``[0, leg_weight · e₀]`` whatever the importance scale, and the fallback
  to the least-energy leg above;
* the final return maximises the importance of distinct new cells minus
  ``P`` per repeated cell, then the number of new cells (coverage, J1), then
  the lower energy.

Cost per step (all bounded): the reward map is searched in growing balls
around the UAV (exact: a cell farther than ``r`` has ``W < γmax − λ·r / m₀``, so
once the chosen target and the recorded candidates beat that bound nothing
farther can change them; on covplan's grids the bound of each fresh cell
also counts the least energy of the moves to it, so far cells of high
importance widen the ball only once they are near enough to rank), the rewarded search
from the UAV is bounded by ``(1 + leg_weight)`` × the farthest candidate's
energy (rewarded costs are at most that), the rewarded search from the base
(for the candidates' return records only) by the same factor × their energy
home. All shortest-path work
goes through :mod:`covplan._paths` — dict results on networkx, arrays over
``sorted(G)`` on its compiled backend — so either backend gives the same plan.

On the compiled backend (positive edge energies) the planner also avoids
whole-graph work per step, with the same distances (the same floats) and
the same tie-break paths: a bounded search runs on the sub-matrix of the
cells within ``cutoff / e0`` moves (a box of rows and columns on covplan's
grids, else a move-bounded breadth-first search); the rewarded searches are
bounded by the rewarded cost of the targets' least-energy paths (an upper
bound on their rewarded distance); the rewarded distances from the base are
kept across steps and updated only where the newly visited cells can change
them; and the tie-break rebuild memoises each node's predecessor per
distance array (with positive energies it never backs up), so candidates
share the rebuild of their common part. The cost of a step then follows the
cells within reach of the UAV, not the size of the island.

The engines are their own modules: the per-plan context and its searches
in :mod:`covplan.planners._paper_context`, the windowed searches in
:mod:`covplan.planners._dijkstra`, the return search of step 5 in
:mod:`covplan.planners._best_return`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import networkx as nx
import numpy as np

from covplan._errors import CovplanInputError
from covplan._types import Node
from covplan._validate import check_int, check_number
from covplan.plan import Candidate, Plan, Step, make_plan
from covplan.planners._best_return import best_return_walk
from covplan.planners._dijkstra import Window
from covplan.planners._paper_context import Context as _Context
from covplan.planners._params import check_keywords
from covplan.planners._reach import check_end

__all__ = ["PAPER_DEFAULTS", "SCORING", "best_return", "paper_walk", "plan_paper"]

#: The scoring keywords every planner takes (:func:`covplan.evaluate`'s own names).
SCORING = ("alpha", "revisit_penalty", "unspent_penalty")


#: The paper planner's parameters and their defaults (``visited_penalty=None``
#: means "the largest importance in G", i.e. 100 on the paper's 0/1/10/100 maps).
PAPER_DEFAULTS: dict[str, Any] = {
    "n_candidates": 5,
    "distance_weight": 1.0,
    "visited_penalty": None,
    "leg_weight": 1.0,
    "beam": 4,
    "max_labels": 200_000,
    "instant_returns": "rewarded",
}


# --------------------------------------------------------------------------- return path
def best_return(
    G: nx.Graph,
    start: Node,
    base: Node,
    budget: float,
    *,
    visited: Sequence[Node] = (),
    visited_penalty: float | None = None,
    beam: int = 4,
    max_labels: int = 200_000,
) -> list[Node]:
    """The best-reward walk ``start -> base`` whose energy fits ``budget``.

    The objective is the importance of the distinct cells entered that are
    not in ``visited``, minus ``visited_penalty`` for every position (except
    the final arrival at the base) that repeats a visited cell. Ties: the
    larger objective, then more distinct new cells (coverage), then the
    lower energy, then fewer moves, then the first walk found by the search.

    It is an energy-limited Bellman-Ford-style label search: labels (a walk
    prefix, its energy, its objective) are extended in order of energy; a
    label is dropped when it cannot get home within the budget
    (``energy + home(v) > budget``) or when ``beam`` labels already at the same
    cell are at least as good — (objective, new cells) at least as high,
    energy at least as low. With visited sets this dominance is a heuristic
    (two walks with equal scores may have collected different cells), which
    is why ``beam`` labels, not one, must dominate.
    **Distinct cells are guaranteed by construction**: every label carries
    the set of fresh cells its walk entered, and re-entering one counts as a
    revisit, not as reward. When the budget leaves less slack over the least
    energy home than ``2 ×`` the smallest edge energy, no feasible walk can
    repeat a cell, so the sets are skipped and dominance is exact (the usual
    case for the planner's final return, which starts when no further target
    fits). The search stops adding labels after ``max_labels``; with a large
    slack (tens of moves over the least energy home) it can stop before the
    longest walks are complete, so the result is then good rather than best
    — but never worse than the least-energy path home, which always
    competes.

    Parameters
    ----------
    G
        Graph with ``energy`` edges and ``importance`` nodes.
    start, base
        Where the walk starts and ends.
    budget
        Energy available for the walk.
    visited
        Cells already visited besides ``start`` and ``base`` (which always
        count as visited): their importance is not counted again.
    visited_penalty
        Penalty per repeated position; by default the largest importance in G.
    beam, max_labels
        Labels kept per cell against dominance, and the total label budget.

    Returns
    -------
    list
        The walk, ``start`` first and ``base`` last.

    Raises
    ------
    networkx.NetworkXNoPath
        ``base`` cannot be reached from ``start`` within ``budget``.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> from covplan.importance import set_importance
    >>> G = set_importance(grid_from_dims(2, 2), [[0, 0], [0, 10]])
    >>> best_return(G, (0, 1), (0, 0), 1.0)
    [(0, 1), (0, 0)]
    >>> best_return(G, (0, 1), (0, 0), 3.0)
    [(0, 1), (1, 1), (1, 0), (0, 0)]
    """
    ctx = _Context(G, base, distance_weight=1.0, visited_penalty=visited_penalty, leg_weight=1.0)
    for n in (start, base, *visited):
        ctx.visit(n)
    i = ctx.idx.get(start)
    if i is None or ctx.home[i] > budget * (1 + 1e-9) + 1e-9:
        msg = f"the base {base!r} cannot be reached from {start!r} with budget {budget!r}"
        raise nx.NetworkXNoPath(msg)
    path, _ = best_return_walk(ctx, start, float(budget), beam=beam, max_labels=max_labels)
    return path


# --------------------------------------------------------------------------- one step
def _leg(
    ctx: _Context,
    pos: Node,
    target: Node,
    reach: Any,
    rw: Any,
    left: float,
    reserve: float,
) -> tuple[list[Node], float, bool]:
    """The leg to ``target``: (path, energy, fits), rewarded path first."""
    need = ctx.home[ctx.idx[target]] + reserve
    rw_path: list[Node] | None = None
    if math.isfinite(ctx.dist(rw, target)):
        p = ctx.path(ctx.G, rw, pos, target, rewarded=True)
        e = ctx.energy(p)
        if left > e + need:
            return p, e, True
        rw_path = p
    e = ctx.dist(reach, target)
    if left > e + need:
        return ctx.path(ctx.G, reach, pos, target, rewarded=False), e, True
    if rw_path is not None:
        return rw_path, ctx.energy(rw_path), False
    return ctx.path(ctx.G, reach, pos, target, rewarded=False), e, False


def _instant_return(ctx: _Context, target: Node, rw_home: Any, budget: float) -> tuple[Node, ...]:
    """The rewarded Dijkstra path home from ``target`` if it fits, else the least-energy one."""
    if rw_home is not None and math.isfinite(ctx.dist(rw_home, target)):
        if rw_home is ctx.rw_win:
            p = ctx.rewarded_return(target)
        else:
            p = ctx.path(ctx.H, rw_home, ctx.base, target, rewarded=True)
            p.reverse()
        limit = budget * (1 + 1e-9) + 1e-12
        # the rewarded distance bounds the path's energy (cell costs are >= 0)
        if ctx.dist(rw_home, target) <= limit or ctx.energy(p) <= limit:
            return tuple(p)
    if ctx.home[ctx.idx[target]] < math.inf:
        return tuple(ctx.home_path(target))
    return ()


def _rank(
    ctx: _Context, pos: Node, left: float, reserve: float, k: int, radius: float
) -> tuple[Any, np.ndarray, np.ndarray, np.ndarray, list[int]] | None:
    """The reward map over the fresh cells within ``radius`` of ``pos`` and the ranking.

    Returns ``(reach, ids, W, fits, rank)``: ``rank`` holds positions in
    ``ids`` — the chosen target (first in W order that fits) then the best
    ``k − 1`` others — or is empty when none fits; ``None`` when no fresh cell
    is within the radius.
    """
    reach = ctx.search(ctx.G, pos, rewarded=False, cutoff=radius)
    ids, d = ctx.fresh_reached(reach)
    if len(ids) == 0:
        return None
    W = ctx.imp[ids] - ctx.dw * (d / ctx.unit)  # (d / unit: the same floats in any unit)
    # the least-energy leg is the cheapest possible: a lower bound on B_target
    fits = left > d + ctx.home[ids] + reserve
    if not fits.any():
        return reach, ids, W, fits, []
    order = np.lexsort((ids, -W))  # W descending, then node sort order
    first = int(np.argmax(fits[order]))
    chosen = int(order[first])
    rank = [chosen, *[int(i) for i in order[:k] if int(i) != chosen][: k - 1]]
    return reach, ids, W, fits, rank


def _step(
    ctx: _Context,
    pos: Node,
    left: float,
    reserve: float,
    k: int,
    rewarded_returns: bool,
    records: bool = True,
) -> Step | None:
    """One decision at ``pos``; ``None`` when no unvisited cell fits the battery.

    ``records=False`` (with ``k = 1``, for :func:`paper_walk`): the chosen
    target and its leg only, no return paths (the same target and leg).

    The reward map is exact over every cell within reach, but it is searched
    in growing balls: a cell farther than ``r`` has ``W < γmax − λ·r / m₀``, so once
    the chosen target and the recorded candidates all have ``W`` at least
    that, no farther cell can change the result (a second search with the
    radius this bound gives is always enough). A ball where fewer than ``k``
    cells rank is replaced by the whole reach, or with windowed searches
    (compiled backend) by one four times as wide until ``k`` rank.
    """
    budget = left - reserve
    if budget <= 0:
        return None
    radius = budget
    if ctx.lam > 0:
        radius = min(budget, 4.0 * ctx.e0 * (k + 1))
    res = _rank(ctx, pos, left, reserve, k, radius)
    if ctx.fast is not None:
        # windowed searches: a ball where too little fits grows fourfold (up to the
        # reach) rather than jumping to the reach; a ball of k ranked cells is checked
        # as the first one is, below
        while radius < budget and (res is None or len(res[4]) < k):
            radius = min(budget, 4.0 * radius)
            res = _rank(ctx, pos, left, reserve, k, radius)
    if radius < budget:
        if res is None or len(res[4]) < k:
            # nothing (or too little) fits in the first ball: the whole reach
            res = _rank(ctx, pos, left, reserve, k, budget)
        else:
            thr = float(min(res[2][i] for i in res[4]))
            need = ctx.ball_needed(pos, thr, radius)
            if need is not None:
                # a farther cell could still rank: search the ball beyond which
                # every cell has W < thr; the ranking found there is final (its
                # threshold can only be higher)
                res = _rank(ctx, pos, left, reserve, k, min(budget, need))
    if res is None or not res[4]:
        return None
    reach, ids, W, _, rank = res
    targets = [ctx.nodes[int(ids[i])] for i in rank]
    # rewarded costs are at most (1 + leg_weight) x energy: bound both searches
    far = max(ctx.dist(reach, t) for t in targets)
    cutoff = ctx.rw_cutoff(far)
    if isinstance(reach, Window) and cutoff is not None:
        # the rewarded distance to a target is at most the rewarded cost of its
        # least-energy leg (which the bound above covers): search no farther
        cutoff = min(cutoff, max(ctx.rewarded_bound(reach, pos, t) for t in targets))
    rw = ctx.search(ctx.G, pos, rewarded=True, cutoff=cutoff)
    rw_home = None
    if rewarded_returns:
        if ctx.fast is not None:
            # kept up to date across steps; within the bound below it is the
            # same as the bounded search (and no target's distance exceeds it)
            home_ok = [t for t in targets if math.isfinite(ctx.home[ctx.idx[t]])]
            need = max((ctx.rewarded_home_bound(t) for t in home_ok), default=0.0)
            rw_home = ctx.rewarded_home_win(need)
        else:
            far_home = float(max(ctx.home[ctx.idx[t]] for t in targets))
            rw_home = ctx.search(ctx.H, ctx.base, rewarded=True, cutoff=ctx.rw_cutoff(far_home))
    cands = []
    for i, t in zip(rank, targets, strict=True):
        # for the chosen one the lower-bound test passed, so the least-energy leg fits
        path, e, ok = _leg(ctx, pos, t, reach, rw, left, reserve)
        ret = _instant_return(ctx, t, rw_home, left - e - reserve) if records else ()
        cands.append(Candidate(t, float(W[i]), tuple(path), ret, bool(ok)))
    c0 = cands[0]
    return Step(
        position=pos,
        battery_left=float(left),
        target=c0.target,
        outbound=c0.outbound,
        return_path=c0.return_path,
        candidates=tuple(cands),
    )


# --------------------------------------------------------------------------- parameters
def _check_params(
    *,
    n_candidates: Any,
    distance_weight: Any,
    visited_penalty: Any,
    leg_weight: Any,
    beam: Any,
    max_labels: Any,
    instant_returns: Any,
) -> dict[str, Any]:
    if instant_returns not in ("rewarded", "shortest"):
        msg = f"instant_returns={instant_returns!r} must be 'rewarded' or 'shortest'"
        raise CovplanInputError(msg)
    return {
        "n_candidates": check_int(n_candidates, "n_candidates", minimum=1),
        "distance_weight": check_number(distance_weight, "distance_weight"),
        "visited_penalty": None
        if visited_penalty is None
        else check_number(visited_penalty, "visited_penalty"),
        "leg_weight": check_number(leg_weight, "leg_weight"),
        "beam": check_int(beam, "beam", minimum=1),
        "max_labels": check_int(max_labels, "max_labels", minimum=1),
        "instant_returns": instant_returns,
    }


# --------------------------------------------------------------------------- the planner
def plan_paper(
    G: nx.Graph,
    base: Node,
    battery: float,
    *,
    reserve: float = 0.0,
    end: Node | None = None,
    n_candidates: int = 5,
    distance_weight: float = 1.0,
    visited_penalty: float | None = None,
    leg_weight: float = 1.0,
    beam: int = 4,
    max_labels: int = 200_000,
    instant_returns: str = "rewarded",
    alpha: Sequence[float] = (1.0, 1.0, 1.0),
    revisit_penalty: float = 100.0,
    unspent_penalty: float = 1.0,
    **unknown: Any,
) -> Plan:
    """The seed paper's planner: greedy one-target-ahead flight that can always get home.

    Called through ``covplan.plan_coverage(G, base, battery, method="paper")``,
    which validates ``G``, ``base``, ``battery`` and ``reserve`` first. The
    method is described in the module docstring.

    Parameters
    ----------
    G
        Graph with ``energy`` edges and ``importance`` nodes; never mutated.
    base
        Start node (and end node of a closed flight).
    battery
        Starting battery (units of ``energy``).
    reserve
        Energy that must be left at landing.
    end
        The landing node of a one-way flight (``None``: back at ``base``):
        every step keeps the UAV able to reach ``end``, and the final
        return flies there.
    n_candidates
        Candidates recorded per step (the paper's Fig. 4b shows 5); the
        chosen target is the first.
    distance_weight
        ``λ`` in ``W = r − λ·d / m₀``: importance lost per cheapest move
        away from the UAV on covplan's grids (``m₀`` the smallest positive
        edge energy; ``G.graph`` has ``"cell_size"``), so the plan does not
        depend on the unit of energy (Wh or J: the same walk); per unit of
        energy on other graphs (``m₀ = 1``). 1.0 is the paper's
        ``W = γ − distance`` on its unit-energy grids (one move costs one
        point of importance).
    visited_penalty
        ``P``: a visited cell's reward in ``W`` is ``−P``, and the return
        search charges ``P`` per repeated cell. ``None`` (default) is the
        largest importance in ``G`` — 100 on the paper's 0/1/10/100 maps,
        the same −100 per revisit as the paper's score.
    leg_weight
        Scale of the cell costs of the rewarded legs, relative to the
        smallest edge energy: entering a visited cell costs ``leg_weight``
        moves extra, an unvisited cell of the top importance nothing. 1.0
        makes a one-move detour worth it when it swaps two visited or
        worthless cells for valuable ones, without long detours.
    beam, max_labels
        Limits of the return-path search (:func:`best_return`).
    instant_returns
        The instantaneous return path recorded with each candidate:
        ``"rewarded"`` (default) the rewarded Dijkstra path home when it fits,
        ``"shortest"`` always the least-energy path home — it saves one search
        per step on large grids and changes nothing but the records (the
        move rule uses the least energy home either way).
    alpha, revisit_penalty, unspent_penalty
        The scoring of :func:`covplan.evaluate` used for ``Plan.metrics``
        (they do not change the walk).
    **unknown
        Any other keyword: refused with a :class:`CovplanInputError` naming it.

    Returns
    -------
    Plan
        ``walk`` base -> ... -> base (or -> end with ``end``), ``targets``,
        ``steps`` (one per target, each with its top-``n_candidates``
        candidates), ``info`` (why it stopped, the return search's statistics).

    Raises
    ------
    CovplanInputError
        An unknown or invalid parameter.
    InfeasibleError
        ``end`` cannot be reached within ``battery - reserve``.

    Notes
    -----
    Move rule: a target ``t`` is flown to only if
    ``left > B_target + home(t) + reserve`` (the paper's strict inequality),
    so a cell exactly half a battery away is not visited as a target.
    Tie rules: candidates by larger ``W``, then the smaller node in sort order
    (G's node order when nodes are not comparable); paths by the tie-break
    rule of :mod:`covplan._paths`; return walks as in :func:`best_return`.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> from covplan.importance import set_importance
    >>> from covplan.planners import plan_coverage
    >>> G = set_importance(grid_from_dims(1, 4), [[0, 1, 1, 100]])
    >>> p = plan_coverage(G, (0, 0), 7, method="paper")
    >>> p.walk
    ((0, 0), (0, 1), (0, 2), (0, 3), (0, 2), (0, 1), (0, 0))
    >>> p.targets, p.metrics.reward
    (((0, 3),), 102.0)
    >>> plan_coverage(G, (0, 0), 6, method="paper").targets  # 3 + 3 = 6 is not < 6
    ((0, 1), (0, 2))
    >>> plan_coverage(G, (0, 0), 3, method="paper", end=(0, 3)).walk  # one way
    ((0, 0), (0, 1), (0, 2), (0, 3))
    """
    check_keywords("paper", unknown, [*PAPER_DEFAULTS, *SCORING])
    params = _check_params(
        n_candidates=n_candidates,
        distance_weight=distance_weight,
        visited_penalty=visited_penalty,
        leg_weight=leg_weight,
        beam=beam,
        max_labels=max_labels,
        instant_returns=instant_returns,
    )
    battery, reserve = float(battery), float(reserve)
    end = check_end(G, base, end, battery - reserve)
    ctx = _context(G, base, end, params)
    walk, steps, split, info = _fly(ctx, base, battery, reserve, params, True)
    return make_plan(
        G,
        walk,
        battery=battery,
        reserve=reserve,
        method="paper",
        params=params,
        targets=[s.target for s in steps],
        steps=steps,
        split=split,
        info=info,
        alpha=alpha,
        revisit_penalty=revisit_penalty,
        unspent_penalty=unspent_penalty,
        end=end,
    )


def _context(G: nx.Graph, base: Node, end: Node | None, params: dict[str, Any]) -> _Context:
    """The planner's context for ``params``, whose ``visited_penalty`` it sets to the one used."""
    # "home" is where the flight lands: the base, or the end of a one-way flight
    ctx = _Context(
        G,
        base if end is None else end,
        distance_weight=params["distance_weight"],
        visited_penalty=params["visited_penalty"],
        leg_weight=params["leg_weight"],
    )
    params["visited_penalty"] = ctx.P
    return ctx


def _fly(
    ctx: _Context,
    base: Node,
    battery: float,
    reserve: float,
    params: dict[str, Any],
    records: bool,
) -> tuple[list[Node], list[Step], int, dict[str, Any]]:
    """The paper planner's flight: (walk, steps, split, info); see :func:`_step`'s ``records``."""
    ctx.visit(base)
    walk: list[Node] = [base]
    steps: list[Step] = []
    pos, left = base, battery
    k = params["n_candidates"] if records else 1
    rewarded_returns = records and params["instant_returns"] == "rewarded"
    for _ in range(len(ctx.nodes) + 1):
        step = _step(ctx, pos, left, reserve, k, rewarded_returns, records)
        if step is None:
            break
        steps.append(step)
        walk.extend(step.outbound[1:])
        for n in step.outbound:
            ctx.visit(n)
        left -= ctx.energy(step.outbound)
        pos = step.target
    split = len(walk) - 1
    ret, info = best_return_walk(
        ctx, pos, left - reserve, beam=params["beam"], max_labels=params["max_labels"]
    )
    walk.extend(ret[1:])
    info["steps"] = len(steps)
    info["battery_left_at_return"] = left
    return walk, steps, split, info


def paper_walk(
    G: nx.Graph,
    base: Node,
    battery: float,
    *,
    reserve: float = 0.0,
    end: Node | None = None,
    distance_weight: float = 1.0,
) -> Plan:
    """The walk of :func:`plan_paper` (its defaults but ``distance_weight``), without records.

    Each step ranks the reward map for the chosen target alone and routes
    only its leg, without the other candidates and the return paths (what
    :mod:`covplan.planners.lookahead` does not read): the same targets and
    walk as :func:`plan_paper`, whose exact ball search finds the chosen
    target whatever the number of candidates. ``plan.steps`` is empty.

    Parameters
    ----------
    G, base, battery, reserve, end, distance_weight
        As in :func:`plan_paper`.

    Returns
    -------
    Plan
        ``walk``, ``targets`` and ``info`` as :func:`plan_paper`'s; no ``steps``.

    Raises
    ------
    CovplanInputError
        An invalid ``distance_weight``.
    InfeasibleError
        ``end`` cannot be reached within ``battery - reserve``.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> from covplan.importance import set_importance
    >>> G = set_importance(grid_from_dims(1, 4), [[0, 1, 1, 100]])
    >>> paper_walk(G, (0, 0), 7).walk
    ((0, 0), (0, 1), (0, 2), (0, 3), (0, 2), (0, 1), (0, 0))
    """
    params = _check_params(**{**PAPER_DEFAULTS, "distance_weight": distance_weight})
    battery, reserve = float(battery), float(reserve)
    end = check_end(G, base, end, battery - reserve)
    ctx = _context(G, base, end, params)
    walk, steps, split, info = _fly(ctx, base, battery, reserve, params, False)
    return make_plan(
        G,
        walk,
        battery=battery,
        reserve=reserve,
        method="paper",
        params=params,
        targets=[s.target for s in steps],
        split=split,
        info=info,
        end=end,
    )
