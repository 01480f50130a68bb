"""Interactive maps of a grid and its plans (folium / Leaflet), for Jupyter and the browser.

:func:`explore` makes a :class:`folium.Map`, as
:meth:`geopandas.GeoDataFrame.explore` does, with

* the importance cells, coloured as :mod:`covplan.plot` colours them (the
  paper's four classes, or ``viridis`` for other values), with a tooltip per
  cell (or one image for very large grids);
* the walk of a plan — or of every plan of a fleet, one colour each — with
  arrowheads along it and a tooltip per leg;
* the base(s) (white squares), the end of a one-way flight (a white
  diamond) and the targets (white dots) with popups:
  target number, walk position, cell, importance, energy used and battery
  left (the per-waypoint fields of :func:`covplan.convert.plan_to_gdf`);
* the no-fly zones of ``G.graph["no_fly"]`` when the graph has them, and
  optionally an outline (e.g. the coast) as the basemap.

The page works offline: Leaflet's JavaScript and CSS (vendored from the npm
package ``leaflet`` into ``covplan/data/js/leaflet/`` by
``scripts/vendor_leaflet.py``) are inlined into the HTML, folium's other
default resources (jQuery, Bootstrap, Font Awesome, awesome-markers) are not
used and not linked, and there is no tile layer unless ``tiles=`` asks for
one. In Jupyter the map shows itself; elsewhere :func:`save_map` writes it
(``m.save("map.html")``, folium's own writer, gives the same page).
"""

from __future__ import annotations

import base64
import functools
import json
import re
from collections.abc import Hashable, Sequence
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import geopandas as gpd
import matplotlib
import matplotlib.colors as mcolors
import networkx as nx
import numpy as np
import pandas as pd
import pyproj
import shapely
from shapely.geometry.base import BaseGeometry

from covplan._errors import CovplanInputError
from covplan.convert import _check_plan, plan_to_gdf, walk_coordinates
from covplan.grid import _require_grid, read_boundary
from covplan.importance import PAPER_LEVELS, importance_array
from covplan.plan import Plan

if TYPE_CHECKING:
    from types import ModuleType

    import folium


def _plot() -> ModuleType:
    """covplan.plot (its colours and helpers), imported on first use: it loads pyplot."""
    from covplan import plot

    return plot


__all__ = ["FLEET_COLORS", "NO_FLY_COLOR", "explore", "save_map"]

#: One colour per plan of a fleet (cycled), chosen apart from the class colours.
FLEET_COLORS = (
    "#000000",
    "#e7298a",
    "#00a0c8",
    "#7b2fbf",
    "#ff7f00",
    "#8c510a",
    "#666666",
    "#b8e186",
)
#: Colour of the no-fly zones.
NO_FLY_COLOR = "#b2182b"
#: Grids with more cells than this are drawn as one image instead of one polygon per cell.
MAX_CELL_POLYGONS = 20_000
_CELLS = ("auto", "polygons", "image")
_LANE = 0.15  # a leg is drawn this many cells to the right of its direction
_DECIMALS = 6  # lon/lat decimals written (about 0.1 m)
_LEAFLET = ("covplan", "data", "js", "leaflet")


# --------------------------------------------------------------------------- offline assets
@functools.cache
def _leaflet_assets() -> tuple[str, str]:
    """Leaflet's JavaScript and CSS, ready to inline (the CSS images as data URIs)."""
    root = resources.files(_LEAFLET[0]).joinpath(*_LEAFLET[1:])
    js = root.joinpath("leaflet.js").read_text(encoding="utf-8")
    js = re.sub(r"^//# sourceMappingURL=.*$", "", js, flags=re.MULTILINE)
    css = root.joinpath("leaflet.css").read_text(encoding="utf-8")

    def data_uri(match: re.Match[str]) -> str:
        png = root.joinpath("images", match.group(1)).read_bytes()
        return f"url(data:image/png;base64,{base64.b64encode(png).decode('ascii')})"

    css = re.sub(r"url\(images/([\w.-]+\.png)\)", data_uri, css)
    return js, css


