"""Fleets and sorties: several flights sharing one area (:func:`plan_fleet`).

A :class:`Vehicle` is a base, a battery and a landing node (``end``: back at
the base by default, or a one-way flight to a recovery site); several
vehicles may share a base — sorties from one base with fresh batteries are
vehicles with the same base. :func:`plan_fleet` plans one flight per
vehicle, from its base to its end, so that the team collects the most
importance: the objective is the importance of the *distinct* cells the
team covers (a cell seen by two flights counts once), ties broken by less
total energy, then by the earlier candidate (vehicles are tried in their
order).

Methods
-------
``"sequential"``
    Each vehicle in turn is planned with the single-flight planner
    ``planner=`` (default ``"paper"``) on the importance the earlier flights
    left (a copy of ``G`` whose covered cells are worth 0; ``G`` is never
    modified): the paper's method extended to a team, and the baseline.
``"lookahead"``
    The tours improved jointly. Starts: the sequential plan with
    ``planner="lookahead"`` and the sequential plan with ``planner=``; the
    better is improved by moves between tours, each a re-planning with
    ``method="lookahead"`` on the importance the other flights leave:

    * *re-plan*: one vehicle re-planned on what all the others leave;
    * *relocate / exchange*: vehicle ``j`` re-planned on what the others
      except ``i`` leave (so ``j`` may take cells, whole clusters, from
      ``i``'s tour), then ``i`` re-planned on what the others, ``j``'s new
      tour included, leave (``i`` takes others in exchange).

    A move is kept when the team's (reward, −energy) improves; rounds of all
    the moves repeat until one brings no gain (at most ``rounds``). The
    result is never below either start.

    On *dense* undirected graphs — at most :data:`TEAM_MAX_NODES` nodes of
    mean degree at least ``min(TEAM_MIN_DEGREE, n − 1)``, e.g. complete
    graphs, where a leg is one edge and collects nothing on the way — and
    two vehicles or more, the moves are a *team search* instead
    (:mod:`covplan._fleet_op`): an iterated local search over all the tours
    at once on the shortest-path closure of the valuable nodes, with a
    shared pool of targets (insertion into whichever tour takes a target
    best, swaps with the pool), relocate, exchange and *cross* (two tours
    exchange the tails of their target sequences, each keeping its end),
    started from scratch and kept only when it beats the sequential plan
    with ``planner=`` (the lookahead start is not made there).

    On other undirected graphs (grids) with two vehicles or more the
    re-planning moves are followed by a *grid team search*
    (:mod:`covplan._fleet_grid`): the same search on the leg closure of a
    candidate set (the walks' valuable nodes and the most important others
    within reach, at most 300 in all), from the moves' targets; its walks
    (legs that collect the most on the way, then detours on what the other
    walks leave) are kept when the team's (reward, −energy) improves, and
    then each vehicle is re-planned once on what the others leave.
    ``info["team_search"] == "grid"``; ``moves_reward``,
    ``team_search_reward`` and ``team_kept`` say which won. DiGraphs keep
    the re-planning moves only (the search needs symmetric leg energies).

    On graphs of more than :data:`LARGE_NODES` nodes (the island at 250 m
    and finer) every re-planning costs a whole single-flight plan, so
    ``lookahead`` makes one start, each vehicle in turn with the
    single-flight ``"lookahead"`` (each flight never below ``"paper"``'s on
    the importance the earlier flights left), and no moves;
    ``info["large"]`` says so.
``"optimal"``
    An exact MILP for small instances (:mod:`covplan._fleet_milp`): one walk
    per vehicle (the single-flight ``optimal`` model per vehicle, with its
    flow connectivity) and a shared "covered" variable per cell, so a cell
    seen by several flights counts once. Lexicographic: the most team reward
    (proven, with its bound and gap), then the least total energy for it.
    ``solver="auto"|"scip"|"highs"``, ``time_limit=60`` (seconds of the
    MILP, both stages; after a time-out the ``"lookahead"`` plan's time
    comes on top), ``mip_gap=1e-6``. Out of time, the better of the solver's incumbent and
    the ``"lookahead"`` plan comes back, with ``info["status"] ==
    "time_limit"`` and the proven ``bound`` and ``gap``.
``"auto"``
    ``"optimal"`` when the fleet is small — at most :data:`AUTO_MAX_VEHICLES`
    vehicles and at most :data:`AUTO_MAX_EDGES` edges within reach summed over
    the vehicles (an edge is within a vehicle's reach when some walk from its
    base to its end within ``battery - reserve`` can use it) — with a time
    limit of :data:`AUTO_TIME_LIMIT` seconds, its plans kept only when the
    reward is proven optimal; otherwise (or when the proof does not finish)
    ``"lookahead"``. ``info["auto"]`` says which ran.

Every method works on undirected graphs, DiGraphs (wind) and complete
graphs, as the single-flight planners.

Scoring
-------
``fleet.plans[i]`` is vehicle ``i``'s flight scored on its own
(``plan.metrics`` by :func:`covplan.evaluate` on the effective importance, as
if it flew alone). ``fleet.metrics`` (:class:`FleetMetrics`) is recomputed
from the walks by :func:`evaluate_fleet`: the team reward, the distinct cells,
the cells seen more than once, energy and unspent energy per vehicle, and the
paper's score extended to the team — every position of any walk on a cell
already seen (by that flight or another, the base of a second sortie from
the same base included; a walk's landing, its closing return to its base or
its arrival at the end of a one-way flight, excepted) is a revisit.
"""

