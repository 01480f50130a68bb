"""Plans as GeoDataFrames: waypoints (points) or legs (lines), in any CRS.

:func:`plan_to_gdf` turns a :class:`~covplan.plan.Plan` into the table a GIS
analyst loads: one row per waypoint of the closed walk (``kind="waypoints"``)
or one LineString per leg (``kind="legs"``). Coordinates are the cell centres
(node attributes ``x``, ``y``) reprojected from ``G.graph["crs"]`` to ``crs``
(lon/lat by default). :mod:`covplan.io` writes these frames to files.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import geopandas as gpd
import networkx as nx
import numpy as np
import pandas as pd
import pyproj
import shapely

from covplan._errors import CovplanInputError, GraphSchemaError, WalkError
from covplan._types import Node
from covplan._validate import check_crs, check_is_graph
from covplan.grid import _require_grid
from covplan.plan import Plan

__all__ = ["grid_to_gdfs", "plan_to_gdf", "walk_coordinates"]

#: Columns of ``plan_to_gdf(..., kind="waypoints")`` (besides ``geometry``).
WAYPOINT_COLUMNS = (
    "order",
    "leg",
    "cell",
    "row",
    "col",
    "importance",
    "first_visit",
    "target",
    "landing",
    "energy_used",
    "battery_left",
)
#: Columns of ``plan_to_gdf(..., kind="legs")`` (besides ``geometry``).
LEG_COLUMNS = (
    "leg",
    "start_order",
    "end_order",
    "waypoints",
    "moves",
    "energy",
    "battery_start",
    "battery_end",
    "reward",
)

_KINDS = ("waypoints", "legs")


def _target_crs(G: nx.Graph, crs: Any, what: str) -> tuple[Any, pyproj.CRS | None]:
    """The grid's CRS and the output CRS (``None`` = keep grid coordinates)."""
    check_is_graph(G, what)
    grid_crs = G.graph.get("crs")
    if grid_crs is not None:
        check_crs(grid_crs, "G.graph['crs']", what=what)
    if crs is None:
        return grid_crs, None if grid_crs is None else pyproj.CRS.from_user_input(grid_crs)
    if grid_crs is None:
        msg = (
            f"{what}: the grid has no CRS (G.graph['crs'] is None), so its cells cannot be "
            f"placed in crs={crs!r}; pass crs=None to keep grid coordinates, or build the grid "
            "from a georeferenced boundary (covplan.grid_from_boundary)"
        )
        raise CovplanInputError(msg)
    return grid_crs, check_crs(crs, what=what)


def walk_coordinates(
    G: nx.Graph, nodes: Sequence[Node], *, crs: Any = "EPSG:4326"
) -> tuple[np.ndarray, np.ndarray]:
    """Cell-centre coordinates of ``nodes``, reprojected to ``crs``.

    Parameters
    ----------
    G
        A graph whose nodes carry ``x`` and ``y`` in ``G.graph["crs"]``.
    nodes
        The nodes (e.g. a plan's walk).
    crs
        The output CRS; ``None`` keeps the grid's own coordinates. For a
        geographic CRS the arrays are ``(lon, lat)``.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        x (or lon) and y (or lat), one value per node.

    Raises
    ------
    CovplanInputError
        ``crs`` is given but the grid has no CRS, ``crs`` (or the grid's) is
        not a CRS.
    WalkError
        A node is not in ``G``.
    GraphSchemaError
        A node lacks ``x`` or ``y``.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> xs, ys = walk_coordinates(grid_from_dims(2, 2), [(0, 0), (1, 1)], crs=None)
    >>> xs.tolist(), ys.tolist()
    ([0.5, 1.5], [1.5, 0.5])
    """
    grid_crs, out = _target_crs(G, crs, "walk_coordinates")
    data = G.nodes
    for i, n in enumerate(nodes):
        if n not in G:
            msg = (
                f"walk_coordinates: position {i}, {n!r}, is not a node of G; "
                "pass nodes of the graph (e.g. a plan's walk on the graph it was made on)"
            )
            raise WalkError(msg)
    try:
        xs = np.array([data[n]["x"] for n in nodes], dtype=float)
        ys = np.array([data[n]["y"] for n in nodes], dtype=float)
    except KeyError as exc:
        msg = (
            f"node attribute {exc.args[0]!r} is missing; plans can only be placed on a map "
            "when every node has cell-centre coordinates 'x' and 'y' (covplan grids do)"
        )
        raise GraphSchemaError(msg) from None
    if crs is not None and out is not None and not out.equals(pyproj.CRS.from_user_input(grid_crs)):
        tr = pyproj.Transformer.from_crs(grid_crs, out, always_xy=True)
        xs, ys = tr.transform(xs, ys)
        xs, ys = np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)
    return xs, ys