def _offline_map(G: nx.Graph, *, tiles: str | None, attr: str | None) -> folium.Map:
    """A folium Map with Leaflet inlined and none of folium's CDN resources."""
    import folium

    crs = "Simple" if G.graph.get("crs") is None else "EPSG3857"
    if tiles is not None and crs == "Simple":
        msg = (
            f"explore: tiles={tiles!r} needs a georeferenced grid, but G.graph['crs'] is None; "
            "build the grid from a boundary (covplan.grid_from_boundary) or leave tiles=None"
        )
        raise CovplanInputError(msg)
    m = folium.Map(
        tiles=None, crs=crs, control_scale=crs != "Simple", prefer_canvas=False, zoom_snap=0.25
    )
    m.default_js = []
    m.default_css = []
    m.glyphicons_css = ""  # Bootstrap 3's icon font, linked from a CDN; covplan draws no icons
    js, css = _leaflet_assets()
    header = m.get_root().header  # type: ignore[attr-defined]
    header.add_child(folium.Element(f"<style>{css}</style>"), name="leaflet_css")
    header.add_child(folium.Element(f"<script>{js}</script>"), name="leaflet")
    header.add_child(
        folium.Element(
            f"<style>.leaflet-container {{ background: {_plot().NO_DATA_COLOR}; }} "
            ".covplan-cells { image-rendering: pixelated; } "
            ".covplan-cell { shape-rendering: crispEdges; }</style>"
        ),
        name="covplan_background",
    )
    if tiles is not None:
        folium.TileLayer(tiles, attr=attr, name="tiles").add_to(m)
    return m


def save_map(m: folium.Map, path: str | Path) -> Path:
    """Write a map made by :func:`explore` to an HTML file, atomically.

    Parameters
    ----------
    m
        The map (any folium element with a root figure).
    path
        The ``.html`` file to write; its directory must exist.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    CovplanInputError
        ``m`` is not a folium map, or the directory of ``path`` does not exist.

    Examples
    --------
    >>> import tempfile
    >>> from covplan.grid import grid_from_dims
    >>> out = Path(tempfile.mkdtemp()) / "map.html"
    >>> save_map(explore(grid_from_dims(3, 3)), out).read_text()[:15]
    '<!DOCTYPE html>'
    """
    if not hasattr(m, "get_root"):
        msg = f"save_map: expected a folium Map (from covplan.explore), got {type(m).__name__}"
        raise CovplanInputError(msg)
    from covplan._files import atomic_write

    path = Path(path)
    atomic_write(path, m.get_root().render())
    return path


