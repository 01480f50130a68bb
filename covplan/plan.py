"""The result of planning: :class:`Plan` and the per-step records."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import networkx as nx

from covplan._types import Node
from covplan.metrics import Metrics, evaluate

__all__ = ["Candidate", "Plan", "Step", "make_plan"]


@dataclass(frozen=True)
class Candidate:
    """A target the planner considered at one step.

    Attributes
    ----------
    target
        The candidate cell.
    value
        The planner's score for it (for ``paper``: the reward map ``W``).
    outbound
        The path from the UAV's position to it.
    return_path
        The instantaneous return path home from it.
    feasible
        Whether the battery allowed it.

    Examples
    --------
    >>> from covplan import grid_from_dims, plan_coverage, set_importance
    >>> G = set_importance(grid_from_dims(1, 4), [[0, 1, 1, 100]])
    >>> step = plan_coverage(G, (0, 0), 6, method="paper").steps[0]
    >>> best = step.candidates[0]
    >>> best.target == step.target, best.feasible, best.outbound[0]
    (True, True, (0, 0))
    """

    target: Node
    value: float
    outbound: tuple[Node, ...]
    return_path: tuple[Node, ...]
    feasible: bool


@dataclass(frozen=True)
class Step:
    """One decision of a step-wise planner.

    Attributes
    ----------
    position
        Where the UAV stood.
    battery_left
        Its battery then.
    target
        The chosen target.
    outbound
        The path flown to it.
    return_path
        The instantaneous best return path home from the target.
    candidates
        The top-k alternatives (the chosen one first).

    Examples
    --------
    >>> from covplan import grid_from_dims, plan_coverage, set_importance
    >>> G = set_importance(grid_from_dims(1, 4), [[0, 1, 1, 100]])
    >>> step = plan_coverage(G, (0, 0), 6, method="paper").steps[0]
    >>> step.position, step.battery_left, step.target
    ((0, 0), 6.0, (0, 1))
    >>> step.outbound
    ((0, 0), (0, 1))
    """

    position: Node
    battery_left: float
    target: Node
    outbound: tuple[Node, ...]
    return_path: tuple[Node, ...]
    candidates: tuple[Candidate, ...] = ()


@dataclass(frozen=True)
class Plan:
    """A flight from a base, with how it was made and how it scores.

    The flight is closed (back at the base) or one-way: planned with
    ``end=`` it lands at another node, :attr:`end`.

    Attributes
    ----------
    walk
        The walk base -> ... -> end: a closed walk base -> ... -> base by
        default (``(base,)`` when it stays home), or a one-way walk to the
        landing node.
    outbound
        The walk from the base to the last target.
    return_leg
        The walk from the last target to the landing node
        (``outbound[-1] == return_leg[0]`` and
        ``outbound + return_leg[1:] == walk``).
    targets
        The chosen target cells in order.
    steps
        Per-step records of step-wise planners (empty for others).
    battery, reserve
        The starting battery and the reserve kept at landing.
    method, params
        The planner and its parameters.
    metrics
        :func:`covplan.evaluate` of ``walk``, recomputed, never copied.
    info
        Planner diagnostics (e.g. solver status, bound and gap).

    Examples
    --------
    >>> from covplan import grid_from_dims, plan_coverage, set_importance
    >>> G = set_importance(grid_from_dims(1, 4), [[0, 1, 1, 100]])
    >>> plan = plan_coverage(G, (0, 0), 6, method="paper")
    >>> plan.base, plan.targets, len(plan.walk) - 1
    ((0, 0), ((0, 1), (0, 2)), 6)
    >>> plan.outbound + plan.return_leg[1:] == plan.walk
    True
    >>> plan.metrics.reward
    102.0
    >>> plan.end == plan.base  # a closed flight
    True
    """

    walk: tuple[Node, ...]
    outbound: tuple[Node, ...]
    return_leg: tuple[Node, ...]
    targets: tuple[Node, ...]
    steps: tuple[Step, ...]
    battery: float
    reserve: float
    method: str
    params: Mapping[str, Any]
    metrics: Metrics
    info: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))

    @property
    def base(self) -> Node:
        """The base: first (and last) node of the walk.

        Examples
        --------
        >>> from covplan.grid import grid_from_dims
        >>> make_plan(grid_from_dims(1, 2), [(0, 1)], battery=0, method="manual").base
        (0, 1)
        """
        return self.walk[0]

    @property
    def end(self) -> Node:
        """The landing node: last node of the walk (the base for a closed flight).

        Examples
        --------
        >>> from covplan import grid_from_dims, plan_coverage
        >>> plan_coverage(grid_from_dims(1, 3), (0, 0), 2, method="paper", end=(0, 2)).end
        (0, 2)
        """
        return self.walk[-1]

    @property
    def closed(self) -> bool:
        """Whether the flight returns to its base (``end == base``).

        Examples
        --------
        >>> from covplan.grid import grid_from_dims
        >>> make_plan(grid_from_dims(1, 2), [(0, 1)], battery=0, method="manual").closed
        True
        """
        return self.walk[-1] == self.walk[0]


def make_plan(
    G: nx.Graph,
    walk: Sequence[Node],
    *,
    battery: float,
    reserve: float = 0.0,
    method: str,
    params: Mapping[str, Any] | None = None,
    targets: Sequence[Node] = (),
    steps: Sequence[Step] = (),
    split: int | None = None,
    info: Mapping[str, Any] | None = None,
    alpha: Sequence[float] = (1.0, 1.0, 1.0),
    revisit_penalty: float = 100.0,
    unspent_penalty: float = 1.0,
    end: Node | None = None,
) -> Plan:
    """Assemble a :class:`Plan`, scoring the walk with :func:`evaluate`.

    Parameters
    ----------
    G
        The graph the walk is on.
    walk
        The closed walk base -> ... -> base, or with ``end`` the one-way walk
        base -> ... -> end.
    battery
        The starting battery (the graph's energy units).
    reserve
        The energy kept at landing.
    method
        The name of the planner that made the walk.
    params
        The planner's parameters, stored read-only in ``Plan.params``.
    targets
        The chosen target cells in order.
    steps
        Per-step records of a step-wise planner.
    split
        The index in ``walk`` where the return leg starts; by default the last
        visit of the last target (or 0 when there is no target).
    info
        Planner diagnostics, stored read-only in ``Plan.info``.
    alpha, revisit_penalty, unspent_penalty
        :func:`evaluate`'s scoring keywords, used for ``Plan.metrics``.
    end
        The landing node the walk must end at (``None``: its base).

    Returns
    -------
    Plan
        The plan, with ``metrics`` recomputed from ``walk``.

    Raises
    ------
    WalkError, GraphSchemaError
        From :func:`evaluate`: the walk is not a walk on ``G`` closed (or
        ending at ``end``), or ``G`` lacks ``importance``/``energy``.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> G = grid_from_dims(1, 3)
    >>> p = make_plan(G, [(0, 0), (0, 1), (0, 2), (0, 1), (0, 0)], battery=4,
    ...               method="manual", targets=[(0, 2)])
    >>> p.outbound, p.return_leg
    (((0, 0), (0, 1), (0, 2)), ((0, 2), (0, 1), (0, 0)))
    """
    walk_t = tuple(walk)
    targets_t = tuple(targets)
    if split is None:
        split = 0
        if targets_t:
            last = targets_t[-1]
            idx = [i for i, n in enumerate(walk_t) if n == last]
            split = idx[-1] if idx else 0
    metrics = evaluate(
        G,
        walk_t,
        battery,
        alpha=alpha,
        revisit_penalty=revisit_penalty,
        unspent_penalty=unspent_penalty,
        end=end,
    )
    return Plan(
        walk=walk_t,
        outbound=walk_t[: split + 1],
        return_leg=walk_t[split:],
        targets=targets_t,
        steps=tuple(steps),
        battery=float(battery),
        reserve=float(reserve),
        method=method,
        params=MappingProxyType(dict(params or {})),
        metrics=metrics,
        info=MappingProxyType(dict(info or {})),
    )
