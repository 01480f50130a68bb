"""Running a batch: one run, the executors (this process, a local pool, Dask), :func:`run_batch`."""

from __future__ import annotations

import contextlib
import json
import os
import sys
import time
import warnings
from collections.abc import Generator, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from covplan._errors import CovplanInputError, CovplanWarning, ScenarioError
from covplan.batch.figures import (
    _figure_modules,
    _write_departure_figures,
    _write_run_figures,
    _write_sweep_figures,
)
from covplan.batch.maps import _clear_graphs, _energy_graph, _graph
from covplan.batch.results import _INT_METRICS, _METRIC_FIELDS, _frame, _ResultStore, _row_strings
from covplan.batch.specs import RunSpec

__all__ = ["run_batch"]


def _input_row(run: RunSpec) -> dict[str, Any]:
    """The columns of a row that describe the run's inputs."""
    return {
        "run_id": run.run_id,
        "scenario": run.scenario,
        "map": run.map.name,
        "base": run.base_name,
        "base_row": run.base[0],
        "base_col": run.base[1],
        "battery": run.battery,
        "method": run.method,
        "params": json.dumps(_params_column(run), sort_keys=True),
        "reserve": run.reserve,
        "revisit_penalty": float(run.scoring.revisit_penalty),
        "unspent_penalty": float(run.scoring.unspent_penalty),
        "alpha": json.dumps([float(a) for a in run.scoring.alpha]),
    } | _energy_columns(run)


def _params_column(run: RunSpec) -> dict[str, Any]:
    """The method's parameters; a fleet run adds its vehicles' bases as ``fleet``."""
    params = dict(run.params)
    if run.fleet is not None:
        params["fleet"] = [[name, node[0], node[1]] for name, node in run.fleet]
    return params


def _vehicles(run: RunSpec) -> list[Any]:
    """A fleet run's vehicles: ``<base>-<i>`` (the i-th from that base), each with the battery."""
    from covplan.fleet import Vehicle

    count: dict[str, int] = {}
    out = []
    for name, node in run.fleet or ():
        count[name] = count.get(name, 0) + 1
        out.append(Vehicle(node, run.battery, name=f"{name}-{count[name]}"))
    return out


def _execute_fleet(run: RunSpec, G: Any, row: dict[str, Any], result: dict[str, Any]) -> None:
    """A fleet run's metric columns: the team's, recomputed by :func:`covplan.evaluate_fleet`.

    ``reward``, ``distinct_cells``, ``coverage_area``, ``revisits`` and
    ``paper_score`` are the team's; ``moves``, ``energy``, ``unspent``,
    ``time_s``, ``importance_gain``, ``J_total`` and ``targets`` are the sums
    over the vehicles of their own flights' values.
    """
    from covplan.fleet import evaluate_fleet, plan_fleet
    from covplan.metrics import evaluate

    vehicles = _vehicles(run)
    t0 = time.perf_counter()
    fleet = plan_fleet(G, vehicles, method=run.method, reserve=run.reserve, **run.params)
    row["run_time"] = time.perf_counter() - t0
    score = run.scoring.kwargs()
    team = evaluate_fleet(
        G,
        [p.walk for p in fleet.plans],
        [v.battery for v in vehicles],
        revisit_penalty=score.get("revisit_penalty", 100.0),
        unspent_penalty=score.get("unspent_penalty", 1.0),
    )
    own = [evaluate(G, p.walk, run.battery, **score).as_dict() for p in fleet.plans]
    tm = team.as_dict()
    for name in _METRIC_FIELDS:
        if name in ("reward", "distinct_cells", "coverage_area", "revisits", "paper_score"):
            v = tm[name]
        else:
            v = sum(o[name] for o in own)
        row[name] = int(v) if name in _INT_METRICS else float(v)
    row["targets"] = sum(len(p.targets) for p in fleet.plans)
    row["status"] = "ok"


def _energy_columns(run: RunSpec) -> dict[str, Any]:
    """``uav``, ``battery_wh``, ``wind``, ``departure`` (empty for a run in moves)."""
    if run.energy is None:
        return {"uav": None, "battery_wh": None, "wind": None, "departure": None}
    uav, wind = run.energy.labels()
    return {
        "uav": uav,
        "battery_wh": float(run.energy.battery_wh),
        "wind": wind,
        "departure": run.energy.departure,
    }


_Stream = Generator[tuple[RunSpec, dict[str, Any]], None, None]


