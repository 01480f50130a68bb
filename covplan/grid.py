"""Grid graphs from boundaries: the one model every covplan module shares.

A boundary (a vector file, a GeoDataFrame/GeoSeries or a shapely polygon) is
rasterised into square cells in a projected CRS; every cell whose centre lies
inside the boundary becomes a node ``(row, col)`` of a :class:`networkx.Graph`.
The attribute schema is described in ``docs/design.md`` and is the contract of
the whole package:

* node ``(row, col)``, row 0 at the north edge, col 0 at the west edge;
* node attributes ``x``, ``y`` (cell centre), ``importance`` (float >= 0) and
  ``inside`` (bool);
* edge attributes ``length`` (CRS units) and ``energy`` (battery units, 1.0 per
  orthogonal move, sqrt(2) per diagonal move);
* graph attributes ``crs``, ``cell_size``, ``shape``, ``origin``,
  ``connectivity`` and ``name``.
"""

from __future__ import annotations

import math
import os
import warnings
from operator import itemgetter
from pathlib import Path
from typing import Any

import geopandas as gpd
import networkx as nx
import numpy as np
import pyproj
import shapely
from shapely.geometry.base import BaseGeometry

from covplan import _nxbulk
from covplan._errors import (
    BoundaryError,
    CovplanInputError,
    CovplanWarning,
    GraphSchemaError,
    OutsideGridError,
)
from covplan._files import read_vector
from covplan._types import BoundaryLike, Node
from covplan._validate import check_crs, check_int, check_is_graph, check_number
from covplan.airspace import ZonesLike, _restrict_in_place

__all__ = [
    "cell_at",
    "grid_arrays",
    "grid_from_boundary",
    "grid_from_dims",
    "read_boundary",
]

#: Largest raster (rows x cols) a grid may have: about 50 million cells.
MAX_CELLS = 50_000_000

_SQRT2 = math.sqrt(2.0)


# --------------------------------------------------------------------------- boundaries
def read_boundary(boundary: BoundaryLike, *, crs: Any = None) -> gpd.GeoDataFrame:
    """Read a boundary into a one-row GeoDataFrame of its (multi)polygon.

    Parameters
    ----------
    boundary
        A path to any vector file geopandas reads (shapefile, GeoPackage,
        GeoJSON...), a GeoDataFrame or GeoSeries, or a shapely Polygon or
        MultiPolygon. Several features are dissolved into one geometry.
    crs
        The CRS of a shapely geometry, or of a file or frame that carries none.
        Ignored when the input already has a CRS.

    Returns
    -------
    geopandas.GeoDataFrame
        One row, column ``geometry``, in the input's CRS.

    Raises
    ------
    BoundaryError
        The file is missing or not a vector file, the geometry is empty or not
        polygonal, or no CRS is known. Invalid (self-intersecting) polygons are
        repaired with :func:`shapely.make_valid` and a :class:`CovplanWarning`.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> gdf = read_boundary(box(0, 0, 1000, 500), crs="EPSG:32605")
    >>> float(gdf.area.iloc[0])
    500000.0
    """
    geom, src_crs = _boundary_geometry(boundary, crs)
    return gpd.GeoDataFrame(geometry=[geom], crs=src_crs)


