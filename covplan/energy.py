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
import operator
from typing import Any

import networkx as nx
import numpy as np

from covplan import _nxbulk
from covplan._errors import CovplanInputError, GraphSchemaError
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
    data = list(_nxbulk.node_dicts(G).values())
    try:
        xs = np.fromiter(map(operator.itemgetter("x"), data), dtype=float, count=n)
        ys = np.fromiter(map(operator.itemgetter("y"), data), dtype=float, count=n)
    except (KeyError, TypeError, ValueError):  # missing or odd values: say which node below
        nan = float("nan")
        xs = np.array([_as_float(d.get("x", nan)) for d in data], dtype=float)
        ys = np.array([_as_float(d.get("y", nan)) for d in data], dtype=float)
    bad = ~(np.isfinite(xs) & np.isfinite(ys))
    if bad.any():
        node = nodes[int(np.argmax(bad))]
        msg = (
            f"node {node!r} has no finite 'x', 'y'; apply_energy with wind needs every node's "
            "cell-centre coordinates (build the grid with grid_from_boundary or grid_from_dims)"
        )
        raise GraphSchemaError(msg)
    return xs, ys


def _as_float(value: Any) -> float:
    """``value`` as a float, NaN if it is not a real number."""
    try:
        return float(value)
    except (TypeError, ValueError):
        return float("nan")


def _lengths(data: list[dict]) -> np.ndarray:
    """Each edge's ``length`` (NaN where it is missing or not a number)."""
    try:
        return np.fromiter(map(operator.itemgetter("length"), data), dtype=float, count=len(data))
    except (KeyError, TypeError, ValueError):
        nan = float("nan")
        return np.array([_as_float(d.get("length", nan)) for d in data], dtype=float)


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
    with _nxbulk.gc_paused():  # millions of small dicts without cycles
        nodes, tails, heads, arc_data = _nxbulk.arcs(G)  # both ways on a Graph
        head_at = _nxbulk.head_indices(nodes, heads)
        del heads
        if not directed:
            # each edge once, from its end met first (the order of G.edges())
            once = head_at >= tails
            arc_data = list(itertools.compress(arc_data, once.tolist()))
            tails, head_at = tails[once], head_at[once]
        m = len(arc_data)
        length = _lengths(arc_data)
        bad = ~(np.isfinite(length) & (length >= 0))
        if bad.any():
            k = int(np.argmax(bad))
            u, v = nodes[tails[k]], nodes[head_at[k]]
            msg = (
                f"edge {u!r}-{v!r} has length {arc_data[k].get('length')!r}; apply_energy needs "
                "every edge's 'length' in metres (a finite number >= 0), as covplan grids have"
            )
            raise GraphSchemaError(msg)
        keep = np.ones(m, dtype=bool)
        speed = np.full(m, airspeed)
        if field is not None and m:
            xs, ys = _node_coords(G, nodes)
            # each arc's direction and middle, with fewer 4-million-entry temporaries (the
            # same floats: the middle is (tail + head) / 2, and x / 2 is x * 0.5 exactly)
            xt, mx = xs[tails], xs[head_at]
            dx = mx - xt
            mx += xt
            mx *= 0.5
            yt, my = ys[tails], ys[head_at]
            dy = my - yt
            my += yt
            my *= 0.5
            del xt, yt
            dist = np.hypot(dx, dy)
            ex, ey = np.zeros(m), np.zeros(m)
            moved = dist > 0
            np.divide(dx, dist, out=ex, where=moved)
            np.divide(dy, dist, out=ey, where=moved)
            del dx, dy, dist, moved
            if field.kind == "constant":  # one vector everywhere: no arrays of it
                wu, wv = (float(c[0]) for c in field.uv(mx[:1], my[:1]))
            else:
                wu, wv = field.uv(mx, my)
            del mx, my
            speed = ground_speed(airspeed, wu, wv, ex, ey)
            del wu, wv, ex, ey
            keep = np.isfinite(speed)
        with np.errstate(invalid="ignore"):
            time = length / speed
        energy = power * time / 3600.0
        if not keep.all():  # arcs the wind makes impossible (never in still air)
            arc_data = list(itertools.compress(arc_data, keep.tolist()))
            energy, time, tails, head_at = energy[keep], time[keep], tails[keep], head_at[keep]
        # a copy of each dict with the two keys set: the same keys in the same order as
        # {**d, "energy": e, "time_s": t} or dict(d, energy=e, time_s=t), and a little faster
        # (the copies are made in one C loop, then two stores each)
        new_data = list(map(dict, arc_data))
        for d, e, t in zip(new_data, energy.tolist(), time.tolist(), strict=True):
            d["energy"] = e
            d["time_s"] = t
        del arc_data, energy, time
        H = nx.DiGraph() if directed else nx.Graph()
        H.graph.update(G.graph)
        H.graph.update(uav=uav, battery=battery, wind=field)
        # as H.add_nodes_from(G.nodes(data=True)) and H.add_edges_from(the arcs) would
        # give, filled straight into networkx's dicts (docs/benchmarks.md, "Energy and wind")
        node_data = list(map(dict, _nxbulk.node_dicts(G).values()))
        _nxbulk.build_from_arcs(H, nodes, node_data, tails, head_at, new_data)
    return H