from __future__ import annotations

import dataclasses
import importlib
import sys
import time
from collections.abc import Hashable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import networkx as nx

from covplan import _fleet_grid, _fleet_milp, _fleet_op, _nxbulk
from covplan._errors import CovplanInputError, InfeasibleError, WalkError
from covplan._types import Node
from covplan._validate import (
    check_battery,
    check_choice,
    check_graph,
    check_int,
    check_is_graph,
    check_node,
    check_number,
)
from covplan.metrics import evaluate
from covplan.plan import Plan, make_plan
from covplan.planners import METHODS, plan_coverage
from covplan.planners._params import keyword_names
from covplan.planners._reach import check_end
from covplan.visits import discounted

__all__ = ["FLEET_METHODS", "FleetMetrics", "FleetPlan", "Vehicle", "evaluate_fleet", "plan_fleet"]

#: The fleet planning methods.
FLEET_METHODS = ("auto", "sequential", "lookahead", "optimal")

_TOL = 1e-9

#: The parameters of ``method="optimal"`` (the fleet MILP), not passed to the single flights.
_OPTIMAL_PARAMS = ("solver", "time_limit", "mip_gap")
#: ``auto`` tries the MILP for at most this many vehicles...
AUTO_MAX_VEHICLES = 3
#: ... and at most this many edges within reach, summed over the vehicles...
AUTO_MAX_EDGES = 40
#: ... with this time limit (seconds), keeping its plans only when proven optimal.
AUTO_TIME_LIMIT = 10.0
#: ``lookahead``'s team search on the matrix (:mod:`covplan._fleet_op`) runs on undirected
#: graphs of at most this many nodes whose mean degree is at least min(TEAM_MIN_DEGREE, n - 1)
#: (dense graphs, e.g. complete ones, where a leg is one edge and collects nothing on the way).
TEAM_MAX_NODES = 1500
#: On graphs of more nodes than this, ``lookahead`` plans one start, each vehicle in turn with
#: the single-flight ``lookahead`` (itself never below ``paper`` on the same importance), and
#: no moves: a re-planning costs a whole single-flight plan there (see docs/fleets.md).
LARGE_NODES = 100_000
TEAM_MIN_DEGREE = 8


@dataclass(frozen=True)
class Vehicle:
    """One flight of a fleet: where it takes off, its battery, where it lands.

    Attributes
    ----------
    base
        The node it takes off from.
    battery
        Its battery, in the units of G's edge ``energy`` (a finite number >= 0).
    end
        Where it lands: ``None`` (back at ``base``), or another node for a
        one-way flight (to a recovery site); its plan is a walk from ``base``
        to ``end`` (see ``end=`` of :func:`covplan.plan_coverage`).
    name
        Its name in legends and file names (``None``: ``"vehicle1"``,
        ``"vehicle2"``... by position in the fleet).

    Raises
    ------
    CovplanInputError
        A battery that is not a finite number >= 0, a name that is not a
        non-empty string, a base or end that is not hashable.

    Examples
    --------
    >>> Vehicle((7, 6), 40)
    Vehicle(base=(7, 6), battery=40.0, end=None, name=None)
    >>> Vehicle((7, 6), 40, name="kona-1").name
    'kona-1'
    >>> Vehicle((7, 6), 40, end=(13, 8)).end  # one way, landing at Hilo
    (13, 8)
    """

    base: Node
    battery: float
    end: Node | None = field(default=None, kw_only=True)
    name: str | None = field(default=None, kw_only=True)

    def __post_init__(self) -> None:
        for what, node in (("base", self.base), ("end", self.end)):
            if not isinstance(node, Hashable):
                msg = f"Vehicle {what}={node!r} is not hashable; pass a node of the graph"
                raise CovplanInputError(msg)
        b = check_number(self.battery, "Vehicle battery", meaning="battery units (G's energy)")
        object.__setattr__(self, "battery", b)
        if self.name is not None and (not isinstance(self.name, str) or not self.name.strip()):
            msg = f"Vehicle name={self.name!r} is not a non-empty string; pass e.g. name='uav1'"
            raise CovplanInputError(msg)