def _boundary_geometry(
    boundary: BoundaryLike, crs: Any, *, stacklevel: int = 3
) -> tuple[BaseGeometry, pyproj.CRS]:
    if isinstance(boundary, str | os.PathLike):
        path = Path(boundary)
        frame = read_vector(path, "boundary file", error=BoundaryError)
        geoms, src_crs, what = frame.geometry, frame.crs, f"file {str(path)!r}"
    elif isinstance(boundary, gpd.GeoDataFrame):
        geoms, src_crs, what = boundary.geometry, boundary.crs, "GeoDataFrame"
    elif isinstance(boundary, gpd.GeoSeries):
        geoms, src_crs, what = boundary, boundary.crs, "GeoSeries"
    elif isinstance(boundary, BaseGeometry):
        geoms, src_crs, what = gpd.GeoSeries([boundary]), None, "geometry"
    else:
        msg = (
            f"boundary of type {type(boundary).__name__} is not supported; pass a file path, "
            "a GeoDataFrame/GeoSeries or a shapely Polygon/MultiPolygon"
        )
        raise BoundaryError(msg)

    if src_crs is None:
        if crs is None:
            msg = (
                f"the boundary {what} has no CRS; pass crs=..., e.g. crs='EPSG:4326' "
                "for lon/lat or the EPSG code of its projection"
            )
            raise BoundaryError(msg)
        src_crs = crs
    src_crs = check_crs(src_crs, error=BoundaryError)

    arr = np.asarray(geoms.values, dtype=object)
    arr = arr[~shapely.is_missing(arr)] if len(arr) else arr
    if len(arr) == 0 or all(shapely.is_empty(arr)):
        msg = f"the boundary {what} is empty; it must contain at least one polygon"
        raise BoundaryError(msg)
    types = set(shapely.get_type_id(arr[~shapely.is_empty(arr)]).tolist())
    if not types <= {3, 6}:  # Polygon, MultiPolygon
        names = sorted({g.geom_type for g in arr if not g.is_empty})
        msg = (
            f"the boundary {what} holds {', '.join(names)} geometries; a boundary must be "
            "Polygon or MultiPolygon (buffer lines or points first)"
        )
        raise BoundaryError(msg)
    invalid = ~shapely.is_valid(arr)
    if invalid.any():
        reason = shapely.is_valid_reason(arr[invalid][0])
        warnings.warn(
            f"the boundary {what} has {int(invalid.sum())} invalid polygon(s) ({reason}); "
            "repaired with shapely.make_valid",
            CovplanWarning,
            stacklevel=stacklevel,
        )
        arr = np.array([_polygonal(shapely.make_valid(g)) for g in arr], dtype=object)
    geom = shapely.union_all(arr)
    geom = _polygonal(geom)
    if geom.is_empty:
        msg = f"the boundary {what} has no area after repair; it must contain a polygon"
        raise BoundaryError(msg)
    if src_crs.is_geographic:
        _check_lonlat_extent(geom, what)
    return geom, src_crs


def _check_lonlat_extent(geom: BaseGeometry, what: str) -> None:
    """A geographic boundary's coordinates must be longitudes and latitudes."""
    minx, miny, maxx, maxy = geom.bounds
    if miny < -90 or maxy > 90 or minx < -540 or maxx > 540:
        msg = (
            f"the boundary {what} has a geographic CRS but coordinates x {minx:g}..{maxx:g}, "
            f"y {miny:g}..{maxy:g} that are not longitudes/latitudes; pass the CRS its "
            "coordinates are in (e.g. crs='EPSG:32605' for metres in UTM zone 5N)"
        )
        raise BoundaryError(msg)


def _polygonal(geom: BaseGeometry) -> BaseGeometry:
    """Keep only the polygonal parts of a geometry (make_valid may add lines)."""
    if geom.geom_type in ("Polygon", "MultiPolygon"):
        return geom
    parts = [g for g in getattr(geom, "geoms", []) if g.geom_type in ("Polygon", "MultiPolygon")]
    return shapely.union_all(parts) if parts else shapely.Polygon()


def _projected(geom: BaseGeometry, src: pyproj.CRS, crs: Any, explicit_src: bool) -> tuple:
    """Project ``geom`` to the CRS the grid is built in (metres)."""
    target: pyproj.CRS | None = None
    if crs is not None and not explicit_src:
        target = check_crs(crs, what="grid_from_boundary")
        if not target.is_projected:
            target = None
    if target is None:
        if src.is_projected:
            return geom, src
        target = _local_utm_crs(geom)
    series = gpd.GeoSeries([geom], crs=src).to_crs(target)
    return series.iloc[0], target


