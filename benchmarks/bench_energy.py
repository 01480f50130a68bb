"""Benchmark: apply_energy and planning in wind on the Big Island at 1 km and 100 m cells.

Run ``python benchmarks/bench_energy.py`` (``--sizes 1000`` for a subset,
``--no-plan`` to skip the planner table, ``--profile`` to add a cProfile of
the trade-wind call: the functions with the most CPU time of their own).
Every size runs in a fresh subprocess, so its peak resident memory
(``getrusage``) is its own; the load average (``/proc/loadavg``, 1 min) at
its start and end is printed with it, since the wall-clock seconds on a
shared machine depend on it.

Table 1, per cell size: nodes and edges of ``hawaii_grid(cell)``, then for
``apply_energy(G, FixedWing(), Battery(400))`` in still air (a Graph), in a
constant trade wind ``(8, 70)`` and in a wind field that varies over the
island (the trade wind turning and weakening towards the west), given as a
callable and as ``(u, v)`` arrays of the raster's shape — all DiGraphs —
the wall-clock and CPU seconds and the arcs of the result; the peak
resident memory of the process (the grid and one result at a time).

Table 2, per cell size and battery: the default planner (``plan_coverage``
with ``method="auto"``) from Hilo airport on a range of 150 km (``--moves``:
other batteries, in moves): on the unit-energy Graph with a battery of
``150 km / cell`` moves, and on the calm DiGraph
(``wind=(0, 0)``: the same moves, one arc each way) and the trade-wind
DiGraph, each with the same battery in Wh (that many still-air moves); the
wall-clock and CPU seconds, the reward, and the ratio of each DiGraph's CPU
seconds to the Graph's (the load average of each run is printed under).
Every graph and battery runs in a fresh subprocess that plans twice on the
same graph: the *first* plan pays the graph's one-off set-up (the compiled
backend's array view, the reversed arcs, the paper planner's grid keys), the
*warm* second plan does not; the ratios compare first with first and warm
with warm, so both graphs are measured in the same state.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

SIZES = (1_000, 100)
KINDS = ("still", "trade", "field", "arrays")
RANGE_M = 150_000.0


def _trade_wind_field(x, y):
    """8 m/s from 70° in the east, turning to 100° and easing to 5 m/s in the west."""
    import numpy as np

    s = np.clip((x - 180_000.0) / 130_000.0, 0.0, 1.0)  # 0 west .. 1 east of the island
    speed = 5.0 + 3.0 * s
    theta = np.radians(100.0 - 30.0 * s)
    return -speed * np.sin(theta), -speed * np.cos(theta)


def _field_arrays(G):
    """``_trade_wind_field`` at the raster's cell centres: ``(u, v)`` of ``G.graph["shape"]``."""
    import numpy as np

    rows, cols = (int(k) for k in G.graph["shape"])
    size = float(G.graph["cell_size"])
    x0, y0 = (float(c) for c in G.graph["origin"])
    xc = x0 + (np.arange(cols) + 0.5) * size
    yc = y0 - (np.arange(rows) + 0.5) * size
    return _trade_wind_field(*np.meshgrid(xc, yc))


def _load() -> float:
    try:
        with open("/proc/loadavg") as f:
            return float(f.read().split()[0])
    except OSError:  # not Linux
        return float("nan")


def _profile(G, uav, battery) -> str:
    """The top of a cProfile of the trade-wind ``apply_energy`` (own CPU time, 12 rows)."""
    import cProfile
    import io
    import pstats

    import covplan

    prof = cProfile.Profile(time.process_time)
    prof.enable()
    H = covplan.apply_energy(G, uav, battery, wind=(8.0, 70.0))
    prof.disable()
    del H
    out = io.StringIO()
    pstats.Stats(prof, stream=out).sort_stats("tottime").print_stats(12)
    return out.getvalue()


