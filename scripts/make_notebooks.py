"""Write the notebooks in ``notebooks/`` (without outputs) from the cells below.

The notebooks are generated so that their source lives in one reviewable
Python file and is always saved with no outputs (git keeps only the code and
prose). Edit the cells here, then run ``python scripts/make_notebooks.py``.
``tests/test_notebooks.py`` executes both notebooks from top to bottom.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

ROOT = Path(__file__).resolve().parents[1]

M = new_markdown_cell
C = new_code_cell

HAWAII = [
    M(
        """# Volcano survey flights over the Island of Hawaiʻi

This notebook plans UAV survey flights over the Big Island with covplan, the
way a GIS analyst would: from the island's boundary file and a volcano layer,
to a grid of cells with an importance each, to closed flights from two bases,
a comparison of planners, a battery sweep, and finally a mission for the
ground station and a GeoJSON for QGIS.

The data are the files covplan ships in `data/hawaii/`: the island's
coastline from OpenStreetMap (© OpenStreetMap contributors, ODbL) and the
volcano layer (summits from the Smithsonian Global Volcanism Program, rift
zones drawn approximately). See `data/README.md` for sources and accuracy."""
    ),
    M(
        """## Settings

The **cell size** is the unit of survey: about the ground footprint of the
camera (≈ 100 m at 120 m altitude). The planning time grows with the number of
cells, so this notebook defaults to 2 km cells; set the environment variable
`COVPLAN_CELL_SIZE` (metres) to change it — the automated test runs it at
10 km. The **range** of the aircraft is given in kilometres and turned into a
battery in moves (one move = one cell) below, so the plans mean the same
flight at any cell size."""
    ),
    C(
        """import os
from pathlib import Path

import geopandas as gpd
import matplotlib.pyplot as plt
import pandas as pd

import covplan
from covplan.planners import METHODS
from covplan.plot import plot_battery_sweep, plot_importance, plot_plan

CELL_SIZE = float(os.environ.get("COVPLAN_CELL_SIZE", "2000"))  # metres
RANGE_KM = 150.0  # usable range of the aircraft on one battery
DATA = Path("..") / "data" / "hawaii"
OUT = Path("output")
OUT.mkdir(exist_ok=True)

battery = RANGE_KM * 1_000 / CELL_SIZE  # in moves of one cell
print(f"cells of {CELL_SIZE:g} m; battery {battery:g} moves = {RANGE_KM:g} km")"""
    ),
    M(
        """## The boundary and the volcano layer

The boundary is a plain shapefile in lon/lat (EPSG:4326). The volcano layer is
a GeoPackage with points (summits) and lines (rift zones), each feature with
an `importance` class: 100 for the active summits (Kīlauea, Mauna Loa), 10
for Hualālai, Mauna Kea and the rift zones, 1 for Kohala."""
    ),
    C(
        """boundary = gpd.read_file(DATA / "big_island.shp")
volcanoes = gpd.read_file(DATA / "volcanoes.gpkg")
print(boundary.crs, f"{boundary.to_crs(boundary.estimate_utm_crs()).area.iloc[0] / 1e6:,.0f} km²")
volcanoes[["name", "kind", "status", "importance"]]"""
    ),
    M(
        """## The grid

`grid_from_boundary` projects the lon/lat boundary to its UTM zone (5N,
EPSG:32605) and keeps every square cell whose centre is on land. The result
is a plain `networkx.Graph`: nodes `(row, col)` with the cell centre `x`,
`y` in metres, edges between neighbouring cells with the `energy` of the move
(1 per move)."""
    ),
    C(
        """G = covplan.grid_from_boundary(boundary, CELL_SIZE, name="hawaii")
print(G)
print(G.graph["crs"], "raster", G.graph["shape"])"""
    ),
    M(
        """## Importance

