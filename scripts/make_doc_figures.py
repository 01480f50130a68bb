"""Make the figures of the documentation site (``docs/img/guide_*.png``, ...).

The User guide's figures are drawn from the objects the guide itself builds:
this script runs the guide's ```` ```python ```` blocks in order (in a
temporary working directory laid out like a clone, as ``tests/test_docs.py``
does), then plots the resulting grid and plans. So a figure in the docs is
always what the guide's code gives.

The *Energy and wind* page's figures (``docs/img/energy_*.png``) and the
*Choosing a battery* page's (``docs/img/sizing_hilo.png``) are drawn the same
way from the objects those pages' code builds.

The *Fleets and sorties* figure (``docs/img/fleet_hawaii.png``) is drawn from
the fleet that page's code plans.

Run from anywhere:
``python scripts/make_doc_figures.py [--out docs/img] [--only energy|sizing|fleet]``.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import tempfile
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
GUIDE = ["index", "grid", "importance", "planning", "export", "no_fly", "raster", "batch"]
_FENCE = re.compile(r"^```python[^\n]*\n(.*?)^```", re.DOTALL | re.MULTILINE)


def run_guide(pages: list[str] = GUIDE) -> dict[str, Any]:
    """Execute the guide's python blocks in a temporary clone-like directory."""
    ns: dict[str, Any] = {"__name__": "__guide__"}
    here = Path.cwd()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        shutil.copytree(ROOT / "data", work / "data")
        if (ROOT / "scenarios").is_dir():
            shutil.copytree(ROOT / "scenarios", work / "scenarios")
        os.chdir(work)
        try:
            for name in pages:
                text = (DOCS / "guide" / f"{name}.md").read_text(encoding="utf-8")
                for i, block in enumerate(_FENCE.findall(text), 1):
                    exec(compile(block, f"guide/{name}.md block {i}", "exec"), ns)
        finally:
            os.chdir(here)
            plt.close("all")
    return ns


def run_page(page: str) -> dict[str, Any]:
    """Execute the python blocks of one docs page, in order, in one namespace."""
    ns: dict[str, Any] = {"__name__": "__docs__"}
    text = (DOCS / page).read_text(encoding="utf-8")
    for i, block in enumerate(_FENCE.findall(text), 1):
        exec(compile(block, f"{page} block {i}", "exec"), ns)
    plt.close("all")
    return ns


def _save(fig: Any, out: Path, name: str) -> None:
    path = out / name
    fig.savefig(path, dpi=110, bbox_inches="tight")
    plt.close(fig)
    print(f"wrote {path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}")


def figure_importance(ns: dict[str, Any], out: Path) -> None:
    from covplan.plot import plot_importance

    fig, ax = plt.subplots(figsize=(8, 5))
    plot_importance(ns["G"], ax=ax, boundary=ns["boundary"])
    ax.set_title("Maui, 1 km cells: importance from the zones and rift-zone layers")
    _save(fig, out, "guide_importance.png")


def figure_plan(ns: dict[str, Any], out: Path) -> None:
    from covplan.plot import plot_plan

    fig, ax = plt.subplots(figsize=(8, 5))
    plot_plan(ns["G"], ns["plan"], ax=ax, boundary=ns["boundary"])
    _save(fig, out, "guide_plan.png")


def figure_candidates(ns: dict[str, Any], out: Path) -> None:
    from covplan.plot import plot_candidates

    fig, ax = plt.subplots(figsize=(8, 5))
    plot_candidates(ns["G"], ns["paper"], step=0, n_candidates=5, ax=ax, boundary=ns["boundary"])
    _save(fig, out, "guide_candidates.png")


def figure_map(ns: dict[str, Any], out: Path) -> None:
    """The guide's interactive map (covplan.explore), as headless Chromium shows it."""
    import subprocess

    import covplan

    exe = shutil.which("chromium") or shutil.which("chromium-browser")
    if exe is None:
        print("skipped guide_map.png: headless Chromium not installed (apt-get install chromium)")
        return
    with tempfile.TemporaryDirectory() as tmp:
        page = covplan.save_map(
            covplan.explore(ns["G"], ns["plan"], boundary=ns["boundary"]), Path(tmp) / "map.html"
        )
        shot = Path(tmp) / "map.png"
        subprocess.run(
            [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
             "--no-first-run", "--disable-background-networking", "--disable-component-update",
             "--disable-sync", f"--user-data-dir={Path(tmp) / 'profile'}",
             f"--screenshot={shot}", "--window-size=900,560", "--virtual-time-budget=5000",
             page.as_uri()],
            check=True, capture_output=True, timeout=180,
        )  # fmt: skip
        shutil.copyfile(shot, out / "guide_map.png")
    print(f"wrote {out / 'guide_map.png'}")


def figure_no_fly(ns: dict[str, Any], out: Path) -> None:
    from covplan.plot import plot_plan

    fig, ax = plt.subplots(figsize=(8, 5))
    plot_plan(ns["R"], ns["plan_nf"], ax=ax, boundary=ns["boundary"])
    _save(fig, out, "guide_no_fly.png")


