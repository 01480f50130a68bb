"""Wind over the area: a constant wind, a gridded field, a function, a forecast.

:func:`wind_field` turns any of these into a :class:`WindField`, whose
:meth:`~WindField.uv` gives the wind vector — eastward ``u`` and northward
``v`` components in m/s, the direction the air moves *to* — at any points of
the grid's CRS:

* ``(speed_ms, from_deg)`` — a constant wind, meteorological convention: the
  direction it blows *from*, degrees clockwise from north (a trade wind
  ``(8, 70)`` comes from the east-north-east and blows to the west-south-west);
* ``(u, v)`` — two arrays of the grid's raster shape ``G.graph["shape"]``
  (row 0 north), read between cell centres by bilinear interpolation;
* a callable ``f(x, y) -> (u, v)`` taking numpy arrays of coordinates in the
  grid's CRS;
* a NetCDF forecast — a path or an :class:`xarray.Dataset` (needs the
  ``wind`` extra: ``pip install "covplan[wind]"``) with components ``u10`` /
  ``v10`` (or ``u`` / ``v``, ``U`` / ``V``), coordinates ``x`` / ``y`` in the
  grid's CRS or ``longitude`` / ``latitude`` (``lon`` / ``lat``, 0–360 or
  −180–180), and optionally a time axis ``time`` (or ``valid_time``);
  ``at=`` picks the time, interpolated linearly between the two forecast
  times around it. Points outside the forecast's extent take the value of
  its nearest edge.

Components are taken along the grid's axes (easting, northing); in a UTM
zone these differ from true east and north by the meridian convergence, at
most a few degrees.

Examples
--------
>>> from covplan.grid import grid_from_dims
>>> w = wind_field(grid_from_dims(2, 2), (10.0, 90.0))  # from the east
>>> u, v = w.uv([0.5], [0.5])
>>> round(float(u[0]), 6), round(float(v[0]), 6)
(-10.0, 0.0)
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from datetime import UTC, datetime
from numbers import Real
from pathlib import Path
from types import MappingProxyType
from typing import Any

import networkx as nx
import numpy as np

from covplan._errors import CovplanInputError, GraphSchemaError

__all__ = ["WindField", "wind_components", "wind_field"]

UV = tuple[np.ndarray, np.ndarray]

#: Names tried, in order, for the components and coordinates of a forecast.
FORECAST_COMPONENTS = (("u10", "v10"), ("u", "v"), ("U", "V"))
FORECAST_COORDS = (("x", "y"), ("longitude", "latitude"), ("lon", "lat"))
FORECAST_TIMES = ("time", "valid_time")


@dataclass(frozen=True)
class WindField:
    """A wind field over an area: what it is, and its vector at any points.

    Attributes
    ----------
    kind
        ``"constant"``, ``"grid"``, ``"function"`` or ``"forecast"``; a
        ``"constant"`` field has one vector everywhere (:func:`covplan.apply_energy`
        reads it at one point only).
    description
        A sentence saying what the field is (for titles and reports).
    params
        Plain values that describe it (speed and direction of a constant
        wind, the forecast's file and time, ...).
    function
        ``f(x, y) -> (u, v)`` on numpy arrays; use :meth:`uv`.

    Examples
    --------
    >>> w = wind_field(None, (8.0, 70.0))
    >>> w.kind, w.description
    ('constant', '8 m/s from 70°')
    """

    kind: str
    description: str
    params: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    function: Callable[[np.ndarray, np.ndarray], UV] = field(
        default=lambda x, y: (np.zeros_like(x), np.zeros_like(y)), repr=False, compare=False
    )

    def uv(self, x: Any, y: Any) -> UV:
        """Eastward and northward components (m/s) at the points ``(x, y)``.

        Parameters
        ----------
        x, y
            Coordinates in the grid's CRS (numbers or arrays of one shape).

        Returns
        -------
        tuple of numpy.ndarray
            ``(u, v)``, float arrays of the shape of ``x``.

        Raises
        ------
        CovplanInputError
            The field gives a value that is not finite.

        Examples
        --------
        >>> u, v = wind_field(None, (5.0, 0.0)).uv([0.0, 1.0], [0.0, 1.0])  # from the north
        >>> u.tolist(), v.tolist()
        ([0.0, 0.0], [-5.0, -5.0])
        """
        xs = np.asarray(x, dtype=float)
        ys = np.asarray(y, dtype=float)
        u, v = self.function(xs, ys)
        u = np.broadcast_to(np.asarray(u, dtype=float), xs.shape).copy()
        v = np.broadcast_to(np.asarray(v, dtype=float), xs.shape).copy()
        if not (np.all(np.isfinite(u)) and np.all(np.isfinite(v))):
            msg = f"the wind field ({self.description}) gives a value that is not finite"
            raise CovplanInputError(msg)
        return u, v


def wind_components(speed_ms: float, from_deg: float) -> tuple[float, float]:
    """Convert a wind speed and direction to eastward and northward components.

    Parameters
    ----------
    speed_ms
        The wind speed, m/s.
    from_deg
        The direction the wind blows from, degrees clockwise from north.

    Returns
    -------
    tuple of float
        ``(u, v)``, m/s (a wind from the north has ``v < 0``).

    Examples
    --------
    >>> u, v = wind_components(8.0, 270.0)  # a westerly blows to the east
    >>> round(u, 9), round(v, 9)
    (8.0, 0.0)
    """
    theta = math.radians(float(from_deg))
    return -float(speed_ms) * math.sin(theta), -float(speed_ms) * math.cos(theta)


def _number(value: Any) -> bool:
    return isinstance(value, Real) and not isinstance(value, bool)


def wind_field(G: nx.Graph | None, wind: Any, *, at: Any = None) -> WindField:
    """The :class:`WindField` of any wind input (see the module's list).

    Parameters
    ----------
    G
        The grid the wind blows over: needed for ``(u, v)`` arrays (its
        raster geometry) and for a forecast in longitude/latitude (its CRS).
    wind
        ``(speed_ms, from_deg)``, ``(u, v)`` arrays of the raster's shape, a
        callable ``f(x, y) -> (u, v)``, a NetCDF path, an
        :class:`xarray.Dataset`, or a :class:`WindField` (returned as is).
    at
        The time to read a forecast at (a :class:`numpy.datetime64`, a
        :class:`datetime.datetime` or an ISO string); needed when the
        forecast has more than one time.

    Returns
    -------
    WindField
        The field, with its ``kind``, ``description`` and ``params``.

    Raises
    ------
    CovplanInputError
        A wind that is none of these, a speed < 0, arrays of the wrong shape
        or not finite, a forecast without the variables or coordinates
        above, ``at`` outside the forecast's times (or given for a wind that
        is not a forecast).

    Examples
    --------
    >>> import numpy as np
    >>> from covplan.grid import grid_from_dims
    >>> G = grid_from_dims(1, 2, cell_size=10.0)
    >>> w = wind_field(G, (np.array([[0.0, 4.0]]), np.zeros((1, 2))))
    >>> w.uv([10.0], [5.0])[0].tolist()  # half-way between the two cell centres
    [2.0]
    """
    if isinstance(wind, WindField):
        if at is not None:
            msg = "at= is for a forecast file; this wind is already a WindField"
            raise CovplanInputError(msg)
        return wind
    if isinstance(wind, str | os.PathLike) or _is_dataset(wind):
        return _forecast(G, wind, at)
    if at is not None:
        msg = (
            f"at={at!r} picks a time in a forecast; the wind {_short(wind)} has no time "
            "axis (pass a NetCDF forecast, or drop at=)"
        )
        raise CovplanInputError(msg)
    if callable(wind):
        name = getattr(wind, "__qualname__", type(wind).__name__)
        return WindField("function", f"wind from {name}(x, y)", MappingProxyType({"name": name}),
                         wind)  # fmt: skip
    if isinstance(wind, tuple | list) and len(wind) == 2:
        a, b = wind
        if _number(a) and _number(b):
            return _constant(float(a), float(b))
        return _grid_arrays(G, a, b)
    msg = (
        f"wind={_short(wind)} is not a wind: pass (speed_ms, from_deg), (u, v) arrays of "
        "the grid's shape, a function f(x, y) -> (u, v), or a NetCDF forecast file"
    )
    raise CovplanInputError(msg)


def _short(value: Any) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _constant(speed: float, from_deg: float) -> WindField:
    if not math.isfinite(speed) or speed < 0 or not math.isfinite(from_deg):
        msg = (
            f"wind=({speed!r}, {from_deg!r}): the speed must be a finite number of m/s >= 0 "
            "and the direction a finite number of degrees (where the wind blows from)"
        )
        raise CovplanInputError(msg)
    u0, v0 = wind_components(speed, from_deg)
    frm = from_deg % 360.0

    def constant(x: np.ndarray, y: np.ndarray) -> UV:
        return np.full(x.shape, u0), np.full(x.shape, v0)

    params = MappingProxyType({"speed_ms": speed, "from_deg": frm})
    return WindField("constant", f"{speed:g} m/s from {frm:g}°", params, constant)


def _grid_arrays(G: nx.Graph | None, a: Any, b: Any) -> WindField:
    try:
        u = np.asarray(a, dtype=float)
        v = np.asarray(b, dtype=float)
    except (TypeError, ValueError):
        msg = "wind=(u, v): the two components must be numeric arrays of the grid's raster shape"
        raise CovplanInputError(msg) from None
    try:
        size = float(G.graph["cell_size"])  # type: ignore[union-attr]
        x0, y0 = (float(c) for c in G.graph["origin"])  # type: ignore[union-attr]
        shape = tuple(int(s) for s in G.graph["shape"])  # type: ignore[union-attr]
    except (AttributeError, KeyError):
        msg = (
            "wind=(u, v) arrays need a covplan grid (graph attributes cell_size, origin, shape) "
            "to place them; pass a function f(x, y) -> (u, v) for another graph"
        )
        raise GraphSchemaError(msg) from None
    if u.shape != shape or v.shape != shape:
        msg = (
            f"wind=(u, v): the arrays have shapes {u.shape} and {v.shape}; both must have the "
            f"grid's raster shape {shape} (G.graph['shape'], row 0 north)"
        )
        raise CovplanInputError(msg)
    if not (np.all(np.isfinite(u)) and np.all(np.isfinite(v))):
        msg = "wind=(u, v): the arrays hold NaN or infinite values; fill them (e.g. with 0)"
        raise CovplanInputError(msg)
    rows, cols = shape
    xc = x0 + (np.arange(cols) + 0.5) * size
    yc = y0 - (np.arange(rows) + 0.5) * size
    u, v = u.copy(), v.copy()

    def gridded(x: np.ndarray, y: np.ndarray) -> UV:
        wu, wv = _bilinear_many(yc, xc, (u, v), y, x)
        return wu, wv

    speed = np.hypot(u, v)
    params = MappingProxyType({"shape": shape, "max_speed_ms": float(speed.max(initial=0.0))})
    return WindField("grid", f"gridded wind, up to {params['max_speed_ms']:.3g} m/s", params,
                     gridded)  # fmt: skip


def _axis_position(coords: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Fractional index of each ``q`` along a monotonic axis, clamped to its ends."""
    n = len(coords)
    if n == 1:
        return np.zeros(q.shape)
    if coords[0] > coords[-1]:
        return (n - 1) - np.interp(q, coords[::-1], np.arange(n, dtype=float))
    return np.interp(q, coords, np.arange(n, dtype=float))


def _bilinear_many(
    ycoords: np.ndarray,
    xcoords: np.ndarray,
    layers: tuple[np.ndarray, ...],
    qy: np.ndarray,
    qx: np.ndarray,
) -> list[np.ndarray]:
    """Bilinear interpolation of each of ``layers`` (``[y, x]`` arrays) at ``(qy, qx)``.

    The layers share the rectilinear axes ``ycoords``, ``xcoords``; the cell
    and the weights of each query point are found once for all of them.
    """
    fr = _axis_position(ycoords, qy)
    fc = _axis_position(xcoords, qx)
    ncols = len(xcoords)
    r0 = np.clip(np.floor(fr).astype(np.int64), 0, max(len(ycoords) - 2, 0))
    c0 = np.clip(np.floor(fc).astype(np.int64), 0, max(ncols - 2, 0))
    r1 = np.minimum(r0 + 1, len(ycoords) - 1)
    c1 = np.minimum(c0 + 1, ncols - 1)
    tr = fr - r0
    tc = fc - c0
    sr, sc = 1 - tr, 1 - tc
    # flat positions of the four corners (one gather each in the raveled layer)
    i00, i01 = r0 * ncols + c0, r0 * ncols + c1
    i10, i11 = r1 * ncols + c0, r1 * ncols + c1
    out = []
    for values in layers:
        flat = np.ravel(values)
        top = flat[i00] * sc + flat[i01] * tc
        bottom = flat[i10] * sc + flat[i11] * tc
        out.append(top * sr + bottom * tr)
    return out


def _is_dataset(value: Any) -> bool:
    return type(value).__name__ == "Dataset" and type(value).__module__.startswith("xarray")


def _xarray() -> Any:
    try:
        import xarray
    except ImportError:  # pragma: no cover - the wind extra is part of dev
        msg = 'reading a wind forecast needs xarray: pip install "covplan[wind]"'
        raise CovplanInputError(msg) from None
    return xarray


def _pick(names: Any, pairs: tuple[tuple[str, str], ...], what: str, source: str) -> tuple:
    for a, b in pairs:
        if a in names and b in names:
            return a, b
    wanted = ", ".join(f"{a}/{b}" for a, b in pairs)
    msg = f"the forecast {source} has no {what} ({wanted}); it has {sorted(map(str, names))}"
    raise CovplanInputError(msg)


def _forecast(G: nx.Graph | None, wind: Any, at: Any) -> WindField:
    xr = _xarray()
    if _is_dataset(wind):
        ds, source = wind, "dataset"
    else:
        path = Path(wind)
        if not path.is_file():
            msg = f"the wind forecast {str(path)!r} does not exist; give a NetCDF file's path"
            raise CovplanInputError(msg)
        source = path.name
        try:
            with xr.open_dataset(path) as opened:
                ds = opened.load()
        except (OSError, ValueError) as exc:
            msg = f"cannot read the wind forecast {str(path)!r} as NetCDF: {exc}"
            raise CovplanInputError(msg) from None
    un, vn = _pick(ds.data_vars, FORECAST_COMPONENTS, "wind components", source)
    xn, yn = _pick(ds.coords, FORECAST_COORDS, "coordinates", source)
    tn = next((t for t in FORECAST_TIMES if t in ds[un].dims), None)
    extra = [d for d in ds[un].dims if d not in (xn, yn, tn) and ds[un].sizes[d] != 1]
    if extra:
        msg = (
            f"the forecast {source}: {un} has the dimensions {extra} besides time and space; "
            f"select one level first, e.g. ds.isel({extra[0]}=0)"
        )
        raise CovplanInputError(msg)
    order = [d for d in (tn, yn, xn) if d is not None]
    u = ds[un].squeeze([d for d in ds[un].dims if d not in order]).transpose(*order).values
    v = ds[vn].squeeze([d for d in ds[vn].dims if d not in order]).transpose(*order).values
    u, v = np.asarray(u, dtype=float), np.asarray(v, dtype=float)
    when = None
    if tn is not None:
        times = np.asarray(ds[tn].values).astype("datetime64[ns]")
        (u, v), when = _at_time(u, v, times, at, source)
    elif at is not None:
        msg = f"at={at!r}: the forecast {source} has no time axis ({'/'.join(FORECAST_TIMES)})"
        raise CovplanInputError(msg)
    if not (np.all(np.isfinite(u)) and np.all(np.isfinite(v))):
        msg = f"the forecast {source} holds NaN wind values at that time; fill or crop them"
        raise CovplanInputError(msg)
    xc = np.asarray(ds[xn].values, dtype=float)
    yc = np.asarray(ds[yn].values, dtype=float)
    to_lonlat = _lonlat_transform(G, source) if xn != "x" else None
    wraps = bool(xn != "x" and xc.max(initial=0.0) > 180.0)

    def forecast(x: np.ndarray, y: np.ndarray) -> UV:
        qx, qy = (x, y) if to_lonlat is None else to_lonlat(x, y)
        qx = np.mod(qx, 360.0) if wraps else qx
        wu, wv = _bilinear_many(yc, xc, (u, v), qy, qx)
        return wu, wv

    at_text = "" if when is None else f" at {np.datetime_as_string(when, unit='m')}"
    params = MappingProxyType(
        {"source": source, "components": (un, vn), "at": None if when is None else str(when)}
    )
    return WindField("forecast", f"forecast {un}/{vn} from {source}{at_text}", params, forecast)


def _at_time(
    u: np.ndarray, v: np.ndarray, times: np.ndarray, at: Any, source: str
) -> tuple[tuple[np.ndarray, np.ndarray], np.datetime64]:
    first, last = np.datetime_as_string(times[0]), np.datetime_as_string(times[-1])
    if at is None:
        if len(times) == 1:
            return (u[0], v[0]), times[0]
        msg = (
            f"the forecast {source} has {len(times)} times from {first} to {last}; "
            "pick the departure time with at=, e.g. at='" + first[:16] + "'"
        )
        raise CovplanInputError(msg)
    if isinstance(at, datetime) and at.tzinfo is not None:
        at = at.astimezone(UTC).replace(tzinfo=None)  # forecast times are UTC
    try:
        t = np.datetime64(at, "ns")
    except (TypeError, ValueError):
        msg = f"at={at!r} is not a time; give e.g. '2026-06-01T14:00' or a datetime"
        raise CovplanInputError(msg) from None
    if np.any(np.diff(times) <= np.timedelta64(0, "ns")):
        msg = f"the forecast {source}'s times are not increasing; sort it by time first"
        raise CovplanInputError(msg)
    if t < times[0] or t > times[-1]:
        msg = f"at={at!r} is outside the forecast {source}'s times, {first} to {last}"
        raise CovplanInputError(msg)
    i = int(np.searchsorted(times, t, side="right")) - 1
    i = min(i, len(times) - 2) if len(times) > 1 else 0
    if len(times) == 1:
        return (u[0], v[0]), t
    span = (times[i + 1] - times[i]) / np.timedelta64(1, "ns")
    w = float((t - times[i]) / np.timedelta64(1, "ns")) / float(span)
    return ((1 - w) * u[i] + w * u[i + 1], (1 - w) * v[i] + w * v[i + 1]), t


def _lonlat_transform(G: nx.Graph | None, source: str) -> Callable[[Any, Any], Any]:
    crs = None if G is None else G.graph.get("crs")
    if crs is None:
        msg = (
            f"the forecast {source} is in longitude/latitude but the grid has no CRS "
            "(G.graph['crs']); build the grid from a georeferenced boundary"
        )
        raise GraphSchemaError(msg)
    import pyproj

    return pyproj.Transformer.from_crs(crs, "EPSG:4326", always_xy=True).transform