@dataclass(frozen=True)
class FleetMetrics:
    """The team's scores, recomputed from the walks (see :func:`evaluate_fleet`).

    Attributes
    ----------
    reward
        Importance of the distinct cells the team saw.
    distinct_cells, coverage_area
        The distinct cells, and their area (``cell_size²`` each).
    repeated_cells
        Distinct cells seen more than once (by one flight or several).
    revisits
        Positions on a cell already seen (a walk's landing excepted: its
        closing return, or its arrival at its end).
    vehicle_rewards
        Per vehicle, the importance of the cells it saw first (vehicles in
        order); they sum to ``reward``.
    energy, unspent, time_s
        Per vehicle.
    total_energy
        Sum of ``energy``.
    paper_score
        ``reward − revisit_penalty·revisits − unspent_penalty·Σ unspent``.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> G = grid_from_dims(1, 3)
    >>> m = evaluate_fleet(G, [[(0, 1), (0, 0), (0, 1)], [(0, 1), (0, 2), (0, 1)]], [2, 3])
    >>> m.reward, m.repeated_cells, m.revisits, m.unspent, m.paper_score
    (3.0, 1, 1, (0.0, 1.0), -98.0)
    """

    reward: float
    distinct_cells: int
    coverage_area: float
    repeated_cells: int
    revisits: int
    vehicle_rewards: tuple[float, ...]
    energy: tuple[float, ...]
    unspent: tuple[float, ...]
    time_s: tuple[float, ...]
    total_energy: float
    paper_score: float

    def as_dict(self) -> dict[str, Any]:
        """The metrics as a plain dict.

        Returns
        -------
        dict
            Field name to value.

        Examples
        --------
        >>> from covplan.grid import grid_from_dims
        >>> evaluate_fleet(grid_from_dims(1, 2), [[(0, 0)]], [1]).as_dict()["reward"]
        1.0
        """
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class FleetPlan:
    """One closed flight per vehicle and how the team scores.

    Attributes
    ----------
    plans
        One :class:`covplan.Plan` per vehicle, in the order of ``vehicles``,
        each a valid flight on its own, scored alone.
    metrics
        :class:`FleetMetrics` recomputed from the walks.
    vehicles
        The vehicles.
    method, params
        The fleet method and its parameters.
    info
        Diagnostics: the starts' rewards, the moves tried and kept, rounds,
        ``team_search`` / ``large`` (which rule of ``"lookahead"`` ran:
        ``True`` the dense graphs' search, ``"grid"`` the grid team search,
        with ``moves_reward``, ``team_search_reward``, ``team_kept`` and its
        CPU seconds ``team_search_cpu``);
        for ``"optimal"`` (and ``"auto"`` when it ran the MILP) ``status``,
        ``bound`` (proven upper bound on the team reward), ``gap``
        (``(bound - reward) / max(1, |bound|)``), ``solver``,
        ``energy_status``, ``model`` sizes, ``seconds`` and ``source``
        (``"milp"`` or ``"lookahead"``).

    Examples
    --------
    >>> from covplan import grid_from_dims, set_importance
    >>> G = set_importance(grid_from_dims(1, 5), [[9, 1, 0, 1, 9]])
    >>> fleet = plan_fleet(G, [Vehicle((0, 0), 2), Vehicle((0, 4), 2)], method="sequential")
    >>> fleet.names, fleet.metrics.reward
    (('vehicle1', 'vehicle2'), 20.0)
    """

    plans: tuple[Plan, ...]
    metrics: FleetMetrics
    vehicles: tuple[Vehicle, ...]
    method: str
    params: Mapping[str, Any]
    info: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))

    @property
    def names(self) -> tuple[str, ...]:
        """Each vehicle's name (``"vehicle<i>"``, from 1, for an unnamed one).

        Examples
        --------
        >>> from covplan import grid_from_dims
        >>> G = grid_from_dims(1, 2)
        >>> plan_fleet(G, [Vehicle((0, 0), 0, name="a"), Vehicle((0, 1), 0)]).names
        ('a', 'vehicle2')
        """
        return vehicle_names(self.vehicles)


