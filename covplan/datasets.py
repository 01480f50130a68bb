"""Bundled data: the Island of Hawaiʻi and the paper's two 15 x 15 maps.

* :func:`hawaii_boundary` — the Big Island's coastline (OpenStreetMap land
  polygons via ``roaring-landmask``, © OpenStreetMap contributors, ODbL);
* :func:`hawaii_volcanoes` — summits (Smithsonian GVP) and approximate rift
  zone centre lines, each with an importance class;
* :func:`hawaii_grid` — the island grid with importance in the classes
  0 / 1 / 10 / 100;
* :func:`paper_gaussian_map`, :func:`paper_hawaii_map` — the seed paper's two
  15 x 15 experiment maps, recreated.

The paper writes bases as ``[x, y]`` with x eastward and y northward from the
south-west corner; covplan's nodes are ``(row, col)`` with row 0 at the north
edge. On a 15 x 15 grid ``[x, y]`` is ``(row, col) = (14 - y, x)``:
:func:`paper_base` does the conversion, so ``[7, 6]`` (Mauna Loa's summit) is
``(8, 7)`` and ``[13, 8]`` (Hilo) is ``(6, 13)``.
"""

from __future__ import annotations

from functools import lru_cache
from importlib import resources
from typing import Any

import geopandas as gpd
import networkx as nx
import pyproj

from covplan.grid import (
    _boundary_raster,
    _build_grid,
    cell_at,  # noqa: F401 (used by the doctests)
    grid_from_dims,
)
from covplan.importance import (
    classify_importance,
    importance_from_gaussians,
    importance_from_lines,
    importance_from_points,
    set_importance,
)

__all__ = [
    "HILO_AIRPORT",
    "KILAUEA_SUMMIT",
    "KONA_AIRPORT",
    "MAUNA_LOA_SUMMIT",
    "hawaii_boundary",
    "hawaii_grid",
    "hawaii_volcanoes",
    "paper_base",
    "paper_gaussian_map",
    "paper_hawaii_map",
    "paper_scenarios",
]

#: (lon, lat) of Hilo International Airport, the demo's base.
HILO_AIRPORT = (-155.048, 19.720)
#: (lon, lat) of Kona International Airport (Keāhole), on the west coast.
KONA_AIRPORT = (-156.046, 19.739)
#: (lon, lat) of Kīlauea's summit (Smithsonian GVP).
KILAUEA_SUMMIT = (-155.287, 19.421)
#: (lon, lat) of Mauna Loa's summit (Smithsonian GVP).
MAUNA_LOA_SUMMIT = (-155.608, 19.475)

#: UTM zone 5N, the Big Island's projected CRS.
UTM5N = "EPSG:32605"


def _read(name: str) -> gpd.GeoDataFrame:
    with resources.as_file(resources.files("covplan") / "data" / name) as path:
        return gpd.read_file(path, engine="pyogrio")


def hawaii_boundary() -> gpd.GeoDataFrame:
    """The Island of Hawaiʻi (Big Island) boundary, lon/lat (EPSG:4326).

    Returns
    -------
    geopandas.GeoDataFrame
        One polygon (the coast), read from the file bundled with covplan.

    Examples
    --------
    >>> gdf = hawaii_boundary()
    >>> gdf.crs.to_epsg(), gdf.geom_type.iloc[0]
    (4326, 'Polygon')
    """
    return _read("big_island.geojson")


def hawaii_volcanoes() -> gpd.GeoDataFrame:
    """The Big Island's volcano summits (points) and main rift zones (lines), lon/lat.

    Returns
    -------
    geopandas.GeoDataFrame
        Columns ``name``, ``kind`` (``summit``/``rift``), ``status`` and
        ``importance`` (100 for Kīlauea's and Mauna Loa's summits, 10 for
        Hualālai and Mauna Kea and for the rift zones, 1 for Kohala); the rift
        zones are approximate.

    Examples
    --------
    >>> v = hawaii_volcanoes()
    >>> sorted(v.loc[v.kind == "summit", "name"])[:2]
    ['Hualālai', 'Kohala']
    """
    return _read("volcanoes.geojson")


def _volcano_importance(
    G: nx.Graph, *, summit_radius: float, rift_width: float, land: float = 1.0
) -> nx.Graph:
    """Land 1, outside cells 0, rift zones 10, summits their class (max wins)."""
    set_importance(
        G, {n: (land if inside else 0.0) for n, inside in G.nodes(data="inside", default=True)}
    )
    volc = hawaii_volcanoes()
    importance_from_lines(G, volc[volc.kind == "rift"], "importance", width=rift_width)
    importance_from_points(G, volc[volc.kind == "summit"], "importance", radius=summit_radius)
    return G


