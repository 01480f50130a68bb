"""Benchmark: the default planner's time on the Big Island, against the paper planner's.

Run ``python benchmarks/bench_speed.py`` (``--cells 1000`` and ``--batteries
50 100`` for a subset, ``--cells 100`` for the 1 M-cell island, ``--overhead``
for the per-call overhead only). For every cell size of ``hawaii_grid`` and
every battery (in moves) it plans from Hilo airport with
``plan_coverage(G, base, B)`` (the default, ``auto``: ``lookahead`` on all of
these) and with ``method="paper"``, and prints per case: the rewards, wall
and CPU seconds (``time.process_time``, which other jobs on a shared machine
do not inflate), the ratio default / paper (CPU) and the 1-minute load
average when the case ended. ``--deadline S`` passes ``deadline=S`` to the
default planner (anytime planning; the plan then depends on the machine).

``--overhead``: the per-call cost of a tiny plan (B = 10) on the 250 m grid
(167,145 cells), the first call (which builds what depends only on the
graph) and the mean of the next five.
"""

from __future__ import annotations

import argparse
import os
import time

CELLS = (2_500, 1_000, 250)
BATTERIES = (50, 100, 200, 400, 800, 1_500, 3_000)


def _timed(fn):
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def _load() -> float:
    return os.getloadavg()[0]


def _grid(cell: float):
    from covplan.datasets import HILO_AIRPORT, hawaii_grid
    from covplan.grid import cell_at

    G = hawaii_grid(cell_size=cell)
    return G, cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")


def suite(cells, batteries, deadline: float | None) -> None:
    from covplan.planners import plan_coverage

    kw = {} if deadline is None else {"deadline": deadline}
    print(
        "| cell m | cells | B | default reward | default s | default CPU s "
        "| paper reward | paper CPU s | CPU ratio | load |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for cell in cells:
        G, base = _grid(cell)
        for B in batteries:
            p, _, pc = _timed(lambda: plan_coverage(G, base, B, method="paper"))  # noqa: B023
            d, dw, dc = _timed(lambda: plan_coverage(G, base, B, **kw))  # noqa: B023
            print(
                f"| {cell:g} | {G.number_of_nodes():,} | {B} | {d.metrics.reward:,.0f} "
                f"| {dw:.1f} | {dc:.1f} | {p.metrics.reward:,.0f} | {pc:.1f} "
                f"| {dc / max(pc, 1e-3):.1f} | {_load():.1f} |",
                flush=True,
            )


def overhead(cell: float = 250, B: float = 10, repeat: int = 5) -> None:
    from covplan.planners import plan_coverage

    G, base = _grid(cell)
    _, w0, c0 = _timed(lambda: plan_coverage(G, base, B))
    ws, cs = [], []
    for _ in range(repeat):
        _, w, c = _timed(lambda: plan_coverage(G, base, B))
        ws.append(w)
        cs.append(c)
    print(
        f"B={B:g} on the {cell:g} m grid ({G.number_of_nodes():,} cells): first call "
        f"{w0:.2f} s wall / {c0:.2f} s CPU; next {repeat}: mean {sum(ws) / repeat:.3f} s "
        f"wall / {sum(cs) / repeat:.3f} s CPU (load {_load():.1f})"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", type=float, nargs="+", default=list(CELLS))
    ap.add_argument("--batteries", type=int, nargs="+", default=list(BATTERIES))
    ap.add_argument("--deadline", type=float, default=None)
    ap.add_argument("--overhead", action="store_true")
    args = ap.parse_args()
    if args.overhead:
        overhead()
    else:
        suite(args.cells, args.batteries, args.deadline)


if __name__ == "__main__":
    main()