def _local_utm_crs(geom: BaseGeometry) -> pyproj.CRS:
    """The WGS 84 UTM zone of a lon/lat geometry's centre, across the antimeridian too.

    Longitudes are first unwrapped around their circular mean (so a boundary
    from 179.5° to -179.5° spans 179.5°..180.5°, not the whole globe), then
    the zone and hemisphere are those of the unwrapped geometry's centroid.

    Parameters
    ----------
    geom
        A geometry in longitude/latitude degrees.

    Returns
    -------
    pyproj.CRS
        ``EPSG:326zz`` (north) or ``EPSG:327zz`` (south).

    Raises
    ------
    BoundaryError
        The centre is beyond UTM's latitudes (80°S..84°N); pass a projected
        CRS (e.g. a polar stereographic one) instead.

    Examples
    --------
    >>> from shapely.geometry import Polygon
    >>> fiji = Polygon([(179.5, -17.5), (-179.5, -17.5), (-179.5, -16.5), (179.5, -16.5)])
    >>> _local_utm_crs(fiji).to_epsg()  # centred on 180°: zone 1, southern hemisphere
    32701
    """
    from pyproj.aoi import AreaOfInterest
    from pyproj.database import query_utm_crs_info

    lon = shapely.get_coordinates(geom)[:, 0]
    rad = np.radians(lon)
    ref = math.degrees(math.atan2(float(np.sin(rad).mean()), float(np.cos(rad).mean())))

    def unwrap(xy: np.ndarray) -> np.ndarray:
        return np.column_stack([ref + (xy[:, 0] - ref + 180.0) % 360.0 - 180.0, xy[:, 1]])

    centre = shapely.transform(geom, unwrap).centroid
    cx, cy = (centre.x + 180.0) % 360.0 - 180.0, centre.y
    zones = query_utm_crs_info(
        datum_name="WGS 84",
        area_of_interest=AreaOfInterest(
            west_lon_degree=cx, south_lat_degree=cy, east_lon_degree=cx, north_lat_degree=cy
        ),
    )
    if not zones:
        msg = (
            f"no UTM zone covers the boundary's centre (lon {cx:.4f}, lat {cy:.4f}; UTM spans "
            "80°S..84°N); give the boundary as a GeoDataFrame with its CRS and pass crs= a "
            "projected CRS to build the grid in, e.g. 'EPSG:3031' (Antarctic) "
            "or 'EPSG:3413' (Arctic)"
        )
        raise BoundaryError(msg)
    return pyproj.CRS.from_epsg(int(zones[0].code))


def _crs_string(crs: pyproj.CRS) -> str:
    auth = crs.to_authority()
    return f"{auth[0]}:{auth[1]}" if auth else crs.to_wkt()


# --------------------------------------------------------------------------- grids
def _check_cell_size(cell_size: Any) -> float:
    return check_number(cell_size, "cell_size", above=True, meaning="the side of a cell in metres")


def _check_raster(rows: int, cols: int, what: str) -> None:
    if rows * cols > MAX_CELLS:
        msg = (
            f"{what} gives a raster of {rows} x {cols} cells; choose a larger cell_size or a "
            f"smaller area (at most {MAX_CELLS:,} cells)"
        )
        raise CovplanInputError(msg)


def _check_importance(importance: Any) -> float:
    return check_number(importance, "importance", meaning="the starting importance, e.g. 1")


def _check_connectivity(connectivity: Any) -> int:
    if connectivity not in (4, 8) or isinstance(connectivity, bool):
        msg = (
            f"connectivity={connectivity!r} must be 4 (rook moves, "
            "as in the paper) or 8 (with diagonals)"
        )
        raise CovplanInputError(msg)
    return int(connectivity)