Every land cell starts at 1. The rift zones mark the cells within 1.5 km of
their centre lines (or crossed by them) with their class, and each summit the
cells within 5 km. Where layers overlap the larger value wins. This is the
same layering as `covplan.datasets.hawaii_grid`."""
    ),
    C(
        """covplan.set_importance(G, {n: 1.0 for n in G})
rifts = volcanoes[volcanoes.kind == "rift"]
summits = volcanoes[volcanoes.kind == "summit"]
covplan.importance_from_lines(G, rifts, "importance", width=3_000)
covplan.importance.importance_from_points(G, summits, "importance", radius=5_000)

levels = pd.Series([v for _, v in G.nodes(data="importance")]).value_counts().sort_index()
levels.rename("cells").to_frame()"""
    ),
    C("""fig, ax = plot_importance(G, boundary=boundary, figsize=(7, 7))"""),
    M(
        """## Two bases

Hilo International Airport on the east coast, and Kīlauea's summit (a
field team's launch site next to the most active volcano). `cell_at` turns a
lon/lat into the cell holding it."""
    ),
    C(
        """from covplan.datasets import HILO_AIRPORT, KILAUEA_SUMMIT

bases = {
    "Hilo airport": covplan.cell_at(G, *HILO_AIRPORT, crs="EPSG:4326"),
    "Kīlauea summit": covplan.cell_at(G, *KILAUEA_SUMMIT, crs="EPSG:4326"),
}
bases"""
    ),
    M(
        """## Plans: the paper's planner and the improved one

`method="paper"` is the seed paper's greedy planner: it picks one target at a
time and keeps the way home open. `method="lookahead"` is covplan's improved
heuristic, which plans the sequence of targets as a whole and spends leftover
battery on detours. Both return a closed walk that fits the battery; the
metrics are recomputed from the walk by `covplan.evaluate`, so they compare
like with like."""
    ),
    C(
        """print("registered methods:", sorted(METHODS))
methods = ["paper", "lookahead"]
plans = {}
for base_name, base in bases.items():
    for method in methods:
        plans[base_name, method] = covplan.plan_coverage(G, base, battery, method=method)

table = pd.DataFrame(
    [{"base": b, "method": m, **p.metrics.as_dict()} for (b, m), p in plans.items()]
)
columns = ["moves", "distinct_cells", "reward", "unspent", "revisits", "paper_score"]
table[["base", "method", *columns]]"""
    ),
    C(
        """fig, axes = plt.subplots(2, 2, figsize=(13, 13))
for ax, ((base_name, method), plan) in zip(axes.flat, plans.items(), strict=True):
    plot_plan(G, plan, ax=ax, boundary=boundary, colorbar=False)
    ax.set_title(
        f"{base_name} — {method}\\n"
        f"reward {plan.metrics.reward:g}, score {plan.metrics.paper_score:g}"
    )
fig.tight_layout()"""
    ),
    M(
        """## How much battery? (the paper's Fig. 7, on the real island)

The score of a flight — reward of the distinct cells, minus 100 per revisit
and 1 per unspent unit — against the starting battery, for each base and
planner. Where the curve flattens, a bigger battery buys little."""
    ),
    C(
        """rows = []
for fraction in (0.5, 1.0, 1.5):
    b = round(fraction * battery)
    for base_name, base in bases.items():
        for method in methods:
            if b == battery:  # planned above
                m = plans[base_name, method].metrics
            else:
                m = covplan.plan_coverage(G, base, b, method=method).metrics
            rows.append(
                {"map": "hawaii", "base": base_name, "method": method, "battery": b, **m.as_dict()}
            )
sweep = pd.DataFrame(rows)
fig, ax = plot_battery_sweep(sweep)
sweep.pivot_table(index="battery", columns=["base", "method"], values="paper_score")"""
    ),
    M(
        """## Which battery? (physical energy, battery sizing)

