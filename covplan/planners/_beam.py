"""Beam search over walks that can always get home: a starting tour for ``lookahead``.

Interface: :func:`beam_walk` ``(G, base, budget, d_to, rank, width, imp,
free_moves, stop=, end=) -> walk``, the best closed walk found (by collected
importance) among walks whose every prefix leaves the energy home (``d_to``)
within ``budget``; ``width`` states (node, visited set) kept per move, ties
by ``rank``. With ``end`` (a one-way flight) "home" is ``end``: ``d_to`` is
the energy to ``end`` and the walk found ends there (``[base]`` when none
does).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import networkx as nx

from covplan._paths import TOL
from covplan._types import Node

__all__ = ["beam_walk"]


def beam_walk(
    G: nx.Graph,
    base: Node,
    budget: float,
    d_to: dict[Node, float],
    rank: dict[Node, int],
    width: int,
    imp: dict[Node, float],
    free_moves: bool = False,
    stop: Callable[[], bool] | None = None,
    end: Node | None = None,
) -> list[Node]:
    """Beam search over walks that can always get home; the best closed walk found.

    States are (node, visited set); from every state of a depth each move to a
    neighbour that still leaves the energy home is expanded, states are
    deduplicated, and the ``width`` best by (collected importance, node order)
    are kept. A state at the base (at ``end`` when given) is a complete walk.
    ``stop`` (a deadline) is called after every move; once it returns True
    the best walk so far is returned.
    """
    bit = {v: 1 << i for i, v in enumerate(sorted(d_to, key=rank.__getitem__))}
    lim = budget + TOL * max(1.0, budget)
    adj = G.adj
    start: Any = (0.0, base, bit[base], imp[base], None)  # (energy, node, mask, value, parent)
    beam = [start]
    home = base if end is None else end
    best = start if home == base else None
    # with moves of no energy (``free_moves``) a walk can go on for ever: then a (node,
    # visited set) already expanded with no more energy is not expanded again, so it ends
    expanded: dict[tuple[Node, int], float] = {}
    while beam:
        nxt: dict[tuple[Node, int], tuple] = {}
        for st in beam:
            e0, u, mask, val, _ = st
            if free_moves:
                expanded[(u, mask)] = e0
            for v, data in adj[u].items():
                dv = d_to.get(v)
                if dv is None:
                    continue
                e1 = e0 + float(data.get("energy", 1.0))
                if e1 + dv > lim:
                    continue
                b = bit[v]
                nval = val if mask & b else val + imp[v]
                key = (v, mask | b)
                if free_moves and expanded.get(key, math.inf) <= e1:
                    continue
                old = nxt.get(key)
                if old is None or (nval, -e1) > (old[3], -old[0]):
                    nxt[key] = (e1, v, mask | b, nval, st)
        states = sorted(nxt.values(), key=lambda t: (-t[3], t[0], rank[t[1]], t[2]))
        beam = states[:width]
        for st in beam:
            if st[1] == home and (best is None or st[3] > best[3] + 1e-9):
                best = st
        if stop is not None and stop():
            break
    walk: list[Node] = []
    st = start if best is None else best
    while st is not None:
        walk.append(st[1])
        st = st[4]
    walk.reverse()
    return walk
