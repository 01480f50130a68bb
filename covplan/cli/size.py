"""``covplan size``: choose a battery for an area — sweep capacities, plan each, keep the best.

``covplan size BOUNDARY --base LON,LAT --uav multirotor|fixed-wing|FILE.toml
--capacities 50:1000:50 [--wind 8,70] [--cell-size M] [--method M] --out DIR``
(a negative longitude needs the ``=`` form: ``--base=-155.048,19.72``)
builds the grid of ``BOUNDARY`` (a vector file, every cell of importance 1;
or ``hawaii``: the bundled Island of Hawaiʻi with its volcano importance),
runs :func:`covplan.size_battery` with a progress bar and writes into
``DIR``:

=====================  ====================================================
``sizing.csv``         the sweep's table, one row per capacity
``sizing.png``         reward and range against capacity
                       (:func:`covplan.plot.plot_battery_sizing`)
``plan.png``           the best row's plan over the map
``plan.geojson``       its waypoints (lon/lat)
``plan.plan``          its QGroundControl mission
``plan.waypoints``     the same mission as a ``QGC WPL 110`` file
=====================  ====================================================

A UAV file is TOML with ``kind = "multirotor"`` or ``"fixed-wing"`` and any
parameters of :class:`covplan.Multirotor` / :class:`covplan.FixedWing`
(``airframe_kg = 2.5``, ...). ``--capacities`` is ``START:STOP:STEP``
(``STOP`` included when on the grid) or a comma-separated list.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import tomllib
from pathlib import Path
from typing import Any

from covplan._errors import CovplanInputError

__all__ = ["add_arguments", "main", "parse_capacities", "read_uav"]

#: Files ``covplan size`` writes (the plan's only when the best flight leaves the base).
SIZE_FILES = ("sizing.csv", "sizing.png", "plan.png", "plan.geojson", "plan.plan", "plan.waypoints")
UAV_KINDS = ("multirotor", "fixed-wing")


def parse_capacities(text: str) -> list[float]:
    """``"50:200:50"`` → ``[50, 100, 150, 200]``; ``"100,250"`` → ``[100, 250]``.

    Parameters
    ----------
    text
        ``START:STOP:STEP`` (``STOP`` included) or a comma-separated list, Wh.

    Returns
    -------
    list of float
        The capacities, Wh.

    Raises
    ------
    CovplanInputError
        Not numbers, a step <= 0, or no capacity.

    Examples
    --------
    >>> parse_capacities("50:200:50")
    [50.0, 100.0, 150.0, 200.0]
    >>> parse_capacities("100, 250")
    [100.0, 250.0]
    """
    hint = "give START:STOP:STEP in Wh (e.g. 50:1000:50) or a list (e.g. 100,200,400)"
    try:
        parts = [float(p) for p in text.split(":")] if ":" in text else []
        values = [] if ":" in text else [float(p) for p in text.split(",") if p.strip()]
        if ":" in text and len(parts) != 3:
            raise ValueError(text)
    except ValueError:
        msg = f"--capacities {text!r} is not a list of capacities; {hint}"
        raise CovplanInputError(msg) from None
    if parts:
        start, stop, step = parts
        if not step > 0 or not stop >= start:
            msg = f"--capacities {text!r}: STEP must be > 0 and STOP >= START; {hint}"
            raise CovplanInputError(msg)
        n = int((stop - start) / step + 1e-9) + 1
        return [start + k * step for k in range(n)]
    if not values:
        msg = f"--capacities {text!r} holds no capacity; {hint}"
        raise CovplanInputError(msg)
    return values


def read_uav(spec: str) -> Any:
    """The aircraft of ``--uav``: ``multirotor``, ``fixed-wing`` or a TOML file.

    Parameters
    ----------
    spec
        ``multirotor``, ``fixed-wing`` or the path of a TOML file.

    Returns
    -------
    FixedWing or Multirotor
        The aircraft.

    Raises
    ------
    CovplanInputError
        An unknown name, a missing or unreadable file, a bad ``kind``, an
        unknown key (with the closest spelling) or a bad value.

    Examples
    --------
    >>> read_uav("fixed-wing").airspeed_ms
    16.0
    """
    from covplan._validate import check_choice, did_you_mean
    from covplan.uav import FixedWing, Multirotor

    classes = {"multirotor": Multirotor, "fixed-wing": FixedWing}
    if spec in classes:
        return classes[spec]()
    path = Path(spec)
    if path.suffix.lower() != ".toml" or not path.is_file():
        msg = (
            f"--uav {spec!r} is neither multirotor, fixed-wing nor an existing .toml file"
            f"{did_you_mean(spec, UAV_KINDS)}"
        )
        raise CovplanInputError(msg)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        msg = f"--uav {spec!r} cannot be read as TOML: {exc}"
        raise CovplanInputError(msg) from None
    kind = check_choice(data.pop("kind", None), f"{path.name}: kind", UAV_KINDS)
    cls = classes[kind]
    fields = [f.name for f in dataclasses.fields(cls)]
    for key in data:
        if key not in fields:
            msg = (
                f"{path.name}: {key!r} is not a parameter of {cls.__name__}"
                f"{did_you_mean(key, fields)}; its parameters are {', '.join(fields)}"
            )
            raise CovplanInputError(msg)
    try:
        return cls(**data)
    except CovplanInputError as exc:
        msg = f"{path.name}: {exc}"
        raise CovplanInputError(msg) from None


def _pair(text: str, what: str, example: str) -> tuple[float, float]:
    try:
        a, b = (float(v) for v in text.split(","))
    except ValueError:
        msg = f"{what} {text!r} must be two numbers separated by a comma, e.g. {example}"
        raise CovplanInputError(msg) from None
    return a, b


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``covplan size`` to its sub-command parser.

    Parameters
    ----------
    parser
        The sub-command's parser.

    Examples
    --------
    >>> p = argparse.ArgumentParser()
    >>> add_arguments(p)
    >>> a = p.parse_args(["hawaii", "--base=-155.05,19.72", "--uav", "multirotor",
    ...                   "--capacities", "50:500:50", "--out", "o"])
    >>> a.uav, a.cell_size, a.method
    ('multirotor', 2500.0, 'auto')
    """
    from covplan.planners import METHODS
    from covplan.sizing import OBJECTIVES

    parser.add_argument(
        "boundary",
        metavar="BOUNDARY",
        help="boundary file (every cell importance 1), or 'hawaii' for the bundled island",
    )
    parser.add_argument(
        "--base",
        required=True,
        metavar="LON,LAT",
        help="the base (WGS84); write --base=-155.048,19.72 for a negative longitude",
    )
    parser.add_argument(
        "--uav", required=True, metavar="KIND|FILE", help="multirotor, fixed-wing or a UAV .toml"
    )
    parser.add_argument(
        "--capacities", required=True, metavar="A:B:STEP", help="capacities in Wh, e.g. 50:1000:50"
    )
    parser.add_argument("--wind", default=None, metavar="SPEED,FROM", help="e.g. 8,70 (m/s, deg)")
    parser.add_argument(
        "--cell-size", type=float, default=2_500.0, metavar="M", help="cell side (default 2500)"
    )
    parser.add_argument("--method", default="auto", choices=sorted(METHODS), help="planner")
    parser.add_argument(
        "--objective", default="reward", choices=list(OBJECTIVES), help="what the best maximises"
    )
    parser.add_argument(
        "--max-takeoff-kg", type=float, default=None, metavar="KG", help="take-off mass limit"
    )
    parser.add_argument(
        "--altitude", type=float, default=120.0, metavar="M", help="mission altitude (default 120)"
    )
    parser.add_argument("--out", required=True, metavar="DIR", help="output directory")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")


