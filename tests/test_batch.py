"""covplan.batch: scenario files, run_batch, resumable results, ``covplan run``.

Every row is checked against ``plan_coverage`` + ``evaluate`` run directly on
independently built maps; parallel (``--jobs 2``) and Dask runs must give the
same rows; a killed batch must resume with exactly one row per run.
"""

from __future__ import annotations

import contextlib
import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

import covplan
import covplan.planners as planners
from covplan import ScenarioError, cli
from covplan.batch import (
    COLUMNS,
    MapSpec,
    RunSpec,
    Scoring,
    build_map,
    load_scenarios,
    parse_scenarios,
    read_results,
    run_batch,
)
from covplan.datasets import (
    HILO_AIRPORT,
    KILAUEA_SUMMIT,
    hawaii_grid,
    paper_base,
    paper_gaussian_map,
    paper_hawaii_map,
)
from covplan.grid import cell_at, grid_from_boundary
from covplan.importance import (
    importance_from_lines,
    importance_from_points,
    importance_from_polygons,
    set_importance,
)
from covplan.metrics import evaluate
from covplan.planners import plan_coverage

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "scenarios" / "paper.toml"
HAWAII = ROOT / "scenarios" / "hawaii.toml"
DATA = ROOT / "tests" / "data" / "scenarios"
METRICS = [
    "moves",
    "energy",
    "unspent",
    "distinct_cells",
    "coverage_area",
    "reward",
    "importance_gain",
    "J_total",
    "revisits",
    "paper_score",
]
PAPER_MAPS = {"paper-gaussian": paper_gaussian_map, "paper-hawaii": paper_hawaii_map}


def direct_metrics(G, base, battery, **scoring):
    """plan_coverage then evaluate, outside the batch machinery."""
    plan = plan_coverage(G, base, battery, method="paper")
    return evaluate(G, plan.walk, battery, **scoring).as_dict(), plan


def without_time(df: pd.DataFrame) -> pd.DataFrame:
    return df.drop(columns=["run_time"]).reset_index(drop=True)


def by_id(df: pd.DataFrame) -> pd.DataFrame:
    """A results table in run-id order (a file holds rows in the order runs finished)."""
    return without_time(df.sort_values("run_id"))


def data_rows(path: Path) -> list[list[str]]:
    with open(path, newline="", encoding="utf-8") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == list(COLUMNS)
    return rows[1:]


def count_rows(path: Path) -> int:
    """Complete data lines of a results file being written by another process."""
    if not path.exists():
        return 0
    return max(path.read_bytes().count(b"\n") - 1, 0)


def wait_for_rows(proc: subprocess.Popen, path: Path, n: int, *, limit: float = 120.0) -> int:
    """Wait (on the process, not a sleep) until ``path`` holds ``n`` rows."""
    deadline = time.monotonic() + limit
    while (have := count_rows(path)) < n:
        if proc.poll() is not None:
            pytest.fail(f"the batch ended early (rc {proc.returncode}): {proc.stderr.read()!r}")
        if time.monotonic() > deadline:
            proc.kill()
            pytest.fail(f"only {have} of {n} rows after {limit} s")
        with contextlib.suppress(subprocess.TimeoutExpired):
            proc.wait(timeout=0.05)
    return have


@pytest.fixture(scope="module")
def paper_runs() -> list[RunSpec]:
    return load_scenarios(PAPER)


@pytest.fixture(scope="module")
def paper_done(paper_runs, tmp_path_factory) -> tuple[pd.DataFrame, Path]:
    out = tmp_path_factory.mktemp("paper")
    return run_batch(paper_runs, out=out, progress=False), out


@pytest.fixture(scope="module")
def dask_cluster():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=2,
        processes=False,
        dashboard_address=":0",
        protocol="tcp",
        host="127.0.0.1",
    ) as cluster:
        yield cluster