def _measure(
    cell: float, plan: bool, profile: bool = False, moves: list[float] | None = None
) -> dict:
    import resource

    import covplan
    from covplan.datasets import hawaii_grid

    load0 = _load()
    G = hawaii_grid(cell)
    out: dict = {"cell": cell, "nodes": G.number_of_nodes(), "edges": G.number_of_edges()}
    uav, battery = covplan.FixedWing(), covplan.Battery(400.0)
    winds = (
        ("still", None),
        ("trade", (8.0, 70.0)),
        ("field", _trade_wind_field),
        ("arrays", _field_arrays(G)),
    )
    for name, wind in winds:
        t0, c0 = time.perf_counter(), time.process_time()
        H = covplan.apply_energy(G, uav, battery, wind=wind)
        out[name] = {
            "wall": time.perf_counter() - t0,
            "cpu": time.process_time() - c0,
            "arcs": H.number_of_edges(),
            "type": type(H).__name__,
        }
        if name == "still":
            out["wh_per_move"] = float(next(iter(H.edges(data="energy")))[2])
        del H
    out["peak_mib"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    out["load"] = (load0, _load())
    if profile:
        out["profile"] = _profile(G, uav, battery)
    return out


def _plans(cell: float, kind: str, moves: float) -> dict:
    """Two plans in a row (first, warm) on one graph of ``kind`` with ``moves`` moves."""
    import covplan
    from covplan.datasets import HILO_AIRPORT, hawaii_grid

    G = hawaii_grid(cell)
    uav, battery = covplan.FixedWing(), covplan.Battery(400.0)
    still = covplan.apply_energy(G, uav, battery)
    wh_per_move = float(next(iter(still.edges(data="energy")))[2])
    del still
    wind = {"graph": None, "calm": (0.0, 0.0), "wind": (8.0, 70.0)}[kind]
    H = G if wind is None else covplan.apply_energy(G, uav, battery, wind=wind)
    if wind is not None:
        del G
    base = covplan.cell_at(H, *HILO_AIRPORT, crs="EPSG:4326")
    b = moves if wind is None else moves * wh_per_move
    first = _plan(covplan, H, base, b)
    warm = _plan(covplan, H, base, b)
    return {"first": first, "warm": warm, "same_walk": first.get("walk") == warm.get("walk")}


def _plan(covplan, H, base, battery) -> dict:
    """CPU and wall seconds, reward and planner of ``plan_coverage(H, base, battery)``."""
    load0 = _load()
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        p = covplan.plan_coverage(H, base, battery)
        got = {
            "s": time.perf_counter() - t0,
            "cpu": time.process_time() - c0,
            "reward": p.metrics.reward,
            "used": str(p.info.get("auto", p.method)),
            "walk": hash(tuple(p.walk)),
        }
    except Exception as exc:  # a planner failing on a DiGraph is reported, not fatal
        got = {
            "s": time.perf_counter() - t0,
            "cpu": time.process_time() - c0,
            "error": repr(exc)[:80],
        }
    got["load"] = (load0, _load())
    return got


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=float, nargs="+", default=list(SIZES))
    parser.add_argument("--no-plan", action="store_true", help="skip the planner table")
    parser.add_argument("--profile", action="store_true", help="profile the trade-wind call")
    parser.add_argument(
        "--moves", type=float, nargs="+", help="batteries of Table 2 in moves (default 150 km)"
    )
    parser.add_argument("--child", type=float, help=argparse.SUPPRESS)
    parser.add_argument("--plan-child", nargs=3, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child is not None:
        print(json.dumps(_measure(args.child, not args.no_plan, args.profile, args.moves)))
        return 0
    if args.plan_child is not None:
        cell, kind, moves = args.plan_child
        print(json.dumps(_plans(float(cell), kind, float(moves))))
        return 0
    rows = []
    for cell in args.sizes:
        cmd = [sys.executable, __file__, "--child", str(cell)] + (["--no-plan"] * args.no_plan)
        cmd += ["--profile"] * args.profile
        cmd += ["--moves", *map(str, args.moves)] if args.moves else []
        proc = subprocess.run(cmd, capture_output=True, text=True, check=True)
        rows.append(json.loads(proc.stdout.strip().splitlines()[-1]))
        if not args.no_plan:  # each graph and battery in its own process: first and warm plans
            rows[-1]["plans"] = []
            for m in args.moves or [RANGE_M / cell]:
                row: dict = {"moves": m}
                for kind in ("graph", "calm", "wind"):
                    cmd = [sys.executable, __file__, "--plan-child", str(cell), kind, str(m)]
                    proc = subprocess.run(cmd, capture_output=True, text=True, check=True)
                    row[kind] = json.loads(proc.stdout.strip().splitlines()[-1])
                rows[-1]["plans"].append(row)
    print("Table 1: apply_energy(G, FixedWing(), Battery(400), wind=...)")
    print(f"{'cell m':>7} {'nodes':>8} {'edges':>8} | " + " | ".join(
        f"{k + ' wall s':>12} {'cpu s':>6} {'arcs':>8}" for k in KINDS
    ) + f" | {'peak MiB':>8} {'load':>9}")  # fmt: skip
    for r in rows:
        cols = " | ".join(
            f"{r[k]['wall']:12.2f} {r[k]['cpu']:6.2f} {r[k]['arcs']:8d}" for k in KINDS
        )
        load = f"{r['load'][0]:4.1f}-{r['load'][1]:.1f}"
        print(f"{r['cell']:7.0f} {r['nodes']:8d} {r['edges']:8d} | {cols} | {r['peak_mib']:8.0f} "
              f"{load:>9}")  # fmt: skip
    for r in rows:
        if "profile" in r:
            print(f"\ncProfile of the trade-wind call at {r['cell']:g} m (CPU seconds):")
            print(r["profile"])
    if args.no_plan:
        return 0
    print()
    print("Table 2: default planner, 150 km range from Hilo; ratio = DiGraph CPU s / Graph CPU s")
    print("(each graph and battery in a fresh process: its first plan, then a warm second one)")
    print(f"{'cell m':>7} {'moves':>6} {'plan':>5} | {'Graph s':>8} {'cpu s':>7} {'reward':>7} | "
          f"{'calm s':>8} {'cpu s':>7} {'reward':>7} {'ratio':>6} | "
          f"{'wind s':>8} {'cpu s':>7} {'reward':>7} {'ratio':>6}")  # fmt: skip

    def cell_text(d: dict, ref: float | None) -> str:
        if "error" in d:
            return f"{d['s']:8.2f} {d['cpu']:7.2f} {'error':>7}" + (
                "" if ref is None else f" {'-':>6}"
            )
        ratio = "" if ref is None else f" {d['cpu'] / ref:6.2f}"
        return f"{d['s']:8.2f} {d['cpu']:7.2f} {d['reward']:7g}{ratio}"

    for r in rows:
        for row in r["plans"]:
            for state in ("first", "warm"):
                g, c, w = (row[k][state] for k in ("graph", "calm", "wind"))
                ref = g["cpu"]
                print(f"{r['cell']:7.0f} {row['moves']:6.0f} {state:>5} | {cell_text(g, None)} | "
                      f"{cell_text(c, ref)} | {cell_text(w, ref)}")  # fmt: skip
            for k in ("graph", "calm", "wind"):
                d = row[k]
                loads = (*d["first"]["load"], *d["warm"]["load"])
                load = "{:.1f}-{:.1f}, {:.1f}-{:.1f}".format(*loads)
                if "error" in d["first"]:
                    print(f"    {k}: {d['first']['error']}")
                else:
                    print(f"    {k}: planner used {d['first']['used']}; the same walk twice: "
                          f"{d['same_walk']}; load {load}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
