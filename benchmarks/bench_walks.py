"""Benchmark: the default planner's walks, for comparing two trees case by case.

Run ``python benchmarks/bench_walks.py [quality|oplib|speed|all] > out.txt``
on two trees (``PYTHONPATH=<tree>``) and compare the outputs. Per case it
prints one tab-separated line: the case's name, the battery, the reward, the
CPU seconds (``time.process_time``), the first ten hex digits of the md5 of
the walk (``repr(list(walk))``), ``info["source"]`` and the 1-minute load
average. A change meant to make the planner faster only must give the same
hash on every line; a change of behaviour is judged by the rewards.

The cases: ``quality``, ``lookahead`` on the 42 instances of
``bench_quality.py``; ``oplib``, ``lookahead`` on the 17 OPLib instances
(read from ``../shared/benchmarks/oplib`` as ``bench_oplib.py`` does);
``speed``, the default planner on ``hawaii_grid`` at 2.5 km (B = 200, 400),
1 km (200, 400, 800) and 250 m (200, 400) from Hilo airport, the cases that
run the matrix search.
"""

from __future__ import annotations

import hashlib
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from covplan import cell_at, plan_coverage

SPEED = ((2_500, (200, 400)), (1_000, (200, 400, 800)), (250, (200, 400)))


def row(name: str, G, base, B: float, **kw) -> None:
    """Plan one case and print its line."""
    t = time.process_time()
    p = plan_coverage(G, base, B, **kw)
    c = time.process_time() - t
    h = hashlib.md5(repr(list(p.walk)).encode()).hexdigest()[:10]
    print(
        f"{name}\t{B}\t{p.metrics.reward:.6g}\t{c:.2f}\t{h}\t{p.info.get('source')}"
        f"\tload={os.getloadavg()[0]:.1f}",
        flush=True,
    )


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else argv
    what = argv[0] if argv else "all"
    if what not in ("quality", "oplib", "speed", "all"):
        raise SystemExit(f"unknown case set {what!r}: use quality, oplib, speed or all")
    if what in ("quality", "all"):
        import bench_quality

        for size, name, G, base, b in bench_quality.suite():
            row(f"q:{size}:{name}", G, base, b, method="lookahead")
    if what in ("oplib", "all"):
        from oplib import DEFAULT_DIR, read_best_known, read_oplib

        folder = Path(DEFAULT_DIR)
        for name in sorted(read_best_known(folder)):
            inst = read_oplib(folder / "instances" / f"{name}.oplib")
            row(f"o:{name}", inst.G, inst.base, inst.battery, method="lookahead")
    if what in ("speed", "all"):
        from covplan.datasets import HILO_AIRPORT, hawaii_grid

        for cell, batteries in SPEED:
            G = hawaii_grid(cell_size=cell)
            base = cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
            for B in batteries:
                row(f"s:{cell}", G, base, B)


if __name__ == "__main__":
    main()