def _grid(boundary: str, cell_size: float) -> tuple[Any, Any]:
    from covplan.demo import _check_args
    from covplan.grid import grid_from_boundary, read_boundary

    _check_args(cell_size, 0.0, 120.0)
    if boundary == "hawaii":
        from covplan.datasets import hawaii_boundary, hawaii_grid

        return hawaii_grid(cell_size), hawaii_boundary()
    from covplan.importance import set_importance

    shape = read_boundary(boundary)
    G = grid_from_boundary(shape, cell_size)
    return set_importance(G, dict.fromkeys(G, 1.0)), shape


def main(args: argparse.Namespace) -> int:
    """Run ``covplan size`` with parsed arguments; print the best row.

    Parameters
    ----------
    args
        The parsed options of :func:`add_arguments`.

    Returns
    -------
    int
        The exit code, 0.

    Raises
    ------
    CovplanInputError
        Bad options: the base, capacities, aircraft, wind or output folder.

    Examples
    --------
    >>> import tempfile
    >>> p = argparse.ArgumentParser()
    >>> add_arguments(p)
    >>> out = tempfile.mkdtemp()
    >>> main(p.parse_args(["hawaii", "--base=-155.048,19.72", "--uav", "fixed-wing",
    ...      "--capacities", "100:300:100", "--cell-size", "20000", "--method", "paper",
    ...      "--out", out, "--quiet"]))  # doctest: +ELLIPSIS
    covplan size: best battery ... Wh ...
    0
    """
    import matplotlib

    matplotlib.use("Agg")
    from covplan._files import atomic_write
    from covplan.energy import apply_energy
    from covplan.grid import cell_at
    from covplan.io import save_plan, save_qgc_plan, save_waypoints
    from covplan.outputs import _savefig
    from covplan.plot import plot_battery_sizing, plot_plan
    from covplan.sizing import size_battery

    caps = parse_capacities(args.capacities)
    uav = read_uav(args.uav)
    lon, lat = _pair(args.base, "--base", "-155.048,19.72")
    wind = None if args.wind is None else _pair(args.wind, "--wind", "8,70")
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        msg = f"--out {str(out)!r} is a file; give a directory (it is created if missing)"
        raise CovplanInputError(msg)
    G, boundary = _grid(args.boundary, float(args.cell_size))
    base = cell_at(G, lon, lat, crs="EPSG:4326")
    sizing = size_battery(
        G,
        base,
        uav,
        caps,
        wind=wind,
        method=args.method,
        objective=args.objective,
        max_takeoff_kg=args.max_takeoff_kg,
        progress=not args.quiet,
    )
    out.mkdir(parents=True, exist_ok=True)
    atomic_write(out / "sizing.csv", sizing.table.to_csv(index=False))
    fig, _ = plot_battery_sizing(sizing)
    _savefig(fig, out / "sizing.png")
    written = ["sizing.csv", "sizing.png"]
    best = sizing.best
    if best is None:
        print(f"covplan size: no capacity can take off; wrote {out}/: sizing.csv, sizing.png")
        return 0
    i = int(best.name)
    plan = sizing.plans[i]
    assert plan is not None  # a feasible row has its plan
    H = apply_energy(G, sizing.uav, sizing.battery_of(i), wind=sizing.wind)
    fig, _ = plot_plan(H, plan, boundary=boundary, wind=sizing.wind is not None)
    _savefig(fig, out / "plan.png")
    written.append("plan.png")
    if len(plan.walk) > 1:
        save_plan(H, plan, out / "plan.geojson")
        save_qgc_plan(H, plan, out / "plan.plan", altitude=float(args.altitude))
        save_waypoints(H, plan, out / "plan.waypoints", altitude=float(args.altitude))
        written += ["plan.geojson", "plan.plan", "plan.waypoints"]
    else:
        print("covplan size: the best flight does not leave the base: no mission", file=sys.stderr)
    print(
        f"covplan size: best battery {best['capacity_wh']:g} Wh ({args.objective}): "
        f"{best['battery_kg']:.2f} kg, take-off {best['takeoff_kg']:.2f} kg, "
        f"{best['endurance_min']:.0f} min, reward {best['reward']:g}, "
        f"{int(best['cells'])} cells; wrote {out}/: {', '.join(written)}"
    )
    return 0