def figure_raster(ns: dict[str, Any], out: Path) -> None:
    from covplan.plot import plot_importance

    fig, ax = plt.subplots(figsize=(8, 5))
    plot_importance(ns["H"], ax=ax, boundary=ns["boundary"])
    ax.set_title("Maui, 1 km cells: importance from the summit hazard raster (class breaks)")
    _save(fig, out, "guide_raster.png")


def figure_paper_step(out: Path) -> None:
    """The paper's Fig. 4b on its Hawaiʻi map: the five best targets of one step."""
    import covplan
    from covplan.datasets import hawaii_boundary, paper_base, paper_hawaii_map
    from covplan.plot import plot_candidates, plot_plan

    G = paper_hawaii_map()
    plan = covplan.plan_coverage(G, paper_base(7, 6), 50, method="paper")
    fig, axes = plt.subplots(1, 2, figsize=(13, 6.5))
    plot_plan(G, plan, ax=axes[0], boundary=hawaii_boundary(), colorbar=False)
    plot_candidates(G, plan, step=3, n_candidates=5, ax=axes[1], boundary=hawaii_boundary())
    fig.tight_layout()
    _save(fig, out, "guide_paper_step.png")


def _root_lp(G: Any, base: Any, battery: float, strong: bool) -> tuple[Any, Any, float]:
    """The root LP of ``method="optimal"`` after its cut loop: with or without the new cuts."""
    from covplan.planners.optimal import _Model, _reduced_edges

    d_from, d_to, _, nodes, edges, energy = _reduced_edges(G, base, battery)
    M = _Model(G, base, nodes, edges, energy, battery, battery, "reward", 1, 1, d_from, d_to)
    if not strong:
        M.cuts, M._age, M._cut_keys = [], [], set()  # no radius cuts
    for _ in range(300):
        res = M._run(False, None, 1e-6)
        xs, ys = res.x[: M.m], res.x[M.m : M.m + M.n]
        if strong:
            added = M._separate_components(xs, ys, 1e-6)
            added += M._separate_flow(xs, ys, 1e-6) + M._separate_cliques(ys, 1e-6)
        else:  # subtour cuts only, as the first version did
            added = M._separate_components(xs, ys, 1e-6, shells=0)
            added = added or M._separate_flow(xs, ys, 1e-6)
        if not added:
            break
    return M, ys, -float(res.fun)


def figure_lp_cuts(out: Path) -> None:
    """Why the exact planner needs more than subtour cuts (docs/planners.md)."""
    import numpy as np

    import covplan
    from covplan.importance import importance_from_random

    n, base, battery = 15, (7, 7), 20  # rand15-1 of benchmarks/bench_quality.py, B = 20
    G = importance_from_random(covplan.grid_from_dims(n, n), p=(0.4, 0.3, 0.2, 0.1), seed=1)
    plan = covplan.plan_coverage(G, base, battery, method="optimal", time_limit=None)
    fig, axes = plt.subplots(1, 3, figsize=(15, 5.4))
    for ax, strong in zip(axes[:2], (False, True), strict=True):
        M, ys, bound = _root_lp(G, base, battery, strong)
        img = np.full((n, n), np.nan)
        for i, v in enumerate(M.nodes):
            if M.imp[i] > 0:
                img[v] = ys[i]
        cmap = plt.get_cmap("viridis").copy()
        cmap.set_under("#e8e8e8")  # valued cells the LP does not visit
        im = ax.imshow(img, cmap=cmap, vmin=1e-6, vmax=1)
        ax.set_title(
            ("root LP, subtour cuts only" if not strong else "root LP with radius, clique cuts")
            + f"\nvisit values y; bound {bound:.0f}"
        )
    imp = np.array([[G.nodes[(r, c)]["importance"] for c in range(n)] for r in range(n)])
    axes[2].imshow(np.log10(1 + imp), cmap="Greys", vmin=0, vmax=2.2)
    walk = np.array(plan.walk)
    axes[2].plot(walk[:, 1], walk[:, 0], "-o", color="tab:red", ms=3, lw=2)
    axes[2].set_title(f"proven optimum: reward {plan.metrics.reward:.0f}\n(grey: importance)")
    for ax in axes:
        ax.plot(base[1], base[0], "s", color="white", mec="black", ms=9)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.colorbar(im, ax=axes[:2], shrink=0.8, label="LP visit value y")
    _save(fig, out, "planners_optimal_lp.png")


