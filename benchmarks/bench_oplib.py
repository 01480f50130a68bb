"""Benchmark: planner quality on the public OPLib orienteering instances.

Run ``python benchmarks/bench_oplib.py [--dir ../shared/benchmarks/oplib]
[--time-limit 20]``. Each instance (read by ``benchmarks/oplib.py`` from the
shared folder, never copied into the repository) is a complete graph: base =
depot, battery = COST_LIMIT, energy = the TSPLIB distance. For each method the
reward as a percentage of ``best_known_value`` (all proven optima) and the
wall-clock seconds; ``optimal`` runs with ``--time-limit`` seconds,
``scip`` is ``optimal`` with ``solver="scip"`` (PySCIPOpt, a dependency of covplan;
left out when PySCIPOpt is missing) and ``lookahead-long`` is ``lookahead``
with ``iterations=2000``.
"""

from __future__ import annotations

import argparse
import importlib.util
import platform
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from oplib import DEFAULT_DIR, read_best_known, read_oplib

from covplan import plan_coverage

METHODS = ("paper", "lookahead", "lookahead-long", "optimal") + (
    ("scip",) if importlib.util.find_spec("pyscipopt") else ()
)
#: A longer search of the same heuristic: how much more time buys.
LONG = {"iterations": 2000}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--dir", default=str(DEFAULT_DIR))
    ap.add_argument("--time-limit", type=float, default=20.0)
    ap.add_argument("--methods", nargs="+", default=list(METHODS))
    args = ap.parse_args(argv)
    folder = Path(args.dir)
    best = read_best_known(folder)
    print(f"# OPLib: {len(best)} instances; {platform.processor() or platform.machine()}")
    head = "| instance | best known |" + "".join(f" {m} % | {m} s |" for m in args.methods)
    print(head)
    print("|---" * (2 + 2 * len(args.methods)) + "|")
    pct: dict[str, list[float]] = {m: [] for m in args.methods}
    secs: dict[str, list[float]] = {m: [] for m in args.methods}
    for name in sorted(best):
        inst = read_oplib(folder / "instances" / f"{name}.oplib")
        row = f"| {name} | {best[name]:g} |"
        for m in args.methods:
            params = {"time_limit": args.time_limit} if m in ("optimal", "scip") else {}
            method = m
            if m == "lookahead-long":
                method, params = "lookahead", dict(LONG)
            if m == "scip":
                method, params = "optimal", params | {"solver": "scip"}
            t0 = time.perf_counter()
            plan = plan_coverage(inst.G, inst.base, inst.battery, method=method, **params)
            dt = time.perf_counter() - t0
            p = 100.0 * plan.metrics.reward / best[name]
            pct[m].append(p)
            secs[m].append(dt)
            flag = ""
            if m in ("optimal", "scip"):
                flag = "*" if plan.info.get("status") == "optimal" else ""
            row += f" {p:.2f}{flag} | {dt:.1f} |"
        print(row, flush=True)
    row = "| **mean** | |"
    for m in args.methods:
        row += f" {sum(pct[m]) / len(pct[m]):.2f} | {sum(secs[m]) / len(secs[m]):.1f} |"
    print(row)
    row = "| **worst** | |"
    for m in args.methods:
        row += f" {min(pct[m]):.2f} | {max(secs[m]):.1f} |"
    print(row)
    print("(* = optimal proved within the time limit)")


if __name__ == "__main__":
    main()
