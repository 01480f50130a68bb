"""The battery-sizing figure: reward and range against capacity (matplotlib).

:func:`plot_battery_sizing` draws a :class:`covplan.sizing.Sizing`: the
reward of each row's plan as a step line (the reward is a step function of
the battery) with markers (hollow for the bisection's rows), the still-air
range on a second y axis, the capacities too heavy to take off shaded, and
the best row marked. Artists carry a ``gid``: ``"reward"``, ``"refined"``,
``"range"``, ``"infeasible"``, ``"best"``. Like :mod:`covplan.plot` it takes
``ax=None``, returns ``(fig, ax)`` (``ax`` is the reward axes; the range axes
is ``ax.sizing_range_ax``) and never calls :func:`matplotlib.pyplot.show`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, cast

import matplotlib.pyplot as plt
import numpy as np

from covplan._errors import CovplanInputError

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from covplan.sizing import Sizing

__all__ = ["plot_battery_sizing"]


def plot_battery_sizing(
    sizing: Sizing, *, ax: Axes | None = None, title: str | None = None
) -> tuple[Figure, Axes]:
    """Reward and range against battery capacity, the infeasible region shaded, the best marked.

    Parameters
    ----------
    sizing
        The result of :func:`covplan.size_battery`.
    ax
        Axes to draw on (``None``: a new figure).
    title
        The axes' title (``None``: the aircraft's kind and the objective).

    Returns
    -------
    (Figure, Axes)
        The figure and the reward axes; the range axes (a twin) is
        ``ax.sizing_range_ax``.

    Raises
    ------
    CovplanInputError
        ``sizing`` is not a :class:`~covplan.sizing.Sizing`.

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> from covplan import FixedWing, grid_from_dims, set_importance, size_battery
    >>> G = set_importance(grid_from_dims(1, 4, cell_size=2_000.0), [[0, 1, 1, 20]])
    >>> s = size_battery(G, (0, 0), FixedWing(), [10, 30, 60, 500], method="paper")
    >>> fig, ax = plot_battery_sizing(s)
    >>> sorted({a.get_gid() for a in ax.get_children() if a.get_gid()})
    ['best', 'infeasible', 'refined', 'reward']
    """
    if not all(hasattr(sizing, a) for a in ("table", "plans", "best")):
        msg = (
            f"plot_battery_sizing needs the result of covplan.size_battery, got "
            f"{type(sizing).__name__}"
        )
        raise CovplanInputError(msg)
    t = sizing.table
    if ax is None:
        fig, ax = plt.subplots(figsize=(7.0, 4.6), layout="constrained")
    else:
        fig = cast("Figure", ax.figure)
    cap = t["capacity_wh"].to_numpy(dtype=float)
    feas = t["feasible"].to_numpy(dtype=bool)
    refined = t["refined"].to_numpy(dtype=bool)
    reward = t["reward"].to_numpy(dtype=float)
    rng = t["range_km"].to_numpy(dtype=float)
    ax.step(
        cap[feas],
        reward[feas],
        where="post",
        color="tab:blue",
        lw=1.8,
        gid="reward",
        label="reward of the plan",
    )
    ax.plot(
        cap[feas & ~refined], reward[feas & ~refined], "o", color="tab:blue", ms=4, gid="reward"
    )
    if (feas & refined).any():
        ax.plot(
            cap[feas & refined],
            reward[feas & refined],
            "o",
            mfc="white",
            color="tab:blue",
            ms=5,
            gid="refined",
            label="bisection",
        )
    ax.set_xlabel("battery capacity (Wh)")
    ax.set_ylabel("reward (importance collected)", color="tab:blue")
    if (~feas).any():
        uav, tpl = sizing.uav, sizing.battery
        room = float(uav.max_takeoff_kg) - float(uav.airframe_kg) - float(uav.payload_kg)
        left = max(room * float(tpl.specific_energy_wh_per_kg), 0.0)
        right = cap.max() + 0.03 * (cap.max() - cap.min() + 1.0)
        ax.axvspan(
            left,
            right,
            color="0.85",
            zorder=0,
            gid="infeasible",
            label=f"above max. take-off mass ({left:.0f} Wh)",
        )
    twin = ax.twinx()
    twin.plot(
        cap[feas], rng[feas], "--", color="tab:orange", lw=1.4, gid="range", label="still-air range"
    )
    twin.set_ylabel("still-air range (km)", color="tab:orange")
    twin.set_ylim(bottom=0)
    best = sizing.best
    if best is not None:
        ax.plot(
            [best["capacity_wh"]],
            [best["reward"]],
            marker="*",
            ms=15,
            color="tab:red",
            ls="none",
            gid="best",
            zorder=5,
            label=f"best ({sizing.objective}): {best['capacity_wh']:.4g} Wh",
        )
    ax.set_ylim(bottom=0, top=max(1.0, float(np.nanmax(reward[feas])) if feas.any() else 1.0) * 1.1)
    handles, labels = [], []
    for a in (ax, twin):
        h, lab = a.get_legend_handles_labels()
        handles += h
        labels += lab
    ax.legend(
        handles,
        labels,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.16),
        ncol=3,
        fontsize=8,
        frameon=False,
    )
    kind = getattr(sizing.uav, "kind", type(sizing.uav).__name__)
    ax.set_title(title if title is not None else f"battery sizing: {kind}")
    ax.sizing_range_ax = twin  # type: ignore[attr-defined]
    return fig, ax
