"""The problem collector of the scenario parser and its checks of single values."""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping, Sequence
from numbers import Real
from typing import Any

from covplan._errors import CovplanInputError, ScenarioError
from covplan._validate import check_number

__all__: list[str] = []


class _Problems:
    """Collects every problem of a scenario file before anything runs."""

    def __init__(self, source: str) -> None:
        self.source = source
        self.items: list[str] = []

    def add(self, scenario: str | None, where: str, message: str) -> None:
        head = f"scenario {scenario!r}, field {where!r}: " if scenario else f"field {where!r}: "
        self.items.append(head + message)

    def raise_if_any(self) -> None:
        if not self.items:
            return
        if len(self.items) == 1:
            msg = f"{self.source}: {self.items[0]}"
        else:
            lines = "\n  - ".join(self.items)
            msg = f"{self.source}: {len(self.items)} problems:\n  - {lines}"
        raise ScenarioError(msg)


def _closest(key: str, valid: Sequence[str]) -> str:
    close = difflib.get_close_matches(key, valid, n=1, cutoff=0.5)
    hint = f"did you mean {close[0]!r}? " if close else ""
    return f"{hint}valid keys: {', '.join(valid)}"


def _check_keys(
    table: Mapping[str, Any], valid: Sequence[str], p: _Problems, sc: str | None, where: str
) -> None:
    for key in table:
        if key not in valid:
            name = f"{where}.{key}" if where else key
            # prefer a valid key the table does not have yet (stpe -> step, not stop)
            unused = [k for k in valid if k not in table]
            close = difflib.get_close_matches(key, unused, n=1, cutoff=0.5) or (
                difflib.get_close_matches(key, valid, n=1, cutoff=0.5)
            )
            hint = f"did you mean {close[0]!r}? " if close else ""
            p.add(sc, name, f"unknown key {key!r}; {hint}valid keys: {', '.join(valid)}")


def _is_number(v: Any) -> bool:
    return isinstance(v, Real) and not isinstance(v, bool) and math.isfinite(float(v))


def _is_name(v: Any) -> bool:
    """A non-empty, one-line, printable string (names go into one CSV line each)."""
    return isinstance(v, str) and bool(v.strip()) and v.isprintable()


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _number(
    v: Any,
    p: _Problems,
    sc: str | None,
    where: str,
    *,
    minimum: float | None = None,
    positive: bool = False,
) -> float | None:
    """``v`` as a float (:func:`covplan._validate.check_number`), or ``None`` and a problem."""
    try:
        x = check_number(v, where, minimum=-math.inf)
    except CovplanInputError:
        p.add(sc, where, f"{v!r} is not a number; write a finite number, e.g. 10")
        return None
    if positive and x <= 0:
        p.add(sc, where, f"{v!r} must be > 0")
        return None
    if minimum is not None and x < minimum:
        p.add(sc, where, f"{v!r} must be >= {minimum:g}")
        return None
    return x