# --------------------------------------------------------------------------- the sweep
def test_paper_file_is_the_papers_experiment(paper_runs):
    assert len(paper_runs) == 24
    assert {r.scenario for r in paper_runs} == {"paper-gaussian", "paper-hawaii"}
    assert {(r.base_name, r.base) for r in paper_runs} == {
        ("mauna-loa", paper_base(7, 6)),
        ("hilo", paper_base(13, 8)),
    }
    assert sorted({r.battery for r in paper_runs}) == [20, 25, 30, 40, 50, 60]
    assert {r.method for r in paper_runs} == {"paper"}
    assert {r.scoring for r in paper_runs} == {Scoring(100.0, 1.0, (1.0, 1.0, 1.0))}
    assert len({r.run_id for r in paper_runs}) == 24
    # nesting order: scenario, base, method, battery
    assert [r.battery for r in paper_runs[:7]] == [20, 25, 30, 40, 50, 60, 20]


def test_sweep_rows_equal_plan_coverage_run_directly(paper_runs, paper_done):
    df, out = paper_done
    assert list(df.columns) == list(COLUMNS)
    assert len(df) == 24 and list(df.run_id) == [r.run_id for r in paper_runs]
    assert (df.status == "ok").all() and df.error.isna().all()
    maps = {name: make() for name, make in PAPER_MAPS.items()}
    for run, row in zip(paper_runs, df.itertuples(index=False), strict=True):
        G = maps[run.map.builtin]
        expected, plan = direct_metrics(G, run.base, run.battery)
        assert row.scenario == run.scenario and row.map == run.map.builtin
        assert (row.base, row.base_row, row.base_col) == (run.base_name, *run.base)
        assert row.battery == run.battery and row.method == "paper" and row.params == "{}"
        assert json.loads(row.alpha) == [1.0, 1.0, 1.0]
        assert {m: getattr(row, m) for m in METRICS} == {m: expected[m] for m in METRICS}
        assert row.targets == len(plan.targets)
        assert row.run_time >= 0
    # the file holds exactly those rows, and reads back to the same table
    rows = data_rows(out / "results.csv")
    assert sorted(r[0] for r in rows) == sorted(df.run_id)
    pd.testing.assert_frame_equal(read_results(out), df)


def test_rerun_skips_done_runs_and_never_duplicates(paper_runs, paper_done, tmp_path):
    df, out = paper_done
    before = (out / "results.csv").read_bytes()
    again = run_batch(paper_runs, out=out, progress=False)
    assert (out / "results.csv").read_bytes() == before  # nothing run, nothing written
    pd.testing.assert_frame_equal(again, df)  # run_time included: the stored rows
    # a subset then the whole: the subset is not run twice
    sub = tmp_path / "sub"
    first = run_batch(paper_runs[:3], out=sub, progress=False)
    whole = run_batch(paper_runs[:8], out=sub, progress=False)
    pd.testing.assert_frame_equal(whole.iloc[:3].reset_index(drop=True), first)
    ids = [r[0] for r in data_rows(sub / "results.csv")]
    assert ids == [r.run_id for r in paper_runs[:8]]
    pd.testing.assert_frame_equal(without_time(whole), without_time(df.iloc[:8]))


def test_jobs_2_gives_identical_rows(paper_runs, paper_done, tmp_path):
    df, _ = paper_done
    par = run_batch(paper_runs, jobs=2, out=tmp_path, progress=False)
    pd.testing.assert_frame_equal(without_time(par), without_time(df))
    assert len(data_rows(tmp_path / "results.csv")) == 24


def test_dask_client_gives_identical_rows(paper_runs, paper_done, dask_cluster, tmp_path):
    from distributed import Client

    df, _ = paper_done
    with Client(dask_cluster) as client:
        remote = run_batch(paper_runs, client=client, out=tmp_path, progress=False)
    pd.testing.assert_frame_equal(without_time(remote), without_time(df))
    pd.testing.assert_frame_equal(by_id(read_results(tmp_path)), by_id(df))


def test_cli_scheduler_gives_identical_rows(paper_done, dask_cluster, tmp_path, capsys):
    df, _ = paper_done
    rc = cli.main(
        ["run", str(PAPER), "--out", str(tmp_path), "--scheduler", dask_cluster.scheduler_address]
    )
    assert rc == 0
    assert "24 runs (24 run now, 0 already done), 0 failed" in capsys.readouterr().out
    pd.testing.assert_frame_equal(by_id(read_results(tmp_path)), by_id(df))


