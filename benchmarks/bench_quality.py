"""Benchmark: planner quality against the exact optimum on a fixed, seeded suite of grids.

Run ``python benchmarks/bench_quality.py [--limit-small 60] [--limit-large 60]``.

The exact solves dominate the run time, so they can be done once and reused:
``--save-reference ref.csv`` writes each instance's ``optimal`` result
(status, reward, bound, seconds) and ``--reference ref.csv`` reads them back
instead of solving again, re-measuring only ``paper`` and ``lookahead``.

The suite (42 instances, all deterministic):

* 15 x 15 (20 instances): the paper's Gaussian and Hawaiʻi maps (bases
  ``[7, 6]`` and ``[13, 8]``) and two ``importance_from_random`` maps, batteries 20,
  40, 60, and two long flights (120, 200);
* 25 x 25 and 40 x 40 (22 instances): ``importance_from_random`` maps, seeded
  Gaussian-mixture maps classified into 0/1/10/100, and the island itself
  (``hawaii_grid`` at 6 km and 3.75 km cells: 26 x 22 and 41 x 36 rasters of
  land cells), batteries 30-200.

For each instance ``paper``, ``lookahead``, ``optimal`` (HiGHS, the default
solver) and, when PySCIPOpt imports (a dependency of covplan),
``optimal`` with ``solver="scip"`` (column ``scip``) are run, the exact ones
with a time limit of ``--limit-small`` seconds on 15 x 15 and
``--limit-large`` on the larger grids. The reference is the proven optimum
where either solver proves it; otherwise the lower of their bounds, so a
percentage of an unproven instance is a lower bound on the true percentage.
Printed: one row per instance, then the mean and worst percentage and mean
time per method and size.
"""

from __future__ import annotations

import argparse
import csv
import importlib.util
import platform
import time

import numpy as np

from covplan import grid_from_dims, plan_coverage
from covplan.datasets import hawaii_grid, paper_base, paper_gaussian_map, paper_hawaii_map
from covplan.importance import (
    classify_importance,
    importance_from_gaussians,
    importance_from_random,
    set_importance,
)

LEVELS_P = (0.4, 0.3, 0.2, 0.1)


def _gauss(n: int, seed: int):
    rng = np.random.default_rng(seed)
    G = grid_from_dims(n, n, name=f"gauss{n}-{seed}")
    k = 3
    means = rng.uniform(0.15 * n, 0.85 * n, size=(k, 2))
    covs = [float(rng.uniform(0.02, 0.06) * n * n) for _ in range(k)]
    importance_from_gaussians(G, means, covs, rng.uniform(0.4, 1.0, size=k))
    peak = max(v for _, v in G.nodes(data="importance"))
    set_importance(G, {v: x / peak for v, x in G.nodes(data="importance")})
    return classify_importance(G, [0.05, 0.3, 0.7])


def _rand(n: int, seed: int):
    return importance_from_random(
        grid_from_dims(n, n, name=f"rand{n}-{seed}"), p=LEVELS_P, seed=seed
    )


def _centre(G):
    nodes = sorted(G)
    r = float(np.mean([v[0] for v in nodes]))
    c = float(np.mean([v[1] for v in nodes]))
    return min(nodes, key=lambda v: ((v[0] - r) ** 2 + (v[1] - c) ** 2, v))