def grid_from_boundary(
    boundary: BoundaryLike,
    cell_size: float,
    *,
    crs: Any = None,
    connectivity: int = 4,
    keep_outside: bool = False,
    name: str | None = None,
    exclude: ZonesLike | None = None,
    importance: float = 1.0,
) -> nx.Graph:
    """Build a grid graph of square cells over a boundary.

    Parameters
    ----------
    boundary
        A vector file path, GeoDataFrame/GeoSeries or shapely (Multi)Polygon.
    cell_size
        Side of a cell in the units of the projected CRS (metres).
    crs
        For a shapely geometry, or a file/frame without a CRS: the boundary's
        CRS. For an input that has a CRS: a projected CRS to build the grid in.
        A geographic boundary is otherwise projected to its local UTM zone.
    connectivity
        4 (moves to the rook neighbours, energy 1.0 each, as in the paper) or 8
        (diagonals too, energy sqrt(2)).
    keep_outside
        Keep every cell of the raster, those outside the boundary with
        ``inside=False`` and importance 0 (the paper's variant: the lowest
        importance outside the area).
    name
        Stored as ``G.graph["name"]``; defaults to the file stem or ``"grid"``.
    exclude
        No-fly zones (a vector file, GeoDataFrame/GeoSeries or shapely
        geometry in the grid's CRS): the cells whose square intersects one
        are left out, as :func:`covplan.restrict` does, and the zones are kept
        in ``G.graph["no_fly"]``.
    importance
        The importance every cell inside the boundary starts with (1: every
        cell of the area is worth surveying until importance layers say
        more); cells outside it start at 0.

    Returns
    -------
    networkx.Graph
        Nodes ``(row, col)`` with ``x``, ``y``, ``importance``, ``inside``;
        edges with ``length`` and ``energy``.

    Raises
    ------
    BoundaryError
        See :func:`read_boundary`.
    CovplanInputError
        ``cell_size`` not a finite positive number, or so large that no cell
        centre falls inside the boundary; ``connectivity`` not 4 or 8.

    Examples
    --------
    >>> from shapely.geometry import box
    >>> G = grid_from_boundary(box(0, 0, 300, 200), 100, crs="EPSG:32605")
    >>> G.graph["shape"], G.number_of_nodes(), G.number_of_edges()
    ((2, 3), 6, 7)
    >>> G.nodes[(0, 0)]["x"], G.nodes[(0, 0)]["y"]
    (50.0, 150.0)
    """
    raster = _boundary_raster(
        boundary,
        cell_size,
        crs=crs,
        connectivity=connectivity,
        keep_outside=keep_outside,
        name=name,
        stacklevel=4,
    )
    G = _build_grid(**raster, importance=_check_importance(importance))
    if exclude is not None:
        _restrict_in_place(G, exclude, buffer=0.0, what="grid_from_boundary exclude")
    return G


def _boundary_raster(
    boundary: BoundaryLike,
    cell_size: float,
    *,
    crs: Any,
    connectivity: int,
    keep_outside: bool,
    name: str | None,
    stacklevel: int = 3,
) -> dict[str, Any]:
    """The raster of a boundary: the keyword arguments of :func:`_build_grid`.

    Small (two boolean arrays and scalars), so callers such as
    ``covplan.datasets.hawaii_grid`` can cache it and build a fresh graph from it
    on every call.
    """
    size = _check_cell_size(cell_size)
    conn = _check_connectivity(connectivity)
    explicit_src = isinstance(boundary, BaseGeometry) or (
        not isinstance(boundary, str | os.PathLike)
        and getattr(boundary, "crs", None) is None
        and crs is not None
    )
    geom, src = _boundary_geometry(boundary, crs, stacklevel=stacklevel)
    if isinstance(boundary, str | os.PathLike) and crs is not None:
        # a file that had no CRS takes crs= as its own; otherwise crs= is the target
        explicit_src = gpd.read_file(boundary, rows=0).crs is None
    geom, target = _projected(geom, src, crs, explicit_src)

    minx, miny, maxx, maxy = geom.bounds
    cols = max(1, math.ceil((maxx - minx) / size - 1e-9))
    rows = max(1, math.ceil((maxy - miny) / size - 1e-9))
    _check_raster(rows, cols, f"cell_size={cell_size!r}")
    xs = minx + (np.arange(cols) + 0.5) * size
    ys = maxy - (np.arange(rows) + 0.5) * size
    shapely.prepare(geom)
    X, Y = np.meshgrid(xs, ys)
    inside = shapely.contains_xy(geom, X, Y)
    if not inside.any():
        msg = (
            f"cell_size={cell_size!r} is so large that no cell centre falls inside the boundary "
            f"(its extent is {maxx - minx:.0f} x {maxy - miny:.0f} CRS units); "
            "choose a smaller cell_size"
        )
        raise CovplanInputError(msg)
    if name is None:
        name = Path(boundary).stem if isinstance(boundary, str | os.PathLike) else "grid"
    mask = np.ones_like(inside) if keep_outside else inside
    return {
        "mask": mask,
        "inside": inside,
        "size": size,
        "origin": (float(minx), float(maxy)),
        "crs": _crs_string(target),
        "connectivity": conn,
        "name": name,
    }