def vehicle_names(vehicles: Sequence[Vehicle]) -> tuple[str, ...]:
    """Names of the vehicles, ``"vehicle<i>"`` (from 1) for unnamed ones.

    Examples
    --------
    >>> vehicle_names([Vehicle((0, 0), 1), Vehicle((0, 0), 1, name="spare")])
    ('vehicle1', 'spare')
    """
    return tuple(v.name or f"vehicle{i + 1}" for i, v in enumerate(vehicles))


def evaluate_fleet(
    G: nx.Graph,
    walks: Sequence[Sequence[Node]],
    batteries: Sequence[float],
    *,
    revisit_penalty: float = 100.0,
    unspent_penalty: float = 1.0,
    ends: Sequence[Node | None] | None = None,
) -> FleetMetrics:
    """Score a team of walks on ``G`` (each checked by :func:`covplan.evaluate`).

    Parameters
    ----------
    G
        Graph with node ``importance`` and edge ``energy``.
    walks
        One walk per vehicle: closed, or ending at the vehicle's ``end``.
    batteries
        Each vehicle's starting battery.
    revisit_penalty, unspent_penalty
        The paper's score: −100 per revisit, −1 per unspent unit.
    ends
        Each vehicle's landing node (``None`` for a closed flight); ``None``
        (default): every walk is closed. A walk's landing is never a revisit;
        the landing cell of a one-way flight counts as seen.

    Returns
    -------
    FleetMetrics
        The team's metrics, recomputed from the walks.

    Raises
    ------
    WalkError
        A walk that is not a valid flight within its battery (closed, or
        ending at its ``end``), or walks, batteries and ends of different
        lengths.

    Examples
    --------
    >>> from covplan import grid_from_dims, set_importance
    >>> G = set_importance(grid_from_dims(1, 3), [[5, 1, 5]])
    >>> evaluate_fleet(G, [[(0, 0), (0, 1), (0, 0)], [(0, 2)]], [2, 0]).vehicle_rewards
    (6.0, 5.0)
    >>> evaluate_fleet(G, [[(0, 0), (0, 1)]], [1], ends=[(0, 1)]).reward  # one way
    6.0
    """
    check_is_graph(G, "evaluate_fleet")
    walks = [list(w) for w in walks]
    batteries = list(batteries)
    if len(walks) != len(batteries):
        msg = f"{len(walks)} walks but {len(batteries)} batteries; give one battery per walk"
        raise WalkError(msg)
    ends = [None] * len(walks) if ends is None else list(ends)
    if len(ends) != len(walks):
        msg = f"{len(walks)} walks but {len(ends)} ends; give one end (or None) per walk"
        raise WalkError(msg)
    singles = [
        evaluate(G, w, b, revisit_penalty=revisit_penalty, unspent_penalty=unspent_penalty, end=e)
        for w, b, e in zip(walks, batteries, ends, strict=True)
    ]
    seen: dict[Node, int] = {}
    firsts: list[float] = []
    revisits = 0
    for w in walks:
        own = 0.0
        for i, n in enumerate(w):
            if i == len(w) - 1 and len(w) > 1 and n in seen:  # the landing: no revisit
                continue
            if n in seen:
                revisits += 1
            else:
                own += float(G.nodes[n]["importance"])
            seen[n] = seen.get(n, 0) + 1
        firsts.append(own)
    reward = float(sum(float(G.nodes[n]["importance"]) for n in seen))
    size = float(G.graph.get("cell_size", 1.0))
    unspent = tuple(m.unspent for m in singles)
    rp = float(revisit_penalty)
    up = float(unspent_penalty)
    return FleetMetrics(
        reward=reward,
        distinct_cells=len(seen),
        coverage_area=size**2 * len(seen),
        repeated_cells=sum(1 for c in seen.values() if c > 1),
        revisits=revisits,
        vehicle_rewards=tuple(firsts),
        energy=tuple(m.energy for m in singles),
        unspent=unspent,
        time_s=tuple(m.time_s for m in singles),
        total_energy=float(sum(m.energy for m in singles)),
        paper_score=reward - rp * revisits - up * sum(unspent),
    )


