"""Plot of a fleet plan (re-exported by :mod:`covplan.plot`): one colour per vehicle."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import networkx as nx
import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import PowerNorm
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from covplan._errors import CovplanInputError, GraphSchemaError
from covplan._figures import format_axes, new_ax
from covplan._types import Node
from covplan.fleet import FleetPlan
from covplan.importance import importance_array

__all__ = ["plot_fleet"]

#: Colour behind the cells (raster cells that are not nodes, e.g. the sea).
_SEA = "#eaf2f8"


def _xy(G: nx.Graph, nodes: Sequence[Node]) -> tuple[np.ndarray, np.ndarray]:
    try:
        xs = np.array([float(G.nodes[n]["x"]) for n in nodes])
        ys = np.array([float(G.nodes[n]["y"]) for n in nodes])
    except KeyError:
        msg = "plot_fleet needs node attributes 'x' and 'y' (a covplan grid has them)"
        raise GraphSchemaError(msg) from None
    return xs, ys


def _background(ax: Axes, G: nx.Graph, cmap: str) -> None:
    g = G.graph
    if all(k in g for k in ("shape", "cell_size", "origin")):
        rows, cols = g["shape"]
        x0, y0 = g["origin"]
        size = float(g["cell_size"])
        extent = (x0, x0 + cols * size, y0 - rows * size, y0)
        values = importance_array(G)
        top = float(np.nanmax(values)) if np.isfinite(values).any() else 1.0
        ax.set_facecolor(_SEA)
        im = ax.imshow(values, extent=extent, cmap=cmap, origin="upper", zorder=0,
                       norm=PowerNorm(0.35, vmin=0.0, vmax=max(top, 1e-12)),
                       interpolation="nearest")  # fmt: skip
        im.set_gid("importance")
        ax.set_xlim(extent[0] - size, extent[1] + size)  # room for a base on the edge
        ax.set_ylim(extent[2] - size, extent[3] + size)
        return
    nodes = sorted(G)
    xs, ys = _xy(G, nodes)
    imp = np.array([float(G.nodes[n]["importance"]) for n in nodes])
    sc = ax.scatter(xs, ys, c=imp, cmap=cmap, s=12, zorder=0, edgecolors="none",
                    norm=PowerNorm(0.35, vmin=0.0, vmax=max(float(imp.max()), 1e-12)))  # fmt: skip
    sc.set_gid("importance")


def plot_fleet(
    G: nx.Graph,
    fleet: FleetPlan,
    *,
    ax: Axes | None = None,
    title: str | None = None,
    legend: bool = True,
    cmap: str = "Greys",
    colors: Sequence[Any] | None = None,
    figsize: tuple[float, float] = (7.0, 6.0),
) -> tuple[Figure, Axes]:
    """Draw every vehicle's flight over the importance map, one colour per vehicle.

    Parameters
    ----------
    G
        The graph the fleet was planned on (nodes with ``x``, ``y``).
    fleet
        A :class:`covplan.FleetPlan`.
    ax
        Axes to draw on (a new figure when ``None``).
    title
        The title; by default the team's reward, cells and energy.
    legend
        A legend with each vehicle's name, reward (the importance of the
        cells it saw first, vehicles in order: they sum to the team's) and
        energy.
    cmap
        Colormap of the importance under the flights (a power norm, gamma
        0.35, so that importance 1 shows beside 100).
    colors
        One colour per vehicle (default: matplotlib's ``tab10`` cycle).
    figsize
        Size of a new figure, inches.

    Returns
    -------
    (matplotlib.figure.Figure, matplotlib.axes.Axes)
        Each flight is a :class:`Line2D` with gid ``"vehicle-<i>"`` (from 0)
        and each base a square with gid ``"base-<i>"`` (vehicles sharing a
        base: nested squares, the first vehicle's outermost); the end of a
        one-way flight a diamond with gid ``"end-<i>"``.

    Raises
    ------
    CovplanInputError
        ``fleet`` is not a FleetPlan, or fewer colours than vehicles.
    GraphSchemaError
        Nodes without ``x``/``y``.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> from covplan import Vehicle, grid_from_dims, plan_fleet, set_importance
    >>> G = set_importance(grid_from_dims(3, 3), [[9, 0, 0], [0, 0, 0], [0, 0, 9]])
    >>> fleet = plan_fleet(G, [Vehicle((0, 1), 2), Vehicle((2, 1), 2)], method="sequential")
    >>> fig, ax = plot_fleet(G, fleet)
    >>> sorted(a.get_gid() for a in ax.lines if a.get_gid().startswith("vehicle"))
    ['vehicle-0', 'vehicle-1']
    >>> plt.close(fig)
    """
    if not isinstance(fleet, FleetPlan):
        msg = f"plot_fleet: fleet={fleet!r} is not a FleetPlan; pass plan_fleet's result"
        raise CovplanInputError(msg)
    n = len(fleet.plans)
    palette = list(colors) if colors is not None else [f"C{i % 10}" for i in range(n)]
    if len(palette) < n:
        msg = f"plot_fleet: {len(palette)} colours for {n} vehicles; give one per vehicle"
        raise CovplanInputError(msg)
    fig, ax = new_ax(ax, figsize)
    _background(ax, G, cmap)
    m = fleet.metrics
    handles = []
    for i, (plan, name) in enumerate(zip(fleet.plans, fleet.names, strict=True)):
        xs, ys = _xy(G, plan.walk)
        width = 2.6 - 1.0 * i / max(n - 1, 1)  # later flights thinner: shared legs stay visible
        (line,) = ax.plot(xs, ys, color=palette[i], lw=width, alpha=0.9, zorder=3 + i / n,
                          solid_capstyle="round",
                          label=f"{name}: reward {m.vehicle_rewards[i]:.4g}, "
                                f"energy {m.energy[i]:.4g}")  # fmt: skip
        line.set_gid(f"vehicle-{i}")
        # vehicles sharing a base: nested squares, the first vehicle's outermost
        later = sum(1 for p in fleet.plans[i + 1 :] if p.base == plan.base)
        (base,) = ax.plot(xs[:1], ys[:1], ls="none", marker="s", ms=10 + 5 * later,
                          mfc="white" if later == 0 else "none", mec=palette[i], mew=2,
                          zorder=6 + 0.1 * later, clip_on=False)  # fmt: skip
        base.set_gid(f"base-{i}")
        if not plan.closed:  # a one-way flight: a diamond where it lands
            (end,) = ax.plot(xs[-1:], ys[-1:], ls="none", marker="D", ms=9, mfc="white",
                             mec=palette[i], mew=2, zorder=6, clip_on=False)  # fmt: skip
            end.set_gid(f"end-{i}")
        handles.append(line)
    if legend:
        handles.append(Line2D([], [], ls="none", marker="s", ms=8, mfc="white", mec="black",
                              label="base"))  # fmt: skip
        if not all(p.closed for p in fleet.plans):
            handles.append(Line2D([], [], ls="none", marker="D", ms=7, mfc="white",
                                  mec="black", label="end"))  # fmt: skip
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.0, -0.08), fontsize=8,
                  ncol=1 if n > 3 else 2, frameon=False)  # fmt: skip
    if title is None:
        title = (
            f"{n} flight{'s' if n != 1 else ''} ({fleet.method}): team reward {m.reward:.4g}, "
            f"{m.distinct_cells} cells, {m.repeated_cells} seen more than once, "
            f"energy {m.total_energy:.4g}"
        )
    ax.set_title(title, fontsize=10)
    format_axes(ax, G)
    return fig, ax
