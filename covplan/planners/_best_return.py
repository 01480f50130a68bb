"""The best-reward return home: a label-setting search limited by energy.

The paper planner's return-path engine. Interface:
:func:`best_return_walk` ``(ctx, start, budget, *, beam, max_labels) ->
(walk, info)``, where ``ctx`` is any object with the attributes of
:class:`ReturnContext` (the paper planner's context has them): the walk
``start -> ctx.base`` within ``budget`` that maximises the importance of the
distinct fresh cells minus ``ctx.P`` per repeated position, then the number
of fresh cells, then the lower energy, then fewer moves; never worse than
the least-energy path home (``ctx.home_path(start)``), which always
competes. The method is described in
:func:`covplan.planners.paper.best_return`.
"""

from __future__ import annotations

import heapq
from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np

from covplan._types import Node

__all__ = ["ReturnContext", "best_return_walk"]


class ReturnContext(Protocol):
    """What the search reads: arrays over the node list and the energy home."""

    #: the node the walk ends at
    base: Node
    #: successors: ``adj[v][w]["energy"]`` is the energy of the move ``v -> w``
    adj: Any
    #: node -> position in the arrays below
    idx: dict[Node, int]
    #: importance, least energy home, visited flags (by position)
    imp: np.ndarray
    home: np.ndarray
    visited: np.ndarray
    #: penalty per repeated position
    P: float
    #: smallest positive edge energy, and whether some edge costs nothing
    e0: float
    zero_energy: bool

    def home_path(self, v: Node) -> list[Node]:
        """The least-energy path ``v -> base``."""
        ...

    def energy(self, path: Sequence[Node]) -> float:
        """The energy of ``path``."""
        ...


def _return_value(ctx: ReturnContext, path: Sequence[Node]) -> tuple[float, int]:
    """The return objective of ``path`` (start excluded), counted from scratch.

    ``(importance of the distinct fresh cells − P · repeated positions,
    number of distinct fresh cells)``; the final arrival at the base is not a
    repeat.
    """
    seen: set[Node] = set()
    value = 0.0
    last = len(path) - 1
    for i, n in enumerate(path[1:], start=1):
        j = ctx.idx[n]
        if ctx.visited[j] or n in seen:
            if i != last:
                value -= ctx.P
        else:
            value += float(ctx.imp[j])
            seen.add(n)
    return value, len(seen)


def best_return_walk(
    ctx: ReturnContext, start: Node, budget: float, *, beam: int, max_labels: int
) -> tuple[list[Node], dict[str, Any]]:
    """Label-setting search for the best-reward return ``start -> base``; ``(walk, info)``.

    The objective, tie rules and limits are those of :func:`covplan.planners.paper.best_return`.
    """
    base, adj, idx, imp, home, visited, P = (
        ctx.base,
        ctx.adj,
        ctx.idx,
        ctx.imp,
        ctx.home,
        ctx.visited,
        ctx.P,
    )
    tol = 1e-9 * max(1.0, abs(budget))
    shortest = ctx.home_path(start)
    slack = budget - ctx.home[idx[start]]
    # With no zero-energy edge, a walk with a repeated cell costs at least
    # home(start) + 2·e0; below that slack every feasible walk is simple and
    # the search need not carry visited sets (dominance is then exact).
    track = ctx.zero_energy or slack >= 2.0 * ctx.e0 - tol
    limit = beam if track else 1
    # label: (value, fresh count, energy, node, parent, fresh cells entered or None, depth)
    Label = tuple[float, int, float, Node, int, frozenset | None, int]
    labels: list[Label] = [(0.0, 0, 0.0, start, -1, frozenset() if track else None, 0)]
    heap: list[tuple[float, int]] = [(0.0, 0)]
    accepted: dict[Node, list[tuple[float, int, float]]] = {start: [(0.0, 0, 0.0)]}
    best: tuple[float, int, float, int] | None = None  # key (value, count, -energy, -depth)
    best_id = -1
    truncated = False
    while heap:
        _, li = heapq.heappop(heap)
        value, count, energy, v, _, fresh, depth = labels[li]
        if v == base:
            key = (value, count, -energy, -depth)
            if best is None or key > best:
                best, best_id = key, li
        if truncated:
            continue
        carry = value - (P if (v == base and depth > 0) else 0.0)
        for w, data in adj[v].items():
            if w == v:
                continue
            j = idx[w]
            e2 = energy + float(data["energy"])
            if e2 + home[j] > budget + tol:
                continue
            if visited[j] or (fresh is not None and w in fresh):
                v2 = carry if w == base else carry - P
                c2 = count
                fresh2 = fresh
            else:
                v2 = carry + float(imp[j])
                c2 = count + 1
                fresh2 = fresh | {w} if fresh is not None else None
            acc = accepted.setdefault(w, [])
            dominators = 0
            for av, ac, ae in acc:
                # (objective, new cells) at least as good, energy at most as high
                better = av > v2 + tol or (av >= v2 - tol and ac >= c2)
                if better and ae <= e2 + tol:
                    dominators += 1
                    if dominators >= limit:
                        break
            if dominators >= limit:
                continue
            if len(labels) >= max_labels:
                truncated = True
                break
            acc.append((v2, c2, e2))
            labels.append((v2, c2, e2, w, li, fresh2, depth + 1))
            heapq.heappush(heap, (e2, len(labels) - 1))
    path = shortest
    sv, sc = _return_value(ctx, shortest)
    key = (sv, sc, -ctx.energy(shortest), -(len(shortest) - 1))
    if best_id >= 0:
        out = []
        li = best_id
        while li >= 0:
            out.append(labels[li][3])
            li = labels[li][4]
        out.reverse()
        fv, fc = _return_value(ctx, out)
        found = (fv, fc, -ctx.energy(out), -(len(out) - 1))
        if found > key:
            path, key = out, found
    info = {
        "return_labels": len(labels),
        "return_truncated": truncated,
        "return_sets": bool(track),
        "return_value": key[0],
    }
    return path, info
