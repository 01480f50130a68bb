"""Benchmark: the heuristic planners' rewards on the quality suite and OPLib, with no exact solve.

Run ``python benchmarks/bench_rewards.py [--oplib DIR] [--json OUT]``.

A refactoring must leave every walk as it was: this prints, for each of the
42 instances of ``bench_quality.py`` and the 17 OPLib instances, the reward of
``paper`` and ``lookahead`` (their default parameters) and the CPU seconds,
and the percentage of the reference in ``docs/benchmarks.md`` (the proven
optimum or bound of the quality table; OPLib's best known). Comparing its
output with those tables shows whether a change moved any reward.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from bench_quality import suite
from oplib import DEFAULT_DIR, read_best_known, read_oplib

from covplan import plan_coverage

METHODS = ("paper", "lookahead")


def _run(G, base, battery) -> dict[str, float]:
    row: dict[str, float] = {}
    for m in METHODS:
        t0 = time.process_time()
        plan = plan_coverage(G, base, battery, method=m)
        row[m] = plan.metrics.reward
        row[f"{m}_cpu_s"] = round(time.process_time() - t0, 2)
    return row


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--oplib", default=str(DEFAULT_DIR), help="the OPLib folder")
    ap.add_argument("--json", metavar="OUT", help="also write the rows as JSON here")
    args = ap.parse_args(argv)
    out: dict[str, list[dict]] = {"quality": [], "oplib": []}
    print("| size | map | base | B | paper | lookahead | paper CPU s | lookahead CPU s |")
    print("|---|---|---|---|---|---|---|---|")
    for size, name, G, base, battery in suite():
        row = {"size": size, "map": name, "base": list(base), "B": battery} | _run(G, base, battery)
        out["quality"].append(row)
        print(
            f"| {size} | {name} | {tuple(base)} | {battery} | {row['paper']:g} | "
            f"{row['lookahead']:g} | {row['paper_cpu_s']} | {row['lookahead_cpu_s']} |",
            flush=True,
        )
    folder = Path(args.oplib)
    best = read_best_known(folder)
    print("\n| instance | best known | paper % | lookahead % |")
    print("|---|---|---|---|")
    for name in sorted(best):
        inst = read_oplib(folder / "instances" / f"{name}.oplib")
        row = {"instance": name, "best": best[name]} | _run(inst.G, inst.base, inst.battery)
        out["oplib"].append(row)
        pct = {m: 100.0 * row[m] / best[name] for m in METHODS}
        print(f"| {name} | {best[name]:g} | {pct['paper']:.2f} | {pct['lookahead']:.2f} |")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1), encoding="utf-8")


if __name__ == "__main__":
    main()
