"""The ``covplan`` command line: ``covplan demo``, ``covplan plan``, ``covplan run`` and
``covplan size``.

Each subcommand lives in its own module of this package
(:mod:`covplan.cli.demo`, :mod:`covplan.cli.plan`, :mod:`covplan.cli.run`,
:mod:`covplan.cli.size`), which provides
``add_arguments(parser)`` and ``main(args) -> int`` and calls the library
(:func:`covplan.demo.run_demo`, :func:`covplan.batch.run_batch`,
:func:`covplan.size_battery`); argparse is
used here only. User errors
(:class:`covplan.CovplanError`) print one line and exit 2; anything else is an
internal error and exits 1.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from covplan import __version__
from covplan._errors import CovplanError

__all__ = ["main"]

#: subcommand -> (module, one-line help)
SUBCOMMANDS = {
    "demo": ("covplan.cli.demo", "plan a survey flight over the bundled Island of Hawaiʻi"),
    "run": ("covplan.cli.run", "run a batch of scenarios from a TOML file"),
    "plan": ("covplan.cli.plan", "plan one survey flight over your own boundary and layers"),
    "size": ("covplan.cli.size", "choose a battery: sweep capacities, plan each, keep the best"),
}


def build_parser() -> argparse.ArgumentParser:
    """The ``covplan`` parser with one subparser per entry of :data:`SUBCOMMANDS`."""
    parser = argparse.ArgumentParser(
        prog="covplan",
        description="UAV survey flight planning over areas of nonuniform importance.",
    )
    parser.add_argument("--version", action="version", version=f"covplan {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, help_) in SUBCOMMANDS.items():
        p = sub.add_parser(name, help=help_, description=help_)
        mod = importlib.import_module(module)
        mod.add_arguments(p)
        p.set_defaults(_module=mod)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``covplan`` console script.

    Parameters
    ----------
    argv
        The command-line arguments (``sys.argv[1:]`` by default).

    Returns
    -------
    int
        The exit code: 0 success, 2 a user error (one line on stderr, no
        traceback), 1 an internal error, 130 interrupted; ``covplan run`` adds
        3 (some runs failed).

    Examples
    --------
    >>> main(["run", "no-such-file.toml"])  # the error goes to stderr
    2
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 2
    try:
        return int(args._module.main(args) or 0)
    except CovplanError as exc:
        print(f"covplan {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"covplan {args.command}: interrupted", file=sys.stderr)
        return 130