def figure_energy(out: Path) -> None:
    """docs/energy.md: the still-air plan flown in the trade wind, and the wind-aware plan."""
    import itertools

    import numpy as np

    from covplan._wind_arrows import draw_wind
    from covplan.datasets import hawaii_boundary
    from covplan.plot import plot_plan

    ns = run_page("energy.md")
    windy, plan, aware, battery = ns["windy"], ns["plan"], ns["aware"], ns["battery"]
    cum = np.cumsum([windy.edges[a]["energy"] for a in itertools.pairwise(plan.walk)])
    dry = int(np.argmax(cum > battery.usable_wh))  # the move during which it runs out
    left = len(plan.walk) - 1 - (dry + 1)
    print(f"still-air walk in the wind: {cum[-1]:.1f} Wh; usable energy gone during move "
          f"{dry + 1} of {len(cum)}, {left} moves from home")  # fmt: skip
    fig, axes = plt.subplots(1, 2, figsize=(13, 7.2))
    m, a = plan.metrics, aware.metrics
    title = (
        f"still-air plan flown in 8 m/s from 70°\nreward {m.reward:g}, {m.moves} moves: "
        f"needs {cum[-1]:.0f} Wh of {battery.usable_wh:g} usable"
    )
    plot_plan(ns["still"], plan, ax=axes[0], boundary=hawaii_boundary(), colorbar=False,
              title=title)  # fmt: skip
    draw_wind(axes[0], windy, windy.graph["wind"], arrows=20, color="#f4f4f4")
    x, y = windy.nodes[plan.walk[dry + 1]]["x"], windy.nodes[plan.walk[dry + 1]]["y"]
    axes[0].plot([x], [y], marker="X", ms=14, mfc="#d7191c", mec="white", mew=1.5, ls="none",
                 zorder=7)  # fmt: skip
    box = {"boxstyle": "round", "fc": "white", "ec": "none", "alpha": 0.9}
    axes[0].annotate("usable energy gone", (x, y), xytext=(-12, 16), textcoords="offset points",
                     ha="right", fontsize=9, color="#b2182b", fontweight="bold", zorder=8,
                     bbox=box)  # fmt: skip
    plot_plan(windy, aware, ax=axes[1], boundary=hawaii_boundary(), wind=True, colorbar=False,
              title=f"wind-aware plan in 8 m/s from 70°\nreward {a.reward:g}, {a.moves} moves, "
              f"{a.energy:.0f} Wh of {battery.usable_wh:g} usable")  # fmt: skip
    _save(fig, out, "energy_wind.png")
    hours = sorted(ns["rewards"])
    fig, ax = plt.subplots(figsize=(6.5, 3.2))
    ax.plot(hours, [ns["rewards"][h] for h in hours], marker="o", color="#d7191c")
    ax.set_xticks(hours, [f"{h:02d}:00" for h in hours])
    ax.set_xlabel("departure time (HST)")
    ax.set_ylabel("reward")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.set_title("Hilo airport, fixed wing, 320 Wh usable, synthetic day of trade wind", fontsize=9)
    _save(fig, out, "energy_departure.png")


def figure_sizing(out: Path) -> None:
    """docs/sizing.md: battery sizing from Hilo, multirotor and fixed wing, still air and wind."""
    from covplan.plot import plot_battery_sizing

    ns = run_page("sizing.md")
    fig, axes = plt.subplots(2, 2, figsize=(13, 9.4), layout="constrained")
    for (kind, wind), ax in zip(ns["runs"], axes.T.flat, strict=True):
        s = ns["runs"][kind, wind]
        air = "still air" if wind is None else "trade wind 8 m/s from 70°"
        best = s.best
        plot_battery_sizing(s, ax=ax, title=f"{kind}, {air}: best {best['capacity_wh']:.4g} Wh, "
                            f"reward {best['reward']:g}")  # fmt: skip
    _save(fig, out, "sizing_hilo.png")


def figure_fleet(out: Path) -> None:
    """docs/fleets.md: three UAVs from Hilo and Kona airports (the page's own fleet)."""
    from covplan.plot import plot_fleet

    ns = run_page("fleets.md")
    fleet, seq = ns["fleet"], ns["sequential"]
    fig, ax = plt.subplots(figsize=(8, 7.5))
    m = fleet.metrics
    title = (
        f"three flights of 40 moves on 2.5 km cells ({fleet.method}): team reward {m.reward:g}, "
        f"{m.distinct_cells} cells\n(sequential with the paper's planner: {seq.metrics.reward:g})"
    )
    plot_fleet(ns["G"], fleet, ax=ax, title=title)
    _save(fig, out, "fleet_hawaii.png")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DOCS / "img", help="output directory")
    parser.add_argument(
        "--only", choices=["energy", "sizing", "fleet"], help="make only these figures"
    )
    args = parser.parse_args(argv)
    out = args.out.resolve()
    out.mkdir(parents=True, exist_ok=True)
    if args.only == "energy":
        figure_energy(out)
        return 0
    if args.only == "sizing":
        figure_sizing(out)
        return 0
    if args.only == "fleet":
        figure_fleet(out)
        return 0
    ns = run_guide()
    figure_importance(ns, out)
    figure_plan(ns, out)
    figure_candidates(ns, out)
    figure_map(ns, out)
    figure_no_fly(ns, out)
    figure_raster(ns, out)
    figure_paper_step(out)
    figure_lp_cuts(out)
    figure_energy(out)
    figure_sizing(out)
    figure_fleet(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