def _check_plan(G: nx.Graph, plan: Plan, what: str) -> None:
    if not isinstance(plan, Plan):
        msg = (
            f"{what}: expected a covplan Plan (from plan_coverage or make_plan), "
            f"got {type(plan).__name__}"
        )
        raise CovplanInputError(msg)
    for i, n in enumerate(plan.walk):
        if n not in G:
            msg = (
                f"{what}: walk position {i}, {n!r}, is not a node of G; "
                "pass the graph the plan was made on"
            )
            raise WalkError(msg)


def _waypoint_table(G: nx.Graph, plan: Plan) -> pd.DataFrame:
    walk = plan.walk
    n = len(walk)
    energy = np.zeros(n)
    for i in range(1, n):
        try:
            energy[i] = float(G.adj[walk[i - 1]][walk[i]].get("energy", 1.0))
        except KeyError:
            msg = f"step {i} of the walk, {walk[i - 1]!r} -> {walk[i]!r}, is not an edge of G"
            raise WalkError(msg) from None
    used = np.cumsum(energy)
    split = len(plan.outbound) - 1
    seen: set[Node] = set()
    first = []
    for node in walk:
        first.append(node not in seen)
        seen.add(node)
    is_target = [False] * n
    k = 0
    for i, node in enumerate(walk):
        if k < len(plan.targets) and node == plan.targets[k] and i > 0:
            is_target[i] = True
            k += 1
    grid_like = all(isinstance(v, tuple) and len(v) == 2 for v in walk)
    rows = [int(v[0]) if grid_like else -1 for v in walk]  # type: ignore[index]
    cols = [int(v[1]) if grid_like else -1 for v in walk]  # type: ignore[index]
    return pd.DataFrame(
        {
            "order": np.arange(n, dtype=np.int64),
            "leg": ["outbound" if i <= split else "return" for i in range(n)],
            "cell": [str(v) for v in walk],
            "row": np.array(rows, dtype=np.int64),
            "col": np.array(cols, dtype=np.int64),
            "importance": [float(G.nodes[v].get("importance", 0.0)) for v in walk],
            "first_visit": first,
            "target": is_target,
            "landing": [i == n - 1 and n > 1 for i in range(n)],
            "energy_used": used,
            "battery_left": plan.battery - used,
        }
    )


