"""Input validation shared by the planners (messages name the bad value)."""

from __future__ import annotations

import math
from collections.abc import Hashable
from numbers import Real
from typing import Any

import networkx as nx
import numpy as np
import shapely

from covplan._errors import CovplanInputError, GraphSchemaError, NodeNotInGraphError

__all__ = ["check_battery", "check_graph", "check_node"]


def check_number(value: Any, name: str, *, minimum: float = 0.0) -> float:
    """A finite real number >= ``minimum``, or a :class:`CovplanInputError`."""
    if isinstance(value, bool) or not isinstance(value, Real):
        msg = f"{name}={value!r} is not a number; pass a finite number >= {minimum:g}"
        raise CovplanInputError(msg)
    v = float(value)
    if not math.isfinite(v) or v < minimum:
        msg = f"{name}={value!r} must be a finite number >= {minimum:g}"
        raise CovplanInputError(msg)
    return v


def check_battery(battery: Any, reserve: Any) -> tuple[float, float]:
    """Validate battery and reserve (battery units)."""
    b = check_number(battery, "battery")
    r = check_number(reserve, "reserve")
    if r > b:
        msg = (
            f"reserve={reserve!r} is larger than battery={battery!r}; "
            "the reserve must be at most the battery"
        )
        raise CovplanInputError(msg)
    return b, r


def check_node(G: nx.Graph, node: Any, name: str = "base") -> Hashable:
    """The node itself, or :class:`NodeNotInGraphError` with the nearest hint."""
    try:
        ok = node in G
    except TypeError:
        ok = False
    if ok:
        return node
    zone = _no_fly_zone_of(G, node)
    if zone is not None:
        i, zname = zone
        msg = (
            f"{name} {node!r} lies in no-fly zone {zname!r} (G.graph['no_fly'][{i}]): "
            "covplan.restrict removed its cell; choose a cell outside the zone"
        )
        raise NodeNotInGraphError(msg)
    hint = ""
    if isinstance(node, tuple | list) and len(node) == 2 and G.number_of_nodes():
        try:
            r, c = float(node[0]), float(node[1])
            cells = [n for n in G if isinstance(n, tuple) and len(n) == 2]
            if cells:
                best = min(cells, key=lambda n: ((n[0] - r) ** 2 + (n[1] - c) ** 2, n))
                hint = f"; the nearest node is {best!r}"
        except (TypeError, ValueError):
            hint = ""
    if not hint:
        hint = (
            "; nodes of a covplan grid are (row, col) tuples (use covplan.cell_at for a coordinate)"
        )
    msg = f"{name} {node!r} is not a node of the graph{hint}"
    raise NodeNotInGraphError(msg)


def _no_fly_zone_of(G: nx.Graph, node: Any) -> tuple[int, str] | None:
    """The first no-fly zone (index, name) of ``G.graph["no_fly"]`` over the cell ``node``."""
    zones = G.graph.get("no_fly")
    size, origin = G.graph.get("cell_size"), G.graph.get("origin")
    if not zones or not size or origin is None:
        return None
    try:
        r, c = (int(v) for v in node)
    except (TypeError, ValueError):
        return None
    half = float(size) / 2.0
    x = float(origin[0]) + (c + 0.5) * float(size)
    y = float(origin[1]) - (r + 0.5) * float(size)
    cell = shapely.box(x - half, y - half, x + half, y + half)
    for i, zone in enumerate(zones):
        geom = shapely.from_wkt(zone["wkt"])
        if shapely.intersects(geom, cell) and not shapely.touches(geom, cell):
            return i, str(zone["name"])
    return None


def check_graph(G: nx.Graph) -> None:
    """Every node has a finite ``importance`` >= 0 and every edge an ``energy`` >= 0.

    The check runs on numpy arrays read in one pass (a million-cell grid takes
    well under a second); only when it fails does a plain loop find the first
    offending node or edge for the message.

    Examples
    --------
    >>> from covplan.grid import grid_from_shape
    >>> G = grid_from_shape(2, 2)
    >>> check_graph(G)
    >>> G.nodes[(0, 0)]["importance"] = -1.0
    >>> check_graph(G)
    Traceback (most recent call last):
    ...
    covplan._errors.GraphSchemaError: node (0, 0) has importance -1.0; importance must be ...
    """
    if not isinstance(G, nx.Graph):
        msg = f"G must be a networkx Graph or DiGraph, got {type(G).__name__}"
        raise CovplanInputError(msg)
    if G.is_multigraph():
        msg = "multigraphs are not supported; collapse parallel edges (keep the cheapest) first"
        raise CovplanInputError(msg)
    nan = float("nan")
    try:
        imp = np.fromiter(
            (d.get("importance", nan) for d in G._node.values()),
            dtype=float,
            count=G.number_of_nodes(),
        )
        energy = np.fromiter(
            (d.get("energy", nan) for nbrs in G._adj.values() for d in nbrs.values()),
            dtype=float,
        )
        ok = bool(np.all(imp >= 0) and np.all(np.isfinite(imp)))
        ok = ok and bool(np.all(energy >= 0) and np.all(np.isfinite(energy)))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        _first_bad_attribute(G)


def _first_bad_attribute(G: nx.Graph) -> None:
    """Raise the error for the first node or edge that fails :func:`check_graph`."""
    for n, v in G.nodes(data="importance"):
        if v is None:
            msg = (
                f"node {n!r} has no 'importance' attribute; "
                "set it with covplan.set_importance (0 for unimportant cells)"
            )
            raise GraphSchemaError(msg)
        if not _finite_nonnegative(v):
            msg = f"node {n!r} has importance {v!r}; importance must be a finite number >= 0"
            raise GraphSchemaError(msg)
    for u, w, e in G.edges(data="energy"):
        if e is None:
            msg = (
                f"edge {u!r}-{w!r} has no 'energy' attribute; every edge needs its energy per move"
            )
            raise GraphSchemaError(msg)
        if not _finite_nonnegative(e):
            msg = f"edge {u!r}-{w!r} has energy {e!r}; energies must be finite numbers >= 0"
            raise GraphSchemaError(msg)


def _finite_nonnegative(value: Any) -> bool:
    try:
        v = float(value)
    except (TypeError, ValueError):
        return False
    return math.isfinite(v) and v >= 0
