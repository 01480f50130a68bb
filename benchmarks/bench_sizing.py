"""Benchmark: a 20-capacity battery sweep against 20 independent plans.

Run ``python benchmarks/bench_sizing.py`` (``--uav multirotor`` or
``--uav fixed-wing`` for one aircraft, ``--wind 8,70`` for the trade wind).

On the Big Island at 1 km cells (``hawaii_grid(cell_size=1000)``) from Hilo
airport, for each aircraft, 20 capacities 25, 50, ..., 500 Wh:

* **sweep**: ``size_battery(G, base, uav, caps, refine=False)`` (the
  bisection off, so that both sides plan the same 20 capacities);
* **alone**: for each capacity that can take off,
  ``plan_coverage(apply_energy(G, uav, Battery(c), wind=wind), base, usable_wh)``.

It prints the CPU seconds (``time.process_time``) and wall seconds of each,
the load average, the ratio alone / sweep (of CPU seconds: the machine is
shared), and checks that every row of the sweep collects at least what its
plan alone does, how many rows were taken by an earlier row's proof of
optimality (no search of their own; of them, how many by their own bound of
moves, collected by a shorter row's walk extended by detours) and how many
have the very same walk. Then, unless
``--no-bisection``, the sweep with the bisection on (its seconds and the extra
rows). ``--count N`` plans the first N capacities only (the fixed wing's plans
are long).
"""

from __future__ import annotations

import argparse
import time

import covplan
from covplan.datasets import HILO_AIRPORT, hawaii_grid

CAPACITIES = [25.0 * k for k in range(1, 21)]


def _uav(name: str):
    return covplan.Multirotor() if name == "multirotor" else covplan.FixedWing()


def _load() -> str:
    with open("/proc/loadavg", encoding="ascii") as f:
        return f.read().split()[0]


def _timed(f):
    load0 = _load()
    c0, w0 = time.process_time(), time.perf_counter()
    out = f()
    return out, time.process_time() - c0, time.perf_counter() - w0, f"{load0}-{_load()}"


def run(name: str, wind, caps: list[float], bisection: bool) -> None:
    G = hawaii_grid(cell_size=1_000)
    base = covplan.cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    uav = _uav(name)
    sweep, c_sweep, w_sweep, l_sweep = _timed(
        lambda: covplan.size_battery(G, base, uav, caps, wind=wind, refine=False)
    )

    def alone_all():
        out = {}
        for c in caps:
            b = covplan.Battery(c)
            if uav.total_mass_kg(b) > uav.max_takeoff_kg:
                continue
            H = covplan.apply_energy(G, uav, b, wind=wind)
            out[c] = covplan.plan_coverage(H, base, b.usable_wh)
        return out

    alone, c_alone, w_alone, l_alone = _timed(alone_all)
    rows = sweep.table
    worse = better = same = proof = by_moves = 0
    moved: list[str] = []
    for i, row in rows[rows["feasible"]].iterrows():
        own = alone[row["capacity_wh"]]
        worse += row["reward"] < own.metrics.reward
        better += row["reward"] > own.metrics.reward
        same += sweep.plans[i].walk == own.walk
        proof += sweep.plans[i].info["sizing"].startswith("proof")
        if sweep.plans[i].info.get("sizing_bound") == "moves":
            by_moves += 1
            moved.append(f"{row['capacity_wh']:g}")
    n = len(caps)
    print(
        f"{name:<11} wind={wind!s:<9} {G.number_of_nodes():,} cells  feasible "
        f"{int(rows['feasible'].sum())}/{n}\n"
        f"  sweep  {c_sweep:7.1f} s CPU {w_sweep:7.1f} s wall  (load {l_sweep})\n"
        f"  alone  {c_alone:7.1f} s CPU {w_alone:7.1f} s wall  (load {l_alone})\n"
        f"  ratio alone/sweep {c_alone / c_sweep:5.2f} CPU, {w_alone / w_sweep:5.2f} wall;  "
        f"rows taken by proof {proof} ({by_moves} by their bound of moves), same walk {same}, "
        f"rows better than alone {better}, "
        f"worse {worse}\n  rows by their bound of moves (Wh): {', '.join(moved) or '-'}"
    )
    if not bisection:
        return
    refined, c_ref, w_ref, l_ref = _timed(
        lambda: covplan.size_battery(G, base, uav, caps, wind=wind)
    )
    best = refined.best
    print(
        f"  with bisection: {c_ref:7.1f} s CPU {w_ref:7.1f} s wall (load {l_ref}), "
        f"{int(refined.table['refined'].sum())} refined rows; best {best['capacity_wh']:g} Wh, "
        f"reward {best['reward']:g}, range {best['range_km']:.1f} km"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--uav", choices=["multirotor", "fixed-wing"], default=None)
    parser.add_argument("--wind", default=None, help="SPEED,FROM e.g. 8,70")
    parser.add_argument("--count", type=int, default=len(CAPACITIES), help="capacities planned")
    parser.add_argument("--no-bisection", action="store_true", help="skip the bisection run")
    args = parser.parse_args()
    wind = None
    if args.wind:
        speed, frm = (float(v) for v in args.wind.split(","))
        wind = (speed, frm)
    for name in [args.uav] if args.uav else ["multirotor", "fixed-wing"]:
        run(name, wind, CAPACITIES[: args.count], not args.no_bisection)


if __name__ == "__main__":
    main()