def plan_to_gdf(
    G: nx.Graph, plan: Plan, *, crs: Any = "EPSG:4326", kind: str = "waypoints"
) -> gpd.GeoDataFrame:
    """A plan as a GeoDataFrame of waypoints (points) or legs (lines).

    Parameters
    ----------
    G
        The graph the plan was made on (nodes with ``x``, ``y``,
        ``importance``; edges with ``energy``).
    plan
        A :class:`~covplan.plan.Plan`.
    crs
        The output CRS (lon/lat ``"EPSG:4326"`` by default); ``None`` keeps
        the grid's CRS and coordinates (the only choice for a grid without
        CRS, e.g. :func:`~covplan.grid.grid_from_dims`).
    kind
        ``"waypoints"``: one row per position of the walk, base first and
        last (the end node last for a one-way flight), with columns ``order``
        (0, 1, ...), ``leg`` (``"outbound"`` up to and including the last
        target, then ``"return"``, to the base or the end), ``cell`` (the
        node as text), ``row``, ``col`` (-1 when nodes are not ``(row,
        col)``), ``importance``, ``first_visit`` (the cell is new, so it adds
        to the reward), ``target`` (a chosen target is reached here),
        ``landing`` (the flight lands here: the last row, at the base or at
        the end of a one-way flight; no row of a plan that never flies),
        ``energy_used`` and ``battery_left`` (battery after arriving) and a
        Point ``geometry``.
        ``"legs"``: one row per leg that moves (``outbound``, ``return``) with
        ``start_order``, ``end_order``, ``waypoints``, ``moves``, ``energy``,
        ``battery_start``, ``battery_end``, ``reward`` (importance of the cells
        first visited on that leg) and a LineString ``geometry``.

    Returns
    -------
    geopandas.GeoDataFrame
        In ``crs`` (or G's CRS when ``crs=None``).

    Raises
    ------
    CovplanInputError
        Unknown ``kind``; ``crs`` given for a grid without CRS; not a Plan.
    WalkError
        The plan's walk does not belong to ``G``.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> from covplan.plan import make_plan
    >>> G = grid_from_dims(1, 3)
    >>> p = make_plan(G, [(0, 0), (0, 1), (0, 2), (0, 1), (0, 0)], battery=5,
    ...               method="manual", targets=[(0, 2)])
    >>> wp = plan_to_gdf(G, p, crs=None)
    >>> wp["leg"].tolist()
    ['outbound', 'outbound', 'outbound', 'return', 'return']
    >>> wp["battery_left"].tolist()
    [5.0, 4.0, 3.0, 2.0, 1.0]
    >>> plan_to_gdf(G, p, crs=None, kind="legs")[["leg", "moves", "reward"]].values.tolist()
    [['outbound', 2, 3.0], ['return', 2, 0.0]]
    """
    if kind not in _KINDS:
        msg = f"plan_to_gdf: kind={kind!r} must be 'waypoints' (points) or 'legs' (lines)"
        raise CovplanInputError(msg)
    _check_plan(G, plan, "plan_to_gdf")
    _, out_crs = _target_crs(G, crs, "plan_to_gdf")
    xs, ys = walk_coordinates(G, plan.walk, crs=crs)
    table = _waypoint_table(G, plan)
    if kind == "waypoints":
        return gpd.GeoDataFrame(table, geometry=shapely.points(xs, ys), crs=out_crs)

    split = len(plan.outbound) - 1
    last = len(plan.walk) - 1
    records = []
    geoms = []
    for name, lo, hi in (("outbound", 0, split), ("return", split, last)):
        if hi <= lo:
            continue
        part = table.iloc[lo : hi + 1]
        new = part["first_visit"].to_numpy().copy()
        new[0] = new[0] and lo == 0  # the shared split cell counts for the outbound leg
        used = part["energy_used"].to_numpy()
        records.append(
            {
                "leg": name,
                "start_order": lo,
                "end_order": hi,
                "waypoints": hi - lo + 1,
                "moves": hi - lo,
                "energy": float(used[-1] - used[0]),
                "battery_start": float(plan.battery - used[0]),
                "battery_end": float(plan.battery - used[-1]),
                "reward": float(part["importance"].to_numpy()[new].sum()),
            }
        )
        geoms.append(shapely.linestrings(xs[lo : hi + 1], ys[lo : hi + 1]))
    frame = pd.DataFrame.from_records(records, columns=list(LEG_COLUMNS))
    if len(frame):
        frame = frame.astype(
            {"start_order": "int64", "end_order": "int64", "waypoints": "int64", "moves": "int64"}
        )
    return gpd.GeoDataFrame(frame, geometry=gpd.GeoSeries(geoms, crs=out_crs), crs=out_crs)


