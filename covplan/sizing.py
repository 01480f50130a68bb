"""Battery sizing: sweep battery capacities, plan each, pick the best battery for an area.

A bigger battery stores more energy but weighs more, and the power an aircraft
draws grows with its mass (:meth:`covplan.FixedWing.power_w`,
:meth:`covplan.Multirotor.power_w`). :func:`size_battery` turns each capacity
``c`` of a sweep into a :class:`~covplan.uav.Battery`, checks the take-off mass,
builds the graph of that aircraft and battery with
:func:`covplan.apply_energy`, plans on it with :func:`covplan.plan_coverage`
(reusing the legs routed by the rows before, which do not depend on the
battery, and skipping the rows a proof of optimality settles)
and tabulates the result; the :class:`Sizing` it returns names the
best row.

The endurance as a function of capacity
---------------------------------------
With ``m₀`` the airframe and payload, ``s`` the pack's specific energy
(Wh/kg), ``f`` its usable fraction, the battery's mass is ``m_b = c / s``, the
total mass ``m = m₀ + m_b`` and the still-air endurance
``T(c) = 3600 f c / P(m)`` seconds.

* **Fixed wing**, ``P(m) = k m`` with ``k = g V / ((L/D) η)``:
  ``T(c) = 3600 f c / (k (m₀ + c/s))`` rises, is concave, and tends to
  ``3600 f s / k`` as ``c → ∞`` — the range ``V T`` saturates at
  ``3.6 f s V / k`` km (with the defaults, 317 km), whatever the battery.
* **Multirotor**, ``P(m) = a m^{3/2} + b`` with
  ``a = g^{3/2} / (FM sqrt(2 ρ A))`` (hover, induced) and
  ``b = ½ ρ C_D A_f V³ / η`` (parasite, independent of the mass):
  ``dT/dc = 0`` where ``P(m) = m_b · P'(m)``, i.e. where

  ``a m^{3/2} + b − (3/2) a m_b m^{1/2} = 0,   m = m₀ + m_b``.

  With ``b = 0`` this gives ``m = (3/2) m_b``: the endurance peaks where the
  battery is two thirds of the take-off mass (``m_b = 2 m₀``). With ``b > 0``
  ``m_b = 2m/3 + 2b / (3 a m^{1/2})``: the peak moves to a heavier battery
  (the parasite power is a fixed cost that a bigger pack spreads over more
  energy). The left-hand side falls from ``a m₀^{3/2} + b > 0`` at
  ``m_b = 0`` and becomes negative, so there is exactly one root. For the
  default :class:`~covplan.uav.Multirotor` (``m₀`` = 2.7 kg, ``b`` = 43.75 W)
  the hover-only peak would be at ``m_b`` = 5.40 kg (810 Wh at 150 Wh/kg);
  with the parasite power it is at ``m_b`` = 6.01 kg (902 Wh, 69 % of the
  8.71 kg take-off mass, 33.5 min). Both are above its 6 kg take-off
  limit, so within the limit its endurance only rises (31.4 min at 495 Wh).

The reward as a function of capacity
------------------------------------
The flight's reward is a step function of the budget (a walk either fits or
it does not) and of the path, not a smooth function of the capacity: it is
found by planning each capacity. Between the best row and the grid point
below it, a bisection on that step function finds the lightest battery that
still reaches the best reward (rows with ``refined=True``).

Examples
--------
>>> from covplan import FixedWing, grid_from_dims, set_importance
>>> G = set_importance(grid_from_dims(1, 6, cell_size=2_000.0), [[0, 1, 1, 1, 1, 50]])
>>> s = size_battery(G, (0, 0), FixedWing(), [10, 20, 40], method="paper")
>>> s.table["capacity_wh"].tolist()
[10.0, 20.0, 30.0, 35.0, 36.25, 37.5, 40.0]
>>> s.table["reward"].tolist()
[1.0, 2.0, 4.0, 4.0, 54.0, 54.0, 54.0]
>>> float(s.best["capacity_wh"]), bool(s.best["refined"])  # the lightest for 54
(36.25, True)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Hashable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import networkx as nx
import numpy as np
import pandas as pd

from covplan._errors import CovplanInputError
from covplan._sizing_sweep import Sweep
from covplan._validate import check_choice, check_is_graph, check_node, check_number, show
from covplan.plan import Plan
from covplan.planners import METHODS
from covplan.uav import Battery, FixedWing, Multirotor
from covplan.wind import WindField, wind_field

__all__ = ["COLUMNS", "OBJECTIVES", "Sizing", "knee_index", "size_battery"]

#: The columns of :attr:`Sizing.table`, in order.
COLUMNS = (
    "capacity_wh",
    "battery_kg",
    "takeoff_kg",
    "endurance_min",
    "range_km",
    "usable_wh",
    "budget_wh",
    "reward",
    "cells",
    "unspent_wh",
    "paper_score",
    "reward_per_kg",
    "feasible",
    "reason",
    "refined",
)
#: The objectives that choose :attr:`Sizing.best`.
OBJECTIVES = ("reward", "reward_per_kg", "knee")
#: The knee's capacity step: "another 10 % of capacity".
KNEE_STEP = 0.10
#: The planner's objectives that are not the sweep's (``planner_objective=``).
_PLANNER_OBJECTIVES = ("paper_score",)


@dataclass(frozen=True)
class Sizing:
    """The result of :func:`size_battery`: one row per capacity and the best one.

    Attributes
    ----------
    table
        A :class:`pandas.DataFrame`, one row per capacity in ascending order
        (the grid's and the refinement's), columns :data:`COLUMNS`:
        ``capacity_wh``; ``battery_kg`` (the pack's mass); ``takeoff_kg``
        (airframe, payload and pack); ``endurance_min`` and ``range_km``
        (still-air cruise on the usable energy, range at the airspeed; NaN
        when too heavy); ``usable_wh``; ``budget_wh`` (``usable_wh`` less the
        reserve: what the planner may spend); ``reward``, ``cells`` (distinct
        cells), ``unspent_wh`` (usable energy left at landing) and
        ``paper_score`` of the row's plan; ``reward_per_kg`` (reward per
        kilogram of battery); ``feasible``; ``reason`` (why not, ``""`` when
        feasible); ``refined`` (added by the bisection).
    plans
        The plan of every row in row order (``None`` for an infeasible row).
        Each is scored on its own graph ``apply_energy(G, uav, battery,
        wind=wind)``: energies in Wh, battery ``usable_wh``, reserve
        ``usable_wh - budget_wh``, on the importance ``visited=`` leaves;
        ``plan.info["sizing"]`` says whether its walk is the row's own plan
        (``"cold"``), another row's walk that collects more within this row's
        budget (``"warm <capacity> Wh"``, ``", extended"`` when detours were
        added), or a walk proven optimal for this row by the bound of the row
        of that capacity (``"proof <capacity> Wh"``, the row planned no search
        of its own; ``plan.info["sizing_bound"]`` is ``"solver"`` or
        ``"moves"``, ``plan.info["sizing_walk"]`` names the row whose walk it
        is, ``plan.info["bound"]`` the bound; see :func:`size_battery`);
        ``plan.info["sizing_fallback"]`` is ``True`` when the walk made with the
        sweep's shared legs missed the row's budget and was planned again.
    objective, knee_fraction
        What chooses :attr:`best` (see there).
    uav
        The aircraft, with ``max_takeoff_kg`` as used for the feasibility.
    battery
        The battery template (capacity replaced for each row).
    wind
        The :class:`~covplan.wind.WindField` (``None`` in still air).

    Examples
    --------
    >>> from covplan import Multirotor, grid_from_dims, set_importance
    >>> G = set_importance(grid_from_dims(1, 4, cell_size=500.0), [[0, 1, 1, 9]])
    >>> s = size_battery(G, (0, 0), Multirotor(), [20, 600], method="paper", refine=False)
    >>> s.table["feasible"].tolist(), s.plans[1] is None
    ([True, False], True)
    >>> s.table["reason"][1][:40]
    'the total mass 6.7 kg (airframe 2.2 kg +'
    """

    table: pd.DataFrame
    plans: tuple[Plan | None, ...]
    objective: str
    knee_fraction: float
    uav: FixedWing | Multirotor
    battery: Battery
    wind: WindField | None

    @property
    def best(self) -> pd.Series | None:
        """The row chosen by :attr:`objective` among the feasible rows (``None``: none is).

        * ``"reward"``, ``"reward_per_kg"``: the largest value of that column;
        * ``"knee"``: the row :func:`knee_index` picks with :attr:`knee_fraction`.

        Ties go to the smallest capacity (the lightest battery).

        Examples
        --------
        >>> from covplan import FixedWing, grid_from_dims, set_importance
        >>> G = set_importance(grid_from_dims(1, 3, cell_size=2_000.0), [[0, 1, 5]])
        >>> s = size_battery(G, (0, 0), FixedWing(), [5, 15, 30], method="paper", refine=False)
        >>> float(s.best["capacity_wh"]), float(s.best["reward"])
        (15.0, 6.0)
        """
        i = _best_index(self.table, self.objective, self.knee_fraction)
        return None if i is None else self.table.iloc[i]

    @property
    def best_plan(self) -> Plan | None:
        """The plan of :attr:`best` (``None`` when no row is feasible).

        Examples
        --------
        >>> from covplan import FixedWing, grid_from_dims, set_importance
        >>> G = set_importance(grid_from_dims(1, 3, cell_size=2_000.0), [[0, 1, 5]])
        >>> s = size_battery(G, (0, 0), FixedWing(), [5, 15], method="paper", refine=False)
        >>> s.best_plan.walk
        ((0, 0), (0, 1), (0, 2), (0, 1), (0, 0))
        """
        i = _best_index(self.table, self.objective, self.knee_fraction)
        return None if i is None else self.plans[i]

    def battery_of(self, row: int) -> Battery:
        """The :class:`~covplan.uav.Battery` of row ``row`` (position in :attr:`table`).

        Parameters
        ----------
        row
            The row's position in :attr:`table`.

        Returns
        -------
        Battery
            The row's battery (the template with that capacity).

        Examples
        --------
        >>> from covplan import FixedWing, grid_from_dims
        >>> s = size_battery(grid_from_dims(1, 2), (0, 0), FixedWing(), [50], refine=False)
        >>> s.battery_of(0)
        Battery(capacity_wh=50.0, specific_energy_wh_per_kg=150.0, usable_fraction=0.8)
        """
        c = float(self.table["capacity_wh"].iloc[row])
        return dataclasses.replace(self.battery, capacity_wh=c)


def knee_index(capacity: Sequence[float], reward: Sequence[float], fraction: float) -> int | None:
    """The knee of a reward curve: the first capacity past which 10 % more buys little.

    The rule: with the points in ascending capacity, the knee is the first
    point ``i`` such that the best reward within the next 10 % of capacity —
    over the points ``j`` with ``c_i < c_j <= 1.1 c_i``, and always including
    the next point ``i + 1`` (so a grid coarser than 10 % still compares
    neighbours) — is less than ``(1 + fraction) · R_i``. The last point is the
    knee when no earlier one is (there is nothing more to buy).

    Parameters
    ----------
    capacity
        Capacities, ascending.
    reward
        The reward at each.
    fraction
        The relative gain below which more capacity is not worth it.

    Returns
    -------
    int or None
        Position of the knee; ``None`` for no points.

    Examples
    --------
    >>> knee_index([100, 200, 300, 400], [10, 50, 52, 60], 0.05)
    1
    """
    c = [float(x) for x in capacity]
    r = [float(x) for x in reward]
    for i in range(len(c)):
        window = [
            r[j] for j in range(i + 1, len(c)) if j == i + 1 or c[j] <= c[i] * (1 + KNEE_STEP)
        ]
        if not window or max(window) < (1.0 + fraction) * r[i]:
            return i
    return None


def _best_index(table: pd.DataFrame, objective: str, fraction: float) -> int | None:
    rows = [i for i in range(len(table)) if bool(table["feasible"].iloc[i])]
    if not rows:
        return None
    if objective == "knee":
        caps = table["capacity_wh"].iloc[rows].tolist()
        k = knee_index(caps, table["reward"].iloc[rows].tolist(), fraction)
        return None if k is None else rows[k]
    values = table[objective].iloc[rows].to_numpy(dtype=float)
    return rows[int(np.argmax(values))]  # the first maximum: rows ascend in capacity


def _capacities(capacities_wh: Any) -> list[float]:
    if isinstance(capacities_wh, str | bytes) or not isinstance(capacities_wh, Iterable):
        msg = (
            f"capacities_wh={show(capacities_wh)} is not a sequence of capacities; "
            "pass battery capacities in Wh, e.g. [100, 200, 300] or range(50, 1001, 50)"
        )
        raise CovplanInputError(msg)
    values = list(capacities_wh)
    if not values:
        msg = "capacities_wh is empty; pass at least one battery capacity in Wh, e.g. [100, 200]"
        raise CovplanInputError(msg)
    out = [
        check_number(v, f"capacities_wh[{i}]", above=True, meaning="a battery capacity in Wh")
        for i, v in enumerate(values)
    ]
    return sorted(set(out))


def _refine(sweep: Sweep, objective: str, fraction: float, tol_wh: float | None) -> None:
    """Bisect below the best row to the smallest capacity that reaches its reward."""
    table = _table(sweep)
    i = _best_index(table, objective, fraction)
    if i is None or i == 0:
        return
    hi = float(table["capacity_wh"].iloc[i])
    lo = float(table["capacity_wh"].iloc[i - 1])
    target = sweep.reward(hi)
    tol = (hi - lo) / 16.0 if tol_wh is None else tol_wh
    while hi - lo > tol:
        mid = (lo + hi) / 2.0
        if mid in sweep.rows:
            break
        if sweep.bar is not None:
            sweep.bar.total += 1
            sweep.bar.refresh()
        sweep.row(mid, refined=True)
        sweep.warm()
        if sweep.reward(mid) >= target:
            hi = mid
        else:
            lo = mid


def _table(sweep: Sweep) -> pd.DataFrame:
    records = []
    for c in sorted(sweep.rows):
        row = sweep.rows[c]
        rec = {k: row.get(k, math.nan) for k in COLUMNS[:7]}
        plan = row["plan"]
        if plan is not None:
            m = plan.metrics
            rec |= {
                "reward": m.reward,
                "cells": m.distinct_cells,
                "unspent_wh": m.unspent,
                "paper_score": m.paper_score,
                "reward_per_kg": m.reward / row["battery_kg"],
            }
        rec |= {k: row[k] for k in ("feasible", "reason", "refined")}
        records.append(rec)
    table = pd.DataFrame.from_records(records, columns=list(COLUMNS))
    table["cells"] = table["cells"].astype("Int64")
    for col in ("feasible", "refined"):
        table[col] = table[col].astype(bool)
    return table


def size_battery(
    G: nx.Graph,
    base: Hashable,
    uav: FixedWing | Multirotor,
    capacities_wh: Iterable[float],
    *,
    battery: Battery | None = None,
    wind: Any = None,
    method: str = "auto",
    reserve_fraction: float = 0.0,
    max_takeoff_kg: float | None = None,
    objective: str = "reward",
    knee_fraction: float = 0.05,
    refine: bool = True,
    refine_tol_wh: float | None = None,
    progress: bool = False,
    share: bool = True,
    planner_objective: str | None = None,
    **planner_params: Any,
) -> Sizing:
    """Plan a flight for each battery capacity and choose the best battery.

    Parameters
    ----------
    G
        A covplan grid with node ``importance`` and edge ``length`` (metres),
        as from :func:`covplan.grid_from_boundary`; not changed.
    base
        The base cell.
    uav
        The aircraft (:class:`~covplan.uav.FixedWing` or
        :class:`~covplan.uav.Multirotor`).
    capacities_wh
        The capacities to try, Wh (sorted; duplicates count once).
    battery
        A template :class:`~covplan.uav.Battery` (specific energy, usable
        fraction) whose capacity is replaced by each capacity
        (:func:`dataclasses.replace`); ``None``: ``Battery(c)`` with its
        defaults.
    wind
        As for :func:`covplan.apply_energy` (read once, for every row).
    method
        The planner, as for :func:`covplan.plan_coverage`.
    reserve_fraction
        Share of the usable energy kept at landing on top of the battery's own
        unusable share (0: none); the planner's budget is
        ``usable_wh · (1 − reserve_fraction)``.
    max_takeoff_kg
        The take-off mass limit (``None``: the aircraft's ``max_takeoff_kg``).
        A heavier row is infeasible, with the reason, not an error.
    objective
        What :attr:`Sizing.best` maximises: ``"reward"``, ``"reward_per_kg"``
        (reward per kg of battery), or ``"knee"`` (:func:`knee_index`: the first
        capacity past which another 10 % of capacity buys less than
        ``knee_fraction`` more reward). Ties go to the smallest capacity.
    knee_fraction
        The relative gain of the ``"knee"`` rule (0.05: 5 %).
    refine
        Bisect between the best row and the grid point below it to the
        smallest capacity that reaches the best row's reward, to
        ``refine_tol_wh`` (default: a sixteenth of that grid step, four
        bisections); each probe is a row with ``refined=True``.
    refine_tol_wh
        The bisection's tolerance, Wh.
    progress
        Show a :mod:`tqdm` progress bar (one tick per capacity planned).
    share
        Reuse the legs earlier rows routed and take the rows an earlier
        row's proof settles (see Notes); ``False``: every row is planned in
        full, as its plan alone is (more time, never more reward).
    planner_objective
        The ``objective`` of the planner (``method="optimal"`` or ``"auto"``:
        ``"reward"`` or ``"paper_score"``), which ``objective`` above, the
        sweep's own, would shadow; ``None``: the planner's default. With
        ``"paper_score"`` a row's walks rank by their paper score (then
        reward) and no row is taken by proof (the bound is in reward).
    **planner_params
        Passed to :func:`covplan.plan_coverage` (e.g. ``seed``, ``time_limit``,
        ``visited``: every row is then planned and scored on the importance
        the visit state leaves, and its ``reward`` is :func:`covplan.evaluate`'s
        on that importance).

    Returns
    -------
    Sizing
        ``.table`` (one row per capacity, ascending), ``.best``, ``.plans``.

    Raises
    ------
    CovplanInputError
        ``capacities_wh`` empty or holding a value that is not a number > 0;
        ``uav`` or ``battery`` of the wrong type; a bad ``reserve_fraction``,
        ``max_takeoff_kg``, ``knee_fraction`` or ``refine_tol_wh``; an unknown
        ``objective`` or ``method``; a bad ``wind``.
    NodeNotInGraphError
        ``base`` is not in ``G``.

    Notes
    -----
    Every row is planned from scratch on its own graph
    ``apply_energy(G, uav, battery, wind=wind)`` with its ``budget_wh``, so a
    row is what that :func:`covplan.plan_coverage` call gives — unless a
    proof settles it (below); then each row also tries the walks of the
    other rows that fit its own budget on its own graph and keeps the best
    (by reward, then lower energy). So a row is never worse than its plan
    made alone.

    Rows taken by proof (``method="auto"`` or ``"optimal"``, ``share=True``).
    A move's energy is the row's power ``P`` times the move's time, so a
    closed walk fits a row's budget exactly when its time is at most
    ``T = budget_wh / P``. A bound ``U`` on the reward of every walk within
    row ``b``'s budget, and a known walk that fits ``b`` on its own graph and
    collects ``U``, make that walk optimal for ``b``: no plan of ``b`` alone
    collects more, and ``b`` takes it without a search
    (``plan.info["sizing"] == "proof <capacity> Wh"``, the row whose bound it
    is; ``plan.info["sizing_bound"]`` says which bound). Two bounds:

    * ``"solver"``: the exact solver's bound ``U_a`` on row ``a`` covers
      ``b`` when every walk within ``T_b`` is within ``T_a`` — ``T_b < T_a``,
      or, in still air where every move takes the same time ``τ`` on the
      bipartite grid, both allow the same even number of moves
      ``2·floor(T / 2τ)``;
    * ``"moves"``: the row's own: a closed walk of at most ``M`` moves
      collects at most the base and the ``M - 1`` most important cells in
      reach; ``M`` is the budget over the least energy per move, evened out
      in wind by a potential (a headwind's cost and a tailwind's saving
      cancel around a closed walk). The walk tried is the best known walk
      that fits, extended by detours; when it falls short it is a warm
      start beside the row's own plan (``"warm <capacity> Wh, extended"``).

    The rows are planned shortest flight first (a class's first row's proof
    is the quickest, and a shorter row's walk is what a longer row extends);
    in wind, when every flight is short enough for the exact solver, longest
    first (its proof covers shorter flights). Rows of ``lookahead`` or
    ``paper``, rows whose solver did not finish and do not collect their
    bound of moves, and every row with ``visited=``, ``end=`` or
    ``planner_objective="paper_score"`` are planned in full. The argument in
    full is in :mod:`covplan._sizing_proof`.

    What does not depend on the capacity is shared: the wind (read once) and,
    with ``share=True``, the legs of ``lookahead`` (run by ``auto`` too): the
    rows' graphs are one graph of move times scaled by each row's power, and a
    leg (the shortest path between two targets that collects the most) is
    chosen on the shortest-path DAG, built with a relative tolerance, so it is
    the same on all of them. The walks of the rows planned are those of
    ``share=False``; a walk that missed its budget would be planned again
    without the shared legs (``plan.info["sizing_fallback"]``). One graph with
    scaled budgets would share more but not give the same plans: ties exact
    in real arithmetic fall to each graph's own rounding.

    Examples
    --------
    >>> from covplan import Multirotor, grid_from_dims, set_importance
    >>> imp = [[0, 1, 1], [1, 5, 1], [1, 1, 9]]
    >>> G = set_importance(grid_from_dims(3, 3, cell_size=1_000.0), imp)
    >>> s = size_battery(G, (0, 0), Multirotor(), [20, 40, 80], method="paper")
    >>> s.table["capacity_wh"].tolist()
    [20.0, 40.0, 60.0, 65.0, 67.5, 70.0, 80.0]
    >>> s.table["reward"].tolist()
    [1.0, 1.0, 7.0, 7.0, 8.0, 8.0, 8.0]
    >>> float(s.best["capacity_wh"]), bool(s.best["refined"])
    (67.5, True)
    """
    check_is_graph(G, "size_battery")
    base = check_node(G, base)
    if not isinstance(uav, FixedWing | Multirotor):
        msg = (
            f"uav={show(uav)} is not an aircraft; pass covplan.FixedWing() or covplan.Multirotor()"
        )
        raise CovplanInputError(msg)
    if battery is not None and not isinstance(battery, Battery):
        msg = (
            f"battery={show(battery)} is not a covplan.Battery; pass a template such as "
            "Battery(1.0, specific_energy_wh_per_kg=200) (its capacity is replaced) or None"
        )
        raise CovplanInputError(msg)
    caps = _capacities(capacities_wh)
    if objective in _PLANNER_OBJECTIVES:
        msg = (
            f"objective={objective!r} is not one of size_battery's objectives {OBJECTIVES} "
            f"(what chooses the best row); for the planner's objective pass "
            f"planner_objective={objective!r}"
        )
        raise CovplanInputError(msg)
    objective = check_choice(objective, "objective", OBJECTIVES)
    if planner_objective is not None:
        if method not in ("optimal", "auto"):
            msg = (
                f"planner_objective={planner_objective!r} is an objective of the exact "
                f"solver; method={method!r} takes none: use method='optimal' or 'auto', "
                "or drop it"
            )
            raise CovplanInputError(msg)
        planner_params["objective"] = planner_objective
    method = check_choice(method, "method", sorted(METHODS))
    rf = check_number(
        reserve_fraction, "reserve_fraction", maximum=1.0, meaning="of the usable energy"
    )
    if rf >= 1.0:
        msg = (
            f"reserve_fraction={show(reserve_fraction)} leaves nothing to fly; "
            "use a value in [0, 1)"
        )
        raise CovplanInputError(msg)
    kf = check_number(knee_fraction, "knee_fraction", meaning="a relative reward gain, e.g. 0.05")
    tol = None
    if refine_tol_wh is not None:
        tol = check_number(refine_tol_wh, "refine_tol_wh", above=True, meaning="Wh")
    if max_takeoff_kg is not None:
        limit = check_number(max_takeoff_kg, "max_takeoff_kg", above=True, meaning="kg")
        uav = dataclasses.replace(uav, max_takeoff_kg=limit)
    template = battery if battery is not None else Battery(1.0)
    field = None if wind is None else wind_field(G, wind)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(caps), desc="size_battery", unit="battery")
    try:
        params = dict(planner_params)
        sweep = Sweep(G, base, uav, template, field, rf, method, params, bar, bool(share))
        for c in sweep.order(caps):
            sweep.row(c, refined=False)
        sweep.warm()
        if refine:
            _refine(sweep, objective, kf, tol)
    finally:
        if bar is not None:
            bar.close()
    table = _table(sweep)
    plans = tuple(sweep.rows[c]["plan"] for c in sorted(sweep.rows))
    return Sizing(table, plans, objective, kf, uav, template, field)
