"""The demo: the main job, end to end, on the bundled Island of Hawaiʻi.

It builds the Big Island grid (2.5 km cells by default) with importance from
the volcano layer (land 1, rift zones 10, the Kīlauea and Mauna Loa summits
100), takes the cell of Hilo International Airport (lon −155.048, lat 19.720)
as the base, plans a closed flight with :func:`covplan.plan_coverage` (its
default method unless ``--method`` is given; the candidates figure comes
from the paper planner when the method keeps no per-step records) and a
battery given as a flight range (150 km by default: a fixed-wing sortie; the
battery in moves is range / cell size, 60 moves at 2.5 km, the paper's
largest battery), and writes into ``./covplan-demo/`` (or ``--out DIR``) the
files of :func:`covplan.outputs.save_outputs`: ``importance.png``,
``plan.png``, ``candidates.png``, ``plan.geojson``, ``plan.plan`` (with the
island as geofence), ``plan.waypoints``, ``map.html`` and ``metrics.json``,
and prints a short summary table. ``--cell-size 100`` runs the real mission
size (about a million cells, 1,500 moves for 150 km). With ``uav`` and/or
``wind`` (``--uav``, ``--wind 8,70``: the trade wind) moves cost watt-hours
(:mod:`covplan.flight`) and the summary gives the energy in Wh and the flight
time in minutes. No network is needed.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from covplan.outputs import OUTPUT_FILES

__all__ = ["DEFAULT_BATTERY_KM", "DEFAULT_CELL_SIZE", "run_demo", "run_fleet_demo"]

#: Default cell side of the demo grid, metres.
DEFAULT_CELL_SIZE = 2_500.0
#: Default battery of the demo as a flight range, kilometres (a fixed-wing sortie).
DEFAULT_BATTERY_KM = 150.0
#: Default output directory.
DEFAULT_OUT = "covplan-demo"
#: Files the demo writes, in order.
DEMO_FILES = OUTPUT_FILES


def _default_method() -> str:
    """The default ``method`` of :func:`covplan.plan_coverage`."""
    import inspect

    from covplan.planners import plan_coverage

    return str(inspect.signature(plan_coverage).parameters["method"].default)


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


def run_demo(
    out: str | Path = DEFAULT_OUT,
    *,
    cell_size: float = DEFAULT_CELL_SIZE,
    battery_km: float = DEFAULT_BATTERY_KM,
    method: str | None = None,
    altitude: float = 120.0,
    uav: Any = None,
    wind: tuple[float, float] | None = None,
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
        Battery as a flight range in km. In moves (no ``uav``, no ``wind``)
        the plan's battery is ``battery_km * 1000 / cell_size`` moves; with
        physical energy it is the energy the aircraft spends flying that
        range in still air (see :mod:`covplan.flight`).
    method
        Planning method for :func:`covplan.plan_coverage`; ``None`` uses its
        default. When the plan has no per-step records (only step-wise
        planners keep them), ``candidates.png`` shows the first step of the
        paper planner from the same base and battery.
    altitude
        Mission altitude above the base, metres.
    uav
        An aircraft kind (``"fixed-wing"``, ``"multirotor"``), table or TOML
        file (:func:`covplan.flight.uav_from_spec`): moves cost watt-hours.
    wind
        ``(speed_ms, from_deg)``: a constant wind (with ``FixedWing()`` when
        no ``uav`` is given).
    quiet
        No progress messages on stderr.

    Returns
    -------
    dict
        The content of ``metrics.json``.

    Raises
    ------
    CovplanInputError
        Bad cell size, battery, altitude, method, aircraft or wind, or
        ``out`` is a file.

    Examples
    --------
    >>> import tempfile
    >>> info = run_demo(tempfile.mkdtemp(), cell_size=10_000, quiet=True)
    >>> info["battery_moves"], info["metrics"]["moves"] <= 15, len(info["files"])
    (15.0, True, 8)
    """
    from covplan.datasets import HILO_AIRPORT, hawaii_boundary, hawaii_grid
    from covplan.flight import flight_graph
    from covplan.grid import cell_at
    from covplan.outputs import _Progress, out_dir, save_outputs
    from covplan.planners import plan_coverage

    _check_args(float(cell_size), float(battery_km), float(altitude))
    folder = out_dir(out)
    progress = _Progress(quiet, "covplan demo")

    progress.start(f"building the Island of Hawaiʻi grid at {cell_size:g} m cells")
    G = hawaii_grid(float(cell_size))
    progress.done(f"{G.number_of_nodes():,} cells")
    base = cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    H, battery, energy = flight_graph(G, battery_km=float(battery_km), uav=uav, wind=wind)
    unit = "moves" if energy["energy_unit"] == "moves" else "Wh"

    name = method or _default_method()
    progress.start(f"planning ({name}) from Hilo airport {base} with battery {battery:g} {unit}")
    t0 = time.perf_counter()
    bar = not quiet  # a progress bar of the search, when it runs longer than two seconds
    if method is None:
        plan = plan_coverage(H, base, battery, progress=bar)
    else:
        plan = plan_coverage(H, base, battery, method=method, progress=bar)
    plan_seconds = time.perf_counter() - t0
    progress.done(f"{plan.metrics.moves} moves, reward {plan.metrics.reward:g}")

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
        "battery_moves": battery if unit == "moves" else None,
        "battery": battery,
        **energy,
        "plan_seconds": round(plan_seconds, 3),
    }
    return save_outputs(
        H,
        plan,
        folder,
        info=info,
        boundary=hawaii_boundary(),
        altitude=float(altitude),
        label="covplan demo",
        quiet=quiet,
    )


