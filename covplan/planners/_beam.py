"""Beam search over walks that can always get home: a starting tour for ``lookahead``.

Interface: :func:`beam_walk` ``(G, base, budget, d_to, rank, width, imp,
free_moves, stop=, end=) -> walk``, the best closed walk found (by collected
importance) among walks whose every prefix leaves the energy home (``d_to``)
within ``budget``; ``width`` states (node, visited set) kept per move, ties
by ``rank``. With ``end`` (a one-way flight) "home" is ``end``: ``d_to`` is
the energy to ``end`` and the walk found ends there (``[base]`` when none
does). Visited sets are bitmasks (bits in ``rank`` order), looked up by
their residue modulo ``2 ** 61 - 1`` and compared in full.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import networkx as nx

from covplan._paths import TOL
from covplan._types import Node

__all__ = ["beam_walk"]

#: A prime (2 ** 61 - 1): visited sets are looked up by their residue modulo it.
_P = (1 << 61) - 1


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
    # (energy, node, mask, value, parent, rank of node, mask % _P)
    start: Any = (0.0, base, bit[base], imp[base], None, rank[base], bit[base] % _P)
    beam = [start]
    home = base if end is None else end
    best = start if home == base else None
    # with moves of no energy (``free_moves``) a walk can go on for ever: then a (node,
    # visited set) already expanded with no more energy is not expanded again, so it ends
    expanded: dict[tuple[Node, int], float] = {}
    # each node's moves that can still get home: (neighbour, energy, energy home, bit,
    # importance, rank, bit % _P), in the adjacency's order; built when the node is left
    moves: dict[Node, list[tuple]] = {}
    while beam:
        # the states of the next depth by (node, visited set); a set is looked up by its
        # residue (kept move by move: a new bit adds its own) and checked in full, and the
        # (never seen) sets of the same node and residue go to ``clash``
        nxt: dict[tuple[Node, int], tuple] = {}
        clash: dict[tuple[Node, int], tuple] = {}
        get = nxt.get
        for st in beam:
            e0, u, mask, val, _, _, res = st
            if free_moves:
                expanded[(u, mask)] = e0
            out = moves.get(u)
            if out is None:
                out = moves[u] = _moves(adj[u], d_to, bit, imp, rank)
            for v, w, dv, b, iv, rv, rb in out:
                e1 = e0 + w
                if e1 + dv > lim:
                    continue
                if mask & b:
                    nmask, nval, nres = mask, val, res
                else:
                    nmask, nval, nres = mask | b, val + iv, (res + rb) % _P
                if free_moves and expanded.get((v, nmask), math.inf) <= e1:
                    continue
                key = (v, nres)
                old = get(key)
                table = nxt
                if old is not None and old[2] != nmask:
                    table, key = clash, (v, nmask)
                    old = clash.get(key)
                if old is None or nval > old[3] or (nval == old[3] and e1 < old[0]):
                    table[key] = (e1, v, nmask, nval, st, rv, nres)
        states = sorted([*nxt.values(), *clash.values()], key=_order)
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


def _order(st: tuple) -> tuple:
    """The beam's order: more importance, then less energy, node order, visited set."""
    return (-st[3], st[0], st[5], st[2])


def _moves(
    nbrs: Any, d_to: dict[Node, float], bit: dict[Node, int], imp: dict[Node, float], rank: dict
) -> list[tuple]:
    """The moves out of a node to a node with a way home, with what the beam reads of them."""
    out = []
    for v, data in nbrs.items():
        dv = d_to.get(v)
        if dv is not None:
            b = bit[v]
            out.append((v, float(data.get("energy", 1.0)), dv, b, imp[v], rank[v], b % _P))
    return out