def _attribute_columns(rows: list[dict[str, Any]], skip: set[str]) -> dict[str, list[Any]]:
    """A column per attribute name in ``rows`` (first-seen order), ``None`` where missing."""
    names: dict[str, None] = {}
    for d in rows:
        names.update(dict.fromkeys(k for k in d if k not in skip))
    return {k: [d.get(k) for d in rows] for k in names}


def grid_to_gdfs(
    G: nx.Graph, *, nodes: bool = True, edges: bool = True
) -> gpd.GeoDataFrame | tuple[gpd.GeoDataFrame, gpd.GeoDataFrame]:
    """The cells of a grid as square polygons and its moves as lines (OSMnx's ``graph_to_gdfs``).

    Parameters
    ----------
    G
        A covplan grid graph (``cell_size`` and node ``x``, ``y``).
    nodes
        Return the cells: columns ``row``, ``col`` and every node attribute
        (``x``, ``y``, ``importance``, ``inside``, visit state, ...), one row per
        node in ``(row, col)`` order, each a square of side ``cell_size``.
    edges
        Return the moves: columns ``u``, ``v`` (the node keys) and every edge
        attribute (``length``, ``energy``, ``time_s``, ...), each a line between
        the two cell centres; a DiGraph gives one row per arc.

    Returns
    -------
    geopandas.GeoDataFrame or tuple of two
        ``(cells, moves)`` when both are asked for, else the one asked for,
        in G's CRS.

    Raises
    ------
    GraphSchemaError
        G is not a covplan grid (no ``cell_size``, nodes without ``x``/``y``).
    CovplanInputError
        Neither ``nodes`` nor ``edges`` is asked for.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> cells, moves = grid_to_gdfs(grid_from_dims(2, 2, cell_size=10.0))
    >>> len(cells), float(cells.geometry.area.sum()), len(moves)
    (4, 400.0, 4)
    >>> moves.u[0], moves.v[0], float(moves.energy[0])
    ((0, 0), (0, 1), 1.0)
    """
    if not (nodes or edges):
        msg = "grid_to_gdfs: nodes=False and edges=False ask for nothing; keep one of them True"
        raise CovplanInputError(msg)
    size, _, _, _ = _require_grid(G, "grid_to_gdfs")
    crs = G.graph.get("crs")
    keys = sorted(G.nodes)
    data = [G.nodes[n] for n in keys]
    try:
        xs = np.array([d["x"] for d in data], dtype=float)
        ys = np.array([d["y"] for d in data], dtype=float)
    except KeyError:
        msg = "grid_to_gdfs: every node needs 'x' and 'y' (a covplan grid from grid_from_boundary)"
        raise GraphSchemaError(msg) from None
    out = []
    if nodes:
        half = size / 2.0
        cols = {"row": [n[0] for n in keys], "col": [n[1] for n in keys]}
        cols.update(_attribute_columns(data, {"geometry"}))
        squares = shapely.box(xs - half, ys - half, xs + half, ys + half)
        out.append(gpd.GeoDataFrame(cols, geometry=squares, crs=crs))
    if edges:
        where = {n: i for i, n in enumerate(keys)}
        arcs = sorted(G.edges(data=True), key=lambda e: (where[e[0]], where[e[1]]))
        iu = np.array([where[u] for u, _, _ in arcs], dtype=np.int64)
        iv = np.array([where[v] for _, v, _ in arcs], dtype=np.int64)
        coords = np.stack(
            [np.column_stack([xs[iu], ys[iu]]), np.column_stack([xs[iv], ys[iv]])], axis=1
        )
        lines = shapely.linestrings(coords) if len(arcs) else []
        cols = {"u": [u for u, _, _ in arcs], "v": [v for _, v, _ in arcs]}
        cols.update(_attribute_columns([d for _, _, d in arcs], {"geometry", "u", "v"}))
        out.append(gpd.GeoDataFrame(cols, geometry=lines, crs=crs))
    return tuple(out) if len(out) == 2 else out[0]
