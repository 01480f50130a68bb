"""Scoring any flight's walk, independently of the planner that made it.

A walk is closed (base first and last) unless ``end=`` names another landing
node: a one-way flight from the base to ``end``.

The seed paper's objectives, for a walk on a grid of cell side ``l``:

* ``J1 = l² · Σ ν`` — coverage area of the distinct cells visited;
* ``J2 = B_start − energy`` — unspent energy;
* ``J3 = l² · Σ γ ν`` — importance gain of the distinct cells visited;
* ``J_total = −α1·J1 + α2·J2 − α3·J3`` (minimised);
* ``paper_score = reward − revisit_penalty·revisits − unspent_penalty·unspent``
  (the score of the paper's Fig. 7).

The base counts as a visited cell (as the depot's score does in the
orienteering problem). For a graph without ``cell_size`` the cell area is 1.
On a graph made by :func:`covplan.apply_energy` the energy is in watt-hours
and ``time_s`` (the sum of the moves' ``time_s``) is the flight time.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import networkx as nx

from covplan._errors import GraphSchemaError, WalkError
from covplan._types import Node
from covplan._validate import check_is_graph, check_number, check_numbers

__all__ = ["Metrics", "evaluate", "walk_energy", "walk_time"]

#: Relative tolerance when comparing an energy with a battery.
ENERGY_RTOL = 1e-9


@dataclass(frozen=True)
class Metrics:
    """The scores of one walk, closed or one-way (see :func:`evaluate`).

    ``energy``, ``battery`` and ``unspent`` are in the units of the graph's
    edge ``energy`` (watt-hours on a graph made by
    :func:`covplan.apply_energy`).

    Attributes
    ----------
    battery
        The starting battery.
    moves
        The number of moves (``len(walk) - 1``).
    energy
        The energy of the moves.
    unspent
        ``battery - energy``.
    distinct_cells
        The number of distinct cells visited (the base included).
    coverage_area
        ``J1``: ``distinct_cells`` times the cell area (``cell_size ** 2``).
    reward
        The importance of the distinct cells visited.
    importance_gain
        ``J3``: ``reward`` times the cell area.
    J_total
        ``-α1 J1 + α2 unspent - α3 J3`` (lower is better).
    revisits
        Visits to a cell already seen (the landing at the base, or at the
        end of a one-way flight, excluded).
    paper_score
        ``reward - revisit_penalty * revisits - unspent_penalty * unspent``.
    time_s
        The flight time in seconds, the sum of the moves' ``time_s`` (0.0 on
        a graph whose edges carry none).

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> m = evaluate(grid_from_dims(1, 2, cell_size=10.0), [(0, 0), (0, 1), (0, 0)], 3)
    >>> m.moves, m.energy, m.unspent, m.distinct_cells, m.coverage_area
    (2, 2.0, 1.0, 2, 200.0)
    """

    battery: float
    moves: int
    energy: float
    unspent: float
    distinct_cells: int
    coverage_area: float
    reward: float
    importance_gain: float
    J_total: float
    revisits: int
    paper_score: float
    time_s: float

    def as_dict(self) -> dict[str, Any]:
        """Return the metrics as a plain dict (for tables and JSON).

        Returns
        -------
        dict
            Field name -> value, in the order of the fields.

        Examples
        --------
        >>> from covplan.grid import grid_from_dims
        >>> evaluate(grid_from_dims(1, 2), [(0, 0), (0, 1), (0, 0)], 5).as_dict()["moves"]
        2
        """
        return asdict(self)


def _step(G: nx.Graph, u: Node, v: Node, i: int) -> Any:
    try:
        return G.adj[u][v]
    except (KeyError, TypeError):
        msg = (
            f"step {i} of the walk, {u!r} -> {v!r}, is not an edge of the graph; "
            "consecutive cells must be neighbours"
        )
        raise WalkError(msg) from None


def _energy_of(G: nx.Graph, u: Node, v: Node, i: int) -> float:
    data = _step(G, u, v, i)
    try:
        raw = data["energy"]
    except KeyError:
        msg = (
            f"edge {u!r} -> {v!r} has no 'energy' attribute; "
            "every edge needs one (battery units per move)"
        )
        raise GraphSchemaError(msg) from None
    if _plain_nonnegative(raw):
        return float(raw)
    return check_number(
        raw, f"edge {u!r} -> {v!r} energy", meaning="battery units per move", error=GraphSchemaError
    )


def _plain_nonnegative(value: Any) -> bool:
    """The common case, checked without building a message: a float or int in [0, 1e300]."""
    return type(value) in (float, int) and 0 <= value <= 1e300


def walk_energy(G: nx.Graph, walk: Sequence[Node]) -> float:
    """Total ``energy`` of the moves of a walk.

    Parameters
    ----------
    G
        Graph whose edges carry ``energy``.
    walk
        The nodes in order (need not be closed).

    Returns
    -------
    float
        The sum of the moves' ``energy`` (0.0 for a walk of one node).

    Raises
    ------
    WalkError
        A step that is not an edge of ``G``.
    GraphSchemaError
        An edge without ``energy``, or one that is not a finite number >= 0.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> walk_energy(grid_from_dims(2, 2), [(0, 0), (0, 1), (1, 1)])
    2.0
    """
    return float(sum(_energy_of(G, u, v, i) for i, (u, v) in enumerate(itertools.pairwise(walk))))


def walk_time(G: nx.Graph, walk: Sequence[Node]) -> float:
    """Total ``time_s`` of the moves of a walk, s (a move without ``time_s`` counts 0).

    Parameters
    ----------
    G
        Graph whose edges may carry ``time_s`` (:func:`covplan.apply_energy`
        writes it).
    walk
        The nodes in order (need not be closed).

    Returns
    -------
    float
        The flight time in seconds.

    Raises
    ------
    WalkError
        A step that is not an edge of ``G``.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> G = grid_from_dims(1, 3)
    >>> G.edges[(0, 0), (0, 1)]["time_s"] = 12.5
    >>> walk_time(G, [(0, 0), (0, 1), (0, 2)])
    12.5
    """
    return float(
        sum(
            float(_step(G, u, v, i).get("time_s", 0.0))
            for i, (u, v) in enumerate(itertools.pairwise(walk))
        )
    )


def evaluate(
    G: nx.Graph,
    walk: Sequence[Node],
    battery: float,
    *,
    alpha: Sequence[float] = (1.0, 1.0, 1.0),
    revisit_penalty: float = 100.0,
    unspent_penalty: float = 1.0,
    end: Node | None = None,
) -> Metrics:
    """Score a walk on ``G`` (closed, or one-way to ``end``) flown with a starting battery.

    Parameters
    ----------
    G
        Graph whose edges carry ``energy`` and nodes ``importance``.
    walk
        The walk, base first; it ends at the base (a closed walk; ``[base]``,
        no flight, is valid) or at ``end``.
    battery
        Starting battery, in the units of ``energy``.
    alpha
        The weights ``(α1, α2, α3)`` of ``J_total``: three finite numbers.
    revisit_penalty, unspent_penalty
        The paper's score: −100 per revisit and −1 per unspent unit by
        default (finite numbers).
    end
        Where the walk must end: ``None`` (default) for its first node (a
        closed flight), else the landing node of a one-way flight. The
        landing position is never a revisit, as the return to the base of a
        closed flight is not.

    Returns
    -------
    Metrics
        The scores, recomputed from the walk and the graph.

    Raises
    ------
    WalkError
        Empty walk, a node not in G, a step that is not an edge, a walk that
        does not end where it starts (or at ``end`` when given), energy over
        the battery, or a battery that is not a finite number >= 0.
    GraphSchemaError
        A node of the walk without ``importance`` or with one that is not a
        finite number >= 0 (the schema's rule); an edge of the walk without
        ``energy`` or with a negative or non-finite one; a ``cell_size`` that
        is not a number > 0.
    CovplanInputError
        ``G`` is not a graph; ``alpha`` is not three finite numbers; a
        penalty is not a finite number.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> from covplan.importance import set_importance
    >>> G = set_importance(grid_from_dims(1, 3), [[0, 10, 100]])
    >>> m = evaluate(G, [(0, 0), (0, 1), (0, 2), (0, 1), (0, 0)], 5)
    >>> m.reward, m.unspent, m.revisits, m.paper_score
    (110.0, 1.0, 1, 9.0)

    A one-way flight from ``(0, 0)`` landing at ``(0, 2)``:

    >>> evaluate(G, [(0, 0), (0, 1), (0, 2)], 5, end=(0, 2)).unspent
    3.0
    """
    check_is_graph(G, "evaluate")
    if not isinstance(walk, Iterable) or isinstance(walk, str | bytes):
        msg = (
            f"walk={walk!r} is not a sequence of nodes; pass the closed walk as a list, "
            "e.g. [base, ..., base] ([base] for no flight)"
        )
        raise WalkError(msg)
    walk = list(walk)
    if not walk:
        msg = "the walk is empty; a walk starts and ends at the base, e.g. [base] for no flight"
        raise WalkError(msg)
    b = check_number(battery, "battery", error=WalkError)
    a1, a2, a3 = check_numbers(alpha, "alpha", 3, minimum=None)
    rp = check_number(revisit_penalty, "revisit_penalty", minimum=None)
    up = check_number(unspent_penalty, "unspent_penalty", minimum=None)
    for i, n in enumerate(walk):
        if n not in G:
            msg = f"walk position {i}, {n!r}, is not a node of the graph"
            raise WalkError(msg)
    if end is None:
        if walk[0] != walk[-1]:
            msg = (
                f"the walk starts at {walk[0]!r} but ends at {walk[-1]!r}; "
                "a flight must return to its base (or pass end= for a one-way flight)"
            )
            raise WalkError(msg)
    elif walk[-1] != end:
        msg = (
            f"the walk ends at {walk[-1]!r}, not at end={end!r}; "
            "a one-way flight must land at its end node"
        )
        raise WalkError(msg)
    energy = walk_energy(G, walk)
    if energy > b * (1 + ENERGY_RTOL) + ENERGY_RTOL:
        msg = f"the walk uses energy {energy:g}, more than the battery {b:g}"
        raise WalkError(msg)
    seen: set[Node] = set()
    revisits = 0
    for i, n in enumerate(walk):
        if n in seen and i != len(walk) - 1:
            revisits += 1
        seen.add(n)
    reward = float(sum(_importance_of(G, n) for n in seen))
    size = check_number(
        G.graph.get("cell_size", 1.0), "G.graph['cell_size']", above=True, error=GraphSchemaError
    )
    area = size**2
    unspent = b - energy
    j1 = area * len(seen)
    j3 = area * reward
    return Metrics(
        battery=b,
        moves=len(walk) - 1,
        energy=energy,
        unspent=unspent,
        distinct_cells=len(seen),
        coverage_area=j1,
        reward=reward,
        importance_gain=j3,
        J_total=-a1 * j1 + a2 * unspent - a3 * j3,
        revisits=revisits,
        paper_score=reward - rp * revisits - up * unspent,
        time_s=walk_time(G, walk),
    )


def _importance_of(G: nx.Graph, n: Node) -> float:
    """A node's importance: a finite number >= 0 (the schema), else GraphSchemaError."""
    value = G.nodes[n].get("importance")
    if _plain_nonnegative(value):
        return float(value)
    if value is None:
        msg = (
            f"node {n!r} of the walk has no 'importance' attribute; "
            "set it with covplan.set_importance (0 for unimportant cells)"
        )
        raise GraphSchemaError(msg)
    return check_number(
        value,
        f"node {n!r} importance",
        meaning="the graph schema; set it with covplan.set_importance",
        error=GraphSchemaError,
    )