class _Residual:
    """A working view of the (effective) graph whose covered cells are worth 0.

    It shares the graph's edges and node attribute dicts (an overlay, see
    :func:`covplan._nxbulk.overlay`, not a copy: a million-cell grid would cost
    seconds and a gigabyte per fleet); a covered cell gets its own dict with
    ``importance`` 0, and its shared dict back when it is no longer covered.
    The overlay's cached array view of the energies (built once, on the first
    planning call) stays valid: only node attributes change.
    """

    def __init__(self, G: nx.Graph) -> None:
        self.G = _nxbulk.overlay(G)
        self.data = _nxbulk.node_dicts(G)
        self.imp = {n: float(d) for n, d in G.nodes(data="importance")}
        self.zeroed: set[Node] = set()

    def without(self, covered: set[Node]) -> nx.Graph:
        covered = {n for n in covered if self.imp[n] > 0}
        for n in self.zeroed - covered:
            _nxbulk.set_node_dict(self.G, n, self.data[n])
        for n in covered - self.zeroed:
            _nxbulk.set_node_dict(self.G, n, {**self.data[n], "importance": 0.0})
        self.zeroed = covered
        return self.G

    def value(self, walks: Iterable[Sequence[Node]]) -> float:
        return float(sum(self.imp[n] for n in {n for w in walks for n in w}))


def _check_vehicles(G: nx.Graph, vehicles: Any) -> tuple[Vehicle, ...]:
    if isinstance(vehicles, Vehicle) or not isinstance(vehicles, Iterable):
        msg = f"vehicles={vehicles!r} is not a list of Vehicle; pass e.g. [Vehicle(base, battery)]"
        raise CovplanInputError(msg)
    out = tuple(vehicles)
    if not out:
        msg = "vehicles is empty; pass at least one Vehicle(base, battery)"
        raise CovplanInputError(msg)
    for i, v in enumerate(out):
        if not isinstance(v, Vehicle):
            msg = f"vehicles[{i}]={v!r} is not a Vehicle; build it with Vehicle(base, battery)"
            raise CovplanInputError(msg)
        check_node(G, v.base, f"vehicles[{i}].base")
        if v.end is not None:
            check_node(G, v.end, f"vehicles[{i}].end")
    names = vehicle_names(out)
    if len(set(names)) < len(names):
        dup = next(n for n in names if names.count(n) > 1)
        msg = f"two vehicles are named {dup!r}; give each vehicle its own name (file names use it)"
        raise CovplanInputError(msg)
    return out


