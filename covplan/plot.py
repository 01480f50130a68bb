"""The paper's figures over the real map (matplotlib).

* :func:`plot_importance` — the importance map, coloured by class as in the
  paper (blue zero, green low, yellow medium, red high), with the island
  outline;
* :func:`plot_plan` — the trajectory figure: base, targets, the outbound leg
  in black and the return leg in purple, with arrowheads;
* :func:`plot_candidates` — the next best targets of one step with their
  outgoing and instantaneous return paths (the paper's Fig. 4b);
* :func:`plot_battery_sweep` — total score against starting battery, one line
  per map and base (the paper's Fig. 7);
* :func:`plot_wind` — the wind over the map (a quiver, subsampled).

Every function takes ``ax=None`` (a new figure) or an existing Axes, returns
``(fig, ax)`` and never calls :func:`matplotlib.pyplot.show`. The importance
is drawn as one raster image over the grid's extent (cells that are not nodes
are transparent), so a million-cell grid draws as fast as a small one. For a
projected grid the axes are in kilometres.

Artists carry a ``gid`` so they can be found again: ``"importance"`` (the
image), ``"boundary"`` (the outline), ``"outbound"`` and ``"return"`` (the
arrows, one per move), ``"base"`` and ``"targets"`` (the markers), ``"wind"``
and ``"wind-key"`` (the wind's arrows and their scale), ``"no_fly"`` (the no-fly
zones of a restricted grid, hatched).
"""

from __future__ import annotations

import itertools
import math
import os
from collections.abc import Sequence
from typing import Any, TypeAlias, cast

import geopandas as gpd
import matplotlib.colors as mcolors
import matplotlib.pyplot as plt
import matplotlib.transforms as mtransforms
import networkx as nx
import numpy as np
import shapely
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import PathPatch
from matplotlib.path import Path as MplPath
from shapely.geometry.base import BaseGeometry

from covplan._errors import CovplanInputError
from covplan._figures import crs_kind as _crs_kind
from covplan._figures import format_axes as _format_axes
from covplan._figures import new_ax
from covplan._plot_fleet import plot_fleet
from covplan._plot_sizing import plot_battery_sizing
from covplan._plot_sweep import plot_battery_sweep
from covplan._types import BoundaryLike, Node
from covplan._validate import check_int, check_number, did_you_mean
from covplan._wind_arrows import draw_wind, graph_wind
from covplan.airspace import no_fly_zones
from covplan.convert import _check_plan, walk_coordinates
from covplan.grid import _require_grid, read_boundary
from covplan.importance import PAPER_LEVELS, importance_array
from covplan.plan import Plan
from covplan.wind import wind_field

__all__ = [
    "CLASS_COLORS",
    "OUTBOUND_COLOR",
    "RETURN_COLOR",
    "class_colormap",
    "plot_battery_sizing",
    "plot_battery_sweep",
    "plot_candidates",
    "plot_fleet",
    "plot_importance",
    "plot_plan",
    "plot_wind",
]

#: The paper's class colours: importance -> colour.
CLASS_COLORS: dict[float, str] = {
    0.0: "#2166ac",  # blue: zero
    1.0: "#1a9850",  # green: low
    10.0: "#fee034",  # yellow: medium
    100.0: "#d7191c",  # red: high
}
#: Names of the classes, for the colour bar.
CLASS_NAMES: dict[float, str] = {0.0: "zero", 1.0: "low", 10.0: "medium", 100.0: "high"}
#: Colour of the outbound leg (the paper's black) and of the return leg (purple).
OUTBOUND_COLOR = "black"
RETURN_COLOR = "#7b2fbf"
#: Colour map for importance that is not the paper's four classes.
CONTINUOUS_CMAP = "viridis"
#: Background of cells that are not nodes (e.g. the ocean).
NO_DATA_COLOR = "#e9eef2"
BOUNDARY_COLOR = "#303030"
#: Edge and hatch colour of the no-fly zones.
NO_FLY_COLOR = "#8b0000"

BoundaryArg: TypeAlias = BoundaryLike | None