def _execute(run: RunSpec) -> dict[str, Any]:
    """Run one spec; never raises for a planner failure (the row says ``error``)."""
    from covplan.metrics import evaluate
    from covplan.planners import plan_coverage

    row = _input_row(run)
    result: dict[str, Any] = {"row": row, "walk": None, "targets": None, "split": None}
    t0 = time.perf_counter()
    try:
        G = _graph(run.map) if run.energy is None else _energy_graph(run.map, run.energy)
        if run.fleet is not None:  # no per-run figures: the walk stays None
            t0 = time.perf_counter()
            _execute_fleet(run, G, row, result)
            return result
        t0 = time.perf_counter()
        plan = plan_coverage(
            G,
            run.base,
            run.battery,
            method=run.method,
            reserve=run.reserve,
            **run.params,
            **run.scoring.kwargs(),
        )
        metrics = evaluate(G, plan.walk, run.battery, **run.scoring.kwargs())
    except Exception as exc:  # a failing run is recorded; the batch goes on
        row["run_time"] = time.perf_counter() - t0
        row["status"] = "error"
        row["error"] = f"{type(exc).__name__}: {exc}"
        return result
    row["run_time"] = time.perf_counter() - t0
    m = metrics.as_dict()
    for name in _METRIC_FIELDS:
        v = m[name]
        row[name] = int(v) if name in _INT_METRICS else float(v)
    row["targets"] = len(plan.targets)
    row["status"] = "ok"
    result["walk"] = [tuple(n) if isinstance(n, list) else n for n in plan.walk]
    result["targets"] = list(plan.targets)
    result["split"] = len(plan.outbound) - 1
    return result


