"""Physical energy: what each move costs a given aircraft, in still air or in wind.

:func:`apply_energy` turns a grid whose moves cost 1.0 each into one whose
edge ``energy`` is in watt-hours and ``time_s`` in seconds for a
:class:`~covplan.uav.FixedWing` or :class:`~covplan.uav.Multirotor` carrying
its :class:`~covplan.uav.Battery`. The aircraft holds its cruise airspeed
``V`` and so draws a constant power ``P`` (:meth:`~covplan.uav.FixedWing.power_w`
of its total mass); a move of length ``ℓ`` flown at ground speed ``g`` takes
``ℓ / g`` seconds and costs ``P ℓ / g``.

In still air ``g = V``. In wind ``w`` (the vector the air moves *to*, read at
the middle of the move) along a move of unit direction ``d`` the aircraft
crabs into the crosswind, and the wind triangle gives
``g = w·d + sqrt(V² − (|w|² − (w·d)²))``. The move is impossible — the graph
has no arc for it — where the crosswind ``|w|² − (w·d)²`` reaches ``V²`` or
``g ≤ 0`` (a headwind as fast as the aircraft). Since a move costs
differently each way, the graph with wind is a :class:`networkx.DiGraph`
with one arc each way.

Plan on the result with the battery in its units, watt-hours:
``plan_coverage(Gw, base, battery.usable_wh, reserve=...)``.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from typing import Any

import networkx as nx
import numpy as np

from covplan._errors import CovplanInputError, GraphSchemaError
from covplan.grid import _gc_paused
from covplan.uav import Battery, FixedWing, Multirotor
from covplan.wind import wind_field

__all__ = ["apply_energy", "ground_speed"]


def ground_speed(
    airspeed_ms: float, wind_u: Any, wind_v: Any, dir_x: Any, dir_y: Any
) -> np.ndarray:
    """Ground speed along unit directions ``(dir_x, dir_y)`` in wind ``(wind_u, wind_v)``.

    ``g = w·d + sqrt(V² − (|w|² − (w·d)²))``; NaN where the move is
    impossible (crosswind² ≥ V² or g ≤ 0).

    Parameters
    ----------
    airspeed_ms
        The airspeed ``V`` the aircraft holds, m/s.
    wind_u, wind_v
        Eastward and northward wind components (where the air moves to), m/s.
    dir_x, dir_y
        Unit vector of the move (east, north).

    Returns
    -------
    numpy.ndarray
        Ground speed, m/s, or NaN.

    Examples
    --------
    >>> ground_speed(15.0, -5.0, 0.0, [1.0, -1.0, 0.0], [0.0, 0.0, 1.0]).round(4).tolist()
    [10.0, 20.0, 14.1421]
    >>> ground_speed(10.0, -10.0, 0.0, [1.0], [0.0]).tolist()  # a headwind at the airspeed
    [nan]
    """
    V = float(airspeed_ms)
    wu, wv = np.asarray(wind_u, dtype=float), np.asarray(wind_v, dtype=float)
    along = wu * np.asarray(dir_x, dtype=float) + wv * np.asarray(dir_y, dtype=float)
    cross2 = np.maximum(wu * wu + wv * wv - along * along, 0.0)
    g = along + np.sqrt(np.maximum(V * V - cross2, 0.0))
    return np.where((cross2 >= V * V) | (g <= 0.0), np.nan, g)


def _node_coords(G: nx.Graph, nodes: list[Any]) -> tuple[np.ndarray, np.ndarray]:
    n = len(nodes)
    nan = float("nan")
    xs = np.fromiter((x for _, x in G.nodes(data="x", default=nan)), dtype=float, count=n)
    ys = np.fromiter((y for _, y in G.nodes(data="y", default=nan)), dtype=float, count=n)
    bad = ~(np.isfinite(xs) & np.isfinite(ys))
    if bad.any():
        node = nodes[int(np.argmax(bad))]
        msg = (
            f"node {node!r} has no finite 'x', 'y'; apply_energy with wind needs every node's "
            "cell-centre coordinates (build the grid with grid_from_boundary or grid_from_dims)"
        )
        raise GraphSchemaError(msg)
    return xs, ys


def _arcs(G: nx.Graph, *, both_ways: bool) -> list[tuple[Any, Any, dict]]:
    """``(u, v, data)`` of every arc (``both_ways``) or of every edge once, in adjacency order.

    Read from :meth:`networkx.Graph.adjacency` (the adjacency dicts
    themselves), several times faster than ``G.edges(data=True)`` on a
    million-node grid.
    """
    if both_ways or G.is_directed():
        return [(u, v, d) for u, nbrs in G.adjacency() for v, d in nbrs.items()]
    seen: set[Any] = set()
    arcs: list[tuple[Any, Any, dict]] = []
    for u, nbrs in G.adjacency():
        arcs.extend([(u, v, d) for v, d in nbrs.items() if v not in seen])
        seen.add(u)
    return arcs


def _arc_tuples(
    arcs: list[tuple[Any, Any, dict]], keep: np.ndarray, energy: np.ndarray, time: np.ndarray
) -> Iterator[tuple[Any, Any, dict]]:
    """``(u, v, data)`` of each kept arc: its attributes with the new energy and time."""
    kept = itertools.compress(arcs, keep.tolist())
    for (u, v, d), e, t in zip(kept, energy[keep].tolist(), time[keep].tolist(), strict=True):
        yield u, v, {**d, "energy": e, "time_s": t}


def apply_energy(
    G: nx.Graph,
    uav: FixedWing | Multirotor,
    battery: Battery | None = None,
    *,
    wind: Any = None,
    at: Any = None,
) -> nx.Graph:
    """A copy of ``G`` whose moves cost watt-hours and seconds for this aircraft.

    Parameters
    ----------
    G
        A graph whose edges carry ``length`` (metres) — a covplan grid; with
        ``wind`` its nodes also need ``x``, ``y``. ``G`` is not changed.
    uav
        The aircraft: a :class:`~covplan.uav.FixedWing` or
        :class:`~covplan.uav.Multirotor`.
    battery
        Its :class:`~covplan.uav.Battery`, whose mass it carries (``None``:
        the aircraft's own masses only, e.g. when ``airframe_kg`` includes
        the pack).
    wind
        ``None`` (still air), ``(speed_ms, from_deg)``, ``(u, v)`` arrays of
        the raster's shape, a callable ``f(x, y) -> (u, v)``, a NetCDF
        forecast or a :class:`~covplan.wind.WindField` (see
        :func:`covplan.wind.wind_field`).
    at
        The time at which to read a forecast (see :func:`~covplan.wind.wind_field`).

    Returns
    -------
    networkx.Graph or networkx.DiGraph
        A new graph with ``G``'s nodes and attributes, each edge with
        ``energy`` (Wh) and ``time_s`` (s) and its other attributes kept. With
        ``wind`` (or a directed ``G``) a :class:`~networkx.DiGraph` with one
        arc each way, without the arcs the wind makes impossible. Graph
        attributes ``uav``, ``battery`` and ``wind`` (a
        :class:`~covplan.wind.WindField`, ``None`` in still air) are set.

    Raises
    ------
    InfeasibleError
        The total mass (airframe, payload, battery) is above the aircraft's
        ``max_takeoff_kg``.
    CovplanInputError
        ``uav`` or ``battery`` of the wrong type, or a bad ``wind``.
    GraphSchemaError
        An edge without a finite ``length`` >= 0, or (with wind) a node
        without ``x``, ``y``.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> from covplan.uav import Battery, FixedWing
    >>> G = grid_from_dims(1, 2, cell_size=1_600.0)
    >>> H = apply_energy(G, FixedWing(), Battery(150.0))
    >>> d = H.edges[(0, 0), (0, 1)]
    >>> d["time_s"], round(d["energy"], 3)  # 100 s at 16 m/s and 98.07 W
    (100.0, 2.724)
    >>> Hw = apply_energy(G, FixedWing(), Battery(150.0), wind=(6.0, 90.0))  # from the east
    >>> Hw.edges[(0, 0), (0, 1)]["time_s"], Hw.edges[(0, 1), (0, 0)]["time_s"]
    (160.0, 72.72727272727273)
    """
    if not isinstance(G, nx.Graph) or G.is_multigraph():
        msg = f"G must be a networkx Graph or DiGraph (not a multigraph), got {type(G).__name__}"
        raise CovplanInputError(msg)
    if not isinstance(uav, FixedWing | Multirotor):
        msg = (
            f"uav={uav!r} is not an aircraft; pass covplan.FixedWing(...) or "
            "covplan.Multirotor(...)"
        )
        raise CovplanInputError(msg)
    if battery is not None and not isinstance(battery, Battery):
        msg = f"battery={battery!r} is not a covplan.Battery; pass Battery(capacity_wh) or None"
        raise CovplanInputError(msg)
    power = uav.power_w(uav.check_takeoff(battery))
    airspeed = float(uav.airspeed_ms)
    if wind is None and at is not None:
        msg = f"at={at!r} picks a time in a wind forecast; pass the forecast as wind="
        raise CovplanInputError(msg)
    field = None if wind is None else wind_field(G, wind, at=at)
    directed = field is not None or G.is_directed()
    with _gc_paused():  # millions of small dicts without cycles
        nodes = list(G)
        arcs = _arcs(G, both_ways=directed)
        m = len(arcs)
        nan = float("nan")
        length = np.fromiter((d.get("length", nan) for _, _, d in arcs), dtype=float, count=m)
        bad = ~(np.isfinite(length) & (length >= 0))
        if bad.any():
            u, v, d = arcs[int(np.argmax(bad))]
            msg = (
                f"edge {u!r}-{v!r} has length {d.get('length')!r}; apply_energy needs every "
                "edge's 'length' in metres (a finite number >= 0), as covplan grids have"
            )
            raise GraphSchemaError(msg)
        keep = np.ones(m, dtype=bool)
        speed = np.full(m, airspeed)
        if field is not None and m:
            xs, ys = _node_coords(G, nodes)
            index = dict(zip(nodes, range(len(nodes)), strict=True))
            iu = np.fromiter(map(index.__getitem__, (a[0] for a in arcs)), dtype=np.int64, count=m)
            iv = np.fromiter(map(index.__getitem__, (a[1] for a in arcs)), dtype=np.int64, count=m)
            del index
            dx, dy = xs[iv] - xs[iu], ys[iv] - ys[iu]
            dist = np.hypot(dx, dy)
            with np.errstate(invalid="ignore", divide="ignore"):
                ex, ey = np.where(dist > 0, dx / dist, 0.0), np.where(dist > 0, dy / dist, 0.0)
            wu, wv = field.uv((xs[iu] + xs[iv]) / 2.0, (ys[iu] + ys[iv]) / 2.0)
            speed = ground_speed(airspeed, wu, wv, ex, ey)
            keep = np.isfinite(speed)
        with np.errstate(invalid="ignore"):
            time = length / speed
        energy = power * time / 3600.0
        H = nx.DiGraph() if directed else nx.Graph()
        H.graph.update(G.graph)
        H.graph.update(uav=uav, battery=battery, wind=field)
        H.add_nodes_from(G.nodes(data=True))
        H.add_edges_from(_arc_tuples(arcs, keep, energy, time))
    return H