# --------------------------------------------------------------------------- helpers
def class_colormap() -> tuple[mcolors.Colormap, mcolors.BoundaryNorm]:
    """The paper's four-class colour map and its norm (0 / 1 / 10 / 100).

    Returns
    -------
    tuple
        ``(cmap, norm)``: a :class:`~matplotlib.colors.ListedColormap` (NaN
        transparent) and the :class:`~matplotlib.colors.BoundaryNorm` of the classes.

    Examples
    --------
    >>> cmap, norm = class_colormap()
    >>> [mcolors.to_hex(cmap(norm(v))) for v in (0, 1, 10, 100)]
    ['#2166ac', '#1a9850', '#fee034', '#d7191c']
    """
    cmap = mcolors.ListedColormap(
        [CLASS_COLORS[v] for v in PAPER_LEVELS], name="covplan-classes"
    ).with_extremes(bad=(0.0, 0.0, 0.0, 0.0))
    norm = mcolors.BoundaryNorm([-0.5, 0.5, 5.0, 50.0, 150.0], cmap.N)
    return cmap, norm


def _extent(G: nx.Graph) -> tuple[float, float, float, float]:
    size, x0, y0, (rows, cols) = _require_grid(G, "plotting")
    return x0, x0 + cols * size, y0 - rows * size, y0


def _boundary_lines(G: nx.Graph, boundary: BoundaryArg) -> list[np.ndarray]:
    """The outline rings of ``boundary`` in G's CRS, as coordinate arrays."""
    grid_crs = G.graph.get("crs")
    if isinstance(boundary, BaseGeometry):
        geoms = [boundary]
    else:
        gdf = read_boundary(boundary) if isinstance(boundary, str | os.PathLike) else boundary
        if not isinstance(gdf, gpd.GeoDataFrame | gpd.GeoSeries):
            msg = (
                f"boundary of type {type(boundary).__name__} cannot be drawn; pass a "
                "GeoDataFrame/GeoSeries, a shapely geometry (in G's CRS) or a file path"
            )
            raise CovplanInputError(msg)
        if gdf.crs is not None and grid_crs is not None:
            gdf = gdf.to_crs(grid_crs)
        elif gdf.crs is not None and grid_crs is None:
            msg = (
                "the grid has no CRS, so a boundary with a CRS cannot be placed on it; "
                "pass a shapely geometry in grid units instead"
            )
            raise CovplanInputError(msg)
        geoms = [g for g in gdf.geometry if g is not None and not g.is_empty]
    lines: list[np.ndarray] = []
    for geom in geoms:
        edge = geom.boundary if geom.geom_type in ("Polygon", "MultiPolygon") else geom
        for part in shapely.get_parts(edge):
            if part.geom_type in ("LineString", "LinearRing"):
                lines.append(np.asarray(part.coords)[:, :2])
            else:
                for sub in getattr(part, "geoms", []):
                    lines.append(np.asarray(sub.coords)[:, :2])
    return lines


def _colormap(cmap: str | mcolors.Colormap) -> mcolors.Colormap:
    """A matplotlib colour map by name (or itself), or a CovplanInputError with a hint."""
    if isinstance(cmap, mcolors.Colormap):
        return cmap
    names = list(plt.colormaps())
    if not isinstance(cmap, str) or cmap not in names:
        msg = (
            f"cmap={cmap!r} is not a matplotlib colour map; pass a name from "
            f"matplotlib.pyplot.colormaps() such as 'viridis'{did_you_mean(str(cmap), names)}"
        )
        raise CovplanInputError(msg)
    return plt.get_cmap(cmap)


def _cell_scale(G: nx.Graph) -> float:
    size = G.graph.get("cell_size")
    if size:
        return float(size)
    lengths = [d.get("length", 1.0) for _, _, d in G.edges(data=True)]
    return float(np.median(lengths)) if lengths else 1.0


def _xy(G: nx.Graph, nodes: Sequence[Node]) -> tuple[np.ndarray, np.ndarray]:
    return walk_coordinates(G, nodes, crs=None)


def _offset_right(xs: np.ndarray, ys: np.ndarray, d: float) -> tuple[np.ndarray, np.ndarray]:
    """A polyline shifted ``d`` to the right of its direction (mitred corners).

    A path and the same cells flown back then lie side by side instead of on
    top of each other.
    """
    if len(xs) < 2:
        return xs, ys
    dx, dy = np.diff(xs), np.diff(ys)
    length = np.hypot(dx, dy)
    length[length == 0] = 1.0
    nx_, ny_ = dy / length, -dx / length
    # normal of the segment before and after each vertex
    n1x, n1y = np.r_[nx_[:1], nx_], np.r_[ny_[:1], ny_]
    n2x, n2y = np.r_[nx_, nx_[-1:]], np.r_[ny_, ny_[-1:]]
    denom = 1.0 + n1x * n2x + n1y * n2y
    ok = denom > 1e-6
    safe = np.where(ok, denom, 1.0)
    mx = np.where(ok, (n1x + n2x) / safe, n1x)
    my = np.where(ok, (n1y + n2y) / safe, n1y)
    return xs + d * mx, ys + d * my