class _Planner:
    """The fleet search: single-flight planning calls on a residual graph."""

    def __init__(
        self,
        H: nx.Graph,
        vehicles: tuple[Vehicle, ...],
        reserve: float,
        params: dict[str, Any],
        progress: bool,
    ) -> None:
        self.H = H
        self.res = _Residual(H)
        self.vehicles = vehicles
        self.reserve = reserve
        self.params = params
        self.progress = progress
        self.calls = 0
        self.cache: dict[tuple[Any, ...], Plan] = {}

    def say(self, text: str) -> None:
        if self.progress:
            print(f"plan_fleet: {text}", file=sys.stderr, flush=True)

    def plan(self, i: int, covered: set[Node], method: str) -> Plan:
        v = self.vehicles[i]
        worth = frozenset(n for n in covered if self.res.imp[n] > 0)
        key = (v.base, v.end, v.battery, method, worth)  # the same residual: the same plan
        if key not in self.cache:
            self.calls += 1
            G = self.res.without(set(worth))
            own = {k: x for k, x in self.params.items() if k in _accepted(method)}
            self.cache[key] = plan_coverage(
                G, v.base, v.battery, method=method, reserve=self.reserve, end=v.end, **own
            )
        return self.cache[key]

    def key(self, plans: Sequence[Plan]) -> tuple[float, float]:
        return (
            self.res.value(p.walk for p in plans),
            -float(sum(p.metrics.energy for p in plans)),
        )

    def sequential(self, method: str) -> list[Plan]:
        plans: list[Plan] = []
        covered: set[Node] = set()
        for i in range(len(self.vehicles)):
            p = self.plan(i, covered, method)
            plans.append(p)
            covered |= set(p.walk)
            self.say(f"sequential ({method}) vehicle {i + 1}: +{p.metrics.reward:g}")
        return plans

    def covered_by(self, plans: Sequence[Plan], skip: Iterable[int]) -> set[Node]:
        drop = set(skip)
        return {n for j, p in enumerate(plans) if j not in drop for n in p.walk}

    def improve(
        self, plans: list[Plan], rounds: int, pairs: bool = True
    ) -> tuple[list[Plan], dict[str, int]]:
        key = self.key(plans)
        m = len(plans)
        stats = {"rounds": 0, "moves_tried": 0, "moves_kept": 0}
        for r in range(rounds):
            stats["rounds"] = r + 1
            gained = False
            for i in range(m):  # re-plan one vehicle on what the others leave
                trial = list(plans)
                trial[i] = self.plan(i, self.covered_by(plans, [i]), "lookahead")
                stats["moves_tried"] += 1
                plans, key, kept = self._keep(plans, key, trial)
                gained |= kept
                stats["moves_kept"] += kept
            for i in range(m):  # j takes from i, then i takes what is left
                for j in range(m):
                    if i == j or not pairs:
                        continue
                    trial = list(plans)
                    trial[j] = self.plan(j, self.covered_by(plans, [i, j]), "lookahead")
                    trial[i] = self.plan(i, self.covered_by(trial, [i]), "lookahead")
                    stats["moves_tried"] += 1
                    plans, key, kept = self._keep(plans, key, trial)
                    gained |= kept
                    stats["moves_kept"] += kept
            self.say(f"round {r + 1}: team reward {key[0]:g}")
            if not gained:
                break
        return plans, stats

    def team(self, plans: list[Plan], grid: bool = False) -> list[Plan]:
        """The team search (:mod:`covplan._fleet_op`; on grids :mod:`covplan._fleet_grid`)."""
        vs = self.vehicles
        walks = (_fleet_grid.grid_team_walks if grid else _fleet_op.team_walks)(
            self.H,
            *_flights(vs, self.reserve),
            [p.walk for p in plans],
            seed=int(self.params.get("seed", 0)),
        )
        self.calls += 1
        return [
            make_plan(
                self.H,
                w,
                battery=v.battery,
                reserve=self.reserve,
                method="lookahead",
                info={"source": "team"},
                end=v.end,
            )
            for w, v in zip(walks, vs, strict=True)
        ]

    def grid(self, plans: list[Plan], rounds: int, info: dict[str, Any]) -> list[Plan]:
        """The grid team search from ``plans``, kept when better (then each vehicle re-planned)."""
        cpu = time.process_time()
        trial = self.team(plans, grid=True)
        won = _better(self.key(trial), self.key(plans))
        info.update(team_search="grid", moves_reward=self.key(plans)[0], team_kept=won)
        info["team_search_reward"] = self.key(trial)[0]
        info["team_search_cpu"] = time.process_time() - cpu
        self.say(f"grid team search: team reward {self.key(trial)[0]:g}")
        if not won:
            return plans
        trial, stats = self.improve(trial, min(rounds, 1), pairs=False)  # each re-planned
        info["moves_tried"] += stats["moves_tried"]
        info["moves_kept"] += stats["moves_kept"]
        return trial

    def _keep(
        self, plans: list[Plan], key: tuple[float, float], trial: list[Plan]
    ) -> tuple[list[Plan], tuple[float, float], bool]:
        tkey = self.key(trial)
        if _better(tkey, key):
            return trial, tkey, True
        return plans, key, False


def _accepted(method: str) -> set[str]:
    """The keyword parameters a single-flight method takes (``auto``: those of every method)."""
    names = [method] if method != "auto" else list(METHODS)
    funcs = []
    for name in names:
        mod, func = METHODS[name].split(":")
        funcs.append(getattr(importlib.import_module(mod), func))
    return set(keyword_names(*funcs))


def _better(a: tuple[float, float], b: tuple[float, float]) -> bool:
    """``a`` beats ``b``: more reward, or the same reward for less energy (tolerances)."""
    tol_r = _TOL * max(1.0, abs(b[0]))
    if a[0] > b[0] + tol_r:
        return True
    return abs(a[0] - b[0]) <= tol_r and a[1] > b[1] + _TOL * max(1.0, abs(b[1]))


