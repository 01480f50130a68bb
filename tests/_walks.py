"""Independent walk checks shared by the planner tests (no covplan code involved)."""

from __future__ import annotations

import itertools

import networkx as nx

TOL = 1e-9


def check_walk(G: nx.Graph, walk, base, budget: float) -> float:
    """Assert walk is a closed walk on G from base within budget; return its energy.

    On a DiGraph every step must be an arc ``u -> v`` and its energy is that arc's.
    """
    assert walk[0] == base and walk[-1] == base
    energy = 0.0
    for u, v in itertools.pairwise(walk):
        assert G.has_edge(u, v), (u, v)
        energy += float(G.edges[u, v]["energy"])
    assert energy <= budget + TOL
    return energy


def reward_of(G: nx.Graph, walk) -> float:
    """Importance of the distinct nodes of a walk."""
    return float(sum(G.nodes[v]["importance"] for v in set(walk)))
