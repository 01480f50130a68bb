"""Benchmark: the GIS analyst's desk on the Big Island at 100 m cells (about a million).

Run ``python benchmarks/bench_gisdesk.py [--cell 100] [--out DIR]
[--restrict-only]``. It prints

* ``restrict``: seconds (wall-clock and CPU) to take a 25 km no-fly zone
  (about Kīlauea) out of the grid, with the copy of the graph and without
  (``grid_from_boundary``'s ``exclude=`` path), the cells removed and the
  load average (1 min) before and after;
* ``importance_from_raster``: seconds for a synthetic lon/lat GeoTIFF (a
  distance-to-summit hazard) over the island at three pixel sizes, per stat,
  with the number of pixels, microseconds per pixel and the ratio to the
  fastest run;
* ``save_grid`` / ``load_grid``: seconds, file size in MiB and bytes per
  cell of a GeoPackage of the grid, and whether the round trip is identical.

Times are wall-clock on whatever machine runs it unless marked CPU; compare
the ratios.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import networkx as nx
import numpy as np
import rasterio
from affine import Affine
from shapely.geometry import Point

import covplan
from covplan.airspace import _restrict_in_place
from covplan.datasets import hawaii_grid

#: Island bounds in lon/lat (a little wider than the coast).
BOUNDS = (-156.10, 18.88, -154.78, 20.30)
KILAUEA = (-155.27, 19.41)


def write_hazard(path: Path, pixel_deg: float) -> int:
    """A float32 GeoTIFF of exp(-distance to Kīlauea / 30 km), nodata over the sea's corner."""
    w = int(np.ceil((BOUNDS[2] - BOUNDS[0]) / pixel_deg))
    h = int(np.ceil((BOUNDS[3] - BOUNDS[1]) / pixel_deg))
    lon = BOUNDS[0] + (np.arange(w) + 0.5) * pixel_deg
    lat = BOUNDS[3] - (np.arange(h) + 0.5) * pixel_deg
    dx = (lon[None, :] - KILAUEA[0]) * 105_000.0
    dy = (lat[:, None] - KILAUEA[1]) * 110_500.0
    data = (100.0 * np.exp(-np.hypot(dx, dy) / 30_000.0)).astype("float32")
    data[: h // 8, : w // 8] = -1.0  # no data
    transform = Affine(pixel_deg, 0, BOUNDS[0], 0, -pixel_deg, BOUNDS[3])
    profile = {"driver": "GTiff", "height": h, "width": w, "count": 1, "dtype": "float32",
               "crs": "EPSG:4326", "transform": transform, "nodata": -1.0, "tiled": True,
               "compress": "deflate"}  # fmt: skip
    with rasterio.open(path, "w", **profile) as dst:
        dst.write(data, 1)
    return w * h


def timed(f, *args, **kw):
    t = time.perf_counter()
    out = f(*args, **kw)
    return out, time.perf_counter() - t


def timed_cpu(f, *args, **kw):
    """``f(...)``, its wall-clock seconds and its CPU seconds (``time.process_time``)."""
    t, c = time.perf_counter(), time.process_time()
    out = f(*args, **kw)
    return out, time.perf_counter() - t, time.process_time() - c


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cell", type=float, default=100.0)
    parser.add_argument("--out", type=Path, default=None, help="keep the files here")
    parser.add_argument("--restrict-only", action="store_true", help="stop after restrict")
    args = parser.parse_args()
    tmp = tempfile.TemporaryDirectory()
    out = args.out or Path(tmp.name)
    out.mkdir(parents=True, exist_ok=True)
    G, t_grid, c_grid = timed_cpu(hawaii_grid, args.cell)
    print(f"grid: {G.number_of_nodes():,} cells of {args.cell:g} m in {t_grid:.1f} s, "
          f"{c_grid:.1f} CPU s (the unit of the 'x grid' columns)")  # fmt: skip

    zone = Point(*KILAUEA)
    import geopandas as gpd

    zones = gpd.GeoDataFrame({"name": ["Kīlauea"]}, geometry=[zone], crs="EPSG:4326")
    zones = zones.to_crs(G.graph["crs"]).buffer(25_000).to_frame("geometry")
    load0 = os.getloadavg()[0]
    R, t_copy, c_copy = timed_cpu(covplan.restrict, G, zones)
    H = G.copy()
    _, t_inplace, c_inplace = timed_cpu(_restrict_in_place, H, zones, buffer=0.0, what="bench")
    print(
        f"restrict: {t_copy:.2f} s, {c_copy:.2f} CPU s ({t_copy / t_grid:.2f} x grid) with the "
        f"copy, {t_inplace:.2f} s, {c_inplace:.2f} CPU s ({t_inplace / t_grid:.2f} x grid) in "
        f"place (exclude=); {G.number_of_nodes() - R.number_of_nodes():,} cells removed; "
        f"load {load0:.1f}-{os.getloadavg()[0]:.1f}"
    )
    del H
    if args.restrict_only:
        return 0

    print("\nimportance_from_raster (lon/lat GeoTIFF over the UTM grid)")
    print(f"{'pixel':>10} {'pixels':>12} {'stat':>7} {'s':>7} {'us/pixel':>9} {'ratio':>6} "
          f"{'x grid':>7}")  # fmt: skip
    rows = []
    for pixel in (0.0030, 0.0010, 0.0003):  # about 330 m, 110 m, 33 m
        path = out / f"hazard_{pixel:g}.tif"
        n = write_hazard(path, pixel)
        for stat in ("mean", "max", "centre"):
            _, t = timed(covplan.importance_from_raster, G, path, stat=stat, how="replace")
            rows.append((pixel, n, stat, t))
    fastest = min(r[3] for r in rows)
    for pixel, n, stat, t in rows:
        print(f"{pixel:>9g}° {n:>12,} {stat:>7} {t:>7.2f} {1e6 * t / n:>9.3f} "
              f"{t / fastest:>6.1f} {t / t_grid:>7.2f}")  # fmt: skip

    save_grid = getattr(covplan, "save_grid", None)
    if save_grid is not None:
        print("\nsave_grid / load_grid (GeoPackage)")
        for label, graph in (("grid", G), ("restricted", R)):
            path = out / f"{label}.gpkg"
            _, ts = timed(save_grid, graph, path)
            back, tl = timed(covplan.load_grid, path)
            size = path.stat().st_size
            same = nx.utils.graphs_equal(graph, back) and list(graph) == list(back)
            print(
                f"{label:>10}: save {ts:.1f} s ({ts / t_grid:.1f} x grid), load {tl:.1f} s "
                f"({tl / t_grid:.1f} x grid), {size / 2**20:.0f} MiB "
                f"({size / graph.number_of_nodes():.0f} B/cell), identical: {same}"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