def plan_fleet(
    G: nx.Graph,
    vehicles: Sequence[Vehicle],
    *,
    method: str = "auto",
    reserve: float = 0.0,
    planner: str = "paper",
    visited: Any = None,
    revisit_after: float | None = None,
    now: float | None = None,
    rounds: int = 10,
    progress: bool = False,
    **params: Any,
) -> FleetPlan:
    """Plan one flight per vehicle (closed, or one way to its ``end``): the team sees the most.

    Parameters
    ----------
    G
        Graph with node ``importance`` and edge ``energy`` (a covplan grid,
        a DiGraph, a complete graph). Never mutated.
    vehicles
        The :class:`Vehicle` s, at least one; bases may be shared. A vehicle
        with an ``end`` flies one way: its plan is a walk from its base to
        its end (every method; the moves of ``"lookahead"`` re-plan it so).
    method
        ``"sequential"``, ``"lookahead"``, ``"optimal"`` (the exact MILP) or
        ``"auto"`` (``"optimal"`` on small fleets, else ``"lookahead"``); see
        :mod:`covplan.fleet`.
    reserve
        Energy each flight must keep at landing.
    planner
        The single-flight method (:data:`covplan.planners.METHODS`) of the
        sequential plan (``"paper"``); the lookahead moves re-plan with
        ``"lookahead"``.
    visited, revisit_after, now
        Visit state, as for :func:`covplan.plan_coverage`: the plans and
        metrics are on the effective importance.
    rounds
        At most this many rounds of moves (``"lookahead"``; not used by the
        team search of dense graphs nor on graphs of more than
        :data:`LARGE_NODES` nodes; after a grid team search that won, one
        more round of re-planning each vehicle, unless ``rounds=0``).
    progress
        Print a line per planning stage on stderr.
    **params
        Parameters of the single-flight planners: each planning call receives
        those its method takes (e.g. ``k=`` goes to ``"paper"``, ``seed=``
        and ``iterations=`` to ``"lookahead"``); one that none of them takes
        is an error. ``method="optimal"`` and ``"auto"`` also take
        ``solver=`` (``"auto"``: SCIP when PySCIPOpt imports, else HiGHS),
        ``time_limit=`` (seconds; default 60, and 10 for ``auto``) and
        ``mip_gap=`` (1e-6) for the MILP.

    Returns
    -------
    FleetPlan
        One plan per vehicle, in the order of ``vehicles``, and the team's metrics.

    Raises
    ------
    CovplanInputError
        An unknown method or planner, a bad ``solver``, ``time_limit`` or
        ``mip_gap``, a vehicle list that is empty or holds something else than
        :class:`Vehicle`, two vehicles of the same name, a bad reserve or
        ``rounds``.
    NodeNotInGraphError
        A base or end not in ``G``.
    InfeasibleError
        A vehicle's ``end`` that its battery (less the reserve) cannot reach.

    Examples
    --------
    Two sorties from the middle of a corridor with a valuable cell at each
    end; together they see both:

    >>> from covplan import grid_from_dims, set_importance
    >>> G = set_importance(grid_from_dims(1, 7), [[50, 0, 0, 0, 0, 0, 50]])
    >>> fleet = plan_fleet(G, [Vehicle((0, 3), 6), Vehicle((0, 3), 6)])
    >>> fleet.metrics.reward, sorted(p.walk[3] for p in fleet.plans)
    (100.0, [(0, 0), (0, 6)])
    """
    check_graph(G)
    method = check_choice(method, "method", FLEET_METHODS)
    planner = check_choice(planner, "planner", METHODS)
    vs = _check_vehicles(G, vehicles)
    r = 0.0
    for v in vs:
        _, r = check_battery(v.battery, reserve)
    for i, v in enumerate(vs):
        try:
            check_end(G, v.base, v.end, v.battery - r)
        except InfeasibleError as exc:
            raise InfeasibleError(f"vehicles[{i}]: {exc}") from None
    rounds = check_int(rounds, "rounds", minimum=0)
    used = {planner} | ({"lookahead"} if method != "sequential" else set())
    own = set(_OPTIMAL_PARAMS) if method in ("optimal", "auto") else set()
    unknown = sorted(set(params) - own - set().union(*(_accepted(m) for m in used)))
    if unknown:
        taken = sorted(own | set().union(*(_accepted(m) for m in used)))
        msg = (
            f"unknown parameter(s) {unknown} for the single-flight planners {sorted(used)}; "
            f"they take {taken}"
        )
        raise CovplanInputError(msg)
    H = discounted(G, visited, revisit_after=revisit_after, now=now)
    exact = {k: params[k] for k in _OPTIMAL_PARAMS if k in params and method != "sequential"}
    search = _Planner(H, vs, r, dict(params), bool(progress))  # each call takes its own
    info: dict[str, Any] = {"planner": planner}
    best = None
    if method == "optimal" or (method == "auto" and _auto_optimal(H, vs, r, info)):
        best = _optimal_plans(H, vs, r, exact, method, info)
        search.say(f"optimal: {info['status']}, bound {info['bound']}")
    if best is not None and info["status"] == "optimal":
        plans = best
    else:
        large = method != "sequential" and H.number_of_nodes() > LARGE_NODES
        if large:  # one start, no moves: each re-planning costs a whole single-flight plan
            info["large"] = True
            plans = search.sequential("lookahead")
            info["sequential_lookahead_reward"] = search.key(plans)[0]
        else:
            plans = search.sequential(planner)
            info["sequential_reward"] = search.key(plans)[0]
        if method != "sequential" and not large:
            dense = _dense(H, vs)
            if planner != "lookahead" and not dense:
                other = search.sequential("lookahead")
                info["sequential_lookahead_reward"] = search.key(other)[0]
                if not _better(search.key(plans), search.key(other)):  # ties: lookahead's
                    plans = other
            if dense:  # the team search on the matrix instead of re-planning moves
                trial = search.team(plans)
                info["team_search"] = True
                if _better(search.key(trial), search.key(plans)):
                    plans = trial
            else:
                plans, stats = search.improve(plans, rounds)
                info.update(stats)
                if len(vs) > 1 and not H.is_directed():  # the team search on candidates
                    plans = search.grid(plans, rounds, info)
        if best is not None and _better(search.key(best), search.key(plans)):
            plans = best  # method="optimal" out of time: its incumbent, when better
        elif method == "optimal":
            info["source"] = "lookahead"
    if "bound" in info:
        value = search.key(plans)[0]
        if info["bound"] is not None:
            info["bound"] = max(info["bound"], value)
        info["gap"] = _gap(info["bound"], value)
    info["planning_calls"] = search.calls
    scored = tuple(
        dataclasses.replace(p, metrics=evaluate(H, p.walk, p.battery, end=v.end))
        for p, v in zip(plans, vs, strict=True)
    )
    metrics = evaluate_fleet(
        H, [p.walk for p in scored], [v.battery for v in vs], ends=[v.end for v in vs]
    )
    return FleetPlan(
        plans=scored,
        metrics=metrics,
        vehicles=vs,
        method=method,
        params=MappingProxyType({"reserve": r, "planner": planner, "rounds": rounds, **params}),
        info=MappingProxyType(info),
    )


