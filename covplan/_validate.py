"""Input validation shared by the planners (messages name the bad value)."""

from __future__ import annotations

import difflib
import math
from collections.abc import Hashable, Iterable
from numbers import Real
from typing import Any

import networkx as nx
import numpy as np

from covplan import _nxbulk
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
            (d.get("importance", nan) for d in _nxbulk.node_dicts(G).values()),
            dtype=float,
            count=G.number_of_nodes(),
        )
        energy = np.fromiter(
            (
                d.get("energy", nan)
                for nbrs in _nxbulk.successors(G).values()
                for d in nbrs.values()
            ),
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


def did_you_mean(value: str, choices: Iterable[str]) -> str:
    """A hint naming the choice closest to ``value``: ``" (did you mean 'x'?)"``, or ``""``.

    Parameters
    ----------
    value
        What the user typed.
    choices
        The accepted spellings.

    Returns
    -------
    str
        The hint to append to an error message, or ``""`` when nothing is close.

    Examples
    --------
    >>> did_you_mean("lookahed", ["paper", "lookahead"])
    " (did you mean 'lookahead'?)"
    >>> did_you_mean("zzz", ["paper"])
    ''
    """
    close = difflib.get_close_matches(str(value), [str(c) for c in choices], n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""
