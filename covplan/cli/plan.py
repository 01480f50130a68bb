"""``covplan plan``: one plan on your own files, with the outputs of ``covplan demo``.

::

    covplan plan BOUNDARY --base LON,LAT (--battery KM | --battery-wh WH)
        [--uav KIND|FILE.toml] [--wind SPEED,FROM]
        [--importance FILE[:COLUMN[=VALUE]] ...] [--raster FILE] [--no-fly FILE ...]
        [--cell-size M] [--method NAME] [--out DIR]

The grid covers BOUNDARY (any vector file of polygons) with square cells of
``--cell-size`` metres in the boundary's UTM zone; every cell inside starts
at importance 1. Then, in this order:

``--importance FILE[:COLUMN[=VALUE]]`` (repeatable)
    A vector layer (the file's first layer) laid on the grid with
    ``how="max"``: polygons mark the cells whose centre they contain, lines
    the cells within ``--line-width / 2`` of them (default: one cell wide)
    and points the cell holding them (and those within ``--point-radius``).
    A file of mixed geometries is split by type. The feature's importance:

    - ``FILE``: its column ``importance`` (an error names the file's columns
      when there is none);
    - ``FILE:COLUMN``: its numeric column ``COLUMN`` (an empty value is an
      error: give a ``VALUE`` for them);
    - ``FILE:COLUMN=VALUE``: column ``COLUMN``, ``VALUE`` where it is empty;
    - ``FILE:=VALUE``: the number ``VALUE`` for every feature.
``--raster FILE``
    A GeoTIFF: each cell takes the mean of the raster over its square where
    that is above its importance (:func:`covplan.importance_from_raster`).
``--no-fly FILE`` (repeatable)
    Zones removed from the grid (:func:`covplan.restrict`); they are drawn
    hatched, and the ``.plan`` geofence excludes them (the boundary is its
    inclusion polygon).

The base is the cell holding ``LON,LAT`` (WGS 84); a negative longitude
needs the ``--base=-155.048,19.720`` spelling (argparse reads a lone
``-155...`` as an option). The battery and the
energy of a move (see :mod:`covplan.flight`): ``--battery KM`` alone plans in
moves (range / cell size); with ``--uav`` and/or ``--wind`` moves cost
watt-hours and the battery is the energy to fly KM in still air;
``--battery-wh WH`` carries ``covplan.Battery(WH)`` (its mass counts) and
plans with its usable energy. The files written are those of
:func:`covplan.outputs.save_outputs`, with ``metrics.json`` recording every
setting above.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path
from typing import Any

from covplan._errors import CovplanInputError
from covplan._files import read_vector
from covplan.cli._common import add_energy_arguments, energy_rows, method_label, parse_lonlat

__all__ = ["add_arguments", "main", "parse_importance"]

#: Default cell side, metres.
DEFAULT_CELL_SIZE = 1_000.0
#: Default output directory.
DEFAULT_OUT = "covplan-plan"

_GEOMS = {
    "polygons": ("Polygon", "MultiPolygon"),
    "lines": ("LineString", "MultiLineString", "LinearRing"),
    "points": ("Point", "MultiPoint"),
}


def parse_importance(text: str) -> tuple[str, str | None, float | None]:
    """``FILE[:COLUMN[=VALUE]]`` as ``(file, column, value)``.

    ``COLUMN`` empty (``FILE:=VALUE``) is ``None``: the constant ``VALUE``.
    A ``FILE`` that exists as given is taken whole (a colon in its name is
    kept).

    Parameters
    ----------
    text
        The option's value.

    Returns
    -------
    tuple
        ``(file, column, value)``.

    Raises
    ------
    CovplanInputError
        An empty file name or a ``VALUE`` that is not a number.

    Examples
    --------
    >>> parse_importance("zones.gpkg")
    ('zones.gpkg', 'importance', None)
    >>> parse_importance("zones.gpkg:hazard=1")
    ('zones.gpkg', 'hazard', 1.0)
    >>> parse_importance("zones.gpkg:=50")
    ('zones.gpkg', None, 50.0)
    """
    if Path(text).exists() or ":" not in text:
        return text, "importance", None
    path, _, spec = text.rpartition(":")
    column, eq, raw = spec.partition("=")
    value: float | None = None
    if eq:
        try:
            value = float(raw)
        except ValueError:
            value = math.nan
        if not math.isfinite(value):
            msg = (
                f"--importance {text!r}: VALUE {raw!r} must be a finite number "
                "(FILE:COLUMN=VALUE or FILE:=VALUE, e.g. zones.gpkg:=10)"
            )
            raise CovplanInputError(msg)
    elif not column:
        msg = f"--importance {text!r}: give a COLUMN after ':' (FILE:COLUMN) or FILE:=VALUE"
        raise CovplanInputError(msg)
    return path, (column or None), value


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``covplan plan`` to its sub-command parser.

    Parameters
    ----------
    parser
        The sub-command's parser.

    Examples
    --------
    >>> p = argparse.ArgumentParser()
    >>> add_arguments(p)
    >>> a = p.parse_args(["maui.gpkg", "--base=-156.43,20.89", "--battery", "40"])
    >>> a.boundary, a.base, a.battery, a.cell_size
    ('maui.gpkg', (-156.43, 20.89), 40.0, 1000.0)
    """
    from covplan.planners import METHODS

    parser.add_argument("boundary", metavar="BOUNDARY", help="vector file of the area (polygons)")
    parser.add_argument(
        "--base",
        type=parse_lonlat,
        required=True,
        metavar="LON,LAT",
        help=(
            "the take-off and landing point, degrees (WGS 84); write --base=LON,LAT when LON "
            "is negative, e.g. --base=-155.048,19.720"
        ),
    )
    add_energy_arguments(parser, battery=True)
    parser.add_argument(
        "--importance",
        action="append",
        default=[],
        metavar="FILE[:COLUMN[=VALUE]]",
        help=(
            "a vector layer of importance (repeatable): its column 'importance', COLUMN, "
            "COLUMN with VALUE where empty, or :=VALUE for every feature"
        ),
    )
    parser.add_argument("--raster", default=None, metavar="FILE", help="a GeoTIFF of importance")
    parser.add_argument(
        "--no-fly",
        action="append",
        default=[],
        metavar="FILE",
        help="a vector file of no-fly zones (repeatable)",
    )
    parser.add_argument(
        "--cell-size",
        type=float,
        default=DEFAULT_CELL_SIZE,
        metavar="M",
        help=f"cell side in metres (default {DEFAULT_CELL_SIZE:g})",
    )
    parser.add_argument(
        "--line-width",
        type=float,
        default=None,
        metavar="M",
        help="width of the band a line of --importance marks (default one cell)",
    )
    parser.add_argument(
        "--point-radius",
        type=float,
        default=0.0,
        metavar="M",
        help="radius a point of --importance marks around its cell (default 0: its cell)",
    )
    parser.add_argument("--method", default=None, choices=sorted(METHODS), help="planning method")
    parser.add_argument(
        "--altitude",
        type=float,
        default=120.0,
        metavar="M",
        help="mission altitude above the base in metres (default 120)",
    )
    parser.add_argument(
        "--out",
        default=DEFAULT_OUT,
        metavar="DIR",
        help=f"output directory, created if missing (default ./{DEFAULT_OUT})",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress messages")


def _layer(G: Any, text: str, *, width: float, radius: float) -> dict[str, Any]:
    import pandas as pd

    from covplan import importance

    path, column, value = parse_importance(text)
    gdf = read_vector(path, "--importance file")
    if column is None:
        gdf = gdf.assign(_importance=float(value))  # type: ignore[arg-type]
    else:
        if column not in gdf.columns or column == gdf.geometry.name:
            cols = [c for c in gdf.columns if c != gdf.geometry.name]
            msg = (
                f"--importance {text!r}: {Path(path).name!r} has no column {column!r} "
                f"(its columns: {', '.join(map(str, cols)) or 'none'}); give FILE:COLUMN, "
                "or FILE:=VALUE for one importance for every feature"
            )
            raise CovplanInputError(msg)
        values = pd.to_numeric(gdf[column], errors="coerce")
        bad = gdf[column].notna() & values.isna()
        if bad.any():
            msg = (
                f"--importance {text!r}: column {column!r} holds non-numbers "
                f"(e.g. {gdf[column][bad].iloc[0]!r}); give a numeric column"
            )
            raise CovplanInputError(msg)
        if values.isna().any():
            if value is None:
                msg = (
                    f"--importance {text!r}: column {column!r} is empty for "
                    f"{int(values.isna().sum())} feature(s); give FILE:{column}=VALUE "
                    "for their importance"
                )
                raise CovplanInputError(msg)
            values = values.fillna(value)
        gdf = gdf.assign(_importance=values.astype(float))
    kinds = gdf.geometry.geom_type
    used = 0
    for kind, types in _GEOMS.items():
        part = gdf[kinds.isin(types)]
        if not len(part):
            continue
        used += len(part)
        if kind == "polygons":
            importance.importance_from_polygons(G, part, "_importance")
        elif kind == "lines":
            importance.importance_from_lines(G, part, "_importance", width=width)
        else:
            importance.importance_from_points(G, part, "_importance", radius=radius)
    if used == 0:
        msg = f"--importance {text!r}: {Path(path).name!r} has no polygons, lines or points"
        raise CovplanInputError(msg)
    return {"file": path, "column": column, "value": value, "features": used}


def _check(args: argparse.Namespace) -> None:
    """Every option that can be checked before the work starts."""
    if not Path(args.boundary).exists():
        msg = f"BOUNDARY {args.boundary!r} not found; give a vector file of the area"
        raise CovplanInputError(msg)
    for text in args.importance:
        path = parse_importance(text)[0]
        if not Path(path).exists():
            msg = f"--importance file {path!r} not found"
            raise CovplanInputError(msg)
    for path in args.no_fly:
        if not Path(path).exists():
            msg = f"--no-fly file {path!r} not found"
            raise CovplanInputError(msg)
    if args.raster is not None and not Path(args.raster).exists():
        msg = f"--raster {args.raster!r} not found; give a GeoTIFF"
        raise CovplanInputError(msg)
    for name, value, low in (
        ("--cell-size", args.cell_size, 50.0),
        ("--altitude", args.altitude, 0.0),
    ):
        if not (math.isfinite(value) and value > low):
            msg = f"{name} {value:g} must be a finite number > {low:g}"
            raise CovplanInputError(msg)
    if args.line_width is not None and not (math.isfinite(args.line_width) and args.line_width > 0):
        msg = f"--line-width {args.line_width:g} must be a number of metres > 0"
        raise CovplanInputError(msg)
    if not (math.isfinite(args.point_radius) and args.point_radius >= 0):
        msg = f"--point-radius {args.point_radius:g} must be a number of metres >= 0"
        raise CovplanInputError(msg)


def run_plan(args: argparse.Namespace) -> dict[str, Any]:
    """Build the grid, plan and write the files; return ``metrics.json``'s content."""
    from covplan.airspace import restrict
    from covplan.flight import flight_graph, uav_from_spec
    from covplan.grid import cell_at, grid_from_boundary, read_boundary
    from covplan.importance import importance_from_raster
    from covplan.outputs import _Progress, out_dir, save_outputs
    from covplan.planners import plan_coverage

    _check(args)
    uav = None if args.uav is None else uav_from_spec(args.uav)
    folder = out_dir(args.out)
    progress = _Progress(args.quiet, "covplan plan")
    boundary = read_boundary(args.boundary)
    progress.start(f"building the grid of {Path(args.boundary).name} at {args.cell_size:g} m")
    G = grid_from_boundary(boundary, float(args.cell_size))
    progress.done(f"{G.number_of_nodes():,} cells")
    layers = [
        _layer(
            G,
            text,
            width=float(args.line_width or args.cell_size),
            radius=float(args.point_radius),
        )
        for text in args.importance
    ]
    if args.raster is not None:
        importance_from_raster(G, args.raster)
    base = cell_at(G, *args.base, crs="EPSG:4326")
    for path in args.no_fly:
        G = restrict(G, read_vector(path, "--no-fly file"))
    H, battery, energy = flight_graph(
        G, battery_km=args.battery, battery_wh=args.battery_wh, uav=uav, wind=args.wind
    )
    unit = "moves" if energy["energy_unit"] == "moves" else "Wh"
    progress.start(f"planning from {base} with battery {battery:g} {unit}")
    t0 = time.perf_counter()
    kwargs = {} if args.method is None else {"method": args.method}
    plan = plan_coverage(H, base, battery, **kwargs)
    plan_seconds = time.perf_counter() - t0
    progress.done(f"{plan.metrics.moves} moves, reward {plan.metrics.reward:g}")
    info: dict[str, Any] = {
        "boundary": str(args.boundary),
        "crs": G.graph["crs"],
        "cell_size_m": float(args.cell_size),
        "cells": G.number_of_nodes(),
        "base": {"cell": list(base), "lon": args.base[0], "lat": args.base[1]},
        "importance": layers,
        "raster": args.raster,
        "no_fly": list(args.no_fly),
        "battery_km": args.battery,
        "battery": battery,
        **energy,
        "plan_seconds": round(plan_seconds, 3),
    }
    return save_outputs(
        H,
        plan,
        folder,
        info=info,
        boundary=boundary,
        altitude=float(args.altitude),
        label="covplan plan",
        quiet=args.quiet,
    )


def main(args: argparse.Namespace) -> int:
    """Run ``covplan plan`` with parsed arguments; print the summary table.

    Parameters
    ----------
    args
        The parsed options of :func:`add_arguments`.

    Returns
    -------
    int
        The exit code, 0 (user errors raise a :class:`covplan.CovplanError`,
        which :func:`covplan.cli.main` turns into exit code 2).

    Examples
    --------
    >>> import argparse, tempfile
    >>> from importlib import resources
    >>> island = str(resources.files("covplan") / "data" / "big_island.geojson")
    >>> p = argparse.ArgumentParser()
    >>> add_arguments(p)
    >>> out = tempfile.mkdtemp()
    >>> args = [island, "--base=-155.048,19.720", "--battery", "100",
    ...         "--cell-size", "10000", "--out", out, "--quiet"]
    >>> main(p.parse_args(args))  # doctest: +ELLIPSIS
    covplan plan: big_island.geojson
      grid ...
    0
    """
    import matplotlib

    matplotlib.use("Agg")  # files only, no window, also without a display
    info = run_plan(args)
    m = info["metrics"]
    rows = [
        ("grid", f"{info['cells']:,} cells of {info['cell_size_m']:g} m ({info['crs']})"),
        ("base", f"cell {tuple(info['base']['cell'])}"),
        *energy_rows(info),
        ("method", method_label(info)),
        ("moves", f"{m['moves']} ({info['targets']} targets)"),
        ("reward", f"{m['reward']:g}"),
        ("paper score", f"{m['paper_score']:g}"),
    ]
    width = max(len(k) for k, _ in rows)
    lines = "\n".join(f"  {k:<{width}}  {v}" for k, v in rows)
    files = ", ".join(info["files"])
    print(f"covplan plan: {Path(args.boundary).name}\n{lines}\n  wrote {args.out}/: {files}")
    return 0
