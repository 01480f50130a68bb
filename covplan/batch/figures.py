"""The figures of a batch: a plan per run, a battery sweep per map, reward against departure."""

from __future__ import annotations

import functools
import re
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from covplan._errors import CovplanInputError
from covplan._figures import new_ax
from covplan.batch.maps import _energy_graph, _graph
from covplan.batch.specs import MapSpec, RunSpec

__all__: list[str] = []


def _slug(s: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "-", s).strip("-") or "x"


def _figure_modules() -> tuple[Any, Any]:
    try:
        from covplan import io as cio
        from covplan import plot as cplot

        getattr(cio, "save_plan")  # noqa: B009
        getattr(cplot, "plot_plan")  # noqa: B009
    except (ImportError, AttributeError) as exc:
        msg = (
            f"figures need covplan.plot and covplan.io, which are not available ({exc}); "
            "run without --figures"
        )
        raise CovplanInputError(msg) from exc
    return cio, cplot


def _save_figure(fig: Any, path: Path) -> None:
    """Save a matplotlib figure atomically (:func:`covplan._files.atomic_path`)."""
    from covplan._files import atomic_path

    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=120, bbox_inches="tight")


@functools.lru_cache(maxsize=8)
def _outline(spec: MapSpec) -> Any:
    """The coastline to draw under a map's plans (None for the paper's Gaussian map)."""
    if spec.builtin in ("hawaii", "paper-hawaii"):
        from covplan.datasets import hawaii_boundary

        return hawaii_boundary()
    if spec.boundary is not None:
        import geopandas as gpd

        return gpd.read_file(spec.boundary, layer=dict(spec.options).get("boundary_layer"))
    return None


def _write_run_figures(run: RunSpec, result: Mapping[str, Any], out: Path) -> None:
    """Per-run GeoJSON and PNG of a finished run (in this process, never in workers)."""
    if result["row"].get("status") != "ok" or result["walk"] is None:
        return
    import matplotlib.pyplot as plt

    from covplan.plan import make_plan

    cio, cplot = _figure_modules()
    G = _graph(run.map) if run.energy is None else _energy_graph(run.map, run.energy)
    if len(result["walk"]) <= 1:
        print(
            f"covplan run: note: run {run.run_id} ({run.scenario}, {run.base_name}, battery "
            f"{run.battery:g}) stays at its base: no plan figure or GeoJSON",
            file=sys.stderr,
        )
        return
    plan = make_plan(
        G,
        result["walk"],
        battery=run.battery,
        reserve=run.reserve,
        method=run.method,
        params=run.params,
        targets=result["targets"],
        split=result["split"],
        **run.scoring.kwargs(),
    )
    folder = out / "plans" / _slug(run.scenario)
    folder.mkdir(parents=True, exist_ok=True)
    stem = f"{_slug(run.base_name)}_{_slug(run.method)}_B{run.battery:g}_{run.run_id[:8]}"
    if G.graph.get("crs") is not None:  # GeoJSON is lon/lat: only for georeferenced maps
        cio.save_plan(G, plan, folder / f"{stem}.geojson")
    fig, _ = cplot.plot_plan(G, plan, boundary=_outline(run.map))
    try:
        _save_figure(fig, folder / f"{stem}.png")
    finally:
        plt.close(fig)


def _write_sweep_figures(df: pd.DataFrame, out: Path) -> list[Path]:
    """One battery-sweep figure (score against battery) per map."""
    import matplotlib.pyplot as plt

    _, cplot = _figure_modules()
    ok = df[df.status == "ok"]
    paths = []
    for map_name, sub in ok.groupby("map", sort=True):
        physical = sub["uav"].notna()
        if physical.any():  # one line per aircraft and wind too (battery in Wh)
            label = sub["method"] + ", " + sub["uav"].fillna("") + ", " + sub["wind"].fillna("")
            dep = sub["departure"].fillna("")
            label = label.where(dep == "", label + " at " + dep)
            sub = sub.assign(method=label.where(physical, sub["method"]))
        cols = ["map", "base", "method", "battery", "paper_score", "status"]
        fig, _ = cplot.plot_battery_sweep(sub[cols], title=f"Battery sweep: {map_name}")
        path = out / f"sweep_{_slug(str(map_name))}.png"
        try:
            _save_figure(fig, path)
        finally:
            plt.close(fig)
        paths.append(path)
    return paths


def plot_departures(
    results: pd.DataFrame,
    *,
    ax: Any = None,
    y: str = "reward",
    title: str | None = None,
    figsize: tuple[float, float] = (7.0, 4.5),
) -> tuple[Any, Any]:
    """Reward against departure time, one line per (map, base, method, aircraft, battery).

    Parameters
    ----------
    results
        A batch's results (:func:`covplan.batch.run_batch`) with a
        ``departure`` column; rows without a departure or not ``ok`` are
        left out.
    ax
        The Axes to draw on; a new figure when ``None``.
    y
        The metric drawn (``reward`` by default).
    title
        The Axes title.
    figsize
        Size of a new figure, inches.

    Returns
    -------
    (matplotlib.figure.Figure, matplotlib.axes.Axes)
        One line per group, gid ``"departures"``, points sorted by time.

    Raises
    ------
    CovplanInputError
        No row with a departure time.

    Examples
    --------
    >>> import matplotlib.pyplot as plt
    >>> df = pd.DataFrame({"map": "m", "base": "b", "method": "paper", "uav": "fixed-wing",
    ...     "battery_wh": 150.0, "status": "ok", "reward": [3.0, 5.0],
    ...     "departure": ["2026-12-15T08:00:00", "2026-12-15T06:00:00"]})
    >>> fig, ax = plot_departures(df)
    >>> [[float(v) for v in line.get_ydata()] for line in ax.lines]
    [[5.0, 3.0]]
    >>> plt.close(fig)
    """
    import matplotlib.dates as mdates

    rows = results[results["departure"].notna() & (results["status"] == "ok")]
    if not len(rows):
        msg = "plot_departures: no finished run has a departure time; add departures = [...]"
        raise CovplanInputError(msg)
    fig, ax = new_ax(ax, figsize)
    keys = ["map", "base", "method", "uav", "battery_wh"]
    groups = rows.groupby(keys, sort=True)
    for key, sub in groups:
        sub = sub.assign(_t=pd.to_datetime(sub["departure"])).sort_values("_t")
        label = ", ".join(str(k) for k in key[:3]) + f", {key[4]:g} Wh"
        ax.plot(sub["_t"], sub[y].astype(float), marker="o", gid="departures", label=label)
    ax.xaxis.set_major_formatter(mdates.DateFormatter("%d %b %H:%M"))
    fig.autofmt_xdate()
    ax.set_xlabel("departure time")
    ax.set_ylabel(y.replace("_", " "))
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    ax.set_title(title or f"{y.replace('_', ' ').capitalize()} against departure time")
    return fig, ax


def _write_departure_figures(df: pd.DataFrame, out: Path) -> list[Path]:
    """One figure per scenario with a departure axis: reward against departure time."""
    import matplotlib.pyplot as plt

    paths = []
    has = df[df["departure"].notna() & (df["status"] == "ok")]
    for scenario, sub in has.groupby("scenario", sort=True):
        fig, _ = plot_departures(sub, title=f"Reward against departure time: {scenario}")
        path = out / f"departures_{_slug(str(scenario))}.png"
        try:
            _save_figure(fig, path)
        finally:
            plt.close(fig)
        paths.append(path)
    return paths
