"""Benchmark: the paper planner (``method="paper"``) from the paper's grid to the whole island.

Run ``python benchmarks/bench_plan.py`` (``--cases 15x15 100x100`` for a subset,
``--timeout 300`` seconds per case, ``--backend networkx`` by default,
``--instant-returns shortest`` for the planner's cheaper records).

Cases (battery in moves of energy 1):

* ``15x15``: the paper's Gaussian map, base ``[7, 6]``, B = 50;
* ``100x100``: ``importance_from_random`` (seed 0) on a 100 x 100 grid, base (50, 50), B = 400;
* ``hawaii-1km`` / ``hawaii-250m``: ``hawaii_grid`` at 1 km / 250 m cells, base
  Hilo airport, B = 1000.

Each case runs in a fresh subprocess (so a case over the timeout is stopped
and reported as ``timeout``) with ``COVPLAN_PATHS_BACKEND`` set to the chosen
backend, where covplan supports it. ``build`` is the graph's construction,
``plan`` the call to ``plan_coverage`` alone. Ratios are against ``15x15``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys

CASES = ("15x15", "100x100", "hawaii-1km", "hawaii-250m")


def _measure(case: str, instant_returns: str = "rewarded") -> dict:
    import time

    import covplan
    from covplan.datasets import (
        HILO_AIRPORT,
        cell_at,
        hawaii_grid,
        paper_base,
        paper_gaussian_map,
    )

    t0 = time.perf_counter()
    if case == "15x15":
        G, base, battery = paper_gaussian_map(), paper_base(7, 6), 50
    elif case == "100x100":
        G = covplan.importance_from_random(covplan.grid_from_dims(100, 100), seed=0)
        base, battery = (50, 50), 400
    else:
        G = hawaii_grid(1_000 if case == "hawaii-1km" else 250)
        base, battery = cell_at(G, *HILO_AIRPORT, crs="EPSG:4326"), 1000
    t1 = time.perf_counter()
    plan = covplan.plan_coverage(G, base, battery, method="paper", instant_returns=instant_returns)
    t2 = time.perf_counter()
    m = plan.metrics
    return {
        "nodes": G.number_of_nodes(),
        "build": t1 - t0,
        "plan": t2 - t1,
        "steps": len(plan.steps),
        "moves": m.moves,
        "reward": m.reward,
        "revisits": m.revisits,
        "unspent": m.unspent,
    }


def run(case: str, timeout: float, backend: str, instant_returns: str) -> dict:
    env = dict(os.environ, COVPLAN_PATHS_BACKEND=backend)
    code = (
        "import json, sys; sys.path.insert(0, sys.argv[1]); import bench_plan; "
        "print(json.dumps(bench_plan._measure(sys.argv[2], sys.argv[3])))"
    )
    here = os.path.dirname(os.path.abspath(__file__))
    try:
        proc = subprocess.run(
            [sys.executable, "-c", code, here, case, instant_returns],
            env=env,
            capture_output=True,
            text=True,
            timeout=timeout,
        )
    except subprocess.TimeoutExpired:
        return {"status": f"timeout (> {timeout:g} s)"}
    if proc.returncode != 0:
        return {"status": "error: " + proc.stderr.strip().splitlines()[-1]}
    return {"status": "ok", **json.loads(proc.stdout.strip().splitlines()[-1])}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", default=list(CASES), choices=CASES)
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds per case")
    ap.add_argument("--backend", default="networkx", help="COVPLAN_PATHS_BACKEND")
    ap.add_argument(
        "--instant-returns",
        default="rewarded",
        choices=("rewarded", "shortest"),
        help="the planner's instant_returns parameter",
    )
    args = ap.parse_args(argv)
    import covplan

    print(
        f"covplan {covplan.__version__}, Python {platform.python_version()}, "
        f"{platform.machine()}, {os.cpu_count()} cores, paths backend {args.backend!r}, "
        f"instant_returns={args.instant_returns!r}"
    )
    head = ("case", "nodes", "build s", "plan s", "x 15x15", "steps", "ms/step", "moves", "reward")
    print(" | ".join(head))
    ref = None
    for case in args.cases:
        r = run(case, args.timeout, args.backend, args.instant_returns)
        if r["status"] != "ok":
            print(f"{case} | {r['status']}")
            continue
        if case == "15x15":
            ref = r["plan"]
        ratio = f"{r['plan'] / ref:.0f}" if ref else "-"
        per = 1000 * r["plan"] / max(r["steps"], 1)
        print(
            f"{case} | {r['nodes']} | {r['build']:.2f} | {r['plan']:.2f} | {ratio} | "
            f"{r['steps']} | {per:.1f} | {r['moves']} | {r['reward']:g}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