def _zoom_to(ax: Axes, G: nx.Graph, x: np.ndarray, y: np.ndarray, pad: float) -> None:
    """Limit the view to the points' bounding box plus a margin, inside the grid.

    The margin is ``pad`` or 6 % of the box's larger side, whichever is larger.
    """
    x_lo, x_hi, y_lo, y_hi = _extent(G)
    pad = max(pad, 0.06 * max(float(np.ptp(x)), float(np.ptp(y))))
    ax.set_xlim(max(x.min() - pad, x_lo), min(x.max() + pad, x_hi))
    ax.set_ylim(max(y.min() - pad, y_lo), min(y.max() + pad, y_hi))


def _method_name(plan: Plan) -> str:
    used = plan.info.get("auto") if plan.info else None
    return f"{plan.method} ({used})" if used and used != plan.method else str(plan.method)


def _moves(k: int) -> str:
    return f"{k} move" if k == 1 else f"{k} moves"


def _legend_below(ax: Axes, handles: list[Any], *, ncol: int) -> None:
    """A legend under the x-axis label, so it never hides the map.

    Anchored a fixed distance (in points) below the axes, whatever their size.
    """
    below = mtransforms.offset_copy(
        ax.transAxes, fig=cast(Figure, ax.figure), y=-34, units="points"
    )
    ax.legend(
        handles=handles,
        loc="upper center",
        bbox_to_anchor=(0.5, 0.0),
        bbox_transform=below,
        ncol=max(1, min(ncol, 4)),
        fontsize=8,
        frameon=False,
        handlelength=2.2,
        columnspacing=1.4,
    )


def _draw_no_fly(ax: Axes, G: nx.Graph) -> None:
    """The zones of ``G.graph["no_fly"]``, hatched, as one PathPatch (gid ``"no_fly"``)."""
    verts: list[np.ndarray] = []
    codes: list[np.ndarray] = []
    for poly in shapely.get_parts(no_fly_zones(G).geometry.values):
        if poly.geom_type != "Polygon":
            continue
        for ring in (poly.exterior, *poly.interiors):
            xy = np.asarray(ring.coords)[:, :2]
            code = np.full(len(xy), MplPath.LINETO, dtype=np.uint8)
            code[0], code[-1] = MplPath.MOVETO, MplPath.CLOSEPOLY
            verts.append(xy)
            codes.append(code)
    if not verts:
        return
    patch = PathPatch(MplPath(np.concatenate(verts), np.concatenate(codes)),
                      facecolor="none", edgecolor=NO_FLY_COLOR, hatch="////", lw=1.2,
                      zorder=1.5, label="no-fly zone")  # fmt: skip
    patch.set_gid("no_fly")
    ax.add_patch(patch)


