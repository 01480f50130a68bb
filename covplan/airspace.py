"""Airspace: no-fly zones taken out of a grid.

:func:`restrict` removes every cell whose square (not only its centre)
intersects a zone — a national park, an airport's controlled area — and
records the zones on the graph as ``G.graph["no_fly"]``, so plots draw them,
QGroundControl exports carry them as geofence exclusion polygons and a base
inside one is refused with the zone's name.

``G.graph["no_fly"]`` is a list with one dict per zone, in the order the zones
were given (a second :func:`restrict` appends to it)::

    {"name": "Haleakalā National Park", "wkt": "POLYGON ((...))", "buffer": 0.0}

``wkt`` is the zone as removed — buffered, in G's CRS — written at full
precision, so the zones are plain strings that pickle, compare and survive
``covplan.save_grid`` / ``load_grid`` exactly; :func:`no_fly_zones` reads them
back as a GeoDataFrame.
"""

from __future__ import annotations

import operator
import os
from typing import Any, TypeAlias

import geopandas as gpd
import networkx as nx
import numpy as np
import pyproj
import shapely
from shapely.geometry.base import BaseGeometry

from covplan import _nxbulk
from covplan._errors import CovplanInputError, GraphSchemaError
from covplan._files import read_vector
from covplan._validate import check_number

__all__ = ["ZonesLike", "no_fly_zones", "restrict"]

ZonesLike: TypeAlias = str | os.PathLike[str] | gpd.GeoDataFrame | gpd.GeoSeries | BaseGeometry


def _zone_frame(zones: ZonesLike, crs: Any, what: str) -> tuple[list[str], np.ndarray]:
    """Names and geometries (in ``crs``, the grid's) of the zones given."""
    if isinstance(zones, str | os.PathLike):
        zones = read_vector(zones, f"{what}: zone file")
    if isinstance(zones, BaseGeometry):
        frame = gpd.GeoDataFrame(geometry=[zones], crs=crs)
    elif isinstance(zones, gpd.GeoSeries):
        frame = gpd.GeoDataFrame(geometry=zones.reset_index(drop=True))
    elif isinstance(zones, gpd.GeoDataFrame):
        frame = zones.reset_index(drop=True)
    else:
        msg = (
            f"{what}: zones of type {type(zones).__name__} are not supported; pass a vector "
            "file path, a GeoDataFrame/GeoSeries or a shapely geometry (in the grid's CRS)"
        )
        raise CovplanInputError(msg)
    if frame.crs is None and crs is not None and not isinstance(zones, BaseGeometry):
        msg = (
            f"{what}: the zones have no CRS; set one with gdf.set_crs(...) "
            f"(the grid is in {crs}), or pass a shapely geometry in the grid's CRS"
        )
        raise CovplanInputError(msg)
    if frame.crs is not None and crs is None:
        msg = (
            f"{what}: the grid has no CRS (G.graph['crs'] is None), so zones with a CRS "
            "cannot be placed on it; pass a shapely geometry in grid units"
        )
        raise CovplanInputError(msg)
    if frame.crs is not None and not pyproj.CRS.from_user_input(crs).equals(frame.crs):
        frame = frame.to_crs(crs)
    geoms = np.asarray(frame.geometry.values, dtype=object)
    keep = ~(shapely.is_missing(geoms) | shapely.is_empty(geoms)) if len(geoms) else []
    if not np.any(keep):
        msg = f"{what}: the zones are empty; give at least one non-empty geometry"
        raise CovplanInputError(msg)
    if "name" in frame.columns:
        names = [str(v) for v in frame["name"]]
    else:
        names = [f"zone {i}" for i in range(len(frame))]
    geoms = shapely.make_valid(geoms[keep])
    return [n for n, k in zip(names, keep, strict=True) if k], geoms


