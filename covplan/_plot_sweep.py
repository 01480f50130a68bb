"""Battery-sweep figures (re-exported by :mod:`covplan.plot`)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from covplan._errors import CovplanInputError
from covplan._figures import new_ax

__all__ = ["plot_battery_sweep"]


def plot_battery_sweep(
    results: pd.DataFrame | Sequence[dict[str, Any]],
    *,
    ax: Axes | None = None,
    y: str = "paper_score",
    title: str | None = None,
    figsize: tuple[float, float] = (7.0, 4.5),
) -> tuple[Figure, Axes]:
    """Total score against starting battery, one line per map and base (the paper's Fig. 7).

    Parameters
    ----------
    results
        A table (pandas DataFrame, or a list of dicts) with one row per run
        and at least the columns ``map``, ``base``, ``battery`` and ``y``
        (``paper_score``), e.g. the results table of a batch run. When a
        ``method`` column holds several methods there is one line per
        (map, base, method); with a ``status`` column only ``"ok"`` rows are
        drawn; rows whose score is missing are skipped.
    ax
        The Axes to draw on; a new figure when ``None``.
    y
        The metric to plot (any numeric column, e.g. ``reward``).
    title
        The Axes title.
    figsize
        Size of a new figure, inches.

    Returns
    -------
    (matplotlib.figure.Figure, matplotlib.axes.Axes)
        One :class:`Line2D` per group, gid ``"sweep"``, label ``"map, base"``,
        points sorted by battery.

    Raises
    ------
    CovplanInputError
        A required column is missing or the table has no rows to draw.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> rows = [{"map": "m", "base": "[7, 6]", "battery": b, "paper_score": 2 * b}
    ...         for b in (20, 30, 40)]
    >>> fig, ax = plot_battery_sweep(rows)
    >>> [(line.get_label(), [float(b) for b in line.get_xdata()]) for line in ax.lines]
    [('m, [7, 6]', [20.0, 30.0, 40.0])]
    >>> plt.close(fig)
    """
    if isinstance(results, pd.DataFrame):
        frame = results
    elif (
        isinstance(results, Sequence)
        and not isinstance(results, str | bytes)
        and all(isinstance(r, dict) for r in results)
    ):
        frame = pd.DataFrame(list(results))
    else:
        msg = (
            f"plot_battery_sweep: results of type {type(results).__name__} is not a table; pass "
            "a pandas DataFrame (e.g. run_batch's results) or a list of dicts, one per run"
        )
        raise CovplanInputError(msg)
    need = ["map", "base", "battery", y]
    missing = [c for c in need if c not in frame.columns]
    if missing:
        msg = (
            f"plot_battery_sweep: the results table lacks column(s) {missing}; it needs "
            f"{need} (one row per run), it has {list(frame.columns)}"
        )
        raise CovplanInputError(msg)
    if "status" in frame.columns:
        frame = frame[frame["status"] == "ok"]
    frame = frame.assign(
        _b=pd.to_numeric(frame["battery"], errors="coerce").astype(float),
        _y=pd.to_numeric(frame[y], errors="coerce").astype(float),
    ).dropna(subset=["_b", "_y"])
    if frame.empty:
        msg = f"plot_battery_sweep: no rows with a numeric battery and {y!r} to draw"
        raise CovplanInputError(msg)
    keys = ["map", "base"]
    if "method" in frame.columns and frame["method"].nunique() > 1:
        keys.append("method")
    fig, ax = new_ax(ax, figsize)
    frame = frame.assign(**{f"_k{i}": frame[k].astype(str) for i, k in enumerate(keys)})
    groups = frame.groupby([f"_k{i}" for i in range(len(keys))], sort=True)
    markers = ["o", "s", "^", "D", "v", "P", "X", "*"]
    for i, (key, grp) in enumerate(groups):
        grp = grp.sort_values("_b", kind="stable")
        label = ", ".join(str(k) for k in (key if isinstance(key, tuple) else (key,)))
        (line,) = ax.plot(grp["_b"].tolist(), grp["_y"].tolist(), marker=markers[i % len(markers)],
                          lw=1.6, ms=5, label=label)  # fmt: skip
        line.set_gid("sweep")
    batteries = np.unique(frame["_b"].to_numpy())
    if len(batteries) <= 12:
        ax.set_xticks(batteries)
    ax.set_xlabel("starting battery")
    ax.set_ylabel("total score" if y == "paper_score" else y)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, title=", ".join(keys), title_fontsize=8)
    ax.set_title(title or f"{'total score' if y == 'paper_score' else y} against starting battery",
                 fontsize=10)  # fmt: skip
    return fig, ax


# --------------------------------------------------------------------------- wind