# --------------------------------------------------------------------------- importance
def plot_importance(
    G: nx.Graph,
    *,
    ax: Axes | None = None,
    boundary: BoundaryArg = None,
    colorbar: bool = True,
    cmap: str | mcolors.Colormap | None = None,
    title: str | None = None,
    figsize: tuple[float, float] | None = None,
) -> tuple[Figure, Axes]:
    """Draw a grid's importance map, coloured by class as in the paper.

    The no-fly zones of a restricted grid (``G.graph["no_fly"]``, see
    :func:`covplan.restrict`) are drawn hatched, gid ``"no_fly"``.

    Parameters
    ----------
    G
        A covplan grid graph (graph attributes ``cell_size``, ``origin``,
        ``shape``; node attribute ``importance``).
    ax
        The Axes to draw on; a new figure when ``None``.
    boundary
        An outline to draw on top: a GeoDataFrame/GeoSeries (reprojected to
        G's CRS), a file path, or a shapely geometry in G's coordinates.
    colorbar
        Add a colour bar (class names for class data).
    cmap
        Colour map for non-class data (``"viridis"`` by default). When every
        value is one of the paper's classes 0 / 1 / 10 / 100 the class colours
        :data:`CLASS_COLORS` are used.
    title
        The Axes title (default: the grid's name and cell size).
    figsize
        Size of a new figure, inches; by default 7.5 inches wide and as tall
        as the grid's shape needs.

    Returns
    -------
    (matplotlib.figure.Figure, matplotlib.axes.Axes)
        The figure and the axes drawn on (the cells are gid ``"importance"``).

    Raises
    ------
    GraphSchemaError
        G is not a covplan grid (no ``cell_size``/``origin``/``shape``).

    Examples
    --------
    >>> from covplan.datasets import hawaii_grid, hawaii_boundary
    >>> G = hawaii_grid(10_000)
    >>> fig, ax = plot_importance(G, boundary=hawaii_boundary())
    >>> [im.get_gid() for im in ax.images]
    ['importance']
    >>> plt.close(fig)
    """
    extent = _extent(G)
    if figsize is None:
        aspect = (extent[3] - extent[2]) / max(extent[1] - extent[0], 1e-12)
        figsize = (7.5, float(np.clip(6.0 * aspect + 1.8, 3.5, 10.0)))
    fig, ax = new_ax(ax, figsize)
    arr = importance_array(G)
    finite = arr[np.isfinite(arr)]
    classes = finite.size > 0 and bool(np.isin(np.unique(finite), PAPER_LEVELS).all())
    cm: mcolors.Colormap
    norm: mcolors.Normalize
    if classes:
        cm, norm = class_colormap()
    else:
        cm = _colormap(cmap or CONTINUOUS_CMAP).with_extremes(bad=(0.0, 0.0, 0.0, 0.0))
        vmax = float(finite.max()) if finite.size else 1.0
        norm = mcolors.Normalize(vmin=0.0, vmax=vmax if vmax > 0 else 1.0)
    ax.set_facecolor(NO_DATA_COLOR)
    im = ax.imshow(
        np.ma.masked_invalid(arr),
        cmap=cm,
        norm=norm,
        extent=extent,
        origin="upper",
        interpolation="nearest",
        zorder=0,
    )
    im.set_gid("importance")
    if boundary is not None:
        lines = _boundary_lines(G, boundary)
        lc = LineCollection(lines, colors=BOUNDARY_COLOR, linewidths=1.0, zorder=2)
        lc.set_gid("boundary")
        ax.add_collection(lc)
    if G.graph.get("no_fly"):
        _draw_no_fly(ax, G)
    ax.set_xlim(extent[0], extent[1])
    ax.set_ylim(extent[2], extent[3])
    _format_axes(ax, G)
    if colorbar:
        if classes:
            cb = fig.colorbar(im, ax=ax, shrink=0.6, spacing="uniform")
            bounds = getattr(norm, "boundaries", [])
            cb.set_ticks([(a + b) / 2 for a, b in itertools.pairwise(bounds)])
            cb.set_ticklabels([f"{CLASS_NAMES[v]} ({v:g})" for v in PAPER_LEVELS])
            cb.set_label("importance class")
        else:
            cb = fig.colorbar(im, ax=ax, shrink=0.6)
            cb.set_label("importance")
        cb.ax.tick_params(labelsize=8)
    if title is None:
        size = G.graph.get("cell_size")
        name = G.graph.get("name", "grid")
        unit = " m" if _crs_kind(G) == "metres" else ""
        title = f"{name}: importance ({G.number_of_nodes()} cells of {size:g}{unit})"
    ax.set_title(title, fontsize=10)
    return fig, ax


# --------------------------------------------------------------------------- plans
def _arrows(
    ax: Axes,
    xs: np.ndarray,
    ys: np.ndarray,
    *,
    color: str,
    gid: str,
    cell: float,
    lane: float,
    width: float,
) -> Any:
    """One arrow per move ``i -> i+1``, shifted to the right of its direction.

    The shift (``lane`` cells) separates a move and its reverse, so a leg
    flown back along itself stays visible; arrows are shortened a little so
    consecutive heads do not touch.
    """
    dx, dy = np.diff(xs), np.diff(ys)
    length = np.hypot(dx, dy)
    safe = np.where(length > 0, length, 1.0)
    nx_, ny_ = dy / safe, -dx / safe  # unit normal to the right
    shift = lane * cell
    trim = 0.08
    x0 = xs[:-1] + trim * dx + nx_ * shift
    y0 = ys[:-1] + trim * dy + ny_ * shift
    q = ax.quiver(
        x0,
        y0,
        (1 - 2 * trim) * dx,
        (1 - 2 * trim) * dy,
        angles="xy",
        scale_units="xy",
        scale=1.0,
        units="xy",
        width=width,
        headwidth=3.2,
        headlength=3.2,
        headaxislength=2.8,
        minlength=0.0,
        color=color,
        zorder=3,
    )
    q.set_gid(gid)
    return q


