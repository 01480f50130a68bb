"""covplan.batch: every bad scenario file and unusable ``--out`` is a ScenarioError (exit 2).

Each error is checked by class and message (the message names the scenario,
the field and the fix); the CLI must exit 2 without a traceback and without
running anything or touching the output folder.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from test_batch import PAPER

import covplan
from covplan import ScenarioError, cli
from covplan.batch import RunSpec, load_scenarios, read_results, run_batch


@pytest.fixture(scope="module")
def paper_runs() -> list[RunSpec]:
    return load_scenarios(PAPER)


# --------------------------------------------------------------------------- --out
def test_out_dir_errors(paper_runs, tmp_path):
    (tmp_path / "results.csv").write_text("a,b,c\n1,2,3\n", encoding="utf-8")
    with pytest.raises(ScenarioError, match=r"is not a results file of this covplan version"):
        run_batch(paper_runs[:1], out=tmp_path, progress=False)
    from covplan.batch.results import _ResultStore

    other = tmp_path / "busy"
    store = _ResultStore(other)
    try:
        with pytest.raises(ScenarioError, match=r"another covplan run is writing to"):
            run_batch(paper_runs[:1], out=other, progress=False)
    finally:
        store.close()
    assert len(run_batch(paper_runs[:1], out=other, progress=False)) == 1
    (tmp_path / "file").write_text("x", encoding="utf-8")
    with pytest.raises(ScenarioError, match=r"cannot create the output folder"):
        run_batch(paper_runs[:1], out=tmp_path / "file" / "sub", progress=False)
    with pytest.raises(ScenarioError, match=r"is listed twice"):
        run_batch([paper_runs[0], paper_runs[0]], progress=False)
    with pytest.raises(covplan.CovplanInputError, match=r"jobs=0 must be a whole number >= 1"):
        run_batch(paper_runs[:1], jobs=0)
    with pytest.raises(covplan.CovplanInputError, match=r"figures=True needs out="):
        run_batch(paper_runs[:1], figures=True)
    with pytest.raises(covplan.CovplanInputError, match=r"RunSpec records"):
        run_batch([{"battery": 20}])  # type: ignore[list-item]


def _binary(path: Path) -> bytes:
    data = bytes(range(256)) * 4 + b"\n\xff\xfe\x00garbage"
    path.write_bytes(data)
    return data


@pytest.mark.parametrize(
    ("make", "expected"),
    [
        # every case fails for root too (a read-only folder does not)
        (lambda out: out.write_text("x", encoding="utf-8"), r"cannot create the output folder"),
        (lambda out: (out / "results.csv").mkdir(parents=True), r"is a folder, not a results file"),
        (lambda out: out.mkdir() or _binary(out / "results.csv"), r"is not a text results file"),
        (
            lambda out: out.mkdir() or (out / "results.csv").write_bytes(b"\x89PNG\r\x1a\x00\x00"),
            r"is not a covplan results file",
        ),
        (
            lambda out: out.mkdir() or (out / "results.csv").write_text("a,b\n1,2", "utf-8"),
            r"is not a results file of this covplan version",
        ),
    ],
    ids=["out-is-a-file", "results-is-a-folder", "binary", "binary-one-line", "foreign-csv"],
)
def test_unusable_out_is_a_user_error_and_left_alone(capsys, tmp_path, make, expected):
    out = tmp_path / "out"
    make(out)
    target = out / "results.csv" if out.is_dir() else out
    before = target.read_bytes() if target.is_file() else None
    with pytest.raises(ScenarioError, match=expected):
        run_batch(load_scenarios(PAPER)[:1], out=out, progress=False)
    for argv in ([], ["--dry-run"], ["-j", "2"]):
        rc, err = run_cli(capsys, str(PAPER), "--out", str(out), "-q", *argv)
        if argv == ["--dry-run"] and expected.startswith("cannot create"):
            assert rc == 0  # a dry run writes nothing
            continue
        assert rc == 2, err
        assert re.search(expected, err) and "Traceback" not in err
        assert err.startswith("covplan run: error: ")
    if before is not None:
        assert target.read_bytes() == before  # not truncated, not rewritten
    if out.is_dir() and target.is_file():
        with pytest.raises(ScenarioError, match=expected):
            read_results(out)


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root writes anywhere")
def test_read_only_out_is_a_user_error(capsys, tmp_path):
    out = tmp_path / "ro"
    out.mkdir()
    out.chmod(0o500)
    try:
        rc, err = run_cli(capsys, str(PAPER), "--out", str(out), "-q")
    finally:
        out.chmod(0o700)
    assert rc == 2 and "cannot write to the output folder" in err and "Traceback" not in err


# --------------------------------------------------------------------------- user errors
def run_cli(capsys, *argv: str) -> tuple[int, str]:
    rc = cli.main(["run", *argv])
    return rc, capsys.readouterr().err


GOOD = """\
[[scenario]]
name = "g"
map = "paper-gaussian"
bases = [{ name = "hilo", x = 13, y = 8 }]
batteries = [20]
methods = ["paper"]
"""


@pytest.mark.parametrize(
    ("old", "new", "expected"),
    [
        ("batteries = [20]", "batteries = [20,\nfoo", r"TOML syntax error: .*line 6"),
        ('methods = ["paper"]', 'methods = ["paper",', r"TOML syntax.*file ends at line 6"),
        ("batteries", "baterries", r"unknown key 'baterries'; did you mean 'batteries'\?"),
        ("x = 13, y = 8", "rw = 1, col = 2", r"bases\[0\]\.rw'.*did you mean 'row'\?"),
        (
            'map = "paper-gaussian"',
            'map = { boundary = "nope.geojson", cell_size = 1000 }',
            r"scenario 'g', field 'map\.boundary': file '.*nope\.geojson' does not exist",
        ),
        ("[20]", '[20, "lots"]', r"scenario 'g', field 'batteries\[1\]': 'lots' is not a number"),
        ("[20]", "[-5]", r"field 'batteries\[0\]': -5 must be >= 0"),
        (
            "x = 13, y = 8",
            "row = 20, col = 3",
            r"scenario 'g', field 'bases\[0\]': base 'hilo' \(row=20, col=3\) is outside map "
            r"'paper-gaussian' \(15 x 15 raster.*nearest node is \(14, 3\)",
        ),
        (
            "x = 13, y = 8",
            "x = 15, y = 8",
            r"field 'bases\[0\]': base 'hilo' \[x=15, y=8\] is outside map 'paper-gaussian'",
        ),
        (
            "x = 13, y = 8",
            "lon = -155.0, lat = 19.7",
            r"field 'bases\[0\]': base 'hilo' is given by lon/lat but map 'paper-gaussian' "
            "has no CRS",
        ),
        (
            'map = "paper-gaussian"',
            'map = "paper-hawaii"',
            None,  # sanity: the good file with another map is fine
        ),
        (
            '"paper"]',
            '"papr"]',
            r"field 'methods\[0\]\.name': 'papr' is not a planning method.*did you mean 'paper'",
        ),
        (
            'methods = ["paper"]',
            'methods = [{ name = "paper", params = { distance_wieght = 2 } }]',
            r"params\.distance_wieght'.*did you mean 'distance_weight'\?",
        ),
        ('map = "paper-gaussian"', 'map = "paper-gausian"', r"did you mean 'paper-gaussian'\?"),
        (
            'map = "paper-gaussian"',
            'map = { builtin = "paper-gaussian", cell_size = 5 }',
            r"field 'map\.cell_size': the built-in map 'paper-gaussian' has no option 'cell_size'",
        ),
        (
            "batteries = [20]",
            "batteries = { start = 60, stop = 20, step = 10 }",
            r"field 'batteries\.stop': stop=20 is below start=60",
        ),
        (
            "batteries = [20]",
            "batteries = { start = 20, stop = 60, stpe = 10 }",
            r"batteries\.stpe'.*did you mean 'step'\?",
        ),
        (
            'name = "hilo",',
            "",
            r"field 'bases\[0\]\.name': None: every base needs a name",
        ),
        ('name = "hilo"', 'name = "two\\nlines"', r"'two\\nlines': every base needs a name"),
        (
            'methods = ["paper"]',
            'methods = ["paper"]\nscoring = { alpha = [1, 2] }',
            r"field 'scoring\.alpha': \[1, 2\] must be a list of three numbers",
        ),
        (
            'methods = ["paper"]',
            'methods = ["paper"]\nreserve = 30',
            r"field 'batteries\[0\]': battery 20 is below reserve 30",
        ),
    ],
)
def test_user_errors_name_scenario_and_field(capsys, tmp_path, old, new, expected):
    assert old in GOOD
    doc = tmp_path / "s.toml"
    doc.write_text(GOOD.replace(old, new, 1), encoding="utf-8")
    if expected is None:
        assert len(load_scenarios(doc)) == 1
        return
    with pytest.raises(ScenarioError, match=expected):
        load_scenarios(doc)
    rc, err = run_cli(capsys, str(doc), "--out", str(tmp_path / "out"))
    assert rc == 2
    assert err.startswith(f"covplan run: error: {doc}")
    assert "Traceback" not in err
    assert not (tmp_path / "out").exists()  # nothing ran


@pytest.mark.parametrize(
    ("method", "expected"),
    [
        (
            '{ name = "paper", params = { kk = 3 } }',
            r"field 'methods\[0\]\.params\.kk': method 'paper' does not accept it: "
            r"unknown parameter\(s\) \['kk'\] for method='paper'",
        ),
        (
            '{ name = "paper", params = { n_candidates = 0 } }',
            r"field 'methods\[0\]\.params\.n_candidates': method 'paper' does not accept it: "
            r"n_candidates=0 must be a whole number >= 1",
        ),
        (
            '{ name = "auto", params = { time_limit = -3 } }',
            r"field 'methods\[0\]\.params\.time_limit': method 'auto' does not accept it: "
            r"time_limit=-3 must be a finite number > 0 \(seconds; None for no limit\)",
        ),
        (
            '{ name = "optimal", params = { time_limit = -3 } }',
            r"params\.time_limit': method 'optimal' does not accept it: time_limit=-3 must be",
        ),
        (
            '{ name = "optimal", params = { solver = "nope" } }',
            r"params\.solver': method 'optimal' does not accept it: solver='nope' is not known; "
            r"choose one of \['auto', 'highs', 'scip'\]",
        ),
        (
            '{ name = "lookahead", params = { iterations = -1 } }',
            r"params\.iterations': method 'lookahead' does not accept it: "
            r"iterations=-1 must be a whole number >= 0",
        ),
        (
            # auto hands iterations to lookahead only: its value is checked all the same
            '{ name = "auto", params = { iterations = -1 } }',
            r"params\.iterations': method 'auto' does not accept it: "
            r"iterations=-1 must be a whole number >= 0",
        ),
        (
            '{ name = "auto", params = { k = 3 } }',
            r"params\.k': method 'auto' does not accept it: "
            r"unknown parameter\(s\) \['k'\] for method='auto'",
        ),
    ],
)
def test_planner_parameters_are_checked_at_load(capsys, tmp_path, method, expected):
    doc = tmp_path / "s.toml"
    doc.write_text(GOOD.replace('methods = ["paper"]', f"methods = [{method}]"), encoding="utf-8")
    with pytest.raises(ScenarioError, match=expected):
        load_scenarios(doc)
    rc, err = run_cli(capsys, str(doc), "--out", str(tmp_path / "out"))
    assert rc == 2 and err.startswith(f"covplan run: error: {doc}") and "Traceback" not in err
    assert not (tmp_path / "out").exists()  # nothing ran


def test_one_bad_parameter_stops_the_whole_file(tmp_path):
    doc = tmp_path / "s.toml"
    doc.write_text(
        GOOD.replace(
            'methods = ["paper"]',
            'methods = ["paper", { name = "lookahead", params = { iterations = 5 } },'
            ' { name = "optimal", params = { mip_gap = -1, time_limit = 5 } }]',
        ),
        encoding="utf-8",
    )
    with pytest.raises(ScenarioError, match=r"methods\[2\]\.params\.mip_gap'") as exc:
        load_scenarios(doc)
    assert "time_limit" not in str(exc.value)  # only the bad key is named
    good = GOOD.replace(
        'methods = ["paper"]',
        'methods = [{ name = "optimal", params = { mip_gap = 0.01, time_limit = 5 } }]',
    )
    doc.write_text(good, encoding="utf-8")
    (run,) = load_scenarios(doc)
    assert dict(run.params) == {"mip_gap": 0.01, "time_limit": 5}


def test_every_problem_is_listed_before_anything_runs(capsys, tmp_path):
    doc = tmp_path / "bad.toml"
    doc.write_text(
        GOOD.replace("batteries = [20]", "batteries = [20, 0.5, -1]")
        + '\n[[scenario]]\nname = "h"\nmap = "hawaii"\nbases = [{ name = "sea", lon = -150.0,'
        ' lat = 19.0 }]\nbatteries = [20]\nmethods = ["paper"]\ncolour = "red"\n',
        encoding="utf-8",
    )
    rc, err = run_cli(capsys, str(doc), "--out", str(tmp_path / "out"))
    assert rc == 2
    assert "3 problems" in err
    assert "scenario 'g', field 'batteries[2]': -1 must be >= 0" in err
    assert "scenario 'h', field 'colour': unknown key 'colour'" in err
    assert "scenario 'h', field 'bases[0]': base 'sea' is outside map 'hawaii-10000m'" in err
    assert "nearest cell" in err


def test_file_level_errors(capsys, tmp_path):
    rc, err = run_cli(capsys, str(tmp_path / "missing.toml"), "--out", str(tmp_path))
    assert rc == 2 and "missing.toml' does not exist" in err and "paper, hawaii" in err
    empty = tmp_path / "empty.toml"
    empty.write_text("[defaults]\nbatteries = [20]\n", encoding="utf-8")
    with pytest.raises(
        ScenarioError, match=r"defines no scenario; add at least one \[\[scenario\]\]"
    ):
        load_scenarios(empty)
    top = tmp_path / "top.toml"
    top.write_text(GOOD.replace("[[scenario]]", "[[scenarios]]"), encoding="utf-8")
    with pytest.raises(ScenarioError, match=r"unknown key 'scenarios'; did you mean 'scenario'\?"):
        load_scenarios(top)
    dup = tmp_path / "dup.toml"
    dup.write_text(GOOD + GOOD, encoding="utf-8")
    with pytest.raises(ScenarioError, match=r"scenario name 'g' is used twice"):
        load_scenarios(dup)
    rc, err = run_cli(capsys, str(PAPER))
    assert rc == 2 and "--out DIR is required" in err
    rc, err = run_cli(capsys, str(PAPER), "--out", str(tmp_path / "o"), "--jobs", "0")
    assert rc == 2 and "--jobs 0 must be >= 1" in err
    rc, err = run_cli(capsys, str(PAPER), "--out", str(tmp_path / "o"), "--scheduler", "foo://x")
    assert rc == 2 and "cannot connect to the Dask scheduler at 'foo://x'" in err
    rc, err = run_cli(capsys, str(PAPER), "-o", str(tmp_path / "o"), "-j", "2", "--scheduler", "x")
    assert rc == 2 and "--jobs and --scheduler exclude each other" in err
    assert not (tmp_path / "o").exists()


def test_dry_run_lists_runs_without_running(capsys, tmp_path):
    assert cli.main(["run", "paper", "--dry-run", "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert "paper: 24 runs in 2 scenarios, 24 to run" in out
    assert "paper-hawaii: map paper-hawaii; bases mauna-loa (8, 7), hilo (6, 13)" in out
    assert not (tmp_path / "o").exists()


def test_internal_error_exits_1_with_a_traceback(tmp_path):
    script = (
        "import covplan.batch.results as s\n"
        "def boom(self, values):\n"
        "    raise RuntimeError('disk on fire')\n"
        "s._ResultStore.append = boom\n"
        "from covplan.cli import main\n"
        f"raise SystemExit(main(['run', 'paper', '--out', {str(tmp_path)!r}, '-q']))\n"
    )
    proc = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, check=False
    )
    assert proc.returncode == 1
    assert "Traceback" in proc.stderr and "RuntimeError: disk on fire" in proc.stderr