def _zone_cells(G: nx.Graph, geoms: Any) -> np.ndarray:
    """Which nodes' cell squares intersect the interior of any of ``geoms``.

    The cell squares (from ``x``, ``y`` and ``G.graph["cell_size"]``) that
    meet a zone's bounding box are tested against the prepared zone in one
    vectorised :func:`shapely.intersects` call per zone. A square that only
    touches a zone's edge does not count. The result is a
    boolean array over ``list(G)`` (G's node order).

    Examples
    --------
    >>> from shapely.geometry import box
    >>> from covplan.grid import grid_from_dims
    >>> G = grid_from_dims(1, 3)
    >>> _zone_cells(G, [box(0.5, 0.2, 1.2, 0.8)]).tolist()
    [True, True, False]
    >>> _zone_cells(G, [box(1.0, 0.0, 2.0, 1.0)]).tolist()  # exactly cell (0, 1)
    [False, True, False]
    """
    size = G.graph.get("cell_size")
    if not size:
        msg = (
            "no-fly zones need a covplan grid graph with G.graph['cell_size'] (the side of a "
            "cell); build it with grid_from_boundary or grid_from_dims"
        )
        raise GraphSchemaError(msg)
    half = float(size) / 2.0
    data = list(_nxbulk.node_dicts(G).values())  # G's node dicts, in node order
    xy = np.empty((len(data), 2))
    xy[:, 0] = np.fromiter(map(operator.itemgetter("x"), data), dtype=float, count=len(data))
    xy[:, 1] = np.fromiter(map(operator.itemgetter("y"), data), dtype=float, count=len(data))
    hit = np.zeros(len(xy), dtype=bool)
    for geom in np.asarray(geoms, dtype=object).ravel():
        # only the cells whose square meets the zone's bounding box are made into boxes
        x0, y0, x1, y1 = shapely.bounds(geom)
        near = np.flatnonzero(
            (xy[:, 0] + half >= x0)
            & (xy[:, 0] - half <= x1)
            & (xy[:, 1] + half >= y0)
            & (xy[:, 1] - half <= y1)
        )
        if not len(near):
            continue
        cx, cy = xy[near, 0], xy[near, 1]
        shapely.prepare(geom)
        test = _edge_band(geom, cx, cy, 2.0 * half)
        if test is None:  # a geometry collection: every square is tested
            test = np.ones(len(near), dtype=bool)
        elif shapely.get_dimensions(geom) == 2:
            # a square away from the zone's edges lies wholly inside or wholly outside it
            hit[near[~test & shapely.contains_xy(geom, cx, cy)]] = True
        sub = np.flatnonzero(test)
        cx, cy = cx[sub], cy[sub]
        boxes = shapely.box(cx - half, cy - half, cx + half, cy + half)
        inside = shapely.intersects(geom, boxes) & ~shapely.touches(geom, boxes)
        hit[near[sub[inside]]] = True
    return hit


def _edge_band(geom: Any, cx: np.ndarray, cy: np.ndarray, size: float) -> np.ndarray | None:
    """Which of the squares of side ``size`` centred on ``(cx, cy)`` may meet ``geom``'s edges.

    The edges are a polygon's boundary, or a line or point itself. The
    answer is a superset of the squares within reach: each edge is sampled
    every ``size / 2`` and every square whose centre lies in the same
    ``size``-wide bin as a sample, or in one of the eight bins around it, is
    in the band (a square meeting an edge has its centre within
    ``size / √2`` of it, so within ``size / √2 + size / 4 < size`` of a
    sample: at most one bin away on each axis). A square outside the band
    does not meet the edges, so it is wholly inside or wholly outside
    ``geom``. ``None`` for a geometry collection (its parts' dimensions
    differ).
    """
    kind = shapely.get_type_id(geom)
    if kind == 7:  # GeometryCollection
        return None
    edges = shapely.boundary(geom) if shapely.get_dimensions(geom) == 2 else geom
    pts = shapely.get_coordinates(shapely.segmentize(edges, size / 2.0))
    if not len(pts):
        return np.zeros(len(cx), dtype=bool)
    x0, y0 = float(pts[:, 0].min()) - size, float(pts[:, 1].min()) - size
    bx = np.floor((pts[:, 0] - x0) / size).astype(np.int64)
    by = np.floor((pts[:, 1] - y0) / size).astype(np.int64)
    width = int(bx.max()) + 3
    codes = np.unique(by * width + bx)
    band = np.unique((codes[:, None] + (np.arange(-1, 2)[:, None] * width + np.arange(-1, 2))
                      .ravel()[None, :]).ravel())  # fmt: skip
    cbx = np.floor((cx - x0) / size)
    cby = np.floor((cy - y0) / size)
    inside = (cbx >= 0) & (cbx < width) & (cby >= 0) & (cby <= float(by.max()) + 2)
    code = np.where(inside, cby * width + cbx, -1).astype(np.int64)
    return np.isin(code, band) & inside


