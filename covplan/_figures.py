"""Matplotlib helpers shared by covplan's figure modules (:mod:`covplan.plot` and its sweeps)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import networkx as nx
import pyproj
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import FuncFormatter

from covplan._errors import CovplanInputError
from covplan._validate import check_numbers

__all__ = ["crs_kind", "format_axes", "new_ax"]


def new_ax(ax: Axes | None, figsize: tuple[float, float]) -> tuple[Figure, Axes]:
    """``(fig, ax)``: the given Axes and its figure, or a new constrained-layout figure."""
    if ax is None:
        w, h = check_numbers(figsize, "figsize", 2, minimum=0.5)
        fig, ax = plt.subplots(figsize=(w, h), layout="constrained")
        return fig, ax
    if not isinstance(ax, Axes):
        msg = f"ax must be a matplotlib Axes or None, got {type(ax).__name__}"
        raise CovplanInputError(msg)
    return ax.figure, ax  # type: ignore[return-value]


def crs_kind(G: nx.Graph) -> str:
    """``"metres"``, ``"geographic"``, ``"projected"`` (other units) or ``"none"``: G's CRS."""
    crs = G.graph.get("crs")
    if crs is None:
        return "none"
    c = pyproj.CRS.from_user_input(crs)
    if c.is_geographic:
        return "geographic"
    unit = c.axis_info[0].unit_name if c.axis_info else ""
    return "metres" if unit in ("metre", "meter") else "projected"


def format_axes(ax: Axes, G: nx.Graph) -> None:
    """Axis labels and ticks for G's CRS (km for metres), equal aspect."""
    kind = crs_kind(G)
    crs = G.graph.get("crs")
    if kind == "metres":
        km = FuncFormatter(lambda v, _pos: f"{v / 1000:g}")
        ax.xaxis.set_major_formatter(km)
        ax.yaxis.set_major_formatter(km)
        ax.set_xlabel(f"easting (km, {crs})")
        ax.set_ylabel("northing (km)")
    elif kind == "geographic":
        ax.set_xlabel("longitude (°)")
        ax.set_ylabel("latitude (°)")
    elif kind == "projected":
        ax.set_xlabel(f"x ({crs})")
        ax.set_ylabel("y")
    else:
        ax.set_xlabel("x (grid units)")
        ax.set_ylabel("y (grid units)")
    ax.set_aspect("equal")
    ax.tick_params(labelsize=8)