def _worker_init(parent: int) -> None:  # pragma: no cover - runs in worker processes
    """Set up a pool worker: Ctrl-C is the parent's to handle, and the worker dies with it."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _exit_with(parent)


def _exit_with(parent: int, *, interval: float = 0.5) -> None:
    """End this process as soon as process ``parent`` (the batch) has ended, however it ended.

    A pool's workers are children of the forkserver, not of the batch, and the
    forkserver lives as long as its workers do, so neither notices a batch
    killed with SIGKILL. A daemon thread waits on a pidfd of ``parent``
    (Linux >= 5.3: woken by the kernel the moment it exits, no polling, no pid
    reuse) or, elsewhere, checks every ``interval`` seconds that it still
    exists; then it ends the worker with ``os._exit``. The workers gone, the
    forkserver and the resource tracker see their pipes close and exit too.
    """
    import threading

    pidfd = None
    if hasattr(os, "pidfd_open"):
        try:
            pidfd = os.pidfd_open(parent)
        except ProcessLookupError:
            os._exit(1)
        except OSError:  # a kernel without pidfd_open
            pidfd = None

    def watch() -> None:
        if pidfd is not None:
            import select

            select.select([pidfd], [], [])
            os._exit(1)
        while _alive(parent):
            time.sleep(interval)
        os._exit(1)

    threading.Thread(target=watch, name="covplan-exit-with-parent", daemon=True).start()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # it exists, owned by someone else
        return True
    return True


def _run_local(runs: Sequence[RunSpec]) -> _Stream:
    for run in runs:
        yield run, _execute(run)


def _run_pool(runs: Sequence[RunSpec], jobs: int) -> _Stream:
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload(["covplan.batch.run"])
    pool = ProcessPoolExecutor(
        max_workers=jobs, mp_context=ctx, initializer=_worker_init, initargs=(os.getpid(),)
    )
    pending: dict[Any, RunSpec] = {}
    queue = iter(runs)
    window = 2 * jobs
    try:
        while True:
            while len(pending) < window:
                run = next(queue, None)
                if run is None:
                    break
                pending[pool.submit(_execute, run)] = run
            if not pending:
                break
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                run = pending.pop(fut)
                try:
                    yield run, fut.result()
                except BrokenProcessPool as exc:
                    msg = (
                        "a worker process died (out of memory or killed?); every finished run "
                        "is saved; run the same command again to resume"
                    )
                    raise RuntimeError(msg) from exc
    except BaseException:
        # interrupted (Ctrl-C) or failed: do not wait for the runs in flight
        procs = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            with contextlib.suppress(Exception):
                proc.terminate()
        raise
    else:
        pool.shutdown(wait=True)


def _run_dask(runs: Sequence[RunSpec], client: Any) -> _Stream:
    from distributed import as_completed

    futures = {}
    for run in runs:
        fut = client.submit(_execute, run, key=f"covplan-run-{run.run_id}", pure=False)
        futures[fut.key] = (fut, run)
    try:
        for fut in as_completed([f for f, _ in futures.values()]):
            run = futures[fut.key][1]
            try:
                result = fut.result()
            except Exception as exc:  # e.g. KilledWorker: the run took its worker down
                result = _execute_failed(run, exc)
            yield run, result
    finally:
        client.cancel([f for f, _ in futures.values()])


def _execute_failed(run: RunSpec, exc: BaseException) -> dict[str, Any]:
    """The result of a run whose task failed outside :func:`_execute` (e.g. its worker died)."""
    row = _input_row(run)
    row.update(status="error", error=f"{type(exc).__name__}: {exc}")
    return {"row": row, "walk": None, "targets": None, "split": None}


def run_batch(
    runs: Sequence[RunSpec],
    *,
    jobs: int = 1,
    client: Any = None,
    progress: bool = True,
    out: str | os.PathLike[str] | None = None,
    figures: bool = False,
    retry_errors: bool = False,
) -> pd.DataFrame:
    """Run a batch and return one row per run.

    Parameters
    ----------
    runs
        From :func:`load_scenarios` (run ids must be distinct).
    jobs
        Worker processes of a local pool; 1 runs in this process. Each worker
        builds each map once.
    client
        A :class:`dask.distributed.Client`: run on its cluster instead
        (``jobs`` is then ignored). Needs ``covplan[dask]``; the workers need
        covplan and, for maps from files, the same file paths.
    progress
        A tqdm progress bar on stderr (shown only when stderr is a terminal).
    out
        A folder for ``results.csv`` (and figures). Each finished run is
        appended and flushed at once; runs already in the file (same
        ``run_id``) are not run again, so an interrupted batch resumes.
    figures
        Also write ``plans/<scenario>/<...>.geojson`` and ``.png`` per run and
        ``sweep_<map>.png`` per map into ``out`` (needs covplan.plot/io).
    retry_errors
        Run again the runs recorded as ``error`` in ``out`` (their old rows
        are removed first).

    Returns
    -------
    pandas.DataFrame
        Columns :data:`COLUMNS`, rows in the order of ``runs``: the scenario,
        map, base, battery, method, params (JSON), for runs with an aircraft
        ``uav``, ``battery_wh``, ``wind`` and ``departure`` (empty for runs
        in moves), every metric of :func:`covplan.metrics.evaluate` (with
        an aircraft ``battery`` and ``energy`` are in Wh, ``time_s`` the
        flight time in s), ``targets`` (their count),
        ``run_time`` (s), ``status`` (``ok``/``error``) and ``error``.

    Raises
    ------
    ScenarioError
        Duplicate run ids, or ``out`` unusable (not writable, locked by another
        batch, or holding a file that is not a covplan results file).
    CovplanInputError
        ``jobs`` not a whole number >= 1; ``figures`` without ``out`` or
        without covplan.plot.

    Examples
    --------
    >>> from covplan.batch import load_scenarios
    >>> runs = load_scenarios("paper")[:3]
    >>> df = run_batch(runs, progress=False)
    >>> df[["scenario", "base", "battery", "status"]]
             scenario       base  battery status
    0  paper-gaussian  mauna-loa     20.0     ok
    1  paper-gaussian  mauna-loa     25.0     ok
    2  paper-gaussian  mauna-loa     30.0     ok
    """
    from tqdm import tqdm

    runs = list(runs)
    for r in runs:
        if not isinstance(r, RunSpec):
            msg = f"runs must be RunSpec records (from load_scenarios), got {type(r).__name__}"
            raise CovplanInputError(msg)
    ids = [r.run_id for r in runs]
    if len(set(ids)) != len(ids):
        dup = next(r for i, r in enumerate(runs) if r.run_id in ids[:i])
        msg = (
            f"run {dup.scenario}/{dup.base_name}/{dup.method}/B{dup.battery:g} is listed twice "
            "(the same run id); remove the duplicate"
        )
        raise ScenarioError(msg)
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        msg = f"jobs={jobs!r} must be a whole number >= 1"
        raise CovplanInputError(msg)
    if figures and out is None:
        msg = "figures=True needs out= (the folder to write them to)"
        raise CovplanInputError(msg)
    if figures:
        _figure_modules()
    out_dir = Path(out) if out is not None else None
    store = _ResultStore(out_dir) if out_dir is not None else None
    try:
        results: dict[str, list[str]] = {}
        if store is not None:
            wanted = set(ids)
            if retry_errors:
                store.drop({k for k, v in store.rows.items() if k in wanted and v[-2] == "error"})
            results = {k: v for k, v in store.rows.items() if k in wanted}
        todo = [r for r in runs if r.run_id not in results]
        if todo and (client is not None or jobs > 1) and not figures:
            # the workers build their own maps: free the ones validation built here
            _clear_graphs()
        if client is not None:
            stream = _run_dask(todo, client)
        elif jobs > 1 and len(todo) > 1:
            stream = _run_pool(todo, min(jobs, len(todo)))
        else:
            stream = _run_local(todo)
        errors = 0
        with (
            contextlib.closing(stream),
            tqdm(
                total=len(runs),
                initial=len(runs) - len(todo),
                disable=None if progress else True,
                unit="run",
                desc="covplan run",
                file=sys.stderr,
            ) as bar,
        ):
            for run, result in stream:
                if figures and out_dir is not None and result["row"].get("status") == "ok":
                    try:
                        _write_run_figures(run, result, out_dir)
                    except Exception as exc:
                        warnings.warn(
                            f"figures of run {run.run_id} failed ({type(exc).__name__}: {exc})",
                            CovplanWarning,
                            stacklevel=2,
                        )
                values = _row_strings(result["row"])
                if store is not None:
                    store.append(values)
                results[run.run_id] = values
                errors += result["row"].get("status") == "error"
                bar.update(1)
                if errors:
                    bar.set_postfix(errors=errors, refresh=False)
    finally:
        if store is not None:
            store.close()
    df = _frame([results[i] for i in ids if i in results])
    if figures and out_dir is not None and len(df):
        try:
            _write_sweep_figures(df, out_dir)
            _write_departure_figures(df, out_dir)
        except OSError as exc:
            warnings.warn(f"the batch figures failed ({exc})", CovplanWarning, stacklevel=2)
    return df
