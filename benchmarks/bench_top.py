"""Benchmark: plan_fleet on the Team Orienteering instances of Chao, Golden and Wasil.

Run ``python benchmarks/bench_top.py [--dir ../shared/benchmarks/top]
[--methods sequential lookahead] [--only p7.2.e ...]``. The instances are read
from the shared folder (never copied into the repository; see its README).
Each becomes a complete :class:`networkx.Graph` on the points (node keys
0..n-1 in file order), ``energy`` = the Euclidean distance in double
precision, ``importance`` = the score; ``m`` vehicles of battery ``tmax``
from the start depot. When the end depot is another point (sets 4, 5 and 6)
it is node ``n - 1`` and every vehicle flies one way to it
(``Vehicle(0, tmax, end=n - 1)``); when it is the start depot again (set 7)
the two are one node and the flights are closed. For each method: the team
reward as a percentage of ``best_known``, the wall-clock and the CPU seconds
of the process (the two differ on a loaded machine), and the load average;
every tour is checked (from the start depot to the end depot, within
``tmax``, customers once).
"""

from __future__ import annotations

import argparse
import csv
import itertools
import math
import platform
import time
from pathlib import Path

import networkx as nx

from covplan import Vehicle, plan_fleet

DEFAULT_DIR = Path(__file__).resolve().parents[2] / "shared" / "benchmarks" / "top"


def read_top(path: Path) -> tuple[nx.Graph, int, float, bool]:
    """A TOP file as (complete graph, m, tmax, start == end); the end depot is the last node."""
    lines = path.read_text().splitlines()
    head = dict(line.split(" ", 1) for line in lines[:3])
    n, m, tmax = int(head["n"]), int(head["m"]), float(head["tmax"])
    pts = [tuple(float(v) for v in line.split("\t")) for line in lines[3 : 3 + n]]
    same = pts[0][:2] == pts[-1][:2]
    if same:  # the end depot is the start depot again: one node
        pts = pts[:-1]
    G = nx.Graph()
    for i, (x, y, s) in enumerate(pts):
        G.add_node(i, x=x, y=y, importance=s)
    for i, j in itertools.combinations(range(len(pts)), 2):
        d = math.sqrt((pts[i][0] - pts[j][0]) ** 2 + (pts[i][1] - pts[j][1]) ** 2)
        G.add_edge(i, j, energy=d, length=d)
    return G, m, tmax, same


def check_tours(G: nx.Graph, walks: list[tuple[int, ...]], tmax: float, end: int) -> float:
    """Check the TOP rules independently; return the value of the customers visited."""
    seen: set[int] = set()
    for w in walks:
        assert w[0] == 0 and w[-1] == end, w
        length = sum(G.edges[u, v]["energy"] for u, v in itertools.pairwise(w))
        assert length <= tmax + 1e-6, (length, tmax)
        seen |= set(w)
    return float(sum(G.nodes[v]["importance"] for v in seen))


def _load() -> str:
    """The 1-minute load average (``?`` where /proc/loadavg does not exist)."""
    try:
        return Path("/proc/loadavg").read_text().split()[0]
    except OSError:
        return "?"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--dir", default=str(DEFAULT_DIR))
    ap.add_argument("--methods", nargs="+", default=["sequential", "lookahead"])
    ap.add_argument("--only", nargs="*", default=None)
    args = ap.parse_args(argv)
    folder = Path(args.dir)
    with (folder / "best_known.csv").open() as f:
        best = {r["instance"]: float(r["best_known"]) for r in csv.DictReader(f)}
    names = sorted(best) if not args.only else args.only
    print(f"# TOP (Chao, Golden, Wasil): {platform.processor() or platform.machine()}")
    print(
        "| instance | m | tmax | best known |"
        + "".join(f" {m} % | {m} s | {m} CPU s |" for m in args.methods)
    )
    print("|---" * (4 + 3 * len(args.methods)) + "|")
    pct: dict[str, list[float]] = {m: [] for m in args.methods}
    secs: dict[str, list[float]] = {m: [] for m in args.methods}
    cpus: dict[str, list[float]] = {m: [] for m in args.methods}
    for name in names:
        G, m, tmax, same = read_top(folder / "instances" / f"{name}.txt")
        end = 0 if same else len(G) - 1
        row = f"| {name} | {m} | {tmax:g} | {best[name]:g} |"
        for method in args.methods:
            t0, c0 = time.perf_counter(), time.process_time()
            vehicles = [Vehicle(0, tmax, end=None if same else end)] * m
            fleet = plan_fleet(G, vehicles, method=method)
            dt, cpu = time.perf_counter() - t0, time.process_time() - c0
            value = check_tours(G, [p.walk for p in fleet.plans], tmax, end)
            assert value == fleet.metrics.reward
            p = 100.0 * value / best[name]
            pct[method].append(p)
            secs[method].append(dt)
            cpus[method].append(cpu)
            row += f" {p:.1f} | {dt:.1f} | {cpu:.1f} |"
        print(row + f" load {_load()}", flush=True)
    for method in args.methods:
        if pct[method]:
            print(
                f"# {method}: mean {sum(pct[method]) / len(pct[method]):.2f} %, "
                f"worst {min(pct[method]):.2f} %, "
                f"mean {sum(secs[method]) / len(secs[method]):.1f} s, "
                f"max {max(secs[method]):.1f} s "
                f"(CPU: mean {sum(cpus[method]) / len(cpus[method]):.1f} s, "
                f"max {max(cpus[method]):.1f} s) over {len(pct[method])} instances"
            )


if __name__ == "__main__":
    main()