def restrict(G: nx.Graph, zones: ZonesLike, *, buffer: float = 0.0) -> nx.Graph:
    """A copy of the grid without the cells a no-fly zone touches.

    Parameters
    ----------
    G
        A covplan grid graph (``x``, ``y`` on nodes, ``cell_size`` and
        ``crs`` in ``G.graph``); it is not modified.
    zones
        The no-fly zones: a vector file path, a GeoDataFrame or GeoSeries
        (reprojected to G's CRS; a ``name`` column names each zone), or a
        shapely geometry, taken in G's CRS. Any geometry type works: a line
        (a power line) or a point (a mast) removes the cells it lies in, and
        with ``buffer`` those within that distance.
    buffer
        Grow each zone by this distance (CRS units, metres for a projected
        grid) before removing cells: a safety margin around the zone.

    Returns
    -------
    networkx.Graph
        A new graph of the same class with every cell whose square intersects
        the inside of a (buffered) zone removed, with its edges; a cell that
        only touches a zone's edge is kept. ``G.graph["no_fly"]`` holds the
        zones (see the module docstring), after any zones G already had. A
        zone may cut the base off from part of the area; the planners fly
        only what is reachable.

    Raises
    ------
    CovplanInputError
        An unreadable file, zones without a CRS on a grid with one (or the
        reverse), empty zones, or a negative ``buffer``.
    GraphSchemaError
        G has no ``cell_size``.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> from covplan.grid import grid_from_dims
    >>> G = grid_from_dims(3, 3)
    >>> R = restrict(G, box(1.2, 1.2, 1.8, 1.8))  # inside the middle cell (1, 1)
    >>> G.number_of_nodes(), R.number_of_nodes(), (1, 1) in R
    (9, 8, False)
    >>> R.graph["no_fly"][0]["name"]
    'zone 0'
    """
    hit, entries = _zone_hits(G, zones, buffer=buffer, what="restrict")
    # G.copy() then remove_nodes_from(the hit cells), but only the kept part is built
    # (covplan._nxbulk; docs/benchmarks.md, "The GIS desk")
    R = _nxbulk.copy_without(G, hit)
    R.graph["no_fly"] = list(G.graph.get("no_fly") or []) + entries
    return R


def _zone_hits(
    G: nx.Graph, zones: ZonesLike, *, buffer: float, what: str
) -> tuple[np.ndarray, list[dict]]:
    """The cells ``zones`` remove (over ``list(G)``) and their ``G.graph["no_fly"]`` entries."""
    dist = check_number(buffer, "buffer")
    names, geoms = _zone_frame(zones, G.graph.get("crs"), what)
    if dist > 0:
        geoms = shapely.buffer(geoms, dist, quad_segs=16)  # as geom.buffer(dist) does
    entries = [
        {"name": name, "wkt": shapely.to_wkt(g, rounding_precision=-1), "buffer": dist}
        for name, g in zip(names, geoms, strict=True)
    ]
    return _zone_cells(G, geoms), entries


def _restrict_in_place(G: nx.Graph, zones: ZonesLike, *, buffer: float, what: str) -> None:
    """Remove the cells of ``zones`` from G itself and append them to ``G.graph["no_fly"]``."""
    hit, entries = _zone_hits(G, zones, buffer=buffer, what=what)
    nodes = list(G)
    G.remove_nodes_from([n for n, h in zip(nodes, hit.tolist(), strict=True) if h])
    G.graph["no_fly"] = list(G.graph.get("no_fly") or []) + entries


def no_fly_zones(G: nx.Graph) -> gpd.GeoDataFrame:
    """Return the no-fly zones of a restricted grid as a GeoDataFrame in G's CRS.

    Parameters
    ----------
    G
        A grid graph, restricted by :func:`restrict` (or built with
        ``exclude=``) or not.

    Returns
    -------
    geopandas.GeoDataFrame
        Columns ``name``, ``buffer`` and ``geometry`` (the zone as removed,
        buffer included), one row per entry of ``G.graph["no_fly"]``; no rows
        for a grid without zones.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> from covplan.grid import grid_from_dims
    >>> R = restrict(grid_from_dims(3, 3), box(1.2, 1.2, 1.8, 1.8), buffer=0.1)
    >>> zones = no_fly_zones(R)
    >>> zones["name"].tolist(), round(float(zones.area.iloc[0]), 2)
    (['zone 0'], 0.63)
    """
    entries = list(G.graph.get("no_fly") or [])
    return gpd.GeoDataFrame(
        {
            "name": [str(e["name"]) for e in entries],
            "buffer": [float(e.get("buffer", 0.0)) for e in entries],
        },
        geometry=shapely.from_wkt([e["wkt"] for e in entries]) if entries else [],
        crs=G.graph.get("crs"),
    )