The battery above is a number of moves. With a real aircraft the battery's
mass is part of what it carries: a bigger pack flies farther but draws more
power. `covplan.size_battery` sweeps battery capacities in watt-hours, plans
a flight from Hilo for each on that battery's own energy graph (here a fixed
wing, in still air and in an 8 m/s trade wind from 70°), marks those too
heavy to take off, and bisects to the lightest battery that still reaches
the best reward. Coarse cells keep it quick; see `docs/sizing.md` for more."""
    ),
    C(
        """from covplan.datasets import HILO_AIRPORT, hawaii_grid
from covplan.plot import plot_battery_sizing

G_size = hawaii_grid(cell_size=10_000)
hilo = covplan.cell_at(G_size, *HILO_AIRPORT, crs="EPSG:4326")
fig, axes = plt.subplots(1, 2, figsize=(13, 4.6), layout="constrained")
sizings = {}
for ax, wind in zip(axes, [None, (8.0, 70.0)], strict=True):
    sizings[wind] = covplan.size_battery(
        G_size, hilo, covplan.FixedWing(), range(100, 601, 100), wind=wind, method="paper"
    )
    plot_battery_sizing(sizings[wind], ax=ax, title="still air" if wind is None else "trade wind")
sizings[None].table[["capacity_wh", "takeoff_kg", "range_km", "reward", "feasible", "refined"]]"""
    ),
    M(
        """## Export the chosen plan

Take the plan with the best score and write it for the GIS (GeoJSON
waypoints, lon/lat, open it in QGIS) and for the ground station (a
QGroundControl `.plan` mission: takeoff, one waypoint per cell, return to
launch, at 120 m above the base). Check any mission in the ground station
before flying it: covplan knows nothing of terrain or airspace."""
    ),
    C(
        """best_base, best_method = max(plans, key=lambda key: plans[key].metrics.paper_score)
best = plans[best_base, best_method]
print(f"chosen: {best_method} from {best_base}, score {best.metrics.paper_score:g}")

from covplan.io import save_plan, save_qgc_plan

geojson = save_plan(G, best, OUT / "hawaii_plan.geojson")
mission = save_qgc_plan(G, best, OUT / "hawaii.plan", altitude=120)
print(geojson, mission)
gpd.read_file(geojson).head()"""
    ),
    M(
        """## Three days of flights that build on each other

An observatory flies again the next day. `covplan.mark_visited` writes into the
grid which cells each day's flights saw (node attributes `visits` and
`last_visit`; with no `time=`, days are counted 1, 2, 3...), and
`plan_fleet(..., visited=True, revisit_after=3)` plans the next day on what is
left: a cell seen `d` days ago is worth `importance × min(1, d / 3)`. Two UAVs,
one from Hilo and one from Kona, each with a 120 km range, on 5 km cells (a
quick section; the fleet planners are described in the docs' *Fleets and
sorties* page)."""
    ),
    C(
        """from covplan.datasets import HILO_AIRPORT, KONA_AIRPORT, hawaii_grid
from covplan.plot import plot_fleet

D = hawaii_grid(5000)
hilo = covplan.cell_at(D, *HILO_AIRPORT, crs="EPSG:4326")
kona = covplan.cell_at(D, *KONA_AIRPORT, crs="EPSG:4326")
team = [covplan.Vehicle(hilo, 24, name="hilo"), covplan.Vehicle(kona, 24, name="kona")]
fig, axes = plt.subplots(1, 3, figsize=(16, 6))
days = []
for day, ax in zip((1, 2, 3), axes, strict=True):
    fleet = covplan.plan_fleet(D, team, method="sequential", visited=True, revisit_after=3)
    plot_fleet(D, fleet, ax=ax, title=f"day {day}: team reward {fleet.metrics.reward:.4g}")
    covplan.mark_visited(D, fleet)  # day 1, 2, 3
    seen = sum(1 for _, v in D.nodes(data="visits") if v)
    days.append({"day": day, "reward": fleet.metrics.reward, "seen so far": seen})
