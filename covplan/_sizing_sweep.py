"""The rows of a battery sweep (:func:`covplan.size_battery`): planning, sharing, proofs.

Interface: :class:`Sweep` ``(G, base, uav, template, field, reserve_fraction,
method, params, bar, share)``; ``sweep.order(caps)`` the order to plan the
capacities in, ``sweep.row(capacity, refined)`` plans one (its own plan, or a
walk proven optimal for it), ``sweep.warm()`` gives every row the best known
walk that fits it, ``sweep.rows`` (capacity -> the row's record: its plan,
budget, feasibility) and ``sweep.reward(capacity)``. A row is never worse than
its :func:`covplan.plan_coverage` alone: its own plan (the same walk), or a
walk proven optimal for it (:mod:`covplan._sizing_proof`), or a walk that
collects more within its budget.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Hashable, Sequence
from typing import Any

import networkx as nx

from covplan._errors import InfeasibleError
from covplan._paths import TOL
from covplan._sizing_proof import (
    CLASS,
    COVER,
    count_bound,
    move_class,
    move_times,
    moves_bound,
    upper_bound,
)
from covplan.energy import apply_energy
from covplan.metrics import walk_energy
from covplan.plan import Plan, make_plan
from covplan.planners import plan_coverage
from covplan.planners._detours import detours
from covplan.planners._legs import _SHARED_LEGS
from covplan.planners._tour import node_rank
from covplan.planners.auto import AUTO_MAX_MOVES
from covplan.uav import Battery, FixedWing, Multirotor
from covplan.visits import discounted
from covplan.wind import WindField

__all__ = ["Sweep"]

#: The planner parameters of the visit state (:func:`covplan.plan_coverage`): every row is
#: planned and scored on the importance they leave (:func:`covplan.visits.discounted`).
_VISIT_KEYS = ("visited", "revisit_after", "now")
#: The scoring keywords of :func:`covplan.evaluate` a planner takes: every row is scored with them.
_SCORING_KEYS = ("alpha", "revisit_penalty", "unspent_penalty")


class Sweep:
    """The shared inputs of one sweep and the plans made so far (capacity -> entry)."""

    def __init__(
        self,
        G: nx.Graph,
        base: Hashable,
        uav: FixedWing | Multirotor,
        template: Battery,
        field: WindField | None,
        reserve_fraction: float,
        method: str,
        params: dict[str, Any],
        bar: Any,
        share: bool = True,
    ) -> None:
        self.G, self.base, self.uav, self.template = G, base, uav, template
        self.field, self.reserve_fraction = field, reserve_fraction
        params = dict(params)
        #: the visit state: every row plans on, and is scored on, the importance it leaves
        self.visits = {k: params.pop(k) for k in _VISIT_KEYS if k in params}
        #: the landing node and the scoring keywords every row's plan is scored with
        self.end = params.get("end")
        self.scoring = {k: params[k] for k in _SCORING_KEYS if k in params}
        self.method, self.params, self.bar = method, params, bar
        #: what ranks two walks of a row: the planner's objective, then reward, less energy
        self.by_score = params.get("objective") == "paper_score"
        self.rows: dict[float, dict[str, Any]] = {}
        self.share = share
        #: the legs routed by the sweep's plans so far, (a, b) -> path (see :meth:`plan`)
        self.legs: dict[Any, Any] = {}
        #: rows whose walk with the shared legs missed the budget (planned again without)
        self.fallbacks = 0
        #: the exact solver's bounds so far: (flight seconds, move class, bound, capacity)
        self.proofs: list[tuple[float, int | None, float, float]] = []
        #: proofs need the exact solver on a closed flight over ``G``'s own importance
        #: (no ``end``, no ``visited`` discount; see :meth:`proof`)
        plain = self.end is None and self.visits.get("visited") is None
        self.provable = share and method in ("auto", "optimal") and plain and not self.by_score
        imp = [float(v) for _, v in G.nodes(data="importance", default=0.0)]
        self.integral = all(abs(v) < 2.0**52 and v == math.floor(v) for v in imp)
        #: (shortest, longest) move time when all are equal on a bipartite graph (else None)
        self.times: tuple[float, float] | None = None
        self.graphs: dict[float, nx.Graph] = {}
        #: whether G is bipartite (closed walks of an even number of moves), once needed
        self.bipartite: bool | None = None
        #: what gave the bound of each row that has one: "solver" or "moves"
        self.kinds: dict[float, str] = {}
        self._rank: dict[Any, int] | None = None

    @property
    def rank(self) -> dict[Any, int]:
        """The node order that breaks the detours' ties (:func:`node_rank`)."""
        if self._rank is None:
            self._rank = node_rank(self.G.nodes)
        return self._rank

    def _battery(self, capacity: float) -> Battery:
        return dataclasses.replace(self.template, capacity_wh=capacity)

    def _graph(self, battery: Battery) -> nx.Graph:
        """The row's graph: its energies, and the importance the visit state leaves.

        ``plan_coverage(H, ..., visited=v)`` plans on ``discounted(H, v)``: planning
        on that graph is the same plan, and scoring on it gives the reward the
        planner saw.
        """
        H = self.graphs.pop(battery.capacity_wh, None)
        if H is None:
            H = apply_energy(self.G, self.uav, battery, wind=self.field)
        return discounted(H, self.visits.get("visited"), **_rest(self.visits))

    def _key(self, m: Any) -> tuple[float, ...]:
        """How two walks of a row rank: the planner's objective, then more reward, less energy."""
        if self.by_score:
            return (m.paper_score, m.reward, -m.energy)
        return (m.reward, -m.energy)

    def _seconds(self, battery: Battery) -> float:
        """The flight time the row's budget buys: ``budget_wh · 3600 / P``."""
        usable = battery.usable_wh
        budget = usable - usable * self.reserve_fraction
        return budget * 3600.0 / self.uav.power_w(self.uav.total_mass_kg(battery))

    def order(self, caps: Sequence[float]) -> list[float]:
        """The order to plan ``caps`` in, so that the proofs cover as many rows as they can.

        The shortest flight first: within a class of equal move times the
        first row's proof is the quickest and covers the rest, and a shorter
        row's walk, extended, may collect a longer row's bound of moves
        (:meth:`by_moves`). But with unequal move times (wind) and only
        flights the exact solver takes (at most ``AUTO_MAX_MOVES`` moves of a
        cell at the airspeed), the longest first: its proof covers the
        shorter flights. Infeasible capacities first.
        """
        if not self.provable:
            return list(caps)
        keys: dict[float, tuple[float, ...]] = {}
        for c in caps:
            battery = self._battery(c)
            try:
                self.uav.check_takeoff(battery)
            except InfeasibleError:
                keys[c] = (-math.inf,)
                continue
            if not self.graphs and self.field is None:
                self.graphs[c] = apply_energy(self.G, self.uav, battery)
                self.times = move_times(self.graphs[c])
            keys[c] = (self._seconds(battery),)
        cell = self.G.graph.get("cell_size")
        longest = max((k[0] for k in keys.values()), default=-math.inf)
        metres = float(cell) if isinstance(cell, int | float) and cell > 0 else math.inf
        if self.times is None and longest * self.uav.airspeed_ms / metres <= AUTO_MAX_MOVES:
            keys = {c: k if k[0] == -math.inf else (-k[0],) for c, k in keys.items()}
        return sorted(caps, key=lambda c: (keys[c], c))

    def proof(
        self, H: nx.Graph, budget: float, seconds: float
    ) -> tuple[dict[str, Any], float, float] | None:
        """A walk of an earlier row that is optimal for this row, by an earlier row's proof.

        Row ``a``'s bound covers this row ``b`` when every flight within
        ``b``'s budget is within ``a``'s: ``a`` flies longer, or both allow
        the same even number of moves. A walk that fits ``b``'s budget on its
        own graph and collects the bound is then optimal for ``b``. Returns
        (the row whose walk it is, the bound, the capacity whose proof gave
        the bound), or ``None`` when no proof covers this row or no known walk
        fits and collects its bound.
        """
        if not self.provable:
            return None
        cls = move_class(seconds, self.times)
        cover = [
            (ub, cap)
            for t, c, ub, cap in self.proofs
            if seconds * (1.0 + COVER) <= t or (cls is not None and c == cls)
        ]
        if not cover:
            return None
        ub, by = min(cover)
        known = self._fitting(H, budget, least=ub)
        return None if known is None else (known[0], ub, by)

    def _fitting(
        self, H: nx.Graph, budget: float, least: float = -math.inf
    ) -> tuple[dict[str, Any], float] | None:
        """The known walk that fits this row (on its graph ``H``) and collects most, less energy.

        Only the walks that collect at least ``least``; ties: the first row planned.
        """
        best, key = None, None
        for other in self.rows.values():
            walk = other.get("walk")
            if walk is None or other["reward_collected"] < least:
                continue
            if any(not H.has_edge(u, v) for u, v in itertools.pairwise(walk)):
                continue
            energy = walk_energy(H, walk)
            k = (other["reward_collected"], -energy)
            if energy <= budget and (key is None or k > key):
                best, key = other, k
        return None if best is None else (best, float(best["reward_collected"]))

    def by_moves(
        self, H: nx.Graph, budget: float
    ) -> tuple[float | None, tuple[list[Any], dict[str, Any]] | None, bool]:
        """The row's own bound of moves, and the best known walk extended by detours.

        Returns ``(bound, (walk, the row it came from), proven)``: ``bound`` is
        :func:`~covplan._sizing_proof.count_bound` (``None`` when the moves
        have no bound), the walk that of :meth:`_fitting` with detours
        spending this row's leftover battery, ``proven`` whether
        it collects the bound — then it is optimal for this row, whatever a
        search would find, and the row needs none. Otherwise the walk is a
        warm start for :meth:`warm`, beside the row's own plan.
        """
        if self.bipartite is None:
            self.bipartite = nx.is_bipartite(self.G.to_undirected(as_view=True))
        moves = moves_bound(H, budget, self.bipartite)
        if moves is None:
            return None, None, False
        bound = count_bound(H, self.base, budget, moves)
        known = self._fitting(H, budget)
        if known is None:
            return bound, None, False
        other, reward = known
        walk = list(other["walk"])
        if reward >= bound:
            return bound, (walk, other), True
        imp = {v: float(d) for v, d in H.nodes(data="importance", default=0.0)}
        walk = detours(H, walk, budget, self.rank, imp, pairs=True)
        if walk_energy(H, walk) > budget:
            return bound, None, False
        return bound, (walk, other), math.fsum(imp[v] for v in set(walk)) >= bound

    def plan(self, H: nx.Graph, budget: float) -> tuple[Plan, bool]:
        """The row's cold-start plan on its own graph ``H``, and whether it fell back.

        With sharing on, ``lookahead`` (also inside ``auto``) reuses the legs the
        sweep's earlier plans routed: a leg (the shortest path between two
        targets that collects the most) is found on the shortest-path DAG,
        built with a relative tolerance, and the energies of every row's graph
        are one power times the same move times — the same DAG, the same leg,
        whatever the battery. The walk is checked against the budget on ``H``
        and planned again without the shared legs if it missed it.
        """
        if not self.share:
            return plan_coverage(H, self.base, budget, method=self.method, **self.params), False
        token = _SHARED_LEGS.set((H, self.legs))
        try:
            plan = plan_coverage(H, self.base, budget, method=self.method, **self.params)
        finally:
            _SHARED_LEGS.reset(token)
        walk = plan.walk
        if walk_energy(H, walk) <= budget + TOL * max(1.0, budget):
            return plan, False
        self.fallbacks += 1
        return plan_coverage(H, self.base, budget, method=self.method, **self.params), True

    def row(self, capacity: float, refined: bool) -> dict[str, Any]:
        """Plan one capacity (cold start) and record its row."""
        battery = dataclasses.replace(self.template, capacity_wh=capacity)
        takeoff = self.uav.total_mass_kg(battery)
        row: dict[str, Any] = {
            "capacity_wh": capacity,
            "battery_kg": battery.mass_kg,
            "takeoff_kg": takeoff,
            "usable_wh": battery.usable_wh,
            "refined": refined,
        }
        try:
            self.uav.check_takeoff(battery)
        except InfeasibleError as exc:
            row.update(feasible=False, reason=str(exc), plan=None, graph=None)
            self.rows[capacity] = row
            self._tick()
            return row
        endurance = self.uav.endurance_s(battery)
        usable = battery.usable_wh
        reserve = usable * self.reserve_fraction
        budget = usable - reserve
        H = self._graph(battery)
        seconds = self._seconds(battery)
        cls = move_class(seconds, self.times)
        found = self.proof(H, budget, seconds)
        cold, extended, own = None, None, None
        if found is None and self.provable:
            own, extended, proven = self.by_moves(H, budget)
            if proven:
                assert own is not None and extended is not None
                walk, other = extended
                found = {**other, "walk": tuple(walk)}, own, capacity
                extended = None
        if found is not None:
            other, ub, by = found
            moves = by == capacity
            self.kinds.setdefault(by, "moves" if moves else "solver")
            plan = self._proved(H, other, usable, reserve, ub, by, moves=moves)
            self.proofs.append((seconds, cls, ub, by))
        else:
            cold, fallback = self.plan(H, budget)
            plan = self._scored(H, cold, cold.walk, usable, reserve, "cold", fallback)
            if extended is not None:  # a warm start beside the row's own plan
                src = f"warm {extended[1]['capacity_wh']:g} Wh, extended"
                cand = self._scored(H, cold, extended[0], usable, reserve, src)
                if self._key(cand.metrics) > self._key(plan.metrics):
                    plan = cand
            ub = upper_bound(cold, self.method, self.integral) if self.provable else None
            self.kinds[capacity] = "solver"
            if ub is None and own is not None and plan.metrics.reward >= own:
                ub, self.kinds[capacity] = own, "moves"  # its own plan collects its bound
            if ub is not None:
                self.proofs.append((seconds, cls, ub, capacity))
        row.update(
            endurance_min=endurance / 60.0,
            range_km=endurance * float(self.uav.airspeed_ms) / 1000.0,
            budget_wh=budget,
            reserve_wh=reserve,
            feasible=True,
            reason="",
            graph=None,  # rebuilt by :meth:`warm` when needed: 20 kept graphs cost time
            cold=cold,
            plan=plan,
            walk=plan.walk,
            reward_collected=plan.metrics.reward,
            seconds=seconds,
            walk_s=sum(float(H.edges[u, v]["time_s"]) for u, v in itertools.pairwise(plan.walk)),
        )
        self.rows[capacity] = row
        self._tick()
        return row

    def _proved(
        self,
        H: nx.Graph,
        other: dict[str, Any],
        usable: float,
        reserve: float,
        bound: float,
        by: float,
        moves: bool = False,
    ) -> Plan:
        """``other``'s walk as this row's plan, optimal by the proof of row ``by``.

        ``moves``: the bound is the row's own bound of moves, and the walk
        ``other``'s extended by detours (``other["walk"]``).
        """
        src = other["plan"]
        info = {
            "sizing": f"proof {by:g} Wh",
            "sizing_walk": f"{other['capacity_wh']:g} Wh" + (", extended" if moves else ""),
            "sizing_bound": self.kinds.get(by, "solver"),
            "status": "optimal",
            "objective": "reward",
            "bound": bound,
        }
        if self.method == "auto":
            info = {"auto": "optimal"} | info
        return make_plan(
            H,
            other["walk"],
            battery=usable,
            reserve=reserve,
            method=src.method,
            params=src.params,
            info=info,
            end=self.end,
            **self.scoring,
        )

    def _tick(self) -> None:
        if self.bar is not None:
            self.bar.update(1)

    def _scored(
        self,
        H: nx.Graph,
        cold: Plan,
        walk: Sequence[Any],
        usable: float,
        reserve: float,
        src: str,
        fallback: bool = False,
    ) -> Plan:
        info = dict(cold.info) | {"sizing": src}
        if fallback:
            info["sizing_fallback"] = True
        return make_plan(
            H,
            walk,
            battery=usable,
            reserve=reserve,
            method=cold.method,
            params=cold.params,
            targets=cold.targets if src == "cold" else (),
            info=info,
            end=self.end,
            **self.scoring,
        )

    def warm(self) -> None:
        """Give every row the best walk of all rows that fits its own budget (kept if better)."""
        done = [r for r in self.rows.values() if r["feasible"]]
        for row in done:
            if row["cold"] is None:  # optimal by a proof: nothing collects more
                continue
            best = row["plan"]
            key = self._key(best.metrics)
            # only walks that might fit (the move times are every row's) and collect as much
            limit = row["seconds"] * (1.0 + CLASS)
            others = [
                o
                for o in done
                if o is not row
                and o["walk"] != best.walk
                and (self.by_score or o["reward_collected"] >= key[0])
                and o["walk_s"] <= limit
            ]
            if not others:
                continue
            H = self._graph(self._battery(row["capacity_wh"]))
            for other in others:
                walk = other["walk"]
                if any(not H.has_edge(u, v) for u, v in itertools.pairwise(walk)):
                    continue
                if walk_energy(H, walk) > row["budget_wh"]:
                    continue
                src = f"warm {other['capacity_wh']:g} Wh"
                cand = self._scored(H, row["cold"], walk, row["usable_wh"], row["reserve_wh"], src)
                if self._key(cand.metrics) > key:
                    best, key = cand, self._key(cand.metrics)
            row["plan"] = best

    def reward(self, capacity: float) -> float:
        row = self.rows[capacity]
        return float(row["plan"].metrics.reward) if row["feasible"] else -math.inf


def _rest(visits: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in visits.items() if k != "visited"}