#: Files the fleet demo (``covplan demo --fleet N``) writes besides one mission per vehicle.
FLEET_FILES = ("fleet.png", "fleet.geojson", "metrics.json")


def run_fleet_demo(
    out: str | Path = DEFAULT_OUT,
    vehicles: int = 3,
    *,
    cell_size: float = DEFAULT_CELL_SIZE,
    battery_km: float = DEFAULT_BATTERY_KM,
    altitude: float = 120.0,
    method: str = "auto",
    quiet: bool = False,
    **params: Any,
) -> dict[str, Any]:
    """Run the fleet demo: ``vehicles`` sorties from Hilo and Kona airports, planned as a team.

    Vehicles alternate between the two bases — Hilo, Kona, Hilo, Kona… —
    named ``hilo-1``, ``kona-1``, ``hilo-2``…, each with the battery of
    ``battery_km`` (moves = range / cell size). :func:`covplan.plan_fleet`
    plans them; the demo writes ``fleet.png`` (:func:`covplan.plot.plot_fleet`),
    ``fleet.geojson`` and one QGroundControl mission
    ``fleet-<name>.plan`` per vehicle (:func:`covplan.save_fleet`) and
    ``metrics.json``.

    Parameters
    ----------
    out
        Output directory (created if missing).
    vehicles
        How many vehicles (at least 1).
    cell_size, battery_km, altitude
        As for :func:`run_demo`.
    method
        The fleet method (:data:`covplan.fleet.FLEET_METHODS`).
    quiet
        No progress messages on stderr.
    **params
        Passed to :func:`covplan.plan_fleet` (e.g. ``iterations=``).

    Returns
    -------
    dict
        The content of ``metrics.json``: the grid, the team's metrics and,
        per vehicle, its base, reward (the cells it saw first), energy and moves.

    Raises
    ------
    CovplanInputError
        Bad cell size, battery, altitude, vehicle count or method, or
        ``out`` is a file.

    Examples
    --------
    >>> import tempfile
    >>> info = run_fleet_demo(tempfile.mkdtemp(), 2, cell_size=20_000, quiet=True)
    >>> [v["name"] for v in info["vehicles"]], info["method"]
    (['hilo-1', 'kona-1'], 'auto')
    """
    import json

    import matplotlib.pyplot as plt

    from covplan._errors import CovplanInputError
    from covplan._files import atomic_write
    from covplan.datasets import HILO_AIRPORT, KONA_AIRPORT, hawaii_grid
    from covplan.fleet import Vehicle, plan_fleet
    from covplan.grid import cell_at
    from covplan.io import save_fleet
    from covplan.outputs import _Progress, out_dir
    from covplan.plot import plot_fleet

    _check_args(float(cell_size), float(battery_km), float(altitude))
    if isinstance(vehicles, bool) or not isinstance(vehicles, int) or vehicles < 1:
        msg = f"fleet={vehicles!r} is not a whole number of vehicles >= 1; pass e.g. --fleet 3"
        raise CovplanInputError(msg)
    folder = out_dir(out)
    progress = _Progress(quiet, "covplan demo")
    progress.start(f"building the Island of Hawaiʻi grid at {cell_size:g} m cells")
    G = hawaii_grid(float(cell_size))
    progress.done(f"{G.number_of_nodes():,} cells")
    bases = {
        "hilo": cell_at(G, *HILO_AIRPORT, crs="EPSG:4326"),
        "kona": cell_at(G, *KONA_AIRPORT, crs="EPSG:4326"),
    }
    battery = float(battery_km) * 1000.0 / float(cell_size)
    team = []
    for i in range(vehicles):
        where = ("hilo", "kona")[i % 2]
        team.append(Vehicle(bases[where], battery, name=f"{where}-{i // 2 + 1}"))
    progress.start(f"planning {vehicles} flights ({method}) of {battery:g} moves")
    t0 = time.perf_counter()
    fleet = plan_fleet(G, team, method=method, **params)
    seconds = time.perf_counter() - t0
    m = fleet.metrics
    progress.done(f"team reward {m.reward:g}")
    fig, _ = plot_fleet(G, fleet, title=f"covplan demo: {vehicles} flights")
    atomic_write(folder / "fleet.png", lambda fh: fig.savefig(fh, format="png", dpi=120))
    plt.close(fig)
    files = ["fleet.png"]
    files += [p.name for p in save_fleet(G, fleet, folder / "fleet.geojson")]
    files += [p.name for p in save_fleet(G, fleet, folder / "fleet.plan", altitude=altitude)]
    per = []
    for i, (v, name, plan) in enumerate(zip(team, fleet.names, fleet.plans, strict=True)):
        per.append(
            {
                "name": name,
                "base": list(v.base),
                "reward": m.vehicle_rewards[i],
                "energy": m.energy[i],
                "moves": plan.metrics.moves,
                "unspent": m.unspent[i],
            }
        )
    info: dict[str, Any] = {
        "map": "hawaii",
        "crs": G.graph["crs"],
        "cell_size_m": float(cell_size),
        "cells": G.number_of_nodes(),
        "battery_km": float(battery_km),
        "battery_moves": battery,
        "method": method,
        "plan_seconds": round(seconds, 3),
        "team": {
            "reward": m.reward,
            "distinct_cells": m.distinct_cells,
            "repeated_cells": m.repeated_cells,
            "revisits": m.revisits,
            "total_energy": m.total_energy,
            "paper_score": m.paper_score,
        },
        "vehicles": per,
        "files": [*files, "metrics.json"],
    }
    atomic_write(folder / "metrics.json", json.dumps(info, indent=2) + "\n")
    return info
