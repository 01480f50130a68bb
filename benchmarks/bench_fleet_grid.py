"""Benchmark: plan_fleet's lookahead against sequential on the Island of Hawaiʻi grid.

Run ``python benchmarks/bench_fleet_grid.py [--cell 2500] [--battery 40] [--progress]``:
three UAVs (two from Hilo airport, one from Kona airport), unit energy per
move, on :func:`covplan.datasets.hawaii_grid`. Prints the team reward of
``sequential`` (planner ``"paper"``), of ``sequential`` with
``planner="lookahead"`` and of ``lookahead`` (the joint moves), the ratio
lookahead / sequential, and the seconds of each; then the upper bound of
issue 18: the flights from one base chain into one closed flight of their
summed budgets, whose proven dual bound (single-flight ``optimal`` within
``--bound-time`` seconds per base) bounds them; summed over the bases
(``covplan._fleet_milp.chained_bound``). ``--bound-time 0`` skips it.
Seconds are wall (CPU) with the load average.
"""

from __future__ import annotations

import argparse
import os
import time

from covplan import Vehicle, cell_at, plan_fleet
from covplan._fleet_milp import chained_bound
from covplan.datasets import HILO_AIRPORT, KONA_AIRPORT, hawaii_grid


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cell", type=float, default=2500.0)
    ap.add_argument("--battery", type=float, nargs="+", default=[40.0])
    ap.add_argument("--progress", action="store_true")
    ap.add_argument("--bound-time", type=float, default=240.0)
    ap.add_argument("--skip-lookahead", action="store_true")
    args = ap.parse_args(argv)
    G = hawaii_grid(args.cell)
    hilo = cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    kona = cell_at(G, *KONA_AIRPORT, crs="EPSG:4326")
    print(f"# hawaii_grid({args.cell:g}): {G.number_of_nodes()} cells; Hilo {hilo}, Kona {kona}")
    print(
        "| battery | sequential (paper) | s | sequential (lookahead) | s | lookahead | s | gain |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for b in args.battery:
        vs = [Vehicle(hilo, b, name="hilo-1"), Vehicle(kona, b, name="kona"),
              Vehicle(hilo, b, name="hilo-2")]  # fmt: skip
        row = f"| {b:g} |"
        rewards = []
        for method, planner in (("sequential", "paper"), ("sequential", "lookahead"),
                                ("lookahead", "paper")):  # fmt: skip
            if args.skip_lookahead and "lookahead" in (method, planner):
                row += " – | – |"
                rewards.append(float("nan"))
                continue
            t0, c0 = time.perf_counter(), time.process_time()
            fleet = plan_fleet(G, vs, method=method, planner=planner, progress=args.progress)
            dt, cpu = time.perf_counter() - t0, time.process_time() - c0
            rewards.append(fleet.metrics.reward)
            row += f" {fleet.metrics.reward:g} | {dt:.1f} ({cpu:.1f} CPU) |"
            if "team_search_reward" in fleet.info:
                i = fleet.info
                print(f"# re-planning moves {i['moves_reward']:g}; grid team search "
                      f"{i['team_search_reward']:g} in {i['team_search_cpu']:.1f} CPU s, "
                      f"kept: {i['team_kept']}", flush=True)  # fmt: skip
        print(f"{row} {rewards[2] / rewards[0]:.3f} |", flush=True)
        print(f"# load average {os.getloadavg()[0]:.2f}", flush=True)
        if args.bound_time > 0:
            t0, c0 = time.perf_counter(), time.process_time()
            res = chained_bound(G, [v.base for v in vs], [v.battery for v in vs],
                                solver="auto", time_limit=args.bound_time)  # fmt: skip
            dt, cpu = time.perf_counter() - t0, time.process_time() - c0
            for base, budget, bound, reward, status in res["bases"]:
                print(f"# base {base}: one flight of {budget:g}: bound {bound:g}, "
                      f"best found {reward:g} ({status})")  # fmt: skip
            print(f"| {b:g} | bound (chained flights) | {res['bound']:g} | "
                  f"{dt:.1f} ({cpu:.1f} CPU) | lookahead / bound "
                  f"{rewards[2] / res['bound']:.3f} |", flush=True)  # fmt: skip
            print(f"# load average {os.getloadavg()[0]:.2f}", flush=True)


if __name__ == "__main__":
    main()