def grid_from_dims(
    rows: int,
    cols: int,
    *,
    cell_size: float = 1.0,
    connectivity: int = 4,
    name: str = "grid",
    importance: float = 1.0,
) -> nx.Graph:
    """Build a plain rectangular grid, e.g. the paper's 15 x 15 experiments.

    The grid has no CRS (``G.graph["crs"] is None``); cell centres are at
    ``x = (col + 0.5) * cell_size`` and ``y = (rows - row - 0.5) * cell_size``
    so that row 0 is the north edge as in every covplan grid.

    Parameters
    ----------
    rows, cols
        The number of rows and columns (whole numbers >= 1).
    cell_size
        The side of a cell.
    connectivity
        4 (rook moves, energy 1.0) or 8 (diagonals too, energy sqrt(2)).
    name
        Stored as ``G.graph["name"]``.
    importance
        The importance every cell starts with.

    Returns
    -------
    networkx.Graph
        Nodes ``(row, col)`` with ``x``, ``y``, ``importance``, ``inside``;
        edges with ``length`` and ``energy``.

    Raises
    ------
    CovplanInputError
        ``rows``/``cols`` not whole numbers >= 1 or a raster over
        :data:`MAX_CELLS`; ``cell_size`` not a finite positive number;
        ``connectivity`` not 4 or 8; ``importance`` not a finite number >= 0.

    Examples
    --------
    >>> G = grid_from_dims(15, 15)
    >>> G.number_of_nodes(), G.number_of_edges(), G.graph["shape"]
    (225, 420, (15, 15))
    >>> G.edges[(0, 0), (0, 1)]
    {'length': 1.0, 'energy': 1.0}
    """
    rows = check_int(rows, "rows", minimum=1)
    cols = check_int(cols, "cols", minimum=1)
    _check_raster(rows, cols, f"rows={rows}, cols={cols}")
    size = _check_cell_size(cell_size)
    conn = _check_connectivity(connectivity)
    mask = np.ones((int(rows), int(cols)), dtype=bool)
    return _build_grid(
        mask,
        mask,
        size,
        origin=(0.0, float(rows) * size),
        crs=None,
        connectivity=conn,
        name=name,
        importance=_check_importance(importance),
    )


def _build_grid(
    mask: np.ndarray,
    inside: np.ndarray,
    size: float,
    *,
    origin: tuple[float, float],
    crs: str | None,
    connectivity: int,
    name: str,
    adjacency: str = "build",
    importance: float = 0.0,
) -> nx.Graph:
    """Bulk-build the graph of the cells where ``mask`` is true.

    Cells where ``inside`` is true get ``importance``, the others 0.

    The result is exactly what ``add_nodes_from`` (cells in row-major order)
    followed by ``add_edges_from`` (east, south, then south-east and
    south-west neighbours, each in row-major order of the first cell) would
    give — the same nodes, attributes and adjacency order — but the dicts of
    networkx's dict-of-dicts structure are filled directly (through
    :mod:`covplan._nxbulk`), which is several times faster and lighter at a
    million cells: the node keys in the adjacency are the node tuples
    themselves (not copies), cells of one column share their ``x`` float and
    cells of one row their ``y`` float. Each node and each edge still has its
    own attribute dict. ``adjacency="copy"`` gives instead the neighbour order
    that ``G.copy()`` of that graph has (the order of ``covplan.datasets.hawaii_grid``'s
    graphs). The cyclic garbage collector is paused while the
    millions of small dicts are made (they hold no cycles; its repeated
    full-heap passes would otherwise double the time).
    """
    with _nxbulk.gc_paused():
        return _fill_grid(
            mask, inside, size, origin, crs, connectivity, name, adjacency, importance
        )