@lru_cache(maxsize=8)
def _hawaii_raster_cached(cell_size: float, connectivity: int, keep_outside: bool) -> dict:
    # the raster (two boolean arrays), not the graph: building a fresh graph from it is
    # faster than copying a cached one and keeps no million-node graph alive in the cache
    return _boundary_raster(
        hawaii_boundary(),
        cell_size,
        crs=UTM5N,
        connectivity=connectivity,
        keep_outside=keep_outside,
        name="hawaii",
    )


def hawaii_grid(
    cell_size: float = 10_000,
    *,
    connectivity: int = 4,
    keep_outside: bool = False,
    summit_radius: float = 5_000.0,
    rift_width: float = 3_000.0,
) -> nx.Graph:
    """The Big Island grid (UTM 5N) with importance from the volcano layer.

    Land cells get 1, cells within ``rift_width / 2`` of a rift zone (or
    crossed by it) 10, cells within ``summit_radius`` of a summit (or holding
    it) the summit's class; cells outside the coast (``keep_outside=True``) 0.

    Parameters
    ----------
    cell_size
        Cell side in metres (10 km by default; 100 m is the real mission size).
    connectivity
        4 (rook moves) or 8 (diagonals too), as in :func:`covplan.grid_from_boundary`.
    keep_outside
        Keep the raster's cells outside the coast (``inside=False``, importance 0).
    summit_radius
        Cells within this distance (m) of a summit get the summit's class.
    rift_width
        Cells within half this width (m) of a rift zone get 10.

    Returns
    -------
    networkx.Graph
        A new grid graph (the raster is cached, the graph is built afresh).

    Raises
    ------
    CovplanInputError
        ``cell_size`` not a finite positive number or too large for a cell
        centre to fall on the island; ``connectivity`` not 4 or 8.

    Examples
    --------
    >>> G = hawaii_grid(10_000)
    >>> G.graph["crs"], G.number_of_nodes()
    ('EPSG:32605', 103)
    >>> sorted({v for _, v in G.nodes(data="importance")})
    [1.0, 10.0, 100.0]
    """
    raster = _hawaii_raster_cached(float(cell_size), int(connectivity), bool(keep_outside))
    G = _build_grid(**raster, adjacency="copy")  # the neighbour order of a G.copy()
    return _volcano_importance(G, summit_radius=summit_radius, rift_width=rift_width)


def paper_base(x: int, y: int, *, rows: int = 15) -> tuple[int, int]:
    """Convert the paper's ``[x, y]`` base to covplan's ``(row, col)``.

    Parameters
    ----------
    x
        The paper's column (from the west edge).
    y
        The paper's row, counted from the south edge.
    rows
        The number of rows of the map (15 in the paper).

    Returns
    -------
    tuple of int
        ``(rows - 1 - y, x)``.

    Examples
    --------
    >>> paper_base(7, 6), paper_base(13, 8)
    ((8, 7), (6, 13))
    """
    return (rows - 1 - int(y), int(x))


def paper_gaussian_map() -> nx.Graph:
    """The paper's 15 x 15 multivariate-Gaussian map, in classes 0/1/10/100.

    Three Gaussian peaks (one strong, two weaker) over unit cells, classified
    by fixed thresholds; deterministic.

    Returns
    -------
    networkx.Graph
        A new 15 x 15 grid of unit cells named ``"paper-gaussian"``.

    Examples
    --------
    >>> G = paper_gaussian_map()
    >>> G.number_of_nodes(), sorted({v for _, v in G.nodes(data="importance")})
    (225, [0.0, 1.0, 10.0, 100.0])
    """
    G = grid_from_dims(15, 15, name="paper-gaussian")
    importance_from_gaussians(
        G,
        means=[(5.0, 9.5), (11.0, 4.0), (10.5, 11.5)],
        covariances=[
            [[6.0, 1.5], [1.5, 4.0]],
            [[3.0, -1.0], [-1.0, 5.0]],
            [[2.5, 0.0], [0.0, 2.5]],
        ],
        weights=[1.0, 0.6, 0.35],
    )
    peak = max(v for _, v in G.nodes(data="importance"))
    set_importance(G, {n: v / peak for n, v in G.nodes(data="importance")})
    return classify_importance(G, [0.05, 0.3, 0.7])


#: The paper-Hawaiʻi frame: 11.5 km cells, Mauna Loa's summit 7.93 cells from
#: the west edge and 8.65 cells from the north edge, so that the paper's bases
#: [7, 6] and [13, 8] fall on Mauna Loa's summit and Hilo airport.
_PAPER_HAWAII_CELL = 11_500.0
_PAPER_HAWAII_ML_OFFSET = (7.93, 8.65)


