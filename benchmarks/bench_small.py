"""Small flights: auto / lookahead / optimal against each instance's proven optimum.

Reads ``benchmarks/small_flights.csv`` (written by ``benchmarks/small_flights.py``:
the suite's maps, seeds and SCIP-proven optima) and prints, per method, the
mean and worst % of the optimum, the share of instances that ``auto`` proves
within its cap, and the mean and largest times. ``optimal`` runs HiGHS (its
default solver) with ``auto``'s 10 s cap; ``lookahead-before`` is
``lookahead`` without its label search on short flights. Only instances whose optimum is
proven are counted. ``python benchmarks/bench_small.py [max_instances]``.
"""

from __future__ import annotations

import sys
import time

from small_flights import BASE, instance, read_suite

import covplan.planners.lookahead as lookahead_module
from covplan import plan_coverage
from covplan.planners.auto import AUTO_TIME_LIMIT

METHODS = {
    "auto": {},
    "lookahead": {},
    "optimal": {"time_limit": AUTO_TIME_LIMIT},
    "lookahead-before": {},  # lookahead without its label search on short flights
}


def run(G, battery: float, name: str, kw: dict):
    if name != "lookahead-before":
        return plan_coverage(G, BASE, battery, method=name, **kw)
    short_flight = lookahead_module.short_flight
    lookahead_module.short_flight = lambda *a, **k: False
    try:
        return plan_coverage(G, BASE, battery, method="lookahead")
    finally:
        lookahead_module.short_flight = short_flight


def main(limit: int | None = None) -> None:
    rows = [r for r in read_suite() if r["proven"] == "True"][:limit]
    pct: dict[str, list[float]] = {m: [] for m in METHODS}
    secs: dict[str, list[float]] = {m: [] for m in METHODS}
    proved = 0
    print("density seed battery optimum " + " ".join(f"{m}% {m}_s" for m in METHODS))
    for r in rows:
        G = instance(r["density"], int(r["seed"]))
        opt = float(r["optimum"])
        line = [r["density"], r["seed"], r["battery"], f"{opt:g}"]
        for m, kw in METHODS.items():
            t = time.perf_counter()
            p = run(G, float(r["battery"]), m, kw)
            s = time.perf_counter() - t
            pct[m].append(100.0 * p.metrics.reward / opt if opt else 100.0)
            secs[m].append(s)
            if m == "auto":
                proved += p.info.get("auto") == "optimal"
            line += [f"{pct[m][-1]:.2f}", f"{s:.1f}"]
        print(" ".join(line), flush=True)
    n = len(rows)
    print(f"\n{n} instances with a proven optimum; auto proves {proved} of {n} within its cap")
    print("| method | mean % | worst % | mean s | max s |")
    print("| --- | ---: | ---: | ---: | ---: |")
    for m in METHODS:
        print(
            f"| {m} | {sum(pct[m]) / n:.2f} | {min(pct[m]):.2f} "
            f"| {sum(secs[m]) / n:.1f} | {max(secs[m]):.1f} |"
        )


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else None)