def _fill_grid(
    mask: np.ndarray,
    inside: np.ndarray,
    size: float,
    origin: tuple[float, float],
    crs: str | None,
    connectivity: int,
    name: str,
    adjacency: str,
    importance: float,
) -> nx.Graph:
    rows, cols = mask.shape
    x0, y0 = origin
    rr, cc = np.nonzero(mask)
    n = len(rr)
    # one Python object per distinct row/col index and per distinct x / y value
    row_ints = list(range(rows))
    col_ints = list(range(cols))
    x_col = (x0 + (np.arange(cols) + 0.5) * size).tolist()
    y_row = (y0 - (np.arange(rows) + 0.5) * size).tolist()
    r_list = rr.tolist()
    c_list = cc.tolist()
    keys = list(
        zip(map(row_ints.__getitem__, r_list), map(col_ints.__getitem__, c_list), strict=True)
    )
    ins = inside[rr, cc].tolist()
    G = nx.Graph(
        crs=crs,
        cell_size=size,
        shape=(int(rows), int(cols)),
        origin=(float(x0), float(y0)),
        connectivity=connectivity,
        name=name,
    )
    level = {True: float(importance), False: 0.0}  # one float object per value
    node_data = [
        {"x": x, "y": y, "importance": level[i], "inside": i}
        for x, y, i in zip(
            map(x_col.__getitem__, c_list), map(y_row.__getitem__, r_list), ins, strict=True
        )
    ]
    del r_list, c_list, ins
    nbrs: list[dict] = [{} for _ in range(n)]
    _nxbulk.fill(G, keys, node_data, nbrs)
    del node_data

    index = np.full(mask.shape, -1, dtype=np.int64)
    index[rr, cc] = np.arange(n)

    def pairs(dr: int, dc: int) -> tuple[list[int], list[int]]:
        """Node indices (i, j) of the cells (r, c) and their neighbours (r + dr, c + dc)."""
        r_lo, r_hi = max(0, -dr), rows - max(0, dr)
        c_lo, c_hi = max(0, -dc), cols - max(0, dc)
        both = mask[r_lo:r_hi, c_lo:c_hi] & mask[r_lo + dr : r_hi + dr, c_lo + dc : c_hi + dc]
        r1, c1 = np.nonzero(both)
        r1, c1 = r1 + r_lo, c1 + c_lo
        return index[r1, c1].tolist(), index[r1 + dr, c1 + dc].tolist()

    forward: list[tuple[int, int, float]] = [(0, 1, 1.0), (1, 0, 1.0)]
    if connectivity == 8:
        forward += [(1, 1, _SQRT2), (1, -1, _SQRT2)]
    if adjacency == "build":
        for dr, dc, cost in forward:
            iu, iv = pairs(dr, dc)
            length = size * cost
            # the insertion sequence of add_edges_from: u's dict gets v, then v's gets u,
            # and both share one attribute dict
            for i, j in zip(iu, iv, strict=True):
                d = {"length": length, "energy": cost}
                nbrs[i][keys[j]] = d
                nbrs[j][keys[i]] = d
    else:
        # G.copy()'s order: first the smaller neighbours in sorted order (each edge's
        # attribute dict is made here), then the larger ones in the build order
        backward = sorted((-dr, -dc, cost) for dr, dc, cost in forward)
        for dr, dc, cost in backward:
            iu, iv = pairs(dr, dc)
            length = size * cost
            for i, j in zip(iu, iv, strict=True):
                nbrs[i][keys[j]] = {"length": length, "energy": cost}
        for dr, dc, _ in forward:
            iu, iv = pairs(dr, dc)
            for i, j in zip(iu, iv, strict=True):
                nbrs[i][keys[j]] = nbrs[j][keys[i]]
    _nxbulk.touched(G)
    return G


