"""The small-flight suite: 15 x 15 maps of scattered 0/1/10/100 cells, short batteries.

``python benchmarks/small_flights.py`` proves each instance's optimum with SCIP
(long time limit) and writes ``benchmarks/small_flights.csv`` (atomically);
``benchmarks/bench_small.py`` reads it.
"""

from __future__ import annotations

import csv
import io
import sys
import time
from pathlib import Path

from covplan import grid_from_dims, importance_from_random, plan_coverage
from covplan._files import atomic_write

#: name -> probabilities of the levels (0, 1, 10, 100).
DENSITIES = {"sparse": (0.85, 0.08, 0.05, 0.02), "mid": (0.7, 0.15, 0.1, 0.05)}
SEEDS = (0, 1, 2, 3)
BATTERIES = (15, 20, 30, 40)
BASE = (7, 6)
CSV = Path(__file__).with_name("small_flights.csv")
FIELDS = ["density", "seed", "battery", "optimum", "proven", "scip_seconds"]


def instance(density: str, seed: int):
    """The map of one instance (15 x 15, levels 0/1/10/100 drawn with ``seed``)."""
    return importance_from_random(grid_from_dims(15, 15), p=DENSITIES[density], seed=seed)


def instances():
    for density in DENSITIES:
        for seed in SEEDS:
            for battery in BATTERIES:
                yield density, seed, battery


def read_suite() -> list[dict]:
    with CSV.open() as f:
        return list(csv.DictReader(f))


def main(time_limit: float = 600.0) -> None:
    rows = []
    for density, seed, battery in instances():
        G = instance(density, seed)
        t = time.perf_counter()
        p = plan_coverage(G, BASE, battery, method="optimal", solver="scip", time_limit=time_limit)
        sec = time.perf_counter() - t
        rows.append(
            {
                "density": density,
                "seed": seed,
                "battery": battery,
                "optimum": p.metrics.reward,
                "proven": p.info["status"] in ("optimal", "trivial"),
                "scip_seconds": round(sec, 2),
            }
        )
        print(rows[-1], flush=True)
        buf = io.StringIO()
        w = csv.DictWriter(buf, FIELDS, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
        atomic_write(CSV, buf.getvalue())


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 600.0)
