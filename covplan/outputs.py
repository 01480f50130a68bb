"""The files of one plan: figures, GeoJSON, QGroundControl missions, the map and the metrics.

:func:`save_outputs` writes them for ``covplan demo`` and ``covplan plan``
(and for anyone scripting one plan):

=====================  ====================================================
``importance.png``     the importance map with the outline
``plan.png``           the plan over the map (outbound black, return purple)
``candidates.png``     the first step's five best targets with their paths
``plan.geojson``       the waypoints (lon/lat) for QGIS
``plan.plan``          a QGroundControl mission (takeoff, waypoints, RTL)
                       with a geofence: the outline as inclusion polygon,
                       the no-fly zones as exclusion polygons
``plan.waypoints``     the same mission as a ``QGC WPL 110`` file
``map.html``           the interactive map (:func:`covplan.explore`), offline
``metrics.json``       the settings and every metric of the plan
=====================  ====================================================

A plan that stays at its base has no flight to export: the GeoJSON and the
missions are not written (a note says so) and the map shows the grid only.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

import networkx as nx

from covplan.plan import Plan

__all__ = ["OUTPUT_FILES", "save_outputs"]

#: Files :func:`save_outputs` writes, in order (some are skipped, see there).
OUTPUT_FILES = (
    "importance.png",
    "plan.png",
    "candidates.png",
    "plan.geojson",
    "plan.plan",
    "plan.waypoints",
    "map.html",
    "metrics.json",
)


class _Progress:
    """Progress messages on stderr: ``<label>: what ... done (1.2 s)``."""

    def __init__(self, quiet: bool, label: str = "covplan") -> None:
        self.quiet = quiet
        self.label = label
        self.t0 = 0.0

    def start(self, what: str) -> None:
        self.t0 = time.perf_counter()
        if not self.quiet:
            print(f"{self.label}: {what} ...", end="", file=sys.stderr, flush=True)

    def done(self, note: str = "") -> None:
        if not self.quiet:
            dt = time.perf_counter() - self.t0
            extra = f", {note}" if note else ""
            print(f" done ({dt:.1f} s{extra})", file=sys.stderr, flush=True)

    def note(self, text: str) -> None:
        """A note the user needs (printed also when quiet)."""
        print(f"{self.label}: note: {text}", file=sys.stderr, flush=True)


def _savefig(fig: Any, path: Path) -> None:
    import matplotlib.pyplot as plt

    from covplan._files import atomic_path

    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=150, bbox_inches="tight", format="png")
    plt.close(fig)


def out_dir(out: str | Path) -> Path:
    """The output directory, created if missing; a covplan error when it is a file.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out_dir(pathlib.Path(tempfile.mkdtemp()) / "new").is_dir()
    True
    """
    from covplan._errors import CovplanInputError

    path = Path(out)
    if path.exists() and not path.is_dir():
        msg = f"--out {str(path)!r} is a file; give a directory (it is created if missing)"
        raise CovplanInputError(msg)
    path.mkdir(parents=True, exist_ok=True)
    return path


def save_outputs(
    G: nx.Graph,
    plan: Plan,
    out: str | Path,
    *,
    info: dict[str, Any] | None = None,
    boundary: Any = None,
    altitude: float = 120.0,
    label: str = "covplan",
    quiet: bool = False,
) -> dict[str, Any]:
    """Write the files of one plan (see the module's table) and return ``metrics.json``'s content.

    Parameters
    ----------
    G
        The graph the plan was made on (moves, or watt-hours from
        :func:`covplan.apply_energy`; restricted grids keep their no-fly
        zones in ``G.graph["no_fly"]``, which the figures, the map and the
        ``.plan`` geofence show).
    plan
        The plan.
    out
        Output directory (created if missing).
    info
        Settings to record in ``metrics.json`` before the plan's; ``method``,
        ``targets``, ``metrics`` (:meth:`Metrics.as_dict`) and ``files`` are
        added.
    boundary
        The area's outline (GeoDataFrame, file or geometry): drawn in the
        figures and the map, the inclusion polygon of the geofence.
    altitude
        Mission altitude above the base, metres.
    label
        The prefix of the progress messages.
    quiet
        No progress messages on stderr (the note about a plan that stays at
        its base is printed all the same).

    Returns
    -------
    dict
        The content of ``metrics.json``.

    Raises
    ------
    CovplanInputError
        ``out`` is a file.

    Examples
    --------
    >>> import tempfile
    >>> from covplan import plan_coverage
    >>> from covplan.datasets import hawaii_grid
    >>> G = hawaii_grid(20_000)
    >>> plan = plan_coverage(G, sorted(G)[0], 8)
    >>> info = save_outputs(G, plan, tempfile.mkdtemp(), quiet=True)
    >>> info["files"][-2:], info["metrics"]["moves"] <= 8
    (['map.html', 'metrics.json'], True)
    """
    from covplan._files import atomic_write
    from covplan.explore import explore, save_map
    from covplan.io import save_plan, save_qgc_plan, save_waypoints
    from covplan.planners import plan_coverage
    from covplan.plot import plot_candidates, plot_importance, plot_plan

    folder = out_dir(out)
    progress = _Progress(quiet, label)
    flies = len(plan.walk) > 1
    written: list[str] = []
    progress.start("drawing the figures")
    fig, _ = plot_importance(G, boundary=boundary)
    _savefig(fig, folder / "importance.png")
    written.append("importance.png")
    fig, _ = plot_plan(G, plan, boundary=boundary)
    _savefig(fig, folder / "plan.png")
    written.append("plan.png")
    progress.done()
    stepwise = plan
    if not plan.steps and flies:
        progress.start("planning with the paper planner for the candidates figure")
        stepwise = plan_coverage(G, plan.base, plan.battery, reserve=plan.reserve, method="paper")
        progress.done()
    if stepwise.steps:
        fig, _ = plot_candidates(G, stepwise, step=0, n_candidates=5, boundary=boundary)
        _savefig(fig, folder / "candidates.png")
        written.append("candidates.png")
    if flies:
        progress.start("writing the GeoJSON and the missions")
        save_plan(G, plan, folder / "plan.geojson")
        save_qgc_plan(G, plan, folder / "plan.plan", altitude=float(altitude), boundary=boundary)
        save_waypoints(G, plan, folder / "plan.waypoints", altitude=float(altitude))
        written += ["plan.geojson", "plan.plan", "plan.waypoints"]
        progress.done()
    else:
        progress.note(
            f"the plan stays at its base {plan.base!r} (battery {plan.battery:g}): no flight, "
            "so no candidates.png, plan.geojson, plan.plan or plan.waypoints"
        )
    progress.start("writing the interactive map")
    save_map(explore(G, plan if flies else None, boundary=boundary), folder / "map.html")
    written.append("map.html")
    progress.done()
    record = dict(info or {})
    record |= {
        "method": plan.method,
        "method_used": str(plan.info.get("auto", plan.method)),
        "candidates_method": stepwise.method if stepwise.steps else None,
        "params": dict(plan.params),
        "targets": len(plan.targets),
        "metrics": plan.metrics.as_dict(),
        "files": [*written, "metrics.json"],
    }
    text = json.dumps(record, indent=2, default=str, allow_nan=False) + "\n"
    atomic_write(folder / "metrics.json", text)
    return record