pd.DataFrame(days)"""
    ),
]

PAPER = [
    M(
        """# The paper's Figs. 5–7, reproduced

The seed paper (Snyder, Shriwastav, Morrison-Fogel, Song, *Path Planning for
Optimal Coverage of Areas with Nonuniform Importance*, AIAA) runs its planner
on two 15 × 15 maps: a multivariate-Gaussian map and a Hawaiʻi island map,
with cell scores 0 / 1 / 10 / 100, from the bases `[7, 6]` (Mauna Loa's
summit) and `[13, 8]` (Hilo). covplan recreates both maps
(`covplan.datasets.paper_gaussian_map`, `paper_hawaii_map`) and converts the
paper's `[x, y]` bases to its `(row, col)` nodes with `paper_base`. The
figures below are covplan's `method="paper"` on those maps."""
    ),
    C(
        """import matplotlib.pyplot as plt
import pandas as pd

import covplan
from covplan.datasets import hawaii_boundary, paper_base, paper_gaussian_map, paper_hawaii_map
from covplan.plot import plot_battery_sweep, plot_plan

maps = {"gaussian": paper_gaussian_map(), "hawaii": paper_hawaii_map()}
outlines = {"gaussian": None, "hawaii": hawaii_boundary()}  # the coastline over the 11.5 km cells
bases = {"[7, 6]": paper_base(7, 6), "[13, 8]": paper_base(13, 8)}
bases"""
    ),
    M(
        """## Figs. 5 and 6: trajectories for batteries 25 and 50

Each panel: the importance map (red 100, yellow 10, green 1, blue 0), the base
as a white square, targets as white dots, the outbound leg in black and the
return leg in purple."""
    ),
    C(
        """def trajectories(map_name):
    G = maps[map_name]
    fig, axes = plt.subplots(2, 2, figsize=(11, 11))
    for row, (label, base) in enumerate(bases.items()):
        for col, battery in enumerate((25, 50)):
            plan = covplan.plan_coverage(G, base, battery, method="paper")
            plot_plan(G, plan, ax=axes[row, col], boundary=outlines[map_name], colorbar=False)
            axes[row, col].set_title(
                f"{map_name}, base {label}, B = {battery}\\n"
                f"reward {plan.metrics.reward:g}, "
                f"J2 = {plan.metrics.unspent:g}"
            )
    fig.tight_layout()
    return fig


fig5 = trajectories("gaussian")"""
    ),
    C("""fig6 = trajectories("hawaii")"""),
    M(
        """## Fig. 7: total score against starting battery

The paper's score of a flight: the importance of the distinct cells visited,
−100 per revisit and −1 per unspent battery unit, for batteries 20 to 60."""
    ),
    C(
        """rows = []
for map_name, G in maps.items():
    for label, base in bases.items():
        for battery in (20, 30, 40, 50, 60):
            m = covplan.plan_coverage(G, base, battery, method="paper").metrics
            rows.append({"map": map_name, "base": label, "battery": battery, **m.as_dict()})
results = pd.DataFrame(rows)
fig7, ax = plot_battery_sweep(results)
results.pivot_table(index="battery", columns=["map", "base"], values="paper_score")"""
    ),
]


def build(cells: list) -> nbformat.NotebookNode:
    nb = new_notebook(cells=cells)
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3",
        "language": "python",
    }
    nb.metadata["language_info"] = {"name": "python"}
    for i, cell in enumerate(nb.cells):
        cell["id"] = f"cell-{i:02d}"  # stable ids: regenerating gives no diff
    nbformat.validate(nb)
    return nb


NOTEBOOKS = {"hawaii_coverage.ipynb": HAWAII, "paper_figures.ipynb": PAPER}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "notebooks")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    for name, cells in NOTEBOOKS.items():
        path = args.out / name
        nbformat.write(build(cells), path)
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