def _require_grid(G: nx.Graph, what: str) -> tuple[float, float, float, tuple[int, int]]:
    try:
        size = float(G.graph["cell_size"])
        x0, y0 = G.graph["origin"]
        shape = tuple(G.graph["shape"])
    except KeyError as exc:
        msg = (
            f"{what} needs a covplan grid graph with graph attributes cell_size, origin and shape "
            f"(missing {exc.args[0]!r}); build it with grid_from_boundary or grid_from_dims"
        )
        raise GraphSchemaError(msg) from None
    return size, float(x0), float(y0), (int(shape[0]), int(shape[1]))


def cell_at(G: nx.Graph, x: float, y: float, *, crs: Any = None) -> tuple[int, int]:
    """The node ``(row, col)`` whose cell contains a coordinate.

    Parameters
    ----------
    G
        A covplan grid graph.
    x, y
        The coordinate, in ``G.graph["crs"]`` or in ``crs`` (for lon/lat pass
        ``x=lon, y=lat, crs="EPSG:4326"``).
    crs
        The CRS of ``x, y`` when it is not the grid's.

    Returns
    -------
    tuple of int
        The node ``(row, col)``.

    Raises
    ------
    CovplanInputError
        ``x`` or ``y`` is not a finite number; with a geographic ``crs``, a
        latitude beyond ±90° or a longitude beyond ±540° (the message says
        when lon and lat look swapped); ``crs`` is not a CRS, or the grid has
        none.
    OutsideGridError
        The point falls outside the raster, or in a cell that is not a node;
        the message names the nearest node (and suggests swapping lon and lat
        when the swapped point is on the grid).

    Examples
    --------
    >>> G = grid_from_dims(3, 4, cell_size=10.0)
    >>> cell_at(G, 15.0, 25.0)
    (0, 1)
    """
    size, x0, y0, (rows, cols) = _require_grid(G, "cell_at")
    px = check_number(x, "x", minimum=None, meaning="a coordinate")
    py = check_number(y, "y", minimum=None, meaning="a coordinate")
    src = None
    if crs is not None:
        grid_crs = G.graph.get("crs")
        if grid_crs is None:
            msg = (
                "this grid has no CRS (G.graph['crs'] is None); give x, y in grid units and no crs="
            )
            raise CovplanInputError(msg)
        src = check_crs(crs, what="cell_at")
        if src.is_geographic:
            _check_lonlat(px, py)
        tr = pyproj.Transformer.from_crs(
            src, check_crs(grid_crs, "G.graph['crs']", what="cell_at"), always_xy=True
        )
        px, py = tr.transform(px, py)
        if not (math.isfinite(px) and math.isfinite(py)):
            msg = (
                f"the point ({x}, {y}) in {crs} cannot be placed in the grid's CRS "
                f"{grid_crs} (it is outside that projection's domain); "
                "give a point on the grid"
            )
            raise OutsideGridError(msg)
    node = _raster_cell(px, py, size, x0, y0)
    if 0 <= node[0] < rows and 0 <= node[1] < cols and node in G:
        return node
    nearest = _nearest_node(G, px, py)
    where = f"({x}, {y})" + (f" in {crs}" if crs is not None else "")
    if max(abs(node[0]), abs(node[1])) > 10 * max(rows, cols):
        node_text = "far outside the raster"
    else:
        node_text = f"raster cell {node}"
    hint = ""
    if src is not None and src.is_geographic and abs(float(x)) <= 90:
        swapped = _cell_or_none(G, float(y), float(x), crs=crs)
        if swapped is not None:
            hint = f"; did you swap lon and lat? (x={y}, y={x}) is cell {swapped}"
    msg = (
        f"the point {where} lies outside every cell of the grid "
        f"({node_text}); the nearest cell is {nearest}{hint}"
    )
    raise OutsideGridError(msg)


