"""Input validation shared by covplan's modules: one helper per kind of value.

Every helper returns the value in its checked form or raises a
:class:`~covplan._errors.CovplanInputError` (or the subclass passed as
``error``) whose message names the bad value and what would fix it:

* :func:`check_number` / :func:`check_int` — a finite real / whole number in a range;
* :func:`check_choice` — one of a few names, with :func:`did_you_mean`'s hint;
* :func:`check_numbers` — a fixed-length sequence of numbers (e.g. ``alpha``);
* :func:`as_float_array` — an array of numbers (the bad element named);
* :func:`check_crs` — anything pyproj reads as a CRS;
* :func:`check_is_graph`, :func:`check_graph`, :func:`check_node`,
  :func:`nearest_node` — graphs and their nodes;
* :func:`check_battery` — battery and reserve.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable, Sequence
from itertools import chain, repeat
from numbers import Integral, Real
from typing import Any

import networkx as nx
import numpy as np
import pyproj
import shapely

from covplan import _nxbulk
from covplan._errors import CovplanInputError, GraphSchemaError, NodeNotInGraphError
from covplan._types import Node

__all__ = [
    "as_float_array",
    "check_battery",
    "check_choice",
    "check_crs",
    "check_graph",
    "check_int",
    "check_is_graph",
    "check_node",
    "check_number",
    "check_numbers",
    "did_you_mean",
    "nearest_node",
    "show",
]


def show(value: Any, limit: int = 60) -> str:
    """``repr(value)``, shortened for a message (a huge integer by its digit count).

    Examples
    --------
    >>> show(10**400)
    'an integer of 401 digits'
    >>> show("x" * 100)[-5:]
    'xx...'

    """
    if isinstance(value, Integral) and not isinstance(value, bool):
        digits = len(str(abs(int(value)))) if abs(int(value)) < 10**4000 else "over 4000"
        if digits == "over 4000" or int(digits) > 30:
            return f"an integer of {digits} digits"
    try:
        text = repr(value)
    except Exception:  # a broken __repr__ must not hide the real problem
        text = f"<{type(value).__name__}>"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def did_you_mean(value: str, choices: Iterable[str]) -> str:
    """``" (did you mean 'x'?)"`` for the closest of ``choices``, or ``""``.

    Parameters
    ----------
    value
        What the user wrote.
    choices
        The valid spellings.

    Returns
    -------
    str
        The hint to append to a message (with its leading space), or ``""``
        when no choice is close (:func:`difflib.get_close_matches`, cutoff 0.6).

    Examples
    --------
    >>> did_you_mean("lookahed", ["paper", "lookahead", "optimal"])
    " (did you mean 'lookahead'?)"
    >>> did_you_mean("zzz", ["paper"])
    ''
    """
    close = difflib.get_close_matches(str(value), [str(c) for c in choices], n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _bounds_text(minimum: float | None, above: bool, maximum: float | None) -> str:
    parts = []
    if minimum is not None:
        parts.append(f"{'>' if above else '>='} {minimum:g}")
    if maximum is not None:
        parts.append(f"<= {maximum:g}")
    return " and ".join(parts)


def check_number(
    value: Any,
    name: str,
    *,
    minimum: float | None = 0.0,
    above: bool = False,
    maximum: float | None = None,
    meaning: str = "",
    error: type[CovplanInputError] = CovplanInputError,
) -> float:
    """A finite real number in a range, as a float.

    Parameters
    ----------
    value
        The value to check. ``bool``, strings and ``None`` are not numbers;
        numpy scalars are.
    name
        The argument's name, for the message (``f"{name}={value!r} ..."``).
    minimum
        The lower bound (``None``: no lower bound).
    above
        ``True``: the value must be strictly greater than ``minimum``.
    maximum
        The upper bound, inclusive (``None``: none).
    meaning
        What the value is (e.g. ``"the side of a cell in metres"``), added to
        the message in parentheses.
    error
        The error class to raise.

    Returns
    -------
    float

    Raises
    ------
    CovplanInputError
        (or ``error``) Not a real number, NaN, infinite, too large for a float,
        or out of range.

    Examples
    --------
    >>> check_number(2, "battery")
    2.0
    >>> check_number(float("nan"), "battery")
    Traceback (most recent call last):
    ...
    covplan._errors.CovplanInputError: battery=nan must be a finite number >= 0
    >>> check_number("10", "altitude", above=True, meaning="metres")
    Traceback (most recent call last):
    ...
    covplan._errors.CovplanInputError: altitude='10' is not a number; it must be a finite ...
    """
    bounds = _bounds_text(minimum, above, maximum)
    need = f"a finite number {bounds}".rstrip() + (f" ({meaning})" if meaning else "")
    if isinstance(value, bool) or not isinstance(value, Real):
        msg = f"{name}={show(value)} is not a number; it must be {need}"
        raise error(msg)
    try:
        v = float(value)
    except OverflowError:
        v = math.inf
    low_ok = minimum is None or (v > minimum if above else v >= minimum)
    if not math.isfinite(v) or not low_ok or (maximum is not None and v > maximum):
        msg = f"{name}={show(value)} must be {need}"
        raise error(msg)
    return v


def check_int(
    value: Any,
    name: str,
    *,
    minimum: int | None = 0,
    maximum: int | None = None,
    meaning: str = "",
    error: type[CovplanInputError] = CovplanInputError,
) -> int:
    """A whole number (``int`` or numpy integer, not ``bool``) in a range.

    Parameters
    ----------
    value, name, meaning, error
        As for :func:`check_number`.
    minimum, maximum
        Inclusive bounds (``None``: unbounded).

    Returns
    -------
    int

    Raises
    ------
    CovplanInputError
        (or ``error``) Not a whole number, or out of range.

    Examples
    --------
    >>> check_int(3, "rows", minimum=1)
    3
    >>> check_int(2.5, "rows", minimum=1)
    Traceback (most recent call last):
    ...
    covplan._errors.CovplanInputError: rows=2.5 must be a whole number >= 1
    """
    ok = isinstance(value, Integral) and not isinstance(value, bool)
    ok = ok and (minimum is None or value >= minimum) and (maximum is None or value <= maximum)
    if not ok:
        bounds = _bounds_text(minimum, False, maximum)
        need = f"a whole number {bounds}".rstrip() + (f" ({meaning})" if meaning else "")
        msg = f"{name}={show(value)} must be {need}"
        raise error(msg)
    return int(value)


def check_numbers(
    values: Any,
    name: str,
    length: int,
    *,
    minimum: float | None = None,
    error: type[CovplanInputError] = CovplanInputError,
) -> tuple[float, ...]:
    """A sequence of exactly ``length`` finite numbers (each >= ``minimum``).

    Parameters
    ----------
    values
        A list, tuple or 1-D array.
    name
        The argument's name, for the message.
    length
        How many numbers it must hold.
    minimum
        Lower bound of each (``None``: any finite number).
    error
        The error class to raise.

    Returns
    -------
    tuple of float

    Raises
    ------
    CovplanInputError
        (or ``error``) Not a sequence, the wrong length, or an element that is
        not a finite number in range.

    Examples
    --------
    >>> check_numbers([1, 2, 3], "alpha", 3)
    (1.0, 2.0, 3.0)
    >>> check_numbers([1, 2], "alpha", 3)
    Traceback (most recent call last):
    ...
    covplan._errors.CovplanInputError: alpha=[1, 2] must be 3 finite numbers, e.g. (1.0, 1.0, 1.0)
    """
    example = "(" + ", ".join(["1.0"] * length) + ")"
    need = f"{length} finite numbers" + (f" >= {minimum:g}" if minimum is not None else "")
    ok = isinstance(values, Sequence | np.ndarray) and not isinstance(values, str | bytes)
    if not ok or len(values) != length or np.ndim(values) != 1:
        msg = f"{name}={show(values)} must be {need}, e.g. {example}"
        raise error(msg)
    out = []
    for i, v in enumerate(values):
        try:
            out.append(check_number(v, f"{name}[{i}]", minimum=minimum, error=error))
        except CovplanInputError as exc:
            msg = f"{exc}; {name} must be {need}, e.g. {example}"
            raise error(msg) from None
    return tuple(out)


def check_choice(
    value: Any,
    name: str,
    choices: Iterable[str],
    *,
    error: type[CovplanInputError] = CovplanInputError,
) -> str:
    """One of ``choices`` (exact spelling), with a "did you mean" hint otherwise.

    Parameters
    ----------
    value
        The value to check.
    name
        The argument's name, for the message.
    choices
        The valid values.
    error
        The error class to raise.

    Returns
    -------
    str

    Raises
    ------
    CovplanInputError
        (or ``error``) ``value`` is not one of ``choices``.

    Examples
    --------
    >>> check_choice("legs", "kind", ("waypoints", "legs"))
    'legs'
    >>> check_choice("leg", "kind", ("waypoints", "legs"))
    Traceback (most recent call last):
    ...
    covplan._errors.CovplanInputError: kind='leg' must be one of ... (did you mean 'legs'?)
    """
    options = list(choices)
    if isinstance(value, str) and value in options:
        return value
    listed = ", ".join(repr(c) for c in options)
    msg = f"{name}={show(value)} must be one of {listed}{did_you_mean(str(value), options)}"
    raise error(msg)


def as_float_array(
    values: Any,
    name: str,
    *,
    error: type[CovplanInputError] = CovplanInputError,
) -> np.ndarray:
    """``values`` as a float array, or an error naming the first element that is not a number.

    Numeric arrays and nested sequences of real numbers are accepted; text
    (even ``"1"``), ``None``, ragged nesting and integers too large for a
    float are refused.

    Parameters
    ----------
    values
        A scalar, nested sequence or array.
    name
        What the values are, for the message.
    error
        The error class to raise.

    Returns
    -------
    numpy.ndarray

    Raises
    ------
    CovplanInputError
        (or ``error``) Text, ragged nesting, or a value that is not a real number.

    Examples
    --------
    >>> as_float_array([[1, 2], [3, 4]], "importance").shape
    (2, 2)
    >>> as_float_array([1, "high"], "importance")
    Traceback (most recent call last):
    ...
    covplan._errors.CovplanInputError: found 'high' (a str) in importance; every value must be ...
    """
    arr = np.asarray(values, dtype=object) if not isinstance(values, np.ndarray) else values
    if arr.dtype.kind in "biuf":
        return arr.astype(float, copy=False)
    for v in arr.ravel().tolist():
        if isinstance(v, bool) or not isinstance(v, Real) or isinstance(v, np.bool_):
            if isinstance(v, list | tuple | np.ndarray):
                msg = (
                    f"{name} is ragged or nested too deeply (an element is {show(v)}); "
                    "pass a rectangular array of numbers"
                )
            else:
                msg = (
                    f"found {show(v)} (a {type(v).__name__}) in {name}; "
                    "every value must be a finite number"
                )
            raise error(msg)
        try:
            float(v)
        except OverflowError:
            msg = f"found {show(v)} in {name}, too large for a float; values must be finite numbers"
            raise error(msg) from None
    try:
        return np.asarray(values, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:  # pragma: no cover - caught above
        msg = f"{name} cannot be read as numbers ({exc}); pass an array of finite numbers"
        raise error(msg) from None


def check_crs(
    crs: Any,
    name: str = "crs",
    *,
    what: str = "",
    error: type[CovplanInputError] = CovplanInputError,
) -> pyproj.CRS:
    """``crs`` read by pyproj, or an error naming it.

    Parameters
    ----------
    crs
        Anything :meth:`pyproj.CRS.from_user_input` reads (``"EPSG:4326"``,
        an EPSG integer, WKT, a ``pyproj.CRS``).
    name
        The argument's name, for the message.
    what
        A prefix for the message (e.g. the function's name).
    error
        The error class to raise.

    Returns
    -------
    pyproj.CRS

    Raises
    ------
    CovplanInputError
        (or ``error``) pyproj cannot read it.

    Examples
    --------
    >>> check_crs(4326).to_epsg()
    4326
    >>> check_crs("EPSG:nope")
    Traceback (most recent call last):
    ...
    covplan._errors.CovplanInputError: crs='EPSG:nope' is not a CRS pyproj understands; ...
    """
    try:
        return pyproj.CRS.from_user_input(crs)
    except (pyproj.exceptions.CRSError, TypeError, ValueError) as exc:
        prefix = f"{what}: " if what else ""
        msg = (
            f"{prefix}{name}={show(crs)} is not a CRS pyproj understands; "
            "pass e.g. 'EPSG:4326' (lon/lat) or the EPSG code of a projection"
        )
        raise error(msg) from exc


def check_is_graph(G: Any, what: str) -> nx.Graph:
    """``G`` itself when it is a networkx graph, else a :class:`CovplanInputError`.

    Parameters
    ----------
    G
        The value passed as the graph.
    what
        The function's name, for the message.

    Returns
    -------
    networkx.Graph

    Raises
    ------
    CovplanInputError
        ``G`` is not a :class:`networkx.Graph` (or subclass).

    Examples
    --------
    >>> check_is_graph([1, 2], "set_importance")
    Traceback (most recent call last):
    ...
    covplan._errors.CovplanInputError: set_importance: G must be a networkx graph ...
    """
    if not isinstance(G, nx.Graph):
        msg = (
            f"{what}: G must be a networkx graph (e.g. from covplan.grid_from_boundary), "
            f"got {type(G).__name__}"
        )
        raise CovplanInputError(msg)
    return G


def check_battery(battery: Any, reserve: Any) -> tuple[float, float]:
    """Battery and reserve (battery units) as floats, the reserve at most the battery.

    Parameters
    ----------
    battery, reserve
        Finite numbers >= 0.

    Returns
    -------
    (float, float)

    Raises
    ------
    CovplanInputError
        Either is not a finite number >= 0, or the reserve exceeds the battery.

    Examples
    --------
    >>> check_battery(20, 2)
    (20.0, 2.0)
    >>> check_battery(10**400, 0)
    Traceback (most recent call last):
    ...
    covplan._errors.CovplanInputError: battery=an integer of 401 digits must be a finite number >= 0
    """
    b = check_number(battery, "battery")
    r = check_number(reserve, "reserve")
    if r > b:
        msg = (
            f"reserve={show(reserve)} is larger than battery={show(battery)}; "
            "the reserve must be at most the battery"
        )
        raise CovplanInputError(msg)
    return b, r


def nearest_node(G: nx.Graph, node: Any) -> Node | None:
    """The ``(row, col)`` node of ``G`` closest to a ``(row, col)``-like value, or ``None``.

    Ties go to the smallest node. ``None`` when ``node`` is not a pair of
    numbers or G has no ``(row, col)`` nodes.

    Parameters
    ----------
    G
        A graph.
    node
        A pair ``(row, col)`` (numbers; need not be a node).

    Returns
    -------
    tuple or None

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> nearest_node(grid_from_dims(3, 3), (7, 1))
    (2, 1)
    """
    if not isinstance(node, tuple | list) or len(node) != 2:
        return None
    try:
        r, c = float(node[0]), float(node[1])
    except (TypeError, ValueError, OverflowError):
        return None
    if not (math.isfinite(r) and math.isfinite(c)):
        return None
    cells = [n for n in G if isinstance(n, tuple) and len(n) == 2]
    try:
        return min(cells, key=lambda n: ((n[0] - r) ** 2 + (n[1] - c) ** 2, n)) if cells else None
    except TypeError:
        return None


def check_node(G: nx.Graph, node: Any, name: str = "base") -> Node:
    """The node itself, or :class:`NodeNotInGraphError` naming the nearest node.

    Parameters
    ----------
    G
        The graph.
    node
        The value that must be a node of ``G``.
    name
        The argument's name, for the message.

    Returns
    -------
    Node
        ``node``.

    Raises
    ------
    NodeNotInGraphError
        ``node`` is not in ``G`` (unhashable values included).

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> check_node(grid_from_dims(2, 2), (5, 0))
    Traceback (most recent call last):
    ...
    covplan._errors.NodeNotInGraphError: base (5, 0) is not a node ...; the nearest node is (1, 0)
    """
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
    best = nearest_node(G, node)
    if best is not None:
        hint = f"; the nearest node is {best!r}"
    else:
        hint = (
            "; nodes of a covplan grid are (row, col) tuples (use covplan.cell_at for a coordinate)"
        )
    msg = f"{name} {show(node)} is not a node of the graph{hint}"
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

    The check runs on numpy arrays read in one pass (on a graph, not a view,
    by C loops over the attribute dicts: the 4.2 million arcs of a
    million-cell grid in wind in about half a second); only when it fails
    does a plain loop find the first offending node or edge for the message.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> G = grid_from_dims(2, 2)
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
    nodes, succ = _nxbulk.node_dicts(G), _nxbulk.successors(G)
    plain = type(nodes) is dict and type(succ) is dict  # a graph, not a view: dicts of dicts
    try:  # on a graph, C loops (``map`` of ``dict.get``): no Python statement per arc
        if plain:
            got = map(dict.get, nodes.values(), repeat("importance"), repeat(nan))
        else:
            got = (d.get("importance", nan) for d in nodes.values())
        imp = np.fromiter(got, float, len(nodes))
        if plain:
            dicts = chain.from_iterable(map(dict.values, succ.values()))
            got = map(dict.get, dicts, repeat("energy"), repeat(nan))
        else:
            got = (d.get("energy", nan) for nbrs in succ.values() for d in nbrs.values())
        energy = np.fromiter(got, float)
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