def test_progress_bar_is_quiet_without_a_terminal(paper_runs, capsys):
    df = run_batch(paper_runs[:2], progress=True)
    assert len(df) == 2
    assert capsys.readouterr().err == ""


# --------------------------------------------------------------------------- failures
def flaky_planner(G, base, battery, *, reserve=0.0, **params):
    """The real paper planner, except that battery 30 raises."""
    if battery == 30:
        msg = f"boom at battery {battery:g}\nsecond line"
        raise RuntimeError(msg)
    from covplan.planners.paper import plan_paper

    return plan_paper(G, base, battery, reserve=reserve, **params)


def interrupting_planner(G, base, battery, *, reserve=0.0, **params):
    if battery == 40:
        raise KeyboardInterrupt
    from covplan.planners.paper import plan_paper

    return plan_paper(G, base, battery, reserve=reserve, **params)


def gaussian_doc(method: str) -> dict:
    return {
        "scenario": [
            {
                "name": "g",
                "map": "paper-gaussian",
                "bases": [{"name": "hilo", "x": 13, "y": 8}],
                "batteries": [20, 25, 30, 40, 50],
                "methods": [method],
            }
        ]
    }


def test_a_failing_run_is_recorded_and_the_batch_goes_on(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(planners.METHODS, "flaky", f"{__name__}:flaky_planner")
    runs = parse_scenarios(gaussian_doc("flaky"))
    df = run_batch(runs, out=tmp_path, progress=False)
    assert list(df.status) == ["ok", "ok", "error", "ok", "ok"]
    bad = df.iloc[2]
    assert bad.error == "RuntimeError: boom at battery 30 second line"  # one line in the csv
    assert bad[METRICS].isna().all() and bad.battery == 30
    G = paper_gaussian_map()
    for row in df[df.status == "ok"].itertuples(index=False):
        expected, _ = direct_metrics(G, (6, 13), row.battery)
        assert row.paper_score == expected["paper_score"] and row.moves == expected["moves"]
    assert len(data_rows(tmp_path / "results.csv")) == 5
    # the CLI says so and exits 3; an error row counts as done
    doc = tmp_path / "flaky.toml"
    doc.write_text(
        '[[scenario]]\nname = "g"\nmap = "paper-gaussian"\n'
        'bases = [{ name = "hilo", x = 13, y = 8 }]\nbatteries = [20, 25, 30, 40, 50]\n'
        'methods = ["flaky"]\n',
        encoding="utf-8",
    )
    assert cli.main(["run", str(doc), "--out", str(tmp_path), "-q"]) == 3
    assert "1 of 5 runs failed" in capsys.readouterr().err
    assert len(data_rows(tmp_path / "results.csv")) == 5
    # --retry-errors runs it again (once fixed) and replaces its row
    monkeypatch.setitem(planners.METHODS, "flaky", "covplan.planners.paper:plan_paper")
    assert cli.main(["run", str(doc), "--out", str(tmp_path), "-q", "--retry-errors"]) == 0
    fixed = read_results(tmp_path)
    assert len(fixed) == 5 and (fixed.status == "ok").all()
    assert (
        fixed.set_index("run_id").loc[bad.run_id, "paper_score"]
        == (direct_metrics(G, (6, 13), 30)[0]["paper_score"])
    )


def test_ctrl_c_keeps_finished_rows_and_resumes(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(planners.METHODS, "paper", f"{__name__}:interrupting_planner")
    doc = tmp_path / "g.toml"
    doc.write_text(
        '[[scenario]]\nname = "g"\nmap = "paper-gaussian"\n'
        'bases = [{ name = "hilo", x = 13, y = 8 }]\nbatteries = [20, 25, 30, 40, 50]\n'
        'methods = ["paper"]\n',
        encoding="utf-8",
    )
    out = tmp_path / "out"
    assert cli.main(["run", str(doc), "--out", str(out), "-q"]) == 130
    err = capsys.readouterr().err
    assert "interrupted" in err and "run the same command again to resume" in err
    assert [r[6] for r in data_rows(out / "results.csv")] == ["20.0", "25.0", "30.0"]
    monkeypatch.setitem(planners.METHODS, "paper", "covplan.planners.paper:plan_paper")
    assert cli.main(["run", str(doc), "--out", str(out), "-q"]) == 0
    assert sorted(float(r[6]) for r in data_rows(out / "results.csv")) == [20, 25, 30, 40, 50]


KILL_SCRIPT = r"""
import sys
import covplan.planners as P
from covplan.planners.paper import plan_paper

def blocking(G, base, battery, **kw):
    # run 13 of 24 (paper-hawaii, mauna-loa, 20) waits here until the test kills us
    if G.graph["name"] == "paper-hawaii" and battery == 20 and base == (8, 7):
        sys.stdin.read()
    return plan_paper(G, base, battery, **kw)

P.METHODS["paper"] = "__main__:blocking"
from covplan.batch import load_scenarios, run_batch
run_batch(load_scenarios(sys.argv[1]), out=sys.argv[2], progress=False)
"""


def test_sigkill_half_way_then_rerun_gives_one_row_per_run(paper_runs, paper_done, tmp_path):
    df, _ = paper_done
    results = tmp_path / "results.csv"
    proc = subprocess.Popen(
        [sys.executable, "-c", KILL_SCRIPT, str(PAPER), str(tmp_path)],
        stdin=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    try:
        wait_for_rows(proc, results, 12)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        proc.stdin.close()
        proc.stderr.close()
    assert proc.returncode == -signal.SIGKILL
    kept = results.read_bytes()
    assert count_rows(results) == 12  # blocked in run 13: exactly the first 12 are saved
    assert [r[0] for r in data_rows(results)] == [r.run_id for r in paper_runs[:12]]
    # rerun: only the 12 missing runs are run, the saved lines stay byte for byte
    again = run_batch(paper_runs, out=tmp_path, progress=False)
    assert results.read_bytes().startswith(kept)
    ids = [r[0] for r in data_rows(results)]
    assert len(ids) == 24 and sorted(ids) == sorted(r.run_id for r in paper_runs)
    pd.testing.assert_frame_equal(without_time(again), without_time(df))


@pytest.mark.slow  # two `covplan run --jobs 2` processes: ~10 s on a busy 2-core machine
def test_sigkill_of_covplan_run_with_a_pool_then_resume(tmp_path):
    doc = tmp_path / "sweep.toml"
    doc.write_text(
        PAPER.read_text(encoding="utf-8").replace(
            "batteries = [20, 25, 30, 40, 50, 60]",
            "batteries = { start = 20, stop = 60, step = 4 }",
        ),
        encoding="utf-8",
    )
    runs = load_scenarios(doc)
    assert len(runs) == 44
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "covplan.cli", "run", str(doc), "--out", str(out), "-j", "2"],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,  # its own process group: the workers are killed too
    )
    try:
        wait_for_rows(proc, out / "results.csv", 6)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
        proc.stderr.close()
    saved = [r[0] for r in data_rows(out / "results.csv")]
    assert 6 <= len(saved) < 44 and len(set(saved)) == len(saved)
    rerun = subprocess.run(
        [sys.executable, "-m", "covplan.cli", "run", str(doc), "--out", str(out), "-j", "2"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert rerun.returncode == 0, rerun.stderr
    rows = data_rows(out / "results.csv")
    assert sorted(r[0] for r in rows) == sorted(r.run_id for r in runs)  # one row per run
    assert [r[0] for r in rows[: len(saved)]] == saved
    df = read_results(out).set_index("run_id")
    maps = {name: make() for name, make in PAPER_MAPS.items()}
    for run in runs[::11]:  # spot checks against a direct run
        expected, _ = direct_metrics(maps[run.map.builtin], run.base, run.battery)
        assert df.loc[run.run_id, "paper_score"] == expected["paper_score"]


def _descendants(pid: int) -> dict[int, str]:
    """The processes below ``pid`` (from /proc) with their command lines."""
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        with contextlib.suppress(OSError, ValueError, IndexError):
            fields = stat.read_text().rsplit(")", 1)[1].split()
            children.setdefault(int(fields[1]), []).append(int(stat.parent.name))
    found: dict[int, str] = {}
    todo = list(children.get(pid, []))
    while todo:
        child = todo.pop()
        with contextlib.suppress(OSError):
            cmd = (Path("/proc") / str(child) / "cmdline").read_bytes()
            found[child] = cmd.replace(b"\0", b" ").decode(errors="replace")
        todo += children.get(child, [])
    return found


def _pidfds(pids) -> dict[int, int]:
    """pidfd -> pid of the processes that still exist (a pidfd never names a reused pid)."""
    fds = {}
    for pid in pids:
        with contextlib.suppress(ProcessLookupError):
            fds[os.pidfd_open(pid)] = pid
    return fds


def _wait_gone(fds: dict[int, int], *, limit: float) -> list[int]:
    """Wait on pidfds (each wakes when its process exits) for all to end; the pids left."""
    import select

    waiting = dict(fds)
    deadline = time.monotonic() + limit
    while waiting and (wait := deadline - time.monotonic()) > 0:
        ready, _, _ = select.select(list(waiting), [], [], wait)
        for fd in ready:
            del waiting[fd]
    return sorted(waiting.values())


ORPHAN_SCRIPT = r"""
import os, sys
if sys.argv[1] == "poll":
    del os.pidfd_open  # the portable path: poll the parent's pid
from covplan.batch.run import _exit_with

parent = os.getpid()
child = os.fork()
if child == 0:
    _exit_with(parent, interval=0.05)
    print("watching", flush=True)
    sys.stdin.read()  # blocks for ever: only the watcher can end this process
    os._exit(0)
sys.stdin.read()
"""


@pytest.mark.skipif(not hasattr(os, "pidfd_open"), reason="waits on pidfds (Linux)")
@pytest.mark.parametrize("how", ["pidfd", "poll"])
def test_a_worker_ends_when_its_batch_is_killed(how):
    proc = subprocess.Popen(
        [sys.executable, "-c", ORPHAN_SCRIPT, how],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    fds: dict[int, int] = {}
    try:
        assert proc.stdout.readline() == "watching\n"
        fds = _pidfds(_descendants(proc.pid))
        assert len(fds) == 1
        proc.kill()
        proc.wait()
        assert _wait_gone(fds, limit=60.0) == []
    finally:
        proc.stdin.close()
        proc.stdout.close()
        for fd in fds:
            with contextlib.suppress(OSError):
                signal.pidfd_send_signal(fd, signal.SIGKILL)
            os.close(fd)


@pytest.mark.slow  # a real `covplan run --jobs 2`: 4.4-8.4 s on the busy 2-core machine
@pytest.mark.skipif(
    not Path("/proc/self/stat").exists() or not hasattr(os, "pidfd_open"),
    reason="reads /proc and waits on pidfds (Linux)",
)
def test_sigkill_of_covplan_run_leaves_no_workers(tmp_path):
    doc = tmp_path / "sweep.toml"
    doc.write_text(
        PAPER.read_text(encoding="utf-8").replace(
            "batteries = [20, 25, 30, 40, 50, 60]",
            "batteries = { start = 20, stop = 60, step = 0.5 }",  # 324 runs: far from done
        ),
        encoding="utf-8",
    )
    out = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-m", "covplan.cli", "run", str(doc), "--out", str(out), "-j", "2"],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    fds: dict[int, int] = {}
    try:
        wait_for_rows(proc, out / "results.csv", 1)  # the pool's workers are running
        below = _descendants(proc.pid)
        fds = _pidfds(below)
        # the forkserver, its two workers and the resource tracker
        assert len(fds) >= 4, below
        assert any("resource_tracker" in cmd for cmd in below.values()), below
        assert sum("forkserver" in cmd for cmd in below.values()) >= 3, below
        assert proc.poll() is None
        proc.send_signal(signal.SIGKILL)  # only the batch: nobody cleans up after it
        proc.wait()
        assert proc.returncode == -signal.SIGKILL
        left = _wait_gone(fds, limit=60.0)
        assert not left, {p: below[p] for p in left}
    finally:
        proc.stderr.close()
        for fd in fds:  # never leave a process behind, whatever failed
            with contextlib.suppress(OSError):
                signal.pidfd_send_signal(fd, signal.SIGKILL)
            os.close(fd)


def test_truncated_last_line_is_dropped_and_rerun(paper_runs, paper_done, tmp_path):
    df, done = paper_done
    data = (done / "results.csv").read_bytes()
    cut = data.rstrip(b"\n").rfind(b"\n") + 1 + 20  # the last row, cut after 20 bytes
    (tmp_path / "results.csv").write_bytes(data[:cut])
    with pytest.warns(covplan.CovplanWarning, match="dropped an incomplete last line"):
        again = run_batch(paper_runs, out=tmp_path, progress=False)
    ids = [r[0] for r in data_rows(tmp_path / "results.csv")]
    assert sorted(ids) == sorted(r.run_id for r in paper_runs)
    pd.testing.assert_frame_equal(without_time(again), without_time(df))
    # a header cut short: the file is started afresh
    (tmp_path / "results.csv").write_bytes(b"run_id,scen")
    with pytest.warns(covplan.CovplanWarning, match="incomplete last line") as record:
        run_batch(paper_runs[:2], out=tmp_path, progress=False)
    assert len(record) == 1
    assert len(data_rows(tmp_path / "results.csv")) == 2


def test_malformed_lines_are_dropped_with_a_warning(paper_runs, paper_done, tmp_path):
    _, done = paper_done
    lines = (done / "results.csv").read_text(encoding="utf-8").splitlines(keepends=True)
    broken = [*lines[:3], "garbage,line\n", lines[3], lines[3], *lines[4:6]]
    (tmp_path / "results.csv").write_text("".join(broken), encoding="utf-8")
    with pytest.warns(covplan.CovplanWarning, match="dropped 2 malformed or duplicate"):
        df = run_batch(paper_runs[:6], out=tmp_path, progress=False)
    assert len(df) == 6
    ids = [r[0] for r in data_rows(tmp_path / "results.csv")]
    assert ids == [r.run_id for r in paper_runs[:5]] + [paper_runs[5].run_id]


# --------------------------------------------------------------------------- run ids
def test_run_id_is_stable_and_derived_from_every_input(paper_runs):
    r = paper_runs[0]
    # a literal: changing how ids are derived would orphan every saved results file
    assert r.run_id == "a01efdb863255267"
    assert RunSpec(r.scenario, r.map, r.base_name, r.base, 20, "paper").run_id == r.run_id
    variants = [
        RunSpec(r.scenario, r.map, r.base_name, r.base, 21, "paper"),
        RunSpec(r.scenario, r.map, r.base_name, (8, 8), 20, "paper"),
        RunSpec(r.scenario, r.map, "other", r.base, 20, "paper"),
        RunSpec(r.scenario, r.map, r.base_name, r.base, 20, "paper", {"n_candidates": 3}),
        RunSpec(r.scenario, r.map, r.base_name, r.base, 20, "paper", reserve=1),
        RunSpec(r.scenario, r.map, r.base_name, r.base, 20, "paper", scoring=Scoring(50.0)),
        RunSpec("s2", r.map, r.base_name, r.base, 20, "paper"),
        RunSpec(
            r.scenario, MapSpec("paper-hawaii", builtin="paper-hawaii"), "x", r.base, 20, "paper"
        ),
    ]
    ids = {v.run_id for v in variants}
    assert len(ids) == len(variants) and r.run_id not in ids
    import pickle

    assert pickle.loads(pickle.dumps(r)) == r


def test_run_id_follows_the_content_of_map_files(tmp_path):
    import shutil

    for f in DATA.iterdir():
        shutil.copy(f, tmp_path / f.name)
    first = {r.run_id for r in load_scenarios(tmp_path / "custom.toml")}
    peaks = tmp_path / "peaks.geojson"
    peaks.write_text(peaks.read_text(encoding="utf-8").replace("100.0", "90.0"), encoding="utf-8")
    second = {r.run_id for r in load_scenarios(tmp_path / "custom.toml")}
    assert len(first) == len(second) == 6 and not first & second


# --------------------------------------------------------------------------- maps
def test_custom_map_from_boundary_and_layers(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # relative paths follow the file, not the cwd
    runs = load_scenarios(DATA / "custom.toml")
    assert len(runs) == 6 and {r.reserve for r in runs} == {1.0}
    assert {r.base_name for r in runs} == {"west", "corner"}
    G = build_map(runs[0].map)
    ref = grid_from_boundary(DATA / "island.geojson", 1000)
    set_importance(ref, {n: 1.0 if ins else 0.0 for n, ins in ref.nodes(data="inside")})
    import geopandas as gpd

    importance_from_polygons(ref, gpd.read_file(DATA / "zones.geojson"), "hazard")
    importance_from_lines(ref, gpd.read_file(DATA / "rifts.geojson"), "hazard", width=1500)
    importance_from_points(ref, gpd.read_file(DATA / "peaks.geojson"), "hazard", radius=2500)
    assert dict(G.nodes(data="importance")) == dict(ref.nodes(data="importance"))
    assert {1.0, 10.0, 50.0, 100.0} <= set(dict(G.nodes(data="importance")).values())
    assert G.graph["name"] == "test-island-1km"
    west = next(r for r in runs if r.base_name == "west")
    assert west.base == cell_at(ref, -155.57, 19.46, crs="EPSG:4326")
    df = run_batch(runs, progress=False)
    assert (df.status == "ok").all() and (df.params == '{"n_candidates": 3}').all()
    for run, row in zip(runs, df.itertuples(index=False), strict=True):
        plan = plan_coverage(
            ref, run.base, run.battery, method="paper", reserve=1.0, n_candidates=3
        )
        assert row.paper_score == evaluate(ref, plan.walk, run.battery).paper_score
        assert row.unspent >= 1.0


def test_layers_from_a_geopackage_with_several_layers(tmp_path):
    import geopandas as gpd

    src = {n: gpd.read_file(DATA / f"{n}.geojson") for n in ("island", "zones", "peaks")}
    gpkg = tmp_path / "all.gpkg"
    for name, gdf in src.items():
        gdf.to_file(gpkg, layer=name, driver="GPKG")
    doc = tmp_path / "s.toml"
    doc.write_text(
        '[[scenario]]\nname = "pk"\nbases = [{ name = "b", row = 3, col = 2 }]\n'
        'batteries = [10]\nmethods = ["paper"]\n[scenario.map]\nboundary = "all.gpkg"\n'
        'boundary_layer = "island"\ncell_size = 1000\n[[scenario.map.layers]]\n'
        'kind = "polygons"\npath = "all.gpkg"\nlayer = "zones"\ncolumn = "hazard"\n'
        '[[scenario.map.layers]]\nkind = "points"\npath = "all.gpkg"\nlayer = "peaks"\n'
        'column = "hazard"\nradius = 2500\n',
        encoding="utf-8",
    )
    (run,) = load_scenarios(doc)
    G = build_map(run.map)
    ref = grid_from_boundary(src["island"], 1000)
    set_importance(ref, {n: 1.0 for n in ref})
    importance_from_polygons(ref, src["zones"], "hazard")
    importance_from_points(ref, src["peaks"], "hazard", radius=2500)
    assert dict(G.nodes(data="importance")) == dict(ref.nodes(data="importance"))
    doc.write_text(doc.read_text(encoding="utf-8").replace('layer = "peaks"', 'layer = "nope"'))
    with pytest.raises(
        ScenarioError, match=r"field 'map\.layers\[1\]': cannot read layer 'nope' of file"
    ):
        load_scenarios(doc)


def test_several_real_methods_with_params(tmp_path):
    doc = gaussian_doc("paper")
    doc["scenario"][0]["batteries"] = [20, 30]
    doc["scenario"][0]["methods"] = ["paper", {"name": "lookahead", "params": {"iterations": 5}}]
    runs = parse_scenarios(doc)
    assert [(r.method, dict(r.params), r.battery) for r in runs] == [
        ("paper", {}, 20),
        ("paper", {}, 30),
        ("lookahead", {"iterations": 5}, 20),
        ("lookahead", {"iterations": 5}, 30),
    ]
    df = run_batch(runs, out=tmp_path, progress=False)
    G = paper_gaussian_map()
    for run, row in zip(runs, df.itertuples(index=False), strict=True):
        plan = plan_coverage(G, run.base, run.battery, method=run.method, **run.params)
        m = evaluate(G, plan.walk, run.battery).as_dict()
        assert row.method == run.method and json.loads(row.params) == dict(run.params)
        assert {k: getattr(row, k) for k in METRICS} == {k: m[k] for k in METRICS}
    # parameters are checked against each planner's signature
    doc["scenario"][0]["methods"] = [{"name": "lookahead", "params": {"iteratons": 5}}]
    with pytest.raises(ScenarioError, match=r"no parameter 'iteratons'; did you mean 'iterations'"):
        parse_scenarios(doc)
    # auto passes unknown keys on to the planner it picks, but a near miss is a typo
    doc["scenario"][0]["methods"] = [{"name": "auto", "params": {"time_limt": 1}}]
    with pytest.raises(ScenarioError, match=r"no parameter 'time_limt'; did you mean 'time_limit'"):
        parse_scenarios(doc)
    doc["scenario"][0]["methods"] = [{"name": "auto", "params": {"iterations": 5}}]
    assert len(parse_scenarios(doc)) == 2


def test_hawaii_file_resolves_real_places_and_runs(tmp_path):
    runs = load_scenarios(HAWAII)
    assert {r.map.name for r in runs} == {"hawaii-2000m"}
    G = hawaii_grid(2000)
    bases = {r.base_name: r.base for r in runs}
    assert bases["hilo-airport"] == cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    assert bases["kilauea-summit"] == cell_at(G, *KILAUEA_SUMMIT, crs="EPSG:4326")
    assert len(bases) == 3 and sorted({r.battery for r in runs}) == list(range(40, 161, 20))
    short = [r for r in runs if r.battery == 40 and r.base_name != "hilo-airport"]
    df = run_batch(short, out=tmp_path, progress=False)
    for run, row in zip(short, df.itertuples(index=False), strict=True):
        expected, _ = direct_metrics(G, run.base, 40)
        assert {m: getattr(row, m) for m in METRICS} == {m: expected[m] for m in METRICS}


def test_bundled_scenarios_are_the_shipped_files():
    for name, path in (("paper", PAPER), ("hawaii", HAWAII)):
        bundled = ROOT / "covplan" / "data" / "scenarios" / f"{name}.toml"
        assert bundled.read_text(encoding="utf-8") == path.read_text(encoding="utf-8")
        assert [r.run_id for r in load_scenarios(name)] == [r.run_id for r in load_scenarios(path)]


def test_figures_per_run_and_battery_sweep(paper_runs, tmp_path):
    runs = [r for r in paper_runs if r.battery == 20 and r.base_name == "hilo"]
    df = run_batch(runs, out=tmp_path, figures=True, progress=False)
    assert (df.status == "ok").all()
    for run in runs:
        stem = f"hilo_paper_B{run.battery:g}_{run.run_id[:8]}"
        folder = tmp_path / "plans" / run.scenario
        assert (folder / f"{stem}.png").stat().st_size > 0
        # GeoJSON (lon/lat) only for the georeferenced map
        assert (folder / f"{stem}.geojson").exists() == (run.scenario == "paper-hawaii")
    if (folder / f"{stem}.geojson").exists():
        gj = json.loads((folder / f"{stem}.geojson").read_text(encoding="utf-8"))
        assert gj["type"] == "FeatureCollection" and gj["features"]
    assert sorted(p.name for p in tmp_path.glob("sweep_*.png")) == [
        "sweep_paper-gaussian.png",
        "sweep_paper-hawaii.png",
    ]
