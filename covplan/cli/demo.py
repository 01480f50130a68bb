"""``covplan demo``: plan a survey flight over the bundled Island of Hawaiʻi.

The options map onto :func:`covplan.demo.run_demo`, which does the work and
documents the files it writes; this module parses them and prints the summary
table.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from covplan.cli._common import add_energy_arguments, energy_rows, method_label
from covplan.demo import (
    DEFAULT_BATTERY_KM,
    DEFAULT_CELL_SIZE,
    DEFAULT_OUT,
    _default_method,
    run_demo,
    run_fleet_demo,
)

__all__ = ["add_arguments", "main"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the demo's options to its sub-command parser.

    Parameters
    ----------
    parser
        The ``covplan demo`` sub-command parser; options are added to it.

    Examples
    --------
    >>> import argparse
    >>> p = argparse.ArgumentParser()
    >>> add_arguments(p)
    >>> args = p.parse_args(["--cell-size", "5000", "--out", "demo-out"])
    >>> args.cell_size, args.out
    (5000.0, 'demo-out')
    """
    from covplan.planners import METHODS

    parser.add_argument(
        "--out",
        default=DEFAULT_OUT,
        metavar="DIR",
        help=f"output directory, created if missing (default ./{DEFAULT_OUT})",
    )
    parser.add_argument(
        "--cell-size",
        type=float,
        default=DEFAULT_CELL_SIZE,
        metavar="M",
        help=f"cell side in metres (default {DEFAULT_CELL_SIZE:g}; 100 is the real mission size)",
    )
    parser.add_argument(
        "--battery",
        type=float,
        default=DEFAULT_BATTERY_KM,
        metavar="KM",
        help=(
            f"battery as a flight range in km (default {DEFAULT_BATTERY_KM:g}); "
            "the planner's battery in moves is range / cell size"
        ),
    )
    parser.add_argument(
        "--method",
        default=None,
        choices=sorted(METHODS),
        help=f"planning method (default: plan_coverage's default, {_default_method()!r})",
    )
    parser.add_argument(
        "--altitude",
        type=float,
        default=120.0,
        metavar="M",
        help="mission altitude above the base in metres (default 120)",
    )
    parser.add_argument(
        "--fleet",
        type=int,
        default=None,
        metavar="N",
        help=(
            "plan N flights as a team instead (sorties alternating between Hilo and Kona "
            "airports, each with --battery): fleet.png, fleet.geojson, a mission per vehicle"
        ),
    )
    parser.add_argument(
        "--fleet-method",
        default="auto",
        choices=["auto", "lookahead", "optimal", "sequential"],
        help="with --fleet: the plan_fleet method (default auto)",
    )
    add_energy_arguments(parser, battery=False)
    parser.add_argument("--quiet", action="store_true", help="no progress messages")


def _summary(info: dict[str, Any], out: Path) -> str:
    m = info["metrics"]
    rows = [
        ("grid", f"{info['cells']:,} cells of {info['cell_size_m']:g} m ({info['crs']})"),
        ("base", f"Hilo International Airport, cell {tuple(info['base']['cell'])}"),
        *energy_rows(info),
        ("method", method_label(info)),
        ("moves", f"{m['moves']} ({info['targets']} targets)"),
        ("distinct cells", f"{m['distinct_cells']}"),
        ("reward", f"{m['reward']:g}"),
        ("unspent J2", f"{m['unspent']:g}"),
        ("revisits", f"{m['revisits']}"),
        ("paper score", f"{m['paper_score']:g}"),
        ("plan time", f"{info['plan_seconds']:.2f} s"),
    ]
    width = max(len(k) for k, _ in rows)
    lines = [f"  {k:<{width}}  {v}" for k, v in rows]
    files = ", ".join(info["files"])
    return "covplan demo: Island of Hawaiʻi\n" + "\n".join(lines) + f"\n  wrote {out}/: {files}"


def _fleet_summary(info: dict[str, Any], out: Path) -> str:
    t = info["team"]
    head = (
        f"covplan demo: Island of Hawaiʻi, {len(info['vehicles'])} flights ({info['method']})\n"
        f"  grid  {info['cells']:,} cells of {info['cell_size_m']:g} m; "
        f"battery {info['battery_moves']:g} moves each\n"
        f"  team  reward {t['reward']:g}, {t['distinct_cells']} distinct cells, "
        f"{t['repeated_cells']} seen more than once, energy {t['total_energy']:g}, "
        f"plan time {info['plan_seconds']:.2f} s\n"
    )
    rows = ["  vehicle    base        reward   energy  moves  unspent"]
    for v in info["vehicles"]:
        rows.append(
            f"  {v['name']:<10} {tuple(v['base'])!s:<10} {v['reward']:>7g} "
            f"{v['energy']:>8g} {v['moves']:>6} {v['unspent']:>8g}"
        )
    return head + "\n".join(rows) + f"\n  wrote {out}/: {', '.join(info['files'])}"


def main(args: argparse.Namespace) -> int:
    """Run ``covplan demo`` with parsed arguments; print the summary table.

    Parameters
    ----------
    args
        The parsed options of :func:`add_arguments`.

    Returns
    -------
    int
        The exit code, 0 on success.

    Examples
    --------
    >>> import argparse, tempfile
    >>> p = argparse.ArgumentParser()
    >>> add_arguments(p)
    >>> out = tempfile.mkdtemp()
    >>> code = main(p.parse_args(["--cell-size", "20000", "--out", out, "--quiet"]))
    ... # doctest: +ELLIPSIS
    covplan demo: Island of Hawaiʻi
      grid            26 cells of 20000 m (EPSG:32605)
    ...
    >>> code
    0
    """
    import matplotlib

    matplotlib.use("Agg")  # files only, no window, also without a display
    if getattr(args, "fleet", None) is not None:
        info = run_fleet_demo(
            args.out,
            args.fleet,
            cell_size=args.cell_size,
            battery_km=args.battery,
            method=args.fleet_method,
            altitude=args.altitude,
            quiet=args.quiet,
        )
        print(_fleet_summary(info, Path(args.out)))
        return 0
    info = run_demo(
        args.out,
        cell_size=args.cell_size,
        battery_km=args.battery,
        method=args.method,
        altitude=args.altitude,
        uav=args.uav,
        wind=args.wind,
        quiet=args.quiet,
    )
    print(_summary(info, Path(args.out)))
    return 0
