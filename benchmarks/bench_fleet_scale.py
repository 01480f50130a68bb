"""Benchmark: a fleet on the 100 m island (issue 18's scale target).

Run ``python benchmarks/bench_fleet_scale.py [--cell 100] [--battery 1500]
[--methods sequential auto]``. ``hawaii_grid(cell_size=100)`` (about a
million cells, one unit of energy per move) and four vehicles of
``--battery`` moves: two sorties from Hilo airport and two from Kona airport.
Each method runs in its own child process (so that its peak resident memory,
``resource.getrusage(RUSAGE_SELF).ru_maxrss``, is its own) and prints the
CPU seconds (``time.process_time``) and wall seconds of the grid and of the
plan, the peak RSS, the planning calls, the team reward and each vehicle's,
the load average before and after, and the team reward against
``sequential``'s; ``single-paper`` and ``single-lookahead`` plan one flight
from Hilo airport (``plan_coverage``), for what a fleet costs against it.
Every walk is checked (from its base back to it, along
edges of the grid, within the battery) and the team reward recomputed from
the walks. The target: 4 vehicles × 1,500 moves within 3 minutes and 4 GiB
with the default method (``auto``).
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import resource
import subprocess
import sys
import time


def _load() -> str:
    try:
        return f"{os.getloadavg()[0]:.1f}"
    except OSError:
        return "?"


def child(method: str, cell: float, battery: float) -> dict:
    """Plan the fleet with ``method`` in this process; the figures as a dict."""
    import covplan
    from covplan.datasets import HILO_AIRPORT, KONA_AIRPORT, hawaii_grid

    load0 = _load()
    t0, c0 = time.perf_counter(), time.process_time()
    G = hawaii_grid(cell_size=cell)
    grid_s, grid_cpu = time.perf_counter() - t0, time.process_time() - c0
    grid_rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    hilo = covplan.cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    kona = covplan.cell_at(G, *KONA_AIRPORT, crs="EPSG:4326")
    vehicles = [
        covplan.Vehicle(hilo, battery, name="hilo-1"),
        covplan.Vehicle(kona, battery, name="kona-1"),
        covplan.Vehicle(hilo, battery, name="hilo-2"),
        covplan.Vehicle(kona, battery, name="kona-2"),
    ]
    if method.startswith("single-"):  # one flight, for the cost of a fleet against it
        vehicles = vehicles[:1]
        t0, c0 = time.perf_counter(), time.process_time()
        plan = covplan.plan_coverage(G, hilo, battery, method=method.split("-", 1)[1])
        plan_s, plan_cpu = time.perf_counter() - t0, time.process_time() - c0
        plans, shares, info = [plan], [plan.metrics.reward], {"planning_calls": 1}
        team = plan.metrics.reward
    else:
        t0, c0 = time.perf_counter(), time.process_time()
        fleet = covplan.plan_fleet(G, vehicles, method=method)
        plan_s, plan_cpu = time.perf_counter() - t0, time.process_time() - c0
        plans, shares, info = fleet.plans, fleet.metrics.vehicle_rewards, dict(fleet.info)
        team = fleet.metrics.reward
    seen = set()
    for plan, v in zip(plans, vehicles, strict=True):
        w = plan.walk
        assert w[0] == w[-1] == v.base
        energy = sum(G.edges[a, b]["energy"] for a, b in itertools.pairwise(w))
        assert energy <= v.battery + 1e-9
        seen |= set(w)
    reward = float(sum(G.nodes[n]["importance"] for n in seen))
    assert abs(reward - team) <= 1e-9 * max(1.0, reward)
    return {
        "method": method,
        "cells": G.number_of_nodes(),
        "grid_s": grid_s,
        "grid_cpu": grid_cpu,
        "grid_rss_mib": grid_rss,
        "plan_s": plan_s,
        "plan_cpu": plan_cpu,
        "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "reward": reward,
        "vehicle_rewards": list(shares),
        "moves": [len(p.walk) - 1 for p in plans],
        "calls": info.get("planning_calls"),
        "auto": info.get("auto"),
        "large": info.get("large"),
        "load": f"{load0} -> {_load()}",
    }


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cell", type=float, default=100.0)
    ap.add_argument("--battery", type=float, default=1500.0)
    ap.add_argument("--methods", nargs="+", default=["sequential", "auto"])
    ap.add_argument("--child", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(child(args.child, args.cell, args.battery)))
        return
    print(f"# fleet scale: hawaii_grid({args.cell:g}), 4 vehicles x {args.battery:g} moves")
    print(
        "| method | cells | grid CPU s (wall) | plan CPU s | plan wall s | peak RSS MiB |"
        " calls | team reward | per vehicle | vs sequential | load |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    base = None
    for method in args.methods:
        cmd = [
            sys.executable,
            __file__,
            "--cell",
            str(args.cell),
            "--battery",
            str(args.battery),
            "--child",
            method,
        ]
        out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
        r = json.loads(out.strip().splitlines()[-1])
        if method == "sequential":
            base = r["reward"]
        ratio = f"{r['reward'] / base:.3f}" if base else "-"
        print(
            f"| {method}{' (' + r['auto'] + ')' if r['auto'] else ''} | {r['cells']} | "
            f"{r['grid_cpu']:.1f} ({r['grid_s']:.1f}) | {r['plan_cpu']:.1f} | {r['plan_s']:.1f} | "
            f"{r['peak_rss_mib']:.0f} | {r['calls']} | {r['reward']:g} | "
            f"{', '.join(f'{x:g}' for x in r['vehicle_rewards'])} | {ratio} | {r['load']} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
