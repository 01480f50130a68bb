"""``python -m covplan.cli``: the ``covplan`` command."""

from covplan.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