def _cell_or_none(G: nx.Graph, x: float, y: float, *, crs: Any = None) -> tuple[int, int] | None:
    """:func:`cell_at`, or ``None`` where it would raise.

    Parameters
    ----------
    G, x, y, crs
        As for :func:`cell_at`.

    Returns
    -------
    tuple of int or None

    Examples
    --------
    >>> G = grid_from_dims(3, 4, cell_size=10.0)
    >>> _cell_or_none(G, 15.0, 25.0), _cell_or_none(G, 500.0, 25.0)
    ((0, 1), None)
    """
    try:
        return cell_at(G, x, y, crs=crs)
    except CovplanInputError:
        return None


def _raster_cell(px: float, py: float, size: float, x0: float, y0: float) -> tuple[int, int]:
    """The raster ``(row, col)`` of a point (any finite point, however far)."""
    col = (px - x0) / size
    row = (y0 - py) / size
    limit = 2.0**62
    return (math.floor(max(-limit, min(limit, row))), math.floor(max(-limit, min(limit, col))))


def _check_lonlat(lon: float, lat: float) -> None:
    """A longitude within ±540° and a latitude within ±90°, with a hint when swapped."""
    swap = " — did you swap lon and lat? pass x=lon, y=lat"
    if abs(lat) > 90:
        hint = swap if abs(lon) <= 90 else "; pass x=lon, y=lat"
        msg = f"y={lat:g} is not a latitude (latitudes lie in -90..90){hint}"
        raise CovplanInputError(msg)
    if abs(lon) > 540:
        msg = f"x={lon:g} is not a longitude (longitudes lie in -180..180); pass x=lon, y=lat"
        raise CovplanInputError(msg)


def _nearest_node(G: nx.Graph, x: float, y: float) -> Node | None:
    if G.number_of_nodes() == 0:
        return None
    nodes, xs, ys = grid_arrays(G, "x", "y")
    i = int(np.argmin(np.hypot(xs - x, ys - y)))
    return nodes[i]


def grid_arrays(G: nx.Graph, *attrs: str) -> tuple[Any, ...]:
    """Read node attributes as numpy arrays, nodes in sorted order.

    Parameters
    ----------
    G
        A graph whose nodes carry the attributes.
    *attrs
        Names of numeric node attributes (``"x"``, ``"importance"``...).

    Returns
    -------
    tuple
        ``(nodes, array_1, array_2, ...)``: the sorted list of nodes, then one
        float array per attribute, aligned with ``nodes``.

    Raises
    ------
    GraphSchemaError
        A node without one of ``attrs``, or with a value that is not a number.

    Examples
    --------
    >>> G = grid_from_dims(1, 2)
    >>> nodes, xs = grid_arrays(G, "x")
    >>> nodes, xs.tolist()
    ([(0, 0), (0, 1)], [0.5, 1.5])
    """
    check_is_graph(G, "grid_arrays")
    data = _nxbulk.node_dicts(G)  # the same dicts as G.nodes[n], without the view
    nodes = sorted(data)  # a covplan grid's nodes are inserted sorted: a linear check
    out: list[Any] = [nodes]
    if attrs:
        dicts = list(map(data.__getitem__, nodes))
        for attr in attrs:
            out.append(_attribute_array(dicts, nodes, attr))
    return tuple(out)


def _attribute_array(dicts: list[dict], nodes: list[Node], attr: str) -> np.ndarray:
    """The float array of one node attribute, or a GraphSchemaError naming the first bad node."""
    try:
        return np.fromiter(map(itemgetter(attr), dicts), dtype=float, count=len(nodes))
    except (KeyError, TypeError, ValueError, OverflowError):
        pass
    for n, d in zip(nodes, dicts, strict=True):
        if attr not in d:
            msg = (
                f"node {n!r} has no {attr!r} attribute; covplan grids give every node "
                "'x', 'y', 'importance' and 'inside' (build G with grid_from_boundary)"
            )
            raise GraphSchemaError(msg)
        value = d[attr]
        try:
            float(value)
        except (TypeError, ValueError, OverflowError):
            msg = f"node {n!r} has {attr}={value!r}, which is not a number; set a number"
            raise GraphSchemaError(msg) from None
    raise AssertionError("unreachable")  # pragma: no cover
