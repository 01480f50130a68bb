"""Benchmark: a 20-capacity battery sweep against 20 independent plans.

Run ``python benchmarks/bench_sizing.py`` (``--uav multirotor`` or
``--uav fixed-wing`` for one aircraft, ``--wind 8,70`` for the trade wind).

On the Big Island at 1 km cells (``hawaii_grid(cell_size=1000)``) from Hilo
airport, for each aircraft, 20 capacities 25, 50, ..., 500 Wh:

* **sweep**: ``size_battery(G, base, uav, caps, refine=False)`` (the
  bisection off, so that both sides plan the same 20 capacities);
* **alone**: for each capacity that can take off,
  ``plan_coverage(apply_energy(G, uav, Battery(c), wind=wind), base, usable_wh)``.

It prints the seconds of each, the ratio alone / sweep, and checks that every
row of the sweep collects at least what its plan alone does (the rows that a
neighbour's walk improved are counted). Then the sweep with the bisection on
(its seconds and the extra rows).
"""

from __future__ import annotations

import argparse
import time

import covplan
from covplan.datasets import HILO_AIRPORT, hawaii_grid

CAPACITIES = [25.0 * k for k in range(1, 21)]


def _uav(name: str):
    return covplan.Multirotor() if name == "multirotor" else covplan.FixedWing()


def run(name: str, wind) -> None:
    G = hawaii_grid(cell_size=1_000)
    base = covplan.cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    uav = _uav(name)
    t0 = time.perf_counter()
    sweep = covplan.size_battery(G, base, uav, CAPACITIES, wind=wind, refine=False)
    t_sweep = time.perf_counter() - t0
    t0 = time.perf_counter()
    alone = {}
    for c in CAPACITIES:
        b = covplan.Battery(c)
        if uav.total_mass_kg(b) > uav.max_takeoff_kg:
            continue
        H = covplan.apply_energy(G, uav, b, wind=wind)
        alone[c] = covplan.plan_coverage(H, base, b.usable_wh).metrics.reward
    t_alone = time.perf_counter() - t0
    rows = sweep.table
    worse = better = 0
    for _, row in rows[rows["feasible"]].iterrows():
        r0 = alone[row["capacity_wh"]]
        worse += row["reward"] < r0
        better += row["reward"] > r0
    print(
        f"{name:<11} wind={wind!s:<9} {G.number_of_nodes():,} cells  feasible "
        f"{int(rows['feasible'].sum())}/20  sweep {t_sweep:7.1f} s  alone {t_alone:7.1f} s  "
        f"ratio alone/sweep {t_alone / t_sweep:5.2f}  rows better than alone {better}, "
        f"worse {worse}"
    )
    t0 = time.perf_counter()
    refined = covplan.size_battery(G, base, uav, CAPACITIES, wind=wind)
    t_ref = time.perf_counter() - t0
    best = refined.best
    print(
        f"{'':<11} with bisection: {t_ref:7.1f} s, {int(refined.table['refined'].sum())} "
        f"refined rows; best {best['capacity_wh']:g} Wh, reward {best['reward']:g}, "
        f"range {best['range_km']:.1f} km"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--uav", choices=["multirotor", "fixed-wing"], default=None)
    parser.add_argument("--wind", default=None, help="SPEED,FROM e.g. 8,70")
    args = parser.parse_args()
    wind = None
    if args.wind:
        speed, frm = (float(v) for v in args.wind.split(","))
        wind = (speed, frm)
    for name in [args.uav] if args.uav else ["multirotor", "fixed-wing"]:
        run(name, wind)


if __name__ == "__main__":
    main()