def suite():
    """(size, name, G, base, battery) of every instance, in a fixed order."""
    out = []
    g15 = {
        "paper-gauss@[7,6]": (paper_gaussian_map(), paper_base(7, 6)),
        "paper-gauss@[13,8]": (paper_gaussian_map(), paper_base(13, 8)),
        "paper-hawaii@[7,6]": (paper_hawaii_map(), paper_base(7, 6)),
        "paper-hawaii@[13,8]": (paper_hawaii_map(), paper_base(13, 8)),
        "rand15-1": (_rand(15, 1), (7, 7)),
        "rand15-2": (_rand(15, 2), (3, 10)),
    }
    for name, (G, base) in g15.items():
        for b in (20, 40, 60):
            out.append(("15x15", name, G, base, b))
    out.append(("15x15", "rand15-1", g15["rand15-1"][0], (7, 7), 120))
    out.append(("15x15", "paper-hawaii@[7,6]", g15["paper-hawaii@[7,6]"][0], paper_base(7, 6), 200))
    for n, island_cell in ((25, 6000), (40, 3750)):
        maps = {
            f"rand{n}-3": _rand(n, 3),
            f"gauss{n}-4": _gauss(n, 4),
            f"island-{island_cell // 1000 if island_cell % 1000 == 0 else island_cell / 1000}km": (
                hawaii_grid(island_cell)
            ),
        }
        for name, G in maps.items():
            base = _centre(G)
            for b in (30, 60, 100) if n == 25 else (50, 100, 200):
                out.append((f"{n}x{n}", name, G, base, b))
        # two more per size with another seed and a long flight
        out.append(
            (f"{n}x{n}", f"rand{n}-5", _rand(n, 5), (n // 4, n // 4), 200 if n == 25 else 150)
        )
        out.append((f"{n}x{n}", f"gauss{n}-6", _gauss(n, 6), (n // 2, n // 3), 150))
    return out


EXACT = {"optimal": {}, "scip": {"solver": "scip"}}


def _col(field: str, m: str) -> str:
    """The reference CSV's column of ``field`` for method ``m``: ``reward``, ``reward_scip``."""
    return field if m == "optimal" else f"{field}_{m}"


class _Ref:
    """The recorded result of an exact solver on one instance (from ``--reference``)."""

    def __init__(self, row: dict[str, str], m: str) -> None:
        self.reward = float(row[_col("reward", m)])
        self.info = {"status": row[_col("status", m)], "bound": float(row[_col("bound", m)])}
        self.seconds = float(row[_col("seconds", m)])

    @property
    def metrics(self):
        return self


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--limit-small", type=float, default=60.0)
    ap.add_argument("--limit-large", type=float, default=60.0)
    ap.add_argument("--save-reference", metavar="CSV", help="write optimal's results here")
    ap.add_argument("--reference", metavar="CSV", help="read optimal's results from here")
    args = ap.parse_args(argv)
    methods = ["paper", "lookahead", "optimal"] + (
        ["scip"] if importlib.util.find_spec("pyscipopt") else []
    )
    cases = suite()
    refs = None
    if args.reference:
        with open(args.reference, newline="") as f:
            refs = list(csv.DictReader(f))
        if len(refs) != len(cases):
            raise SystemExit(f"{args.reference} has {len(refs)} rows; the suite has {len(cases)}")
    print(
        f"# planner quality: {len(cases)} instances; "
        f"{platform.machine()}, {platform.python_version()}"
    )
    cols = ["size", "map", "base", "B", "optimum / bound", "status"]
    cols += [f"{m} %" for m in methods] + [f"{m} s" for m in methods]
    print("| " + " | ".join(cols) + " |")
    print("|---" * len(cols) + "|")
    rows = []
    saved = []
    for k, (size, name, G, base, b) in enumerate(cases):
        limit = args.limit_small if size == "15x15" else args.limit_large
        res = {}
        for m in methods:
            ref_row = refs[k] if refs is not None else None
            if m in EXACT and ref_row is not None and _col("status", m) in ref_row:
                if (ref_row["map"], int(ref_row["battery"])) != (name, b):
                    raise SystemExit(f"{args.reference} row {k} is not {name} B={b}")
                opt = _Ref(ref_row, m)
                res[m] = (opt, opt.seconds)
                continue
            method, params = m, {}
            if m in EXACT:
                method, params = "optimal", {"time_limit": limit, **EXACT[m]}
            t0 = time.perf_counter()
            plan = plan_coverage(G, base, b, method=method, **params)
            res[m] = (plan, time.perf_counter() - t0)
        exact = [res[m][0] for m in EXACT if m in res]
        proved_by = {m for m in EXACT if m in res and res[m][0].info["status"] == "optimal"}
        proven = bool(proved_by)
        if proven:
            ref = max(res[m][0].metrics.reward for m in proved_by)
        else:
            ref = min(float(p.info["bound"]) for p in exact)
        ref = max(ref, *(res[m][0].metrics.reward for m in res))
        pct = {m: 100.0 * res[m][0].metrics.reward / ref if ref > 0 else 100.0 for m in res}
        rows.append((size, proven, pct, {m: res[m][1] for m in res}, proved_by))
        row = {"size": size, "map": name, "base": str(base), "battery": b}
        for m in EXACT:
            if m in res:
                row |= {
                    _col("status", m): res[m][0].info["status"],
                    _col("reward", m): res[m][0].metrics.reward,
                    _col("bound", m): res[m][0].info["bound"],
                    _col("seconds", m): round(res[m][1], 2),
                }
        saved.append(row)
        print(
            f"| {size} | {name} | {base} | {b} | {ref:g} | "
            f"{'proved' if proven else 'bound'} | "
            + " | ".join(f"{pct[m]:.1f}" for m in methods)
            + " | "
            + " | ".join(f"{res[m][1]:.1f}" for m in methods)
            + " |",
            flush=True,
        )
        if args.save_reference:  # rewritten after every instance: a long run keeps its results
            with open(args.save_reference, "w", newline="") as f:
                w = csv.DictWriter(f, fieldnames=list(saved[0]))
                w.writeheader()
                w.writerows(saved)
    print()
    print("| size | n | proved | method | mean % | worst % | mean s | max s |")
    print("|---" * 8 + "|")
    for size in ("15x15", "25x25", "40x40", "all"):
        sel = [r for r in rows if size in ("all", r[0])]
        for m in methods:
            p = [r[2][m] for r in sel]
            s = [r[3][m] for r in sel]
            print(
                f"| {size} | {len(sel)} | {sum(r[1] for r in sel)} | {m} | {np.mean(p):.2f} | "
                f"{min(p):.2f} | {np.mean(s):.1f} | {max(s):.1f} |"
            )
    small = [r for r in rows if r[0] == "15x15"]
    for m in EXACT:
        if m in methods:
            n_ok = sum(m in r[4] for r in small)
            print(f"\n15x15 proved by {m} within {args.limit_small:g} s: {n_ok}/{len(small)}")
    proved = [r for r in rows if r[1]]
    if proved:
        p = [r[2]["lookahead"] for r in proved]
        print(
            f"lookahead on the {len(proved)} proved instances: "
            f"mean {np.mean(p):.2f} %, worst {min(p):.2f} %"
        )


if __name__ == "__main__":
    main()
