"""The figures of a batch: a plan per run and a battery sweep per map."""

from __future__ import annotations

import functools
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from covplan._errors import CovplanInputError
from covplan.batch.maps import _graph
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
    G = _graph(run.map)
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
        cols = ["map", "base", "method", "battery", "paper_score", "status"]
        fig, _ = cplot.plot_battery_sweep(sub[cols], title=f"Battery sweep: {map_name}")
        path = out / f"sweep_{_slug(str(map_name))}.png"
        try:
            _save_figure(fig, path)
        finally:
            plt.close(fig)
        paths.append(path)
    return paths