# --------------------------------------------------------------------------- coordinates
class _Placer:
    """Grid coordinates -> map coordinates (lon/lat, or grid units on a plain CRS)."""

    def __init__(self, G: nx.Graph) -> None:
        self.crs = G.graph.get("crs")
        self._to_lonlat = None
        self._to_merc = None
        if self.crs is not None:
            self._to_lonlat = pyproj.Transformer.from_crs(self.crs, "EPSG:4326", always_xy=True)
            self._to_merc = pyproj.Transformer.from_crs(self.crs, "EPSG:3857", always_xy=True)

    def lonlat(self, xs: np.ndarray, ys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self._to_lonlat is None:
            return np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)
        lon, lat = self._to_lonlat.transform(xs, ys)
        return np.asarray(lon, dtype=float), np.asarray(lat, dtype=float)

    def screen(self, xs: np.ndarray, ys: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Coordinates in which the map is linear (Web Mercator metres)."""
        if self._to_merc is None:
            return np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)
        mx, my = self._to_merc.transform(xs, ys)
        return np.asarray(mx, dtype=float), np.asarray(my, dtype=float)

    def frame_crs(self) -> Any:
        return None if self.crs is None else "EPSG:4326"


def _latlngs(lon: np.ndarray, lat: np.ndarray) -> list[list[float]]:
    return np.round(np.column_stack([lat, lon]), _DECIMALS).tolist()


def _as_frame(G: nx.Graph, obj: Any, what: str, *, text: str) -> gpd.GeoDataFrame:
    """Zones or an outline as a GeoDataFrame in the map's CRS.

    A shapely geometry (or WKT when ``text="wkt"``, a file when
    ``text="path"``) is taken to be in G's CRS; a frame without CRS too.
    """
    grid_crs = G.graph.get("crs")
    if isinstance(obj, str) and text == "wkt":
        try:
            obj = shapely.from_wkt(obj)
        except shapely.errors.GEOSException as exc:
            msg = (
                f"{what} is a string that is not WKT ({obj[:60]!r}...); store a shapely "
                "geometry, its WKT or a GeoDataFrame (as covplan.restrict does)"
            )
            raise CovplanInputError(msg) from exc
    elif isinstance(obj, str | Path) and text == "path":
        obj = read_boundary(obj)
    if isinstance(obj, BaseGeometry):
        obj = gpd.GeoDataFrame(geometry=[obj], crs=grid_crs)
    elif isinstance(obj, gpd.GeoSeries):
        obj = gpd.GeoDataFrame(geometry=obj)
    elif isinstance(obj, Sequence) and obj and all(isinstance(g, BaseGeometry) for g in obj):
        obj = gpd.GeoDataFrame(geometry=list(obj), crs=grid_crs)
    if not isinstance(obj, gpd.GeoDataFrame):
        kinds = "a shapely geometry, its WKT or a GeoDataFrame" if text == "wkt" else (
            "a GeoDataFrame/GeoSeries, a shapely geometry (in G's CRS) or a file path"
        )  # fmt: skip
        msg = f"{what} of type {type(obj).__name__} cannot be drawn; pass {kinds}"
        raise CovplanInputError(msg)
    frame = obj[obj.geometry.notna() & ~obj.geometry.is_empty]
    if frame.crs is None:
        frame = frame.set_crs(grid_crs, allow_override=True) if grid_crs is not None else frame
    elif grid_crs is None:
        msg = (
            f"{what} has a CRS ({frame.crs}) but the grid has none, so it cannot be placed; "
            "pass geometries in grid units"
        )
        raise CovplanInputError(msg)
    if grid_crs is not None:
        frame = frame.to_crs("EPSG:4326")
    keep = [c for c in frame.columns if c == frame.geometry.name or _plain(frame[c])]
    return frame[keep]


def _geojson(frame: gpd.GeoDataFrame) -> dict[str, Any]:
    """A frame as a GeoJSON dict (as is: folium would reproject a frame, and fails without CRS)."""
    return json.loads(frame.to_json(drop_id=True))


def _plain(col: Any) -> bool:
    """A column that GeoJSON holds as it is (numbers, booleans, text)."""
    if col.dtype.kind in "biuf" or pd.api.types.is_string_dtype(col.dtype):
        return True
    return col.dtype == object and bool(col.map(type).eq(str).all())


# --------------------------------------------------------------------------- cells
def _colors(values: np.ndarray, cmap: str | None) -> tuple[np.ndarray, list[tuple[str, str]]]:
    """RGBA (0..1) for each value, and the legend entries (label, hex colour)."""
    plot = _plot()
    finite = values[np.isfinite(values)]
    if finite.size and bool(np.isin(np.unique(finite), PAPER_LEVELS).all()):
        cm, norm = plot.class_colormap()
        legend = [
            (f"{plot.CLASS_NAMES[v]} ({v:g})", plot.CLASS_COLORS[v]) for v in reversed(PAPER_LEVELS)
        ]
        return cm(norm(np.ma.masked_invalid(values))), legend
    cmp = matplotlib.colormaps[cmap or plot.CONTINUOUS_CMAP].with_extremes(bad=(0.0, 0.0, 0.0, 0.0))
    vmax = float(finite.max()) if finite.size else 1.0
    linear = mcolors.Normalize(vmin=0.0, vmax=vmax if vmax > 0 else 1.0)
    legend = [
        (f"{v:.3g}", mcolors.to_hex(cmp(linear(v)))) for v in np.linspace(vmax, 0.0, 5)
    ]  # fmt: skip
    return cmp(linear(np.ma.masked_invalid(values))), legend


def _cell_polygons(G: nx.Graph, place: _Placer, rgba: np.ndarray, opacity: float) -> Any:
    import folium

    nodes = sorted(G.nodes)
    size = float(G.graph["cell_size"])
    xs, ys = walk_coordinates(G, nodes, crs=None)
    h = size / 2.0
    cx = np.column_stack([xs - h, xs + h, xs + h, xs - h, xs - h])
    cy = np.column_stack([ys - h, ys - h, ys + h, ys + h, ys - h])
    lon, lat = place.lonlat(cx.ravel(), cy.ravel())
    ring = np.round(np.stack([lon, lat], axis=1), _DECIMALS).reshape(len(nodes), 5, 2).tolist()
    data = G.nodes
    features = []
    for k, n in enumerate(nodes):
        r, c = n
        features.append(
            {
                "type": "Feature",
                "geometry": {"type": "Polygon", "coordinates": [ring[k]]},
                "properties": {
                    "cell": f"({r}, {c})",
                    "importance": float(data[n].get("importance", 0.0)),
                    "style": {"fillColor": mcolors.to_hex(rgba[r, c])},
                },
            }
        )
    return folium.GeoJson(
        {"type": "FeatureCollection", "features": features},
        name="importance",
        style={"stroke": False, "fillOpacity": opacity, "className": "covplan-cell"},
        tooltip=folium.GeoJsonTooltip(fields=["cell", "importance"]),
    )


def _grid_outline(G: nx.Graph, k: int = 65) -> tuple[np.ndarray, np.ndarray]:
    """The raster extent of the grid, ``k`` points a side, in G's coordinates."""
    size, x0, y0, (rows, cols) = _require_grid(G, "explore")
    xs = np.linspace(x0, x0 + cols * size, k)
    ys = np.linspace(y0 - rows * size, y0, k)
    ex = np.r_[xs, xs, np.full(k, xs[0]), np.full(k, xs[-1])]
    ey = np.r_[np.full(k, ys[0]), np.full(k, ys[-1]), ys, ys]
    return ex, ey


def _cell_image(G: nx.Graph, place: _Placer, rgba: np.ndarray, opacity: float) -> Any:
    """The cells as one image, resampled (nearest cell) onto the map's projection."""
    import folium

    size, x0, y0, (rows, cols) = _require_grid(G, "explore")
    ex, ey = _grid_outline(G)
    mx, my = place.screen(ex, ey)
    w_px = int(min(2048, max(64, 2 * cols)))
    h_px = int(min(2048, max(64, 2 * rows)))
    gx = np.linspace(mx.min(), mx.max(), w_px + 1)
    gy = np.linspace(my.max(), my.min(), h_px + 1)
    px, py = np.meshgrid((gx[:-1] + gx[1:]) / 2, (gy[:-1] + gy[1:]) / 2)
    if place.crs is not None:
        back = pyproj.Transformer.from_crs("EPSG:3857", place.crs, always_xy=True)
        px, py = back.transform(px, py)
    col = np.floor((np.asarray(px) - x0) / size).astype(np.int64)
    row = np.floor((y0 - np.asarray(py)) / size).astype(np.int64)
    ok = (row >= 0) & (row < rows) & (col >= 0) & (col < cols)
    img = np.zeros((h_px, w_px, 4))
    img[ok] = rgba[row[ok], col[ok]]
    lon, lat = place.lonlat(ex, ey)
    if place.crs is not None:  # the image spans the Mercator box of the grid
        to_ll = pyproj.Transformer.from_crs("EPSG:3857", "EPSG:4326", always_xy=True)
        lon, lat = to_ll.transform([mx.min(), mx.max()], [my.min(), my.max()])
    bounds = [[float(np.min(lat)), float(np.min(lon))], [float(np.max(lat)), float(np.max(lon))]]
    return folium.raster_layers.ImageOverlay(
        np.round(img * 255.0).astype(np.uint8),
        bounds=bounds,
        name="importance",
        opacity=opacity,
        interactive=False,
        class_name="covplan-cells",
    )


# --------------------------------------------------------------------------- plans
def _fleet_plans(plan: Plan | None, fleet: Any) -> list[Plan]:
    if fleet is None:
        return [] if plan is None else [plan]
    if plan is not None:
        msg = "explore: pass either plan= (one plan) or fleet= (several), not both"
        raise CovplanInputError(msg)
    plans = getattr(fleet, "plans", fleet)
    if isinstance(plans, Plan) or not isinstance(plans, Sequence):
        msg = (
            f"explore: fleet= must be a FleetPlan (with .plans) or a list of Plans, "
            f"got {type(fleet).__name__}; for one plan pass plan="
        )
        raise CovplanInputError(msg)
    return list(plans)


def _walk_colors(color: Any, n: int) -> list[tuple[str, str]] | None:
    """(outbound, return) colour of each of ``n`` plans; None for plot_plan's two colours."""
    if color is None:
        if n == 1:
            return None
        return [(c, c) for c in _cycle(FLEET_COLORS, n)]
    given = [color] if isinstance(color, str) else list(color)
    for c in given:
        if not mcolors.is_color_like(c):
            msg = f"explore: color={c!r} is not a colour; pass e.g. 'magenta' or '#ff00ff'"
            raise CovplanInputError(msg)
    if not given:
        msg = "explore: color= is an empty list; pass one colour per plan, or None"
        raise CovplanInputError(msg)
    return [(mcolors.to_hex(c), mcolors.to_hex(c)) for c in _cycle(given, n)]


def _cycle(items: Sequence[str], n: int) -> list[str]:
    """``n`` items, cycling through ``items``."""
    return [items[i % len(items)] for i in range(n)]


def _arrow_icon(angle: float, color: str, size: int) -> Any:
    import folium

    half = size // 2
    svg = (
        f'<svg width="{size}" height="{size}" viewBox="0 0 10 10" '
        f'style="transform: rotate({angle:.1f}deg); display: block">'
        f'<polygon points="0,0.8 10,5 0,9.2 2.6,5" fill="{color}"/></svg>'
    )
    return folium.DivIcon(html=svg, icon_size=(size, size), icon_anchor=(half, half))


def _draw_plan(
    G: nx.Graph,
    plan: Plan,
    place: _Placer,
    group: Any,
    *,
    label: str,
    colors: tuple[str, str],
    dashed_return: bool,
    max_arrows: int,
) -> None:
    import folium

    cell = float(G.graph.get("cell_size") or 1.0)
    xs, ys = walk_coordinates(G, plan.walk, crs=None)
    legs = plan_to_gdf(G, plan, crs=None, kind="legs")
    for leg in legs.itertuples(index=False):
        part = slice(leg.start_order, leg.end_order + 1)
        ox, oy = _plot()._offset_right(xs[part], ys[part], _LANE * cell)
        color = colors[0] if leg.leg == "outbound" else colors[1]
        lon, lat = place.lonlat(ox, oy)
        tip = (
            f"{label}: {leg.leg}, {leg.moves} moves, energy {leg.energy:.4g}, "
            f"battery {leg.battery_start:.4g} → {leg.battery_end:.4g}, reward {leg.reward:.4g}"
        )
        folium.PolyLine(
            _latlngs(lon, lat),
            color=color,
            weight=3,
            opacity=1.0,
            dash_array="8 5" if dashed_return and leg.leg == "return" else None,
            tooltip=tip,
        ).add_to(group)
        moves = len(ox) - 1
        if moves < 1 or max_arrows < 1:
            continue
        share = max(1, round(max_arrows * moves / max(len(xs) - 1, 1)))
        picks = np.unique(np.linspace(0, moves - 1, min(moves, share)).round().astype(int))
        mx, my = place.screen(ox, oy)
        midx, midy = (ox[picks] + ox[picks + 1]) / 2, (oy[picks] + oy[picks + 1]) / 2
        alon, alat = place.lonlat(midx, midy)
        angles = np.degrees(np.arctan2(-(my[picks + 1] - my[picks]), mx[picks + 1] - mx[picks]))
        for a_lat, a_lon, ang in zip(alat, alon, angles, strict=True):
            folium.Marker(
                [round(float(a_lat), _DECIMALS), round(float(a_lon), _DECIMALS)],
                icon=_arrow_icon(float(ang), color, 12),
                interactive=False,
            ).add_to(group)
    waypoints = plan_to_gdf(G, plan, crs=place.frame_crs())
    targets = waypoints[waypoints["target"]].copy()
    if len(targets):
        targets.insert(0, "target_no", np.arange(1, len(targets) + 1))
        fields = ["target_no", "order", "cell", "importance", "energy_used", "battery_left"]
        aliases = ["target", "walk position", "cell", "importance", "energy used", "battery left"]
        folium.GeoJson(
            _geojson(targets[[*fields, "geometry"]]),
            name=f"{label}: targets",
            control=False,  # switched with its plan's layer
            marker=folium.CircleMarker(
                radius=5,
                color=colors[0],
                weight=2,
                fill=True,
                fill_color="#ffffff",
                fill_opacity=1.0,
            ),
            popup=folium.GeoJsonPopup(fields=fields, aliases=aliases),
            tooltip=folium.GeoJsonTooltip(fields=["target_no"], aliases=[label + ", target"]),
        ).add_to(group)


def _base_marker(
    G: nx.Graph, base: Hashable, place: _Placer, label: str, what: str = "base"
) -> Any:
    """A white square at a base (``what="end"``: a white diamond at a one-way flight's end)."""
    import folium

    bx, by = walk_coordinates(G, [base], crs=None)
    lon, lat = place.lonlat(bx, by)
    turn = " transform: rotate(45deg);" if what == "end" else ""
    html = (
        '<div style="width: 14px; height: 14px; background: #ffffff; '
        f'border: 2.5px solid #000000; box-sizing: border-box;{turn}"></div>'
    )
    return folium.Marker(
        [round(float(lat[0]), _DECIMALS), round(float(lon[0]), _DECIMALS)],
        icon=folium.DivIcon(html=html, icon_size=(14, 14), icon_anchor=(7, 7)),
        tooltip=f"{what} {base} ({label})",
    )


def _legend(entries: list[tuple[str, str]], plans: list[tuple[str, str]]) -> str:
    rows = "".join(
        f'<div><span style="display:inline-block;width:12px;height:12px;background:{c};'
        f'margin-right:5px;vertical-align:middle"></span>{text}</div>'
        for text, c in entries
    )
    rows += "".join(
        f'<div><span style="display:inline-block;width:16px;height:3px;background:{c};'
        f'margin-right:5px;vertical-align:middle"></span>{text}</div>'
        for text, c in plans
    )
    return (
        '<div class="covplan-legend" style="position: absolute; bottom: 26px; right: 10px; '
        "z-index: 1000; background: rgba(255,255,255,0.9); padding: 6px 8px; "
        'font: 12px sans-serif; border-radius: 4px; box-shadow: 0 1px 4px rgba(0,0,0,0.3)">'
        f"<b>importance</b>{rows}</div>"
    )


# --------------------------------------------------------------------------- explore
def explore(
    G: nx.Graph,
    plan: Plan | None = None,
    *,
    fleet: Any = None,
    boundary: Any = None,
    color: str | Sequence[str] | None = None,
    cmap: str | None = None,
    cells: str = "auto",
    opacity: float = 0.75,
    max_arrows: int = 80,
    tiles: str | None = None,
    attr: str | None = None,
    legend: bool = True,
) -> folium.Map:
    """An interactive map of a grid's importance and its plan(s), for Jupyter or a browser.

    Parameters
    ----------
    G
        A covplan grid graph (``cell_size``, ``origin``, ``shape``; nodes
        with ``x``, ``y``, ``importance``). A grid with a CRS is drawn on a
        Web Mercator map in lon/lat; one without (e.g.
        :func:`~covplan.grid.grid_from_dims`) on a plain plane in grid units.
    plan
        A :class:`~covplan.plan.Plan` on ``G`` to draw.
    fleet
        Several plans instead of ``plan``: an object with ``.plans`` (a
        fleet plan) or a list of Plans, one colour each (:data:`FLEET_COLORS`).
    boundary
        An outline drawn under the cells as the basemap (land in a pale
        fill, the outline dark): a GeoDataFrame/GeoSeries, a file path, or a
        shapely geometry in G's CRS.
    color
        The colour of the walk (every plan), or one colour per plan. With
        ``None`` a single plan is drawn as :func:`~covplan.plot.plot_plan`
        draws it (outbound black, return purple); with a colour given, or for
        a fleet, a plan's return leg is dashed.
    cmap
        Colour map for importance that is not the paper's classes
        (``"viridis"``), as for :func:`~covplan.plot.plot_importance`.
    cells
        ``"polygons"``: one polygon per cell with a tooltip (cell,
        importance); ``"image"``: one picture of the grid, resampled onto the
        map's projection (for grids of hundreds of thousands of cells);
        ``"auto"``: polygons up to :data:`MAX_CELL_POLYGONS` cells.
    opacity
        Opacity of the cells, 0 to 1.
    max_arrows
        At most this many arrowheads per plan, spread along its walk (one per
        move on short walks).
    tiles, attr
        A tile layer to put under everything (a URL template such as
        ``"https://tile.example.org/{z}/{x}/{y}.png"`` with its attribution
        ``attr``, or a folium/xyzservices name). The default ``None`` uses no
        tile server, so the page needs no network.
    legend
        Draw the importance legend (and the plans' colours) in a corner.

    Returns
    -------
    folium.Map
        Shown inline in Jupyter; ``save_map(m, "map.html")`` (or
        ``m.save("map.html")``) writes a self-contained page. Layers (cells,
        zones, one per plan) can be switched in the layer control.

    Raises
    ------
    CovplanInputError
        A plan's walk is not on ``G`` (``WalkError``), both ``plan`` and
        ``fleet`` are given, a colour or option is invalid, the no-fly zones
        cannot be read, or ``tiles`` is given for a grid without CRS.
    GraphSchemaError
        G is not a covplan grid.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> from covplan.importance import set_importance
    >>> from covplan.plan import make_plan
    >>> G = set_importance(grid_from_dims(2, 3), [[0, 1, 10], [1, 100, 0]])
    >>> walk = [(1, 0), (1, 1), (0, 1), (0, 2), (0, 1), (0, 0), (1, 0)]
    >>> p = make_plan(G, walk, battery=8, method="manual", targets=[(0, 2)])
    >>> m = explore(G, p)
    >>> type(m).__name__
    'Map'
    >>> "cdn." in m.get_root().render()
    False
    """
    import folium

    _require_grid(G, "explore")
    if cells not in _CELLS:
        msg = f"explore: cells={cells!r} must be 'auto', 'polygons' or 'image'"
        raise CovplanInputError(msg)
    if not (isinstance(opacity, int | float) and 0.0 <= opacity <= 1.0):
        msg = f"explore: opacity={opacity!r} must be a number from 0 to 1"
        raise CovplanInputError(msg)
    if isinstance(max_arrows, bool) or not isinstance(max_arrows, int) or max_arrows < 0:
        msg = f"explore: max_arrows={max_arrows!r} must be a whole number >= 0"
        raise CovplanInputError(msg)
    plans = _fleet_plans(plan, fleet)
    for i, p in enumerate(plans):
        _check_plan(G, p, "explore" if len(plans) == 1 else f"explore: fleet plan {i}")
    pair_colors = _walk_colors(color, max(len(plans), 1))

    m = _offline_map(G, tiles=tiles, attr=attr)
    place = _Placer(G)

    if boundary is not None:
        land = _as_frame(G, boundary, "boundary", text="path")
        folium.map.CustomPane("basemap", z_index=350).add_to(m)  # under the cells' pane (400)
        folium.GeoJson(
            _geojson(land),
            name="boundary",
            style={
                "color": _plot().BOUNDARY_COLOR,
                "weight": 1.2,
                "fillColor": "#f4f1ea",
                "fillOpacity": 1.0,
            },
            interactive=False,
            pane="basemap",
        ).add_to(m)

    values = importance_array(G)
    rgba, entries = _colors(values, cmap)
    n_cells = G.number_of_nodes()
    mode = cells if cells != "auto" else ("polygons" if n_cells <= MAX_CELL_POLYGONS else "image")
    layer = (_cell_polygons if mode == "polygons" else _cell_image)(G, place, rgba, opacity)
    layer.add_to(m)

    zones = G.graph.get("no_fly")
    if isinstance(zones, list) and zones and all(isinstance(z, dict) for z in zones):
        from covplan.airspace import no_fly_zones

        zones = no_fly_zones(G)  # the records covplan.restrict keeps
    if zones is not None:
        frame = _as_frame(G, zones, "G.graph['no_fly']", text="wkt")
        fields = [c for c in ("name", "kind") if c in frame.columns]
        folium.GeoJson(
            _geojson(frame),
            name="no-fly zones",
            style={
                "color": NO_FLY_COLOR,
                "weight": 2,
                "dashArray": "6 4",
                "fillColor": NO_FLY_COLOR,
                "fillOpacity": 0.3,
            },
            tooltip=folium.GeoJsonTooltip(fields=fields) if fields else "no-fly zone",
        ).add_to(m)

    plan_legend: list[tuple[str, str]] = []
    bases: dict[Hashable, str] = {}
    for i, p in enumerate(plans):
        label = p.method if len(plans) == 1 else f"plan {i + 1} ({p.method})"
        pair = (
            pair_colors[i]
            if pair_colors is not None
            else (_plot().OUTBOUND_COLOR, _plot().RETURN_COLOR)
        )
        group = folium.FeatureGroup(name=str(label)).add_to(m)
        _draw_plan(G, p, place, group, label=str(label), colors=pair,
                   dashed_return=pair_colors is not None, max_arrows=max_arrows)  # fmt: skip
        if pair_colors is None:
            plan_legend += [("outbound", pair[0]), ("return", pair[1])]
        else:
            plan_legend.append((str(label), pair[0]))
        bases.setdefault(p.base, str(label))
        if not p.closed:  # a one-way flight: where it lands
            _base_marker(G, p.end, place, str(label), "end").add_to(m)
    for base, label in bases.items():
        _base_marker(G, base, place, label).add_to(m)

    folium.LayerControl(collapsed=True).add_to(m)
    if legend:
        m.get_root().html.add_child(folium.Element(_legend(entries, plan_legend)))  # type: ignore[attr-defined]
    lon, lat = place.lonlat(*_grid_outline(G))
    m.fit_bounds([[float(lat.min()), float(lon.min())], [float(lat.max()), float(lon.max())]])
    return m