def _leg_line(
    ax: Axes, xs: np.ndarray, ys: np.ndarray, *, color: str, gid: str, offset: float
) -> LineCollection:
    """A leg as one line segment per move, shifted right, with a dozen arrowheads.

    For fine grids, where one arrow per cell would be smaller than a pixel.
    """
    px, py = _offset_right(xs, ys, offset)
    pts = np.column_stack([px, py])
    segs = np.stack([pts[:-1], pts[1:]], axis=1)
    lc = LineCollection(list(segs), colors=color, linewidths=1.7, zorder=3, capstyle="round")
    lc.set_gid(gid)
    ax.add_collection(lc)
    n = len(segs)
    every = max(1, math.ceil(n / 12))
    for i in range(every // 2, n, every):
        head = ax.annotate(
            "",
            xy=(px[i + 1], py[i + 1]),
            xytext=(px[i], py[i]),
            arrowprops={"arrowstyle": "-|>", "color": color, "lw": 0.8,
                        "mutation_scale": 13, "shrinkA": 0, "shrinkB": 0},
            zorder=3.5,
        )  # fmt: skip
        head.set_gid(f"{gid}-head")
    return lc


def plot_plan(
    G: nx.Graph,
    plan: Plan,
    *,
    ax: Axes | None = None,
    boundary: BoundaryArg = None,
    colorbar: bool = True,
    title: str | None = None,
    legend: bool = True,
    lane: float = 0.12,
    zoom: bool = False,
    arrows: str = "auto",
    wind: bool = False,
    figsize: tuple[float, float] | None = None,
) -> tuple[Figure, Axes]:
    """Draw a plan over the importance map (the paper's trajectory figure).

    The base is a white square (the end of a one-way flight a white
    diamond), the targets white dots, the outbound leg
    black arrows and the return leg purple arrows, one arrow (or, on fine
    grids, one line segment) per move, so their number equals the walk's
    moves. Each arrow is shifted
    slightly to the right of its direction (``lane``), so a cell pair flown
    both ways shows two arrows side by side.

    Parameters
    ----------
    G
        The grid the plan was made on.
    plan
        A :class:`~covplan.plan.Plan`.
    ax, boundary, colorbar
        As for :func:`plot_importance`.
    title
        The title; by default the method, battery, unspent energy J2, reward
        and the paper's score.
    legend
        Add a legend (legs, base, targets).
    lane
        Sideways shift of the arrows, in cells (0 for none).
    zoom
        Limit the view to the walk with a margin of two cells (``False``, the
        default, shows the whole grid).
    arrows
        ``"each"``: one arrow per move (a :class:`~matplotlib.quiver.Quiver`
        per leg); ``"line"``: one line segment per move (a
        :class:`~matplotlib.collections.LineCollection` per leg) with about a
        dozen arrowheads (gids ``"outbound-head"``, ``"return-head"``), for
        grids whose cells are too small on screen for an arrow each;
        ``"auto"`` (default): ``"line"`` when a cell is under 1/100 of the
        view.
    wind
        Draw the wind of a graph made by :func:`covplan.apply_energy` with
        ``wind=`` under the plan (as :func:`plot_wind` does).
    figsize
        Size of a new figure, inches (default: as for :func:`plot_importance`).

    Returns
    -------
    (matplotlib.figure.Figure, matplotlib.axes.Axes)
        The legs are artists with gids ``"outbound"`` and ``"return"`` (see
        ``arrows``), one arrow or segment per move; the markers :class:`Line2D` with gids
        ``"base"``, ``"targets"`` and, for a one-way plan, ``"end"``.

    Raises
    ------
    CovplanInputError
        ``plan`` is not a Plan; ``WalkError`` if its walk is not on ``G``.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> from covplan.importance import set_importance
    >>> from covplan.plan import make_plan
    >>> G = set_importance(grid_from_dims(2, 3), [[0, 1, 10], [1, 100, 0]])
    >>> walk = [(1, 0), (1, 1), (0, 1), (0, 2), (0, 1), (0, 0), (1, 0)]
    >>> p = make_plan(G, walk, battery=8, method="manual", targets=[(0, 2)])
    >>> fig, ax = plot_plan(G, p)
    >>> {q.get_gid(): q.N for q in ax.collections if q.get_gid() in ("outbound", "return")}
    {'outbound': 3, 'return': 3}
    >>> plt.close(fig)
    """
    _check_plan(G, plan, "plot_plan")
    lane = check_number(lane, "plot_plan: lane", meaning="sideways shift of the arrows, in cells")
    fig, ax = plot_importance(G, ax=ax, boundary=boundary, colorbar=colorbar, figsize=figsize)
    if wind:
        draw_wind(ax, G, graph_wind(G, "plot_plan"), arrows=20, color="#f4f4f4")
    xs, ys = _xy(G, plan.walk)
    cell = _cell_scale(G)
    if arrows not in ("auto", "each", "line"):
        msg = f"plot_plan: arrows={arrows!r} must be 'auto', 'each' or 'line'"
        raise CovplanInputError(msg)
    x_lo, x_hi, y_lo, y_hi = _extent(G)
    span = max(x_hi - x_lo, y_hi - y_lo)
    if zoom and len(xs) > 1:
        span = max(float(np.ptp(xs)), float(np.ptp(ys)), cell) + 4.0 * cell
    mode = arrows if arrows != "auto" else ("line" if cell < span / 100.0 else "each")
    split = len(plan.outbound) - 1
    legs = []
    if split > 0:
        legs.append((slice(0, split + 1), OUTBOUND_COLOR, "outbound"))
    if len(plan.walk) - 1 > split:
        legs.append((slice(split, None), RETURN_COLOR, "return"))
    for part, color, gid in legs:
        if mode == "each":
            _arrows(ax, xs[part], ys[part], color=color, gid=gid, cell=cell, lane=lane,
                    width=max(0.18 * cell, span / 400.0))  # fmt: skip
        else:
            _leg_line(ax, xs[part], ys[part], color=color, gid=gid,
                      offset=max(lane * cell, span / 350.0))  # fmt: skip
    if plan.targets:
        tx, ty = _xy(G, plan.targets)
        many = len(plan.targets) > 80  # keep the path visible under hundreds of dots
        (tl,) = ax.plot(tx, ty, ls="none", marker="o", ms=2.5 if many else 4.5, mfc="white",
                        mec="black", mew=0.3 if many else 0.6, zorder=2.5,
                        label=f"targets ({len(plan.targets)})")  # fmt: skip
        tl.set_gid("targets")
    (bl,) = ax.plot([xs[0]], [ys[0]], ls="none", marker="s", ms=11, mfc="white", mec="black",
                    mew=1.2, zorder=6, label="base")  # fmt: skip
    bl.set_gid("base")
    ends = []
    if not plan.closed:  # a one-way flight: where it lands
        (el,) = ax.plot([xs[-1]], [ys[-1]], ls="none", marker="D", ms=10, mfc="white",
                        mec="black", mew=1.2, zorder=6, label="end")  # fmt: skip
        el.set_gid("end")
        ends.append(el)
    if legend:
        handles: list[Any] = [
            Line2D([], [], color=OUTBOUND_COLOR, lw=2, marker=">", ms=6,
                   label=f"outbound ({_moves(max(split, 0))})"),
            Line2D([], [], color=RETURN_COLOR, lw=2, marker=">", ms=6,
                   label=f"return ({_moves(len(plan.walk) - 1 - split)})"),
            bl,
            *ends,
        ]  # fmt: skip
        if plan.targets:
            handles.append(tl)
        handles += [p for p in ax.patches if p.get_gid() == "no_fly"]
        _legend_below(ax, handles, ncol=len(handles))
    if zoom:
        _zoom_to(ax, G, xs, ys, 2.0 * cell)
    if title is None:
        m = plan.metrics
        title = (
            f"{_method_name(plan)} plan — battery {plan.battery:g}, unspent J2 = {m.unspent:g}, "
            f"reward {m.reward:g}\n{m.moves} moves, {m.distinct_cells} cells, "
            f"{m.revisits} revisit{'' if m.revisits == 1 else 's'}, paper score {m.paper_score:g}"
        )
    ax.set_title(title, fontsize=10)
    return fig, ax


def plot_candidates(
    G: nx.Graph,
    plan: Plan,
    *,
    step: int = 0,
    n_candidates: int = 5,
    ax: Axes | None = None,
    boundary: BoundaryArg = None,
    colorbar: bool = True,
    zoom: bool = True,
    figsize: tuple[float, float] | None = None,
) -> tuple[Figure, Axes]:
    """Draw the ``n_candidates`` best targets of one step with their paths (the paper's Fig. 4b).

    For each candidate of ``plan.steps[step]`` (the chosen one first), its
    outgoing path from the UAV's position (black, the chosen one thicker)
    and its instantaneous return path home (purple, dashed), with an
    arrowhead at the end of each; targets are white dots numbered by rank.
    The walk flown before this step is drawn in grey.

    Parameters
    ----------
    G, plan
        The grid and a plan from a step-wise planner (``plan.steps`` not
        empty, e.g. ``method="paper"``).
    step
        Which step (0 is the first decision at the base; negative counts
        from the end).
    n_candidates
        How many candidates to draw (at most those recorded).
    ax, boundary, colorbar
        As for :func:`plot_importance`.
    zoom
        Limit the view to the paths drawn, the UAV and the base (with a
        margin of two cells); ``False`` shows the whole grid.
    figsize
        Size of a new figure, inches (default: as for :func:`plot_importance`).

    Returns
    -------
    (matplotlib.figure.Figure, matplotlib.axes.Axes)
        Candidate paths are :class:`Line2D` with gids ``"candidate-k-outbound"``
        and ``"candidate-k-return"`` (k = 1, 2, ...), the targets gid
        ``"candidates"``.

    Raises
    ------
    CovplanInputError
        The plan has no step records, ``step`` is out of range or ``n_candidates < 1``.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> from covplan.plan import Candidate, Step, make_plan
    >>> G = grid_from_dims(1, 3)
    >>> c = Candidate((0, 2), 5.0, ((0, 0), (0, 1), (0, 2)), ((0, 2), (0, 1), (0, 0)), True)
    >>> s = Step((0, 0), 4.0, (0, 2), c.outbound, c.return_path, (c,))
    >>> p = make_plan(G, [(0, 0), (0, 1), (0, 2), (0, 1), (0, 0)], battery=4,
    ...               method="manual", targets=[(0, 2)], steps=[s])
    >>> fig, ax = plot_candidates(G, p, n_candidates=5)
    >>> sorted(line.get_gid() for line in ax.lines if line.get_gid().startswith("candidate-"))
    ['candidate-1-outbound', 'candidate-1-return']
    >>> plt.close(fig)
    """
    _check_plan(G, plan, "plot_candidates")
    if not plan.steps:
        msg = (
            f"plot_candidates: this plan (method={plan.method!r}) has no per-step records; "
            "use a step-wise planner such as plan_coverage(..., method='paper')"
        )
        raise CovplanInputError(msg)
    k = len(plan.steps)
    if isinstance(step, bool) or not isinstance(step, int | np.integer) or not -k <= step < k:
        msg = (
            f"plot_candidates: step={step!r} is out of range; this plan has {k} steps (0..{k - 1})"
        )
        raise CovplanInputError(msg)
    n_candidates = check_int(n_candidates, "plot_candidates: n_candidates", minimum=1)
    st = plan.steps[int(step)]
    index = int(step) % k
    cands = list(st.candidates[: int(n_candidates)])
    if not cands:
        from covplan.plan import Candidate

        cands = [Candidate(st.target, float("nan"), st.outbound, st.return_path, True)]
    fig, ax = plot_importance(G, ax=ax, boundary=boundary, colorbar=colorbar, figsize=figsize)
    cell = _cell_scale(G)
    flown: list[Node] = []
    for prev in plan.steps[:index]:
        flown.extend(prev.outbound if not flown else prev.outbound[1:])
    if len(flown) > 1:
        fx, fy = _xy(G, flown)
        (fl,) = ax.plot(fx, fy, color="#8c8c8c", lw=2.2, zorder=3, solid_capstyle="round",
                        label="flown before this step")  # fmt: skip
        fl.set_gid("flown")
    m = len(cands)
    all_x: list[np.ndarray] = []
    all_y: list[np.ndarray] = []
    for rank, cand in enumerate(cands, start=1):
        for kind, path, color, style in (
            ("outbound", cand.outbound, OUTBOUND_COLOR, "-"),
            ("return", cand.return_path, RETURN_COLOR, "--"),
        ):
            if len(path) < 1:
                continue
            px, py = _offset_right(*_xy(G, path), 0.14 * cell)
            all_x.append(px)
            all_y.append(py)
            lw = 2.4 if rank == 1 else 1.3
            (line,) = ax.plot(px, py, color=color, ls=style, lw=lw, zorder=4 if rank == 1 else 3.5)
            line.set_gid(f"candidate-{rank}-{kind}")
            if len(path) > 1:
                ax.annotate(
                    "",
                    xy=(px[-1], py[-1]),
                    xytext=(px[-2], py[-2]),
                    arrowprops={"arrowstyle": "-|>", "color": color, "lw": lw,
                                "mutation_scale": 14, "shrinkA": 0, "shrinkB": 0},
                    zorder=4,
                )  # fmt: skip
    tx, ty = _xy(G, [c.target for c in cands])
    (tl,) = ax.plot(tx, ty, ls="none", marker="o", ms=13, mfc="white", mec="black", mew=1.0,
                    zorder=6, label="candidate targets (rank)")  # fmt: skip
    tl.set_gid("candidates")
    for rank, (x, y) in enumerate(zip(tx, ty, strict=True), start=1):
        ax.text(x, y, str(rank), ha="center", va="center", fontsize=7, fontweight="bold",
                zorder=7)  # fmt: skip
    px, py = _xy(G, [st.position])
    (pl,) = ax.plot(px, py, ls="none", marker="^", ms=11, mfc="white", mec="black", mew=1.2,
                    zorder=7, label="UAV position")  # fmt: skip
    pl.set_gid("position")
    bx, by = _xy(G, [plan.base])
    (bl,) = ax.plot(bx, by, ls="none", marker="s", ms=11, mfc="white", mec="black", mew=1.2,
                    zorder=6, label="base")  # fmt: skip
    bl.set_gid("base")
    handles: list[Any] = [
        Line2D([], [], color=OUTBOUND_COLOR, lw=2, label="outgoing path"),
        Line2D([], [], color=RETURN_COLOR, lw=2, ls="--", label="return path home"),
        pl,
        bl,
    ]
    if len(flown) > 1:
        handles.append(fl)
    for r, c in enumerate(cands, start=1):
        note = "" if c.feasible else ", infeasible"
        handles.append(
            Line2D([], [], ls="none", marker=f"${r}$", ms=7, color="black",
                   label=f"target {c.target}: value {c.value:.4g}{note}")
        )  # fmt: skip
    _legend_below(ax, handles, ncol=2)
    if zoom:
        _zoom_to(ax, G, np.concatenate([*all_x, bx, px]), np.concatenate([*all_y, by, py]),
                 2.0 * cell)  # fmt: skip
    ax.set_title(
        f"step {index}: the {m} best next target{'s' if m > 1 else ''} from {st.position}, "
        f"battery left {st.battery_left:g}",
        fontsize=10,
    )
    return fig, ax


# --------------------------------------------------------------------------- wind
def plot_wind(
    G: nx.Graph,
    wind: Any = None,
    *,
    at: Any = None,
    ax: Axes | None = None,
    boundary: BoundaryArg = None,
    figsize: tuple[float, float] | None = None,
    arrows: int = 25,
    title: str | None = None,
) -> tuple[Figure, Axes]:
    """Draw the wind over the importance map: a quiver, one arrow every few cells.

    Parameters
    ----------
    G
        A covplan grid; its ``G.graph["wind"]`` (set by
        :func:`covplan.apply_energy`) is drawn unless ``wind`` is given.
    wind, at
        Any wind :func:`covplan.wind.wind_field` takes, and a forecast's time.
    ax, boundary, figsize
        As for :func:`plot_importance`.
    arrows
        About this many arrows along the grid's longer side, on cells that are
        nodes; they are to scale, the longest about one spacing long.
    title
        The title (default: the wind's description).

    Returns
    -------
    (matplotlib.figure.Figure, matplotlib.axes.Axes)
        The arrows have gid ``"wind"``, the scale arrow ``"wind-key"``.

    Raises
    ------
    CovplanInputError
        No ``wind`` and a graph without one, or a bad ``wind``.

    Examples
    --------
    >>> from covplan.datasets import hawaii_grid
    >>> fig, ax = plot_wind(hawaii_grid(10_000), (8.0, 70.0), arrows=10)
    >>> [c.get_gid() for c in ax.collections if c.get_gid() == "wind"]
    ['wind']
    >>> plt.close(fig)
    """
    field = graph_wind(G, "plot_wind") if wind is None else wind_field(G, wind, at=at)
    fig, ax = plot_importance(G, ax=ax, boundary=boundary, colorbar=False, figsize=figsize)
    draw_wind(ax, G, field, arrows=arrows, color="white")
    ax.set_title(title if title is not None else f"wind: {field.description}", fontsize=10)
    return fig, ax