def _dense(H: nx.Graph, vs: tuple[Vehicle, ...]) -> bool:
    """The team search's rule: two vehicles or more on a small dense undirected graph."""
    n = H.number_of_nodes()
    if len(vs) < 2 or H.is_directed() or n > TEAM_MAX_NODES:
        return False
    return 2 * H.number_of_edges() >= min(TEAM_MIN_DEGREE, n - 1) * n


def _flights(vs: tuple[Vehicle, ...], reserve: float) -> tuple[list[Node], list[Node], list[float]]:
    """The vehicles' starts, ends (``end=None``: the base) and budgets (battery − reserve)."""
    return (
        [v.base for v in vs],
        [v.base if v.end is None else v.end for v in vs],
        [v.battery - reserve for v in vs],
    )


def _auto_optimal(H: nx.Graph, vs: tuple[Vehicle, ...], reserve: float, info: dict) -> bool:
    """``auto``'s rule: the MILP when the fleet is small (see the module docstring)."""
    small = len(vs) <= AUTO_MAX_VEHICLES
    if small:
        size = _fleet_milp.model_size(
            H,
            *_flights(vs, reserve),
            most=AUTO_MAX_EDGES,
        )
        small = size["edges"] <= AUTO_MAX_EDGES
    info["auto"] = "optimal" if small else "lookahead"
    return small


def _optimal_plans(
    H: nx.Graph, vs: tuple[Vehicle, ...], reserve: float, exact: dict, method: str, info: dict
) -> list[Plan] | None:
    """The fleet MILP's plans (``None``: no solution in time); its diagnostics in ``info``."""
    defaults = {"solver": "auto", "time_limit": 60.0, "mip_gap": 1e-6}
    if method == "auto":
        defaults["time_limit"] = AUTO_TIME_LIMIT
    opts = defaults | exact
    solver, time_limit, gap = _fleet_milp.check_params(
        opts["solver"], opts["time_limit"], opts["mip_gap"]
    )
    walks, diag = _fleet_milp.solve_fleet(
        H,
        *_flights(vs, reserve),
        solver=solver,
        time_limit=time_limit,
        mip_gap=gap,
    )
    info.update(diag)
    info["solver"] = solver
    info["source"] = "milp"
    if walks is None:
        return None
    params = {"solver": solver, "time_limit": time_limit, "mip_gap": gap}
    return [
        make_plan(
            H, w, battery=v.battery, reserve=reserve, method="optimal", params=params, end=v.end
        )
        for w, v in zip(walks, vs, strict=True)
    ]


def _gap(bound: float | None, reward: float) -> float | None:
    """``(bound - reward) / max(1, |bound|)``, the relative gap of the team reward."""
    if bound is None:
        return None
    return max(0.0, (bound - reward) / max(1.0, abs(bound)))
