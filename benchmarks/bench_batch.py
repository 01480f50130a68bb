"""Batch throughput: runs per second of ``run_batch`` with ``jobs=1`` and ``jobs=2``.

Three sweeps: the paper's experiment (``scenarios/paper.toml``: 2 maps x 2 bases
x 6 batteries = 24 runs on 15 x 15 grids), a small Hawaiʻi sweep (the real
island at 2 km cells, 3 bases x batteries 40, 60, 80, 100 = 12 runs) and the
shipped ``scenarios/hawaii.toml`` (3 bases x batteries 40-160 = 21 runs). Each
measurement writes a fresh ``results.csv`` (append + fsync per run) and
includes the pool's start-up (worker processes importing covplan and
building each map once). The paper planner is the method.

    python benchmarks/bench_batch.py [--dask]

``--dask`` also times a Dask ``LocalCluster`` of 2 worker processes.
"""

from __future__ import annotations

import argparse
import platform
import tempfile
import time
import tomllib
from pathlib import Path

import covplan
from covplan.batch import load_scenarios, parse_scenarios, run_batch

ROOT = Path(__file__).resolve().parents[1]


def hawaii_small() -> list:
    doc = tomllib.loads((ROOT / "scenarios" / "hawaii.toml").read_text(encoding="utf-8"))
    doc["scenario"][0]["batteries"] = [40, 60, 80, 100]
    return parse_scenarios(doc, base_dir=ROOT / "scenarios", source="hawaii (small)")


def timed(runs: list, **kw) -> float:
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        df = run_batch(runs, out=out, progress=False, **kw)
        dt = time.perf_counter() - t0
    assert len(df) == len(runs) and (df.status == "ok").all()
    return dt


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dask", action="store_true", help="also time a Dask LocalCluster")
    args = ap.parse_args()
    print(
        f"covplan {covplan.__version__}, Python {platform.python_version()}, {platform.machine()}"
    )
    sweeps = {
        "paper (24 runs, 15x15)": load_scenarios("paper"),
        "hawaii 2 km (12 runs)": hawaii_small(),
        "hawaii.toml (21 runs)": load_scenarios("hawaii"),
    }
    print(f"{'sweep':<24} {'engine':<22} {'seconds':>8} {'runs/s':>8} {'speed-up':>9}")
    for name, runs in sweeps.items():
        base = None
        engines = [("jobs=1", {"jobs": 1}), ("jobs=2", {"jobs": 2})]
        cluster = None
        if args.dask:
            from distributed import Client, LocalCluster

            cluster = LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=":0")
            engines.append(("dask, 2 processes", {"client": Client(cluster)}))
        for label, kw in engines:
            dt = timed(runs, **kw)
            base = base or dt
            print(f"{name:<24} {label:<22} {dt:8.2f} {len(runs) / dt:8.1f} {base / dt:8.2f}x")
        if cluster is not None:
            kw["client"].close()
            cluster.close()


if __name__ == "__main__":
    main()
