"""Batch scenarios: TOML scenario files and :func:`run_batch` (``covplan run`` on the command line).

A scenario file names maps, bases, batteries, planner methods and the scoring;
the runs are their Cartesian product. :func:`load_scenarios` validates the
whole file (every problem is reported at once, naming the scenario and the
field) and returns plain, picklable :class:`RunSpec` records, each with a
stable ``run_id`` derived from its inputs. :func:`run_batch` runs them in this
process, in a local process pool (``jobs``) or on a Dask cluster (``client``)
and appends one row per finished run to ``results.csv`` at once, so an
interrupted batch resumes where it stopped and never writes a row twice.

The file format (see ``docs/batch.md`` for the full reference)::

    [defaults]                      # optional: keys every scenario inherits
    batteries = { start = 20, stop = 60, step = 10 }   # or a list [20, 25, 30]
    methods = ["paper"]             # or [{ name = "paper", params = { ... } }]
    scoring = { revisit_penalty = 100, unspent_penalty = 1, alpha = [1, 1, 1] }

    [[scenario]]
    name = "gaussian"
    map = "paper-gaussian"          # built-ins: hawaii, paper-gaussian, paper-hawaii
    bases = [
        { name = "mauna-loa", x = 7, y = 6 },       # the paper's [x, y]
        { name = "hilo", row = 6, col = 13 },       # covplan's (row, col)
    ]

    [[scenario]]
    name = "island"
    map = { builtin = "hawaii", cell_size = 2000 }
    bases = [{ name = "hilo-airport", lon = -155.048, lat = 19.720 }]

A map of your own is a table with ``boundary`` (a vector file), ``cell_size``
and ``layers`` (``kind`` = ``polygons``/``lines``/``points``, ``path``,
``column``, and ``width`` for lines, ``radius`` for points); relative paths
are resolved against the scenario file's folder.

The package has one module per job: :mod:`~covplan.batch.specs` (the run
records), :mod:`~covplan.batch.maps` (building a map and the per-process graph
cache), :mod:`~covplan.batch.parse` (the scenario document, with
:mod:`~covplan.batch.checks` and :mod:`~covplan.batch.methods` for its fields),
:mod:`~covplan.batch.results` (``results.csv``), :mod:`~covplan.batch.run`
(the executors and :func:`run_batch`) and :mod:`~covplan.batch.figures`.
Everything public is importable from ``covplan.batch``.

Examples
--------
>>> from covplan.batch import load_scenarios, run_batch
>>> runs = load_scenarios("paper")
>>> df = run_batch(runs[:2], progress=False)
>>> list(df.status)
['ok', 'ok']
"""

from __future__ import annotations

from covplan.batch.maps import BOUNDARY_OPTIONS, BUILTIN_MAPS, build_map
from covplan.batch.parse import BUNDLED, load_scenarios, parse_scenarios
from covplan.batch.results import COLUMNS, read_results
from covplan.batch.run import run_batch
from covplan.batch.specs import LayerSpec, MapSpec, RunSpec, Scoring

__all__ = [
    "BOUNDARY_OPTIONS",
    "BUILTIN_MAPS",
    "BUNDLED",
    "COLUMNS",
    "LayerSpec",
    "MapSpec",
    "RunSpec",
    "Scoring",
    "build_map",
    "load_scenarios",
    "parse_scenarios",
    "read_results",
    "run_batch",
]
