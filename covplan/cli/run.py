"""``covplan run``: run a batch of scenarios from a TOML file."""

from __future__ import annotations

import argparse
import contextlib
import sys
import warnings
from pathlib import Path
from typing import Any

from covplan._errors import CovplanInputError, ScenarioError
from covplan.batch import BUNDLED, load_scenarios, read_results, run_batch

__all__ = ["add_arguments", "main"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``covplan run`` to its sub-command parser.

    Parameters
    ----------
    parser
        The ``covplan run`` sub-command parser; options are added to it.

    Examples
    --------
    >>> import argparse
    >>> p = argparse.ArgumentParser()
    >>> add_arguments(p)
    >>> args = p.parse_args(["paper", "--out", "results", "--jobs", "2"])
    >>> args.file, args.jobs
    ('paper', 2)
    """
    parser.add_argument(
        "file", help=f"scenario file (TOML), or a bundled one: {', '.join(BUNDLED)}"
    )
    parser.add_argument(
        "--out",
        "-o",
        metavar="DIR",
        help="output folder: results.csv (appended per run; a rerun resumes) and figures",
    )
    parser.add_argument(
        "--jobs",
        "-j",
        type=int,
        default=1,
        metavar="N",
        help="worker processes (default 1: run in this process)",
    )
    parser.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="run on a Dask cluster, e.g. tcp://10.0.0.5:8786 (needs covplan[dask])",
    )
    parser.add_argument(
        "--figures",
        action=argparse.BooleanOptionalAction,
        default=False,
        help="write a GeoJSON and a PNG per run and a battery-sweep figure per map",
    )
    parser.add_argument(
        "--retry-errors", action="store_true", help="run again the runs recorded as error"
    )
    parser.add_argument("--dry-run", action="store_true", help="validate the file, list the runs")
    parser.add_argument("--quiet", "-q", action="store_true", help="no progress bar or summary")


def _connect(address: str) -> Any:
    try:
        from distributed import Client
    except ImportError as exc:
        msg = "--scheduler needs Dask distributed: pip install 'covplan[dask]'"
        raise CovplanInputError(msg) from exc
    try:
        return Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as exc:
        msg = f"cannot connect to the Dask scheduler at {address!r} ({type(exc).__name__}: {exc})"
        raise CovplanInputError(msg) from exc


def main(args: argparse.Namespace) -> int:
    """Run ``covplan run`` with parsed arguments.

    Parameters
    ----------
    args
        The parsed options of :func:`add_arguments`.

    Returns
    -------
    int
        The exit code: 0 when every run is ok, 3 when some runs failed (see
        results.csv).

    Examples
    --------
    >>> import argparse, tempfile
    >>> p = argparse.ArgumentParser()
    >>> add_arguments(p)
    >>> out = tempfile.mkdtemp()
    >>> code = main(p.parse_args(["paper", "--out", out, "--dry-run", "--quiet"]))
    ... # doctest: +ELLIPSIS
    paper: 24 runs in 2 scenarios, 24 to run
    ...
    >>> code
    0
    """
    with warnings.catch_warnings():
        warnings.showwarning = _show_warning
        return _main(args)


def _show_warning(message: Any, category: Any, *_: Any, **__: Any) -> None:
    print(f"covplan run: warning: {message}", file=sys.stderr)


def _main(args: argparse.Namespace) -> int:
    runs = load_scenarios(args.file)
    scenarios = list(dict.fromkeys(r.scenario for r in runs))
    if args.dry_run:
        done = set()
        if args.out and (Path(args.out) / "results.csv").exists():
            done = set(read_results(args.out).run_id)
        todo = sum(r.run_id not in done for r in runs)
        print(f"{args.file}: {len(runs)} runs in {len(scenarios)} scenarios, {todo} to run")
        for name in scenarios:
            sub = [r for r in runs if r.scenario == name]
            bases = list(dict.fromkeys(f"{r.base_name} {r.base}" for r in sub))
            what = "bases"
            if sub[0].fleet is not None:  # a fleet axis: each team and its vehicles' bases
                what = "fleets"
                bases = list(
                    dict.fromkeys(
                        f"{r.base_name} [{', '.join(n for n, _ in r.fleet)}]" for r in sub
                    )
                )
            batts = sorted({r.battery for r in sub})
            methods = list(dict.fromkeys(r.method for r in sub))
            print(
                f"  {name}: map {sub[0].map.name}; {what} {', '.join(bases)}; methods "
                f"{', '.join(methods)}; batteries {', '.join(f'{b:g}' for b in batts)}"
            )
        return 0
    if not args.out:
        msg = "--out DIR is required (the folder for results.csv); or use --dry-run"
        raise CovplanInputError(msg)
    if args.jobs < 1:
        msg = f"--jobs {args.jobs} must be >= 1"
        raise CovplanInputError(msg)
    if args.scheduler and args.jobs != 1:
        msg = "--jobs and --scheduler exclude each other (the cluster has its own workers)"
        raise CovplanInputError(msg)
    client = _connect(args.scheduler) if args.scheduler else None
    before = 0  # runs already done in --out (they are not run again)
    if (Path(args.out) / "results.csv").exists():
        with contextlib.suppress(ScenarioError):
            prev = read_results(args.out)
            if args.retry_errors:
                prev = prev[prev.status == "ok"]
            before = int(prev.run_id.isin({r.run_id for r in runs}).sum())
    try:
        df = run_batch(
            runs,
            jobs=args.jobs,
            client=client,
            progress=not args.quiet,
            out=args.out,
            figures=args.figures,
            retry_errors=args.retry_errors,
        )
    except KeyboardInterrupt:
        print(
            f"covplan run: interrupted; finished runs are in {Path(args.out) / 'results.csv'}; "
            "run the same command again to resume",
            file=sys.stderr,
        )
        return 130
    finally:
        if client is not None:
            client.close()
    failed = int((df.status == "error").sum())
    if not args.quiet:
        print(
            f"{len(df)} runs ({len(df) - before} run now, {before} already done), "
            f"{failed} failed; results: {Path(args.out) / 'results.csv'}"
        )
    if failed:
        print(
            f"covplan run: {failed} of {len(df)} runs failed; their error is in the 'error' "
            "column of results.csv",
            file=sys.stderr,
        )
        return 3
    return 0
