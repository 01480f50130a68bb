"""The demo: the main job, end to end, on the bundled Island of Hawaiʻi.

It builds the Big Island grid (2.5 km cells by default) with importance from
the volcano layer (land 1, rift zones 10, the Kīlauea and Mauna Loa summits
100), takes the cell of Hilo International Airport (lon −155.048, lat 19.720)
as the base, plans a closed flight with :func:`covplan.plan_coverage` (its
default method unless ``--method`` is given; the candidates figure comes
from the paper planner when the method keeps no per-step records) and a
battery given as a flight range (150 km by default: a fixed-wing sortie; the
battery in moves is range / cell size, 60 moves at 2.5 km, the paper's
largest battery), and writes into ``./covplan-demo/`` (or ``--out DIR``):

=====================  ====================================================
``importance.png``     the importance map with the island outline
``plan.png``           the plan over the map (outbound black, return purple)
``candidates.png``     the first step's five best targets with their paths
``plan.geojson``       the waypoints (lon/lat) for QGIS
``plan.plan``          a QGroundControl mission (takeoff, waypoints, RTL)
``plan.waypoints``     the same mission as a ``QGC WPL 110`` file
``metrics.json``       the settings and every metric of the plan
=====================  ====================================================

and prints a short summary table. ``--cell-size 100`` runs the real mission
size (about a million cells, 1,500 moves for 150 km). No network is needed.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

__all__ = ["DEFAULT_BATTERY_KM", "DEFAULT_CELL_SIZE", "run_demo"]

#: Default cell side of the demo grid, metres.
DEFAULT_CELL_SIZE = 2_500.0
#: Default battery of the demo as a flight range, kilometres (a fixed-wing sortie).
DEFAULT_BATTERY_KM = 150.0
#: Default output directory.
DEFAULT_OUT = "covplan-demo"
#: Files the demo writes, in order.
DEMO_FILES = (
    "importance.png",
    "plan.png",
    "candidates.png",
    "plan.geojson",
    "plan.plan",
    "plan.waypoints",
    "metrics.json",
)


def _default_method() -> str:
    """The default ``method`` of :func:`covplan.plan_coverage`."""
    import inspect

    from covplan.planners import plan_coverage

    return str(inspect.signature(plan_coverage).parameters["method"].default)


class _Progress:
    """Progress messages on stderr: ``what ... done (1.2 s)``."""

    def __init__(self, quiet: bool) -> None:
        self.quiet = quiet
        self.t0 = 0.0

    def start(self, what: str) -> None:
        self.t0 = time.perf_counter()
        if not self.quiet:
            print(f"covplan demo: {what} ...", end="", file=sys.stderr, flush=True)

    def done(self, note: str = "") -> None:
        if not self.quiet:
            dt = time.perf_counter() - self.t0
            extra = f", {note}" if note else ""
            print(f" done ({dt:.1f} s{extra})", file=sys.stderr, flush=True)


def _check_args(cell_size: float, battery_km: float, altitude: float) -> None:
    from covplan._errors import CovplanInputError

    if not cell_size > 0 or cell_size != cell_size:
        msg = f"--cell-size {cell_size:g} must be a positive number of metres, e.g. 2500"
        raise CovplanInputError(msg)
    if cell_size < 50:
        msg = f"--cell-size {cell_size:g} m is below 50 m (tens of millions of cells); use >= 50"
        raise CovplanInputError(msg)
    if not battery_km >= 0 or battery_km == float("inf"):
        msg = f"--battery {battery_km:g} must be a flight range in km >= 0, e.g. 150"
        raise CovplanInputError(msg)
    if not 0 < altitude <= 10_000:
        msg = f"--altitude {altitude:g} must be in (0, 10000] metres above the base, e.g. 120"
        raise CovplanInputError(msg)


def _savefig(fig: Any, path: Path) -> None:
    import matplotlib.pyplot as plt

    from covplan._files import atomic_path

    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=150, bbox_inches="tight", format="png")
    plt.close(fig)


def run_demo(
    out: str | Path = DEFAULT_OUT,
    *,
    cell_size: float = DEFAULT_CELL_SIZE,
    battery_km: float = DEFAULT_BATTERY_KM,
    method: str | None = None,
    altitude: float = 120.0,
    quiet: bool = False,
) -> dict[str, Any]:
    """Run the demo and return what it wrote into ``metrics.json``.

    Parameters
    ----------
    out
        Output directory (created if missing).
    cell_size
        Cell side, metres.
    battery_km
        Battery as a flight range in km; the plan's battery is
        ``battery_km * 1000 / cell_size`` moves.
    method
        Planning method for :func:`covplan.plan_coverage`; ``None`` uses its
        default. When the plan has no per-step records (only step-wise
        planners keep them), ``candidates.png`` shows the first step of the
        paper planner from the same base and battery.
    altitude
        Mission altitude above the base, metres.
    quiet
        No progress messages on stderr.

    Returns
    -------
    dict
        The content of ``metrics.json``.

    Raises
    ------
    CovplanInputError
        Bad cell size, battery, altitude or method, or ``out`` is a file.

    Examples
    --------
    >>> import tempfile
    >>> info = run_demo(tempfile.mkdtemp(), cell_size=10_000, quiet=True)
    >>> info["battery_moves"], info["metrics"]["moves"] <= 15, len(info["files"])
    (15.0, True, 7)
    """
    from covplan._errors import CovplanInputError
    from covplan.datasets import HILO_AIRPORT, hawaii_boundary, hawaii_grid
    from covplan.grid import cell_at
    from covplan.io import save_plan, save_qgc_plan, save_waypoints
    from covplan.planners import plan_coverage
    from covplan.plot import plot_candidates, plot_importance, plot_plan

    _check_args(float(cell_size), float(battery_km), float(altitude))
    out_dir = Path(out)
    if out_dir.exists() and not out_dir.is_dir():
        msg = f"--out {str(out_dir)!r} is a file; give a directory (it is created if missing)"
        raise CovplanInputError(msg)
    out_dir.mkdir(parents=True, exist_ok=True)
    progress = _Progress(quiet)

    progress.start(f"building the Island of Hawaiʻi grid at {cell_size:g} m cells")
    G = hawaii_grid(float(cell_size))
    progress.done(f"{G.number_of_nodes():,} cells")
    base = cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    battery = float(battery_km) * 1000.0 / float(cell_size)

    name = method or _default_method()
    progress.start(f"planning ({name}) from Hilo airport {base} with battery {battery:g} moves")
    t0 = time.perf_counter()
    if method is None:
        plan = plan_coverage(G, base, battery)
    else:
        plan = plan_coverage(G, base, battery, method=method)
    plan_seconds = time.perf_counter() - t0
    progress.done(f"{plan.metrics.moves} moves, reward {plan.metrics.reward:g}")

    boundary = hawaii_boundary()
    written: list[str] = []
    progress.start("drawing the figures")
    fig, _ = plot_importance(G, boundary=boundary)
    _savefig(fig, out_dir / "importance.png")
    written.append("importance.png")
    fig, _ = plot_plan(G, plan, boundary=boundary)
    _savefig(fig, out_dir / "plan.png")
    written.append("plan.png")
    progress.done()
    stepwise = plan
    if not plan.steps:
        progress.start("planning with the paper planner for the candidates figure (Fig. 4b)")
        stepwise = plan_coverage(G, base, battery, method="paper")
        progress.done()
    if stepwise.steps:
        fig, _ = plot_candidates(G, stepwise, step=0, n_candidates=5, boundary=boundary)
        _savefig(fig, out_dir / "candidates.png")
        written.append("candidates.png")
    elif not quiet:
        print("covplan demo: the flight cannot leave the base: no candidates.png", file=sys.stderr)

    progress.start("writing the GeoJSON and the missions")
    save_plan(G, plan, out_dir / "plan.geojson")
    save_qgc_plan(G, plan, out_dir / "plan.plan", altitude=float(altitude))
    save_waypoints(G, plan, out_dir / "plan.waypoints", altitude=float(altitude))
    written += ["plan.geojson", "plan.plan", "plan.waypoints"]
    m = plan.metrics
    info: dict[str, Any] = {
        "map": "hawaii",
        "crs": G.graph["crs"],
        "cell_size_m": float(cell_size),
        "cells": G.number_of_nodes(),
        "base": {
            "name": "Hilo International Airport",
            "cell": list(base),
            "lon": HILO_AIRPORT[0],
            "lat": HILO_AIRPORT[1],
        },
        "battery_km": float(battery_km),
        "battery_moves": battery,
        "method": plan.method,
        "method_used": str(plan.info.get("auto", plan.method)),
        "candidates_method": stepwise.method,
        "params": dict(plan.params),
        "targets": len(plan.targets),
        "plan_seconds": round(plan_seconds, 3),
        "metrics": m.as_dict(),
        "files": [*written, "metrics.json"],
    }
    from covplan._files import atomic_write

    text = json.dumps(info, indent=2, default=str, allow_nan=False) + "\n"
    atomic_write(out_dir / "metrics.json", text)
    progress.done()
    return info