def paper_hawaii_map(**kwargs: Any) -> nx.Graph:
    """The paper's 15 x 15 Hawaiʻi map, recreated on the real island.

    A 15 x 15 grid of 11.5 km cells in UTM 5N framed so that the paper's
    bases fall where the paper puts them: ``[7, 6]`` -> ``(8, 7)`` holds
    Mauna Loa's summit and ``[13, 8]`` -> ``(6, 13)`` holds Hilo airport. All
    225 cells are nodes; ocean cells have ``inside=False`` and importance 0,
    land 1, rift zones 10 and the summits their class (an "exaggerated" map,
    like the paper's).

    Parameters
    ----------
    **kwargs
        ``summit_radius`` (6 km) and ``rift_width`` (4 km) of the volcano
        layering, as in :func:`hawaii_grid`.

    Returns
    -------
    networkx.Graph
        A new grid named ``"paper-hawaii"`` in UTM 5N.

    Examples
    --------
    >>> G = paper_hawaii_map()
    >>> G.number_of_nodes(), G.nodes[(8, 7)]["importance"]
    (225, 100.0)
    >>> cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    (6, 13)
    """
    import numpy as np
    import shapely

    size = _PAPER_HAWAII_CELL
    tr = pyproj.Transformer.from_crs("EPSG:4326", UTM5N, always_xy=True)
    mx, my = tr.transform(*MAUNA_LOA_SUMMIT)
    fx, fy = _PAPER_HAWAII_ML_OFFSET
    x0, y0 = mx - fx * size, my + fy * size
    island = hawaii_boundary().to_crs(UTM5N).geometry.iloc[0]
    xs = x0 + (np.arange(15) + 0.5) * size
    ys = y0 - (np.arange(15) + 0.5) * size
    X, Y = np.meshgrid(xs, ys)
    inside = shapely.contains_xy(island, X, Y)
    G = _build_grid(
        np.ones((15, 15), dtype=bool),
        inside,
        size,
        origin=(x0, y0),
        crs=UTM5N,
        connectivity=4,
        name="paper-hawaii",
    )
    opts = {"summit_radius": 6_000.0, "rift_width": 4_000.0} | kwargs
    return _volcano_importance(G, **opts)


def paper_scenarios() -> list[dict[str, Any]]:
    """The seed paper's runs of Figs. 5-7 as plain records.

    Figs. 5 and 6 fly batteries 25 and 50 from both bases over the Gaussian
    map and the Hawaiʻi map respectively (our reading of the figures); Fig. 7
    scores batteries 20, 30, 40, 50 and 60 from both bases over both maps.
    Every run scores cells 0/1/10/100, −100 per revisit and −1 per unspent
    battery unit. Each record is a new dict with the keys ``name``,
    ``figure``, ``map`` (``"gaussian"`` for :func:`paper_gaussian_map`,
    ``"hawaii"`` for :func:`paper_hawaii_map`), ``base_xy`` (the paper's
    ``[x, y]``), ``base`` (covplan's ``(row, col)``, see :func:`paper_base`),
    ``battery``, ``levels``, ``revisit_penalty`` and ``unspent_penalty``.

    Returns
    -------
    list of dict
        28 runs, in figure, map, base and battery order.

    Examples
    --------
    >>> runs = paper_scenarios()
    >>> len(runs), runs[0]["name"], runs[0]["base"]
    (28, 'fig5-gaussian-[7,6]-B25', (8, 7))
    >>> sorted({r["battery"] for r in runs if r["figure"] == 7})
    [20.0, 30.0, 40.0, 50.0, 60.0]
    """
    plan: list[tuple[int, tuple[str, ...], tuple[int, ...]]] = [
        (5, ("gaussian",), (25, 50)),
        (6, ("hawaii",), (25, 50)),
        (7, ("gaussian", "hawaii"), (20, 30, 40, 50, 60)),
    ]
    runs: list[dict[str, Any]] = []
    for figure, maps, batteries in plan:
        for map_name in maps:
            for x, y in ((7, 6), (13, 8)):
                for battery in batteries:
                    runs.append(
                        {
                            "name": f"fig{figure}-{map_name}-[{x},{y}]-B{battery}",
                            "figure": figure,
                            "map": map_name,
                            "base_xy": (x, y),
                            "base": paper_base(x, y),
                            "battery": float(battery),
                            "levels": (0.0, 1.0, 10.0, 100.0),
                            "revisit_penalty": 100.0,
                            "unspent_penalty": 1.0,
                        }
                    )
    return runs
