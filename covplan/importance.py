"""Importance layers: write the node attribute ``importance`` of a grid.

Every function here validates its values (finite, >= 0), writes them in one
bulk :func:`networkx.set_node_attributes` call and returns the graph, so calls
can be chained. Cells are addressed by their centres (``x``, ``y``).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Hashable, Mapping, Sequence
from itertools import chain
from typing import Any

import geopandas as gpd
import networkx as nx
import numpy as np
import shapely

from covplan import _nxbulk, _raster
from covplan._errors import CovplanInputError, CovplanWarning, GraphSchemaError, ImportanceError
from covplan._validate import (
    as_float_array,
    check_choice,
    check_int,
    check_is_graph,
    check_number,
)
from covplan.grid import grid_arrays

__all__ = [
    "PAPER_LEVELS",
    "classify_importance",
    "importance_array",
    "importance_from_gaussians",
    "importance_from_lines",
    "importance_from_points",
    "importance_from_polygons",
    "importance_from_random",
    "importance_from_raster",
    "set_importance",
]

#: The paper's four cell scores: zero, low, medium, high.
PAPER_LEVELS: tuple[float, float, float, float] = (0.0, 1.0, 10.0, 100.0)

_HOW = ("max", "sum", "replace")

#: The geometry types each layer function takes, and the function for each kind.
_LAYER_TYPES = {
    "importance_from_polygons": ("polygon", ("Polygon", "MultiPolygon")),
    "importance_from_lines": ("line", ("LineString", "MultiLineString", "LinearRing")),
    "importance_from_points": ("point", ("Point", "MultiPoint")),
}


def _check_values(values: Any, nodes: Sequence[Hashable], what: str) -> np.ndarray:
    """Importance values as a float array: numbers, finite, >= 0 (else ImportanceError)."""
    values = as_float_array(values, f"{what}: the importance values", error=ImportanceError)
    bad = ~np.isfinite(values) | (values < 0)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        msg = (
            f"{what}: {int(bad.sum())} importance value(s) are negative or not finite, "
            f"first {float(values[i])!r} at {nodes[i]!r}; importance must be a finite number >= 0"
        )
        raise ImportanceError(msg)
    return values


def _write(G: nx.Graph, nodes: Sequence[Hashable], values: np.ndarray) -> nx.Graph:
    # what nx.set_node_attributes(G, dict(zip(nodes, values)), "importance") does, without
    # the intermediate dict and the per-node NodeView lookups (nodes are all in G here)
    data = _nxbulk.node_dicts(G)
    for attrs, value in zip(map(data.__getitem__, nodes), values.tolist(), strict=True):
        attrs["importance"] = value
    _nxbulk.touched(G)
    return G


def importance_array(G: nx.Graph, *, fill: float = np.nan) -> np.ndarray:
    """The importance of a grid as a 2-D array of ``G.graph["shape"]``.

    Cells that are not nodes hold ``fill``.

    Parameters
    ----------
    G
        A covplan grid graph.
    fill
        The value of raster cells that are not nodes.

    Returns
    -------
    numpy.ndarray
        Shape ``G.graph["shape"]``, indexed ``[row, col]``.

    Raises
    ------
    GraphSchemaError
        G has no ``shape``, a node that is not a ``(row, col)`` cell of it, or
        an importance that is not a number.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> G = set_importance(grid_from_dims(2, 2), [[0, 1], [10, 100]])
    >>> importance_array(G).tolist()
    [[0.0, 1.0], [10.0, 100.0]]
    """
    check_is_graph(G, "importance_array")
    try:
        return _importance_array(G, fill)
    except (TypeError, ValueError, OverflowError, IndexError):
        _raise_bad_cell(G)
        raise


def _raise_bad_cell(G: nx.Graph) -> None:
    """The GraphSchemaError for the first node whose key or importance cannot go in the array."""
    rows, cols = _shape(G, "importance_array")
    for n, v in G.nodes(data="importance", default=0.0):
        if not (isinstance(n, tuple) and len(n) == 2 and 0 <= n[0] < rows and 0 <= n[1] < cols):
            msg = (
                f"node {n!r} is not a (row, col) cell of G.graph['shape'] {(rows, cols)}; "
                "importance_array needs a covplan grid (grid_from_boundary or grid_from_dims)"
            )
            raise GraphSchemaError(msg)
        check_number(
            v,
            f"node {n!r} importance",
            minimum=None,
            meaning="set it with covplan.set_importance",
            error=GraphSchemaError,
        )


def _importance_array(G: nx.Graph, fill: float) -> np.ndarray:
    shape = _shape(G, "importance_array")
    out = np.full(shape, fill, dtype=float)
    data = _nxbulk.node_dicts(G)
    nodes = list(data)
    vals = np.fromiter(
        (d.get("importance", 0.0) for d in map(data.__getitem__, nodes)),
        dtype=float,
        count=len(nodes),
    )
    try:
        rc = np.fromiter(chain.from_iterable(nodes), dtype=np.int64, count=2 * len(nodes))
    except (TypeError, ValueError):  # not (row, col) nodes: the plain loop says what is wrong
        for (r, c), v in zip(nodes, vals.tolist(), strict=True):
            out[r, c] = v
        return out
    rc = rc.reshape(-1, 2)
    out[rc[:, 0], rc[:, 1]] = vals
    return out


def _shape(G: nx.Graph, what: str) -> tuple[int, int]:
    shape = G.graph.get("shape")
    if shape is None:
        msg = (
            f"{what} needs a grid graph with G.graph['shape']; "
            "build it with grid_from_boundary or grid_from_dims"
        )
        raise GraphSchemaError(msg)
    return int(shape[0]), int(shape[1])


def set_importance(
    G: nx.Graph,
    values: np.ndarray | Sequence[Sequence[float]] | Mapping[Hashable, float] | Callable[..., Any],
) -> nx.Graph:
    """Set the importance of every cell.

    Parameters
    ----------
    G
        A covplan grid graph (modified in place and returned).
    values
        A 2-D array of ``G.graph["shape"]`` indexed ``[row, col]``; a mapping
        node -> value (nodes not in it keep their importance); or a vectorised
        callable ``f(x, y)`` of numpy arrays of cell centres returning an array.

    Returns
    -------
    networkx.Graph
        ``G``.

    Raises
    ------
    ImportanceError
        Wrong array shape (or a callable's result of the wrong length), an
        unknown node in the mapping, values that are not numbers (text,
        ``None``, ragged lists), negative or non-finite values.
    CovplanInputError
        ``G`` is not a networkx graph.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> G = grid_from_dims(2, 3)
    >>> _ = set_importance(G, lambda x, y: x + y)
    >>> G.nodes[(0, 0)]["importance"]
    2.0
    >>> _ = set_importance(G, {(0, 0): 100})
    >>> G.nodes[(0, 0)]["importance"]
    100.0
    """
    check_is_graph(G, "set_importance")
    if isinstance(values, Mapping):
        nodes = list(values)
        data = _nxbulk.node_dicts(G)
        missing = [n for n in nodes if n not in data]
        if missing:
            msg = (
                f"set_importance: node {missing[0]!r} is not in the graph ({len(missing)} unknown);"
                " keys must be (row, col) nodes of G"
            )
            raise ImportanceError(msg)
        vals = _check_values([values[n] for n in nodes], nodes, "set_importance")
        return _write(G, nodes, vals)
    if callable(values):
        nodes, xs, ys = grid_arrays(G, "x", "y")
        res = as_float_array(
            values(xs, ys), "set_importance: the callable's result", error=ImportanceError
        )
        if res.ndim > 1 or res.size not in (1, len(nodes)):
            msg = (
                f"set_importance: the callable returned {res.size} value(s) of shape {res.shape} "
                f"for {len(nodes)} cells; it must return one value per cell centre "
                "(an array of the shape of its x, y arguments) or a single number"
            )
            raise ImportanceError(msg)
        out = np.broadcast_to(res.reshape(-1), xs.shape)
        return _write(G, nodes, _check_values(out, nodes, "set_importance"))
    arr = as_float_array(values, "set_importance: the array", error=ImportanceError)
    shape = _shape(G, "set_importance")
    if arr.shape != shape:
        msg = (
            f"set_importance: the array has shape {arr.shape} but the grid's shape is {shape} "
            "(rows, cols); pass an array indexed [row, col] of G.graph['shape']"
        )
        raise ImportanceError(msg)
    nodes = sorted(G.nodes)
    idx = np.array(nodes, dtype=np.int64).reshape(-1, 2)
    vals = arr[idx[:, 0], idx[:, 1]]
    return _write(G, nodes, _check_values(vals, nodes, "set_importance"))


def _layer_values(gdf: gpd.GeoDataFrame, column: str, G: nx.Graph, what: str) -> tuple:
    check_is_graph(G, what)
    if not isinstance(gdf, gpd.GeoDataFrame):
        msg = f"{what}: expected a GeoDataFrame, got {type(gdf).__name__}"
        raise CovplanInputError(msg)
    _check_geometry_types(gdf, what)
    if column not in gdf.columns:
        msg = f"{what}: column {column!r} is not in the layer; its columns are {list(gdf.columns)}"
        raise ImportanceError(msg)
    crs = G.graph.get("crs")
    if gdf.crs is not None and crs is not None:
        gdf = gdf.to_crs(crs)
    elif gdf.crs is None and crs is not None:
        msg = f"{what}: the layer has no CRS; set one with gdf.set_crs(...) (the grid is in {crs})"
        raise ImportanceError(msg)
    vals = _check_values(
        gdf[column].to_numpy(), [f"feature {i}" for i in gdf.index], f"{what} column {column!r}"
    )
    return gdf, vals


def _check_geometry_types(gdf: gpd.GeoDataFrame, what: str) -> None:
    """Every non-empty geometry of the layer is of the kind ``what`` takes."""
    kind, allowed = _LAYER_TYPES[what]
    geoms = gdf.geometry
    types = geoms[~(geoms.isna() | geoms.is_empty)].geom_type
    wrong = types[~types.isin(allowed)]
    if wrong.empty:
        return
    found = ", ".join(f"{n} {t}" for t, n in wrong.value_counts().sort_index().items())
    others = [
        f"{name} for {k}s"
        for name, (k, kinds) in _LAYER_TYPES.items()
        if name != what and wrong.isin(kinds).any()
    ]
    where = f"use {' and '.join(others)}" if others else "split it into polygons, lines and points"
    msg = (
        f"{what} takes {kind} features, but the layer holds {found} feature(s) "
        f"(first at index {wrong.index[0]!r}); {where} (select them with "
        f"gdf[gdf.geom_type.isin({list(allowed)!r})]), or buffer them into polygons first"
    )
    raise ImportanceError(msg)


def _warn_if_unmarked(hits: list[tuple[np.ndarray, float]], what: str, crs: Any) -> None:
    """A layer with features that cover no cell is most likely in the wrong place or CRS."""
    if hits and not any(mask.any() for mask, _ in hits):
        warnings.warn(
            f"{what}: none of the layer's {len(hits)} feature(s) covers a cell of the grid; "
            f"check that the layer's CRS is right (the grid is in {crs}) and that it overlaps "
            "the grid",
            CovplanWarning,
            stacklevel=4,
        )


def _combine(G: nx.Graph, hits: list[tuple[np.ndarray, float]], how: str, what: str) -> nx.Graph:
    """Combine per-feature hit masks with the current importance."""
    check_choice(how, f"{what}: how", _HOW)
    _warn_if_unmarked(hits, what, G.graph.get("crs"))
    nodes, current = grid_arrays(G, "importance")
    layer = np.zeros_like(current)
    covered = np.zeros(current.shape, dtype=bool)
    for mask, value in hits:
        if how == "sum":
            layer[mask] += value
        else:
            layer[mask] = np.maximum(layer[mask], value) if how == "max" else value
        covered |= mask
    if how == "max":
        out = np.where(covered, np.maximum(current, layer), current)
    elif how == "sum":
        out = current + layer
    else:
        out = np.where(covered, layer, current)
    return _write(G, nodes, out)


def importance_from_polygons(
    G: nx.Graph, gdf: gpd.GeoDataFrame, column: str, *, how: str = "max"
) -> nx.Graph:
    """Give the cells whose centre lies in a polygon that polygon's value.

    Parameters
    ----------
    G
        A covplan grid graph (modified in place and returned).
    gdf
        Polygon or MultiPolygon features (e.g. hazard zones), reprojected to
        G's CRS. Lines and points are refused: use
        :func:`importance_from_lines` / :func:`importance_from_points` (which
        take a width / radius), or buffer them into polygons first.
    column
        The column holding each feature's importance.
    how
        ``"max"``: the larger of the cell's current importance and the
        features' (the default); ``"sum"``: add the features' values;
        ``"replace"``: covered cells take the (last) feature value.

    Returns
    -------
    networkx.Graph
        ``G``.

    Raises
    ------
    ImportanceError
        A feature that is not a (Multi)Polygon (also in a mixed layer), a
        missing column, values that are not finite numbers >= 0, or a layer
        without CRS on a grid with one.
    CovplanInputError
        ``gdf`` is not a GeoDataFrame; ``how`` unknown.

    Warns
    -----
    CovplanWarning
        The layer has features but none covers a cell (wrong CRS or place).

    Examples
    --------
    >>> import geopandas as gpd
    >>> from shapely.geometry import box
    >>> from covplan.grid import grid_from_dims
    >>> G = grid_from_dims(2, 2, cell_size=10.0)
    >>> zones = gpd.GeoDataFrame({"v": [100]}, geometry=[box(0, 10, 10, 20)])
    >>> _ = importance_from_polygons(G, zones, "v")
    >>> [G.nodes[n]["importance"] for n in sorted(G)]
    [100.0, 1.0, 1.0, 1.0]
    """
    gdf, vals = _layer_values(gdf, column, G, "importance_from_polygons")
    _, xs, ys = grid_arrays(G, "x", "y")
    hits = []
    for geom, value in zip(gdf.geometry.values, vals, strict=True):
        if geom is None or geom.is_empty:
            continue
        shapely.prepare(geom)
        hits.append((shapely.contains_xy(geom, xs, ys), float(value)))
    return _combine(G, hits, how, "importance_from_polygons")


def importance_from_lines(
    G: nx.Graph, gdf: gpd.GeoDataFrame, column: str, *, width: float, how: str = "max"
) -> nx.Graph:
    """Give the cells near a line (e.g. a rift zone) that line's value.

    A cell takes the value when its centre lies within ``width / 2`` of the
    line, or when the line crosses the cell (so thin lines still mark coarse
    grids).

    Parameters
    ----------
    G
        A covplan grid graph (modified in place and returned).
    gdf
        LineString or MultiLineString features, reprojected to G's CRS.
    column
        The column holding each feature's importance.
    width
        The width of the band marked around each line (CRS units, >= 0).
    how
        As for :func:`importance_from_polygons`.

    Returns
    -------
    networkx.Graph
        ``G``.

    Raises
    ------
    ImportanceError
        A feature that is not a line; see :func:`importance_from_polygons`.
    CovplanInputError
        ``width`` is not a finite number >= 0.

    Examples
    --------
    >>> import geopandas as gpd
    >>> from shapely.geometry import LineString
    >>> from covplan.grid import grid_from_dims
    >>> G = grid_from_dims(3, 3, cell_size=10.0)
    >>> rift = gpd.GeoDataFrame({"v": [10]}, geometry=[LineString([(0, 15), (30, 15)])])
    >>> _ = importance_from_lines(G, rift, "v", width=4.0)
    >>> [int(G.nodes[(r, 1)]["importance"]) for r in range(3)]
    [1, 10, 1]
    """
    width = check_number(width, "importance_from_lines: width", meaning="CRS units")
    gdf, vals = _layer_values(gdf, column, G, "importance_from_lines")
    _, xs, ys = grid_arrays(G, "x", "y")
    size = float(G.graph.get("cell_size", 1.0))
    half = size / 2.0
    # a cell the line crosses has its centre within half * sqrt(2) (the half-diagonal) of
    # the line; test the exact box-line intersection only for the cells inside a buffer a
    # little wider than that (a buffer's polygon lies inside the true one by < 0.5 %)
    reach = half * math.sqrt(2.0) * 1.05
    hits = []
    for geom, value in zip(gdf.geometry.values, vals, strict=True):
        if geom is None or geom.is_empty:
            continue
        zone = shapely.buffer(geom, max(width / 2.0, 1e-9))
        shapely.prepare(zone)
        near = shapely.contains_xy(zone, xs, ys)
        strip = shapely.buffer(geom, reach)
        shapely.prepare(strip)
        cand = np.flatnonzero(shapely.contains_xy(strip, xs, ys))
        cx, cy = xs[cand], ys[cand]
        cells = shapely.box(cx - half, cy - half, cx + half, cy + half)
        shapely.prepare(geom)
        crossed = np.zeros_like(near)
        crossed[cand] = shapely.intersects(geom, cells)
        hits.append((near | crossed, float(value)))
    return _combine(G, hits, how, "importance_from_lines")


def importance_from_points(
    G: nx.Graph, gdf: gpd.GeoDataFrame, column: str, *, radius: float = 0.0, how: str = "max"
) -> nx.Graph:
    """Give the cells within ``radius`` of a point (and the cell holding it) its value.

    Parameters
    ----------
    G
        A covplan grid graph (modified in place and returned).
    gdf
        Point or MultiPoint features (each point of a MultiPoint marks its
        cells), reprojected to G's CRS.
    column
        The column holding each feature's importance.
    radius
        Cells whose centre lies within this distance (CRS units, >= 0) are marked.
    how
        As for :func:`importance_from_polygons`.

    Returns
    -------
    networkx.Graph
        ``G``.

    Raises
    ------
    ImportanceError
        A feature that is not a point; see :func:`importance_from_polygons`.
    CovplanInputError
        ``radius`` is not a finite number >= 0.

    Examples
    --------
    >>> import geopandas as gpd
    >>> from shapely.geometry import Point
    >>> from covplan.grid import grid_from_dims
    >>> G = grid_from_dims(3, 3, cell_size=10.0)
    >>> peak = gpd.GeoDataFrame({"v": [100]}, geometry=[Point(15, 15)])
    >>> _ = importance_from_points(G, peak, "v", radius=10.0)
    >>> sorted(n for n in G if G.nodes[n]["importance"] == 100)
    [(0, 1), (1, 0), (1, 1), (1, 2), (2, 1)]
    """
    radius = check_number(radius, "importance_from_points: radius", meaning="CRS units")
    gdf, vals = _layer_values(gdf, column, G, "importance_from_points")
    _, xs, ys = grid_arrays(G, "x", "y")
    half = float(G.graph.get("cell_size", 1.0)) / 2.0
    hits = []
    for geom, value in zip(gdf.geometry.values, vals, strict=True):
        if geom is None or geom.is_empty:
            continue
        mask = np.zeros(xs.shape, dtype=bool)
        for px, py in shapely.get_coordinates(geom)[:, :2].tolist():
            d2 = (xs - px) ** 2 + (ys - py) ** 2
            mask |= d2 <= radius**2 + 1e-9
            mask |= (np.abs(xs - px) <= half) & (np.abs(ys - py) <= half)
        hits.append((mask, float(value)))
    return _combine(G, hits, how, "importance_from_points")


def importance_from_gaussians(
    G: nx.Graph,
    means: Sequence[Sequence[float]],
    covariances: Sequence[Any],
    weights: Sequence[float] | None = None,
) -> nx.Graph:
    """Importance from a mixture of bivariate Gaussians (the paper's synthetic map).

    ``importance(x, y) = sum_k weights[k] * N((x, y); means[k], covariances[k])``
    evaluated at cell centres, in G's coordinates.

    Parameters
    ----------
    G
        A grid graph (nodes with ``x``, ``y``); it is changed in place.
    means
        The ``(x, y)`` centre of each Gaussian.
    covariances
        One per mean: a 2 x 2 symmetric positive definite matrix or a variance.
    weights
        One finite number >= 0 per mean (1 each by default).

    Returns
    -------
    networkx.Graph
        ``G``.

    Raises
    ------
    CovplanInputError
        ``means`` not finite ``(x, y)`` pairs; not one covariance (or weight)
        per mean; a covariance not a variance or an SPD 2 x 2 matrix.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> G = grid_from_dims(5, 5)
    >>> _ = importance_from_gaussians(G, [(2.5, 2.5)], [1.0], [1.0])
    >>> max(G.nodes, key=lambda n: G.nodes[n]["importance"])
    (2, 2)
    """
    means_a = as_float_array(means, "importance_from_gaussians: means")
    if (
        means_a.ndim != 2
        or means_a.shape[1] != 2
        or len(means_a) == 0
        or not np.isfinite(means_a).all()
    ):
        msg = (
            f"importance_from_gaussians: means of shape {means_a.shape} must be a list of finite "
            "(x, y) pairs, at least one, e.g. [(2.5, 2.5)]"
        )
        raise CovplanInputError(msg)
    k = len(means_a)
    if not isinstance(covariances, Sequence | np.ndarray) or isinstance(covariances, str):
        msg = (
            f"importance_from_gaussians: covariances={covariances!r} must "
            "be a list with one covariance "
            "(a 2 x 2 matrix or a variance) per mean"
        )
        raise CovplanInputError(msg)
    if len(covariances) != k:
        msg = (
            f"importance_from_gaussians: {k} means but {len(covariances)} "
            "covariances; give one per mean"
        )
        raise CovplanInputError(msg)
    w = (
        np.ones(k)
        if weights is None
        else as_float_array(weights, "importance_from_gaussians: weights")
    )
    if w.shape != (k,) or not np.all(np.isfinite(w)) or (w < 0).any():
        msg = (
            "importance_from_gaussians: "
            f"weights={list(np.atleast_1d(w))!r} must be {k} finite numbers >= 0"
        )
        raise CovplanInputError(msg)
    nodes, xs, ys = grid_arrays(G, "x", "y")
    pts = np.column_stack([xs, ys])
    total = np.zeros(len(nodes))
    for mean, cov, weight in zip(means_a, covariances, w, strict=True):
        cov_a = as_float_array(cov, "importance_from_gaussians: a covariance")
        if cov_a.size not in (1, 4) or not np.isfinite(cov_a).all():
            msg = (
                f"importance_from_gaussians: covariance {cov_a.tolist()} must be a finite variance "
                "or a 2 x 2 matrix"
            )
            raise CovplanInputError(msg)
        cov_a = np.eye(2) * float(cov_a.item()) if cov_a.size == 1 else cov_a.reshape(2, 2)
        det = float(np.linalg.det(cov_a))
        if not det > 0 or not np.allclose(cov_a, cov_a.T):
            msg = (
                f"importance_from_gaussians: covariance {cov_a.tolist()} is "
                "not symmetric positive definite"
            )
            raise CovplanInputError(msg)
        d = pts - mean
        m = np.einsum("ij,jk,ik->i", d, np.linalg.inv(cov_a), d)
        total += weight * np.exp(-0.5 * m) / (2 * math.pi * math.sqrt(det))
    return _write(G, nodes, _check_values(total, nodes, "importance_from_gaussians"))


def importance_from_random(
    G: nx.Graph,
    levels: Sequence[float] = PAPER_LEVELS,
    p: Sequence[float] | None = None,
    *,
    seed: int | np.random.Generator,
) -> nx.Graph:
    """Draw each cell's importance from ``levels`` with probabilities ``p``.

    Cells are drawn in sorted node order from ``numpy.random.default_rng(seed)``,
    so the same seed always gives the same map.

    Parameters
    ----------
    G
        The graph; it is changed in place.
    levels
        The values to draw from, finite numbers >= 0.
    p
        One probability per level, summing to 1 (uniform by default).
    seed
        A whole number >= 0 or a :class:`numpy.random.Generator`.

    Returns
    -------
    networkx.Graph
        ``G``.

    Raises
    ------
    CovplanInputError
        ``levels`` empty or not finite numbers >= 0; ``p`` not one
        probability >= 0 per level summing to 1; ``seed`` not a whole number >= 0.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> G = importance_from_random(grid_from_dims(4, 4), seed=1)
    >>> H = importance_from_random(grid_from_dims(4, 4), seed=1)
    >>> all(G.nodes[n]["importance"] == H.nodes[n]["importance"] for n in G)
    True
    """
    lv = _levels(levels, "importance_from_random")
    if p is not None:
        pa = as_float_array(p, "importance_from_random: p")
        if pa.shape != lv.shape or (pa < 0).any() or not math.isclose(pa.sum(), 1.0):
            msg = (
                f"importance_from_random: p={list(pa)!r} must be {len(lv)} "
                "probabilities >= 0 summing to 1"
            )
            raise CovplanInputError(msg)
    else:
        pa = None
    if not isinstance(seed, np.random.Generator):
        seed = np.random.default_rng(check_int(seed, "importance_from_random: seed", minimum=0))
    rng = seed
    nodes = sorted(G.nodes)
    return _write(G, nodes, rng.choice(lv, size=len(nodes), p=pa))


def classify_importance(
    G: nx.Graph,
    thresholds: Sequence[float],
    levels: Sequence[float] = PAPER_LEVELS,
) -> nx.Graph:
    """Quantise importance into classes (the paper's 0 / 1 / 10 / 100).

    A cell with importance ``v`` gets ``levels[i]`` where ``i`` is the number
    of thresholds ``<= v``.

    Parameters
    ----------
    G
        A graph whose nodes carry ``importance``; it is changed in place.
    thresholds
        Strictly increasing finite numbers, one fewer than ``levels``.
    levels
        The class values, finite numbers >= 0.

    Returns
    -------
    networkx.Graph
        ``G``.

    Raises
    ------
    CovplanInputError
        ``thresholds`` not one shorter than ``levels``, not finite or not
        increasing; ``levels`` empty or not finite numbers >= 0.
    GraphSchemaError
        A node without a numeric ``importance``.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> G = set_importance(grid_from_dims(1, 4), [[0.0, 0.2, 0.5, 0.9]])
    >>> _ = classify_importance(G, [0.1, 0.4, 0.8])
    >>> [G.nodes[(0, c)]["importance"] for c in range(4)]
    [0.0, 1.0, 10.0, 100.0]
    """
    th = as_float_array(thresholds, "classify_importance: thresholds")
    lv = _levels(levels, "classify_importance")
    if th.ndim != 1 or len(th) != len(lv) - 1:
        msg = (
            f"classify_importance: {len(lv)} levels need {len(lv) - 1} thresholds, "
            f"got {list(np.atleast_1d(th))}"
        )
        raise CovplanInputError(msg)
    if not np.isfinite(th).all() or (len(th) > 1 and not np.all(np.diff(th) > 0)):
        msg = (
            f"classify_importance: thresholds {th.tolist()} must be finite and strictly increasing"
        )
        raise CovplanInputError(msg)
    nodes, current = grid_arrays(G, "importance")
    return _write(G, nodes, lv[np.searchsorted(th, current, side="right")])


def _levels(levels: Any, what: str) -> np.ndarray:
    """Importance levels: a non-empty flat list of finite numbers >= 0."""
    lv = as_float_array(levels, f"{what}: levels", error=ImportanceError)
    if lv.ndim != 1 or len(lv) == 0:
        msg = (
            f"{what}: levels of shape {lv.shape} must be a non-empty flat list of importance "
            "values, e.g. (0, 1, 10, 100)"
        )
        raise ImportanceError(msg)
    return _check_values(lv, list(range(len(lv))), f"{what} levels")


# --------------------------------------------------------------------------- rasters
def importance_from_raster(
    G: nx.Graph,
    raster: Any,
    *,
    band: int = 1,
    stat: str = "mean",
    how: str = "max",
    scale: Callable[[np.ndarray], Any] | tuple[Sequence[float], Sequence[float]] | None = None,
) -> nx.Graph:
    """Give each cell a statistic of a raster (a hazard model, a density) over its square.

    A pixel belongs to the cell whose square holds the pixel's centre, the
    centre reprojected to G's CRS; pixels are not resampled, so ``"mean"`` is
    exactly the mean of the valid pixels whose centres lie in the square. A
    cell that holds no pixel centre (a cell smaller than a pixel) takes the
    value of the pixel under its own centre. The raster is read in blocks,
    only over the window that covers the grid.

    Parameters
    ----------
    G
        A covplan grid graph (modified in place and returned).
    raster
        A GeoTIFF (any raster GDAL reads) path or an open rasterio dataset;
        or a tuple ``(array, transform, crs)``: a 2-D array (3-D: bands
        first), its affine transform (``affine.Affine``, rasterio's
        ``dataset.transform``) and its CRS. A raster without CRS is taken in
        G's CRS.
    band
        The band to read (from 1).
    stat
        ``"mean"`` (default) or ``"max"`` of the pixels in the cell, or
        ``"centre"``: the pixel under the cell centre.
    how
        Combine with the current importance as
        :func:`importance_from_polygons` does: ``"max"`` (default), ``"sum"``
        or ``"replace"``. Cells without data (nodata pixels, NaN, masked, or
        outside the raster) keep their importance.
    scale
        Map the cell statistic to importance: a vectorised callable
        ``f(values) -> importance``, or class breaks ``(thresholds, levels)``
        as for :func:`classify_importance` (``levels[i]`` where ``i`` thresholds are
        ``<= value``). Without it the statistic is the importance.

    Returns
    -------
    networkx.Graph
        G.

    Raises
    ------
    CovplanInputError
        A missing or unreadable file, a bad band, stat, how, transform or scale.
    ImportanceError
        The (scaled) values are negative or not finite.

    Examples
    --------
    >>> from affine import Affine
    >>> from covplan.grid import grid_from_dims
    >>> G = grid_from_dims(1, 2, cell_size=2.0)  # two 2 x 2 cells
    >>> pixels = np.array([[1.0, 3.0, 10.0, np.nan], [5.0, 7.0, 20.0, 30.0]])
    >>> _ = importance_from_raster(G, (pixels, Affine(1, 0, 0, 0, -1, 2), None))
    >>> [G.nodes[n]["importance"] for n in sorted(G)]
    [4.0, 20.0]
    """
    what = "importance_from_raster"
    if stat not in _raster.STATS:
        msg = f"{what}: stat={stat!r} must be one of {_raster.STATS}"
        raise CovplanInputError(msg)
    if how not in _HOW:
        msg = f"{what}: how={how!r} must be one of {_HOW}"
        raise CovplanInputError(msg)
    mapping = _raster_scale(scale, what)
    size = G.graph.get("cell_size")
    if not size:
        msg = f"{what} needs a covplan grid graph with G.graph['cell_size']"
        raise GraphSchemaError(msg)
    crs = G.graph.get("crs")
    src = _raster.open_raster(raster, band, what)
    try:
        nodes, current, xs, ys = grid_arrays(G, "importance", "x", "y")
        if not nodes:
            return G
        if src.crs is None or crs is None:
            src.crs = None
        values, has = _raster.zonal_values(src, xs, ys, cell_size=float(size), crs=crs, stat=stat)
    finally:
        if src.close is not None:
            src.close()
    layer = np.zeros_like(current)
    if has.any():
        layer[has] = np.asarray(mapping(values[has]), dtype=float)
    _check_values(np.where(has, layer, 0.0), nodes, what)
    if how == "max":
        out = np.where(has, np.maximum(current, layer), current)
    elif how == "sum":
        out = np.where(has, current + layer, current)
    else:
        out = np.where(has, layer, current)
    return _write(G, nodes, out)


def _raster_scale(scale: Any, what: str) -> Callable[[np.ndarray], Any]:
    """The mapping of ``importance_from_raster``'s ``scale`` as a callable."""
    if scale is None:
        return lambda v: v
    if callable(scale):
        return lambda v: np.broadcast_to(np.asarray(scale(v), dtype=float), v.shape)
    try:
        thresholds, levels = scale
        th = np.asarray(thresholds, dtype=float)
        lv = np.asarray(levels, dtype=float)
    except (TypeError, ValueError):
        th = lv = np.zeros(0)
    if th.ndim != 1 or lv.ndim != 1 or len(lv) != len(th) + 1 or np.any(np.diff(th) <= 0):
        msg = (
            f"{what}: scale={scale!r} must be a callable or class breaks (thresholds, levels) "
            "with increasing thresholds and one level more than thresholds"
        )
        raise CovplanInputError(msg)
    return lambda v: lv[np.searchsorted(th, v, side="right")]
