"""Wind arrows on a map's Axes (used by :mod:`covplan.plot`)."""

from __future__ import annotations

import math

import networkx as nx
import numpy as np
from matplotlib.axes import Axes
from matplotlib.quiver import Quiver

from covplan._errors import CovplanInputError
from covplan.grid import _require_grid
from covplan.importance import importance_array
from covplan.wind import WindField

__all__ = ["draw_wind", "graph_wind"]


def graph_wind(G: nx.Graph, what: str) -> WindField:
    """The wind a graph made by ``apply_energy(..., wind=...)`` carries, or an error."""
    field = G.graph.get("wind")
    if not isinstance(field, WindField):
        msg = (
            f"{what}: the graph carries no wind (G.graph['wind'] is {field!r}); make it with "
            "covplan.apply_energy(G, uav, wind=...) or pass wind="
        )
        raise CovplanInputError(msg)
    return field


def draw_wind(ax: Axes, G: nx.Graph, field: WindField, *, arrows: int, color: str) -> Quiver:
    """About ``arrows`` arrows along the grid's longer side, on cells that are nodes.

    The arrows are centred on cell centres every ``k`` cells; their length is
    to scale in data units, the strongest ``0.9 k`` cells long. A key in the
    lower right corner gives the strongest speed.
    """
    size, x0, y0, (rows, cols) = _require_grid(G, "plotting the wind")
    k = max(1, math.ceil(max(rows, cols) / max(int(arrows), 1)))
    rr, cc = np.nonzero(np.isfinite(importance_array(G))[k // 2 :: k, k // 2 :: k])
    rr, cc = rr * k + k // 2, cc * k + k // 2
    x, y = x0 + (cc + 0.5) * size, y0 - (rr + 0.5) * size
    u, v = field.uv(x, y)
    top = float(np.hypot(u, v).max(initial=0.0)) or 1.0
    q = ax.quiver(
        x,
        y,
        u,
        v,
        angles="xy",
        scale_units="xy",
        pivot="middle",
        scale=top / (0.9 * k * size),
        color=color,
        edgecolor="black",
        linewidth=0.4,
        width=0.004,
        zorder=1.5,
    )
    q.set_gid("wind")
    key = ax.quiverkey(
        q, 0.92, 0.03, top, f"{top:.3g} m/s", labelpos="W", coordinates="axes",
        fontproperties={"size": 8},
    )  # fmt: skip
    key.set_gid("wind-key")
    return q
