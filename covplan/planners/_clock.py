"""The search's clock: an optional wall-clock deadline and an optional progress bar.

Interface: :class:`Clock` ``(deadline=None, progress=False, total=...)``;
``clock.expired()`` is True once ``deadline`` seconds of wall clock have passed
since the clock was made (always False without a deadline, so that a search
without one is deterministic); ``clock.step(stage)`` advances the progress bar
by one stage and names it; ``clock.close()`` ends the bar. The bar is
:mod:`tqdm`'s on stderr, shown only when the plan runs longer than
:data:`DELAY` seconds. Neither the bar nor a deadline that has not passed
changes what the search does.
"""

from __future__ import annotations

import math
import time
from typing import Any

from covplan._errors import CovplanInputError

__all__ = ["DELAY", "Clock", "check_deadline"]

#: The progress bar appears only when the plan runs longer than this (seconds).
DELAY = 2.0


def check_deadline(deadline: Any) -> float | None:
    """``deadline`` as seconds (``None``: no deadline), or a :class:`CovplanInputError`.

    Examples
    --------
    >>> check_deadline(None), check_deadline(2)
    (None, 2.0)
    """
    if deadline is None:
        return None
    if isinstance(deadline, bool) or not isinstance(deadline, int | float):
        msg = f"deadline={deadline!r} must be a number of seconds > 0 (or None for no deadline)"
        raise CovplanInputError(msg)
    value = float(deadline)
    if math.isnan(value) or value <= 0:
        msg = f"deadline={deadline!r} must be a number of seconds > 0 (or None for no deadline)"
        raise CovplanInputError(msg)
    return value


class Clock:
    """A wall-clock deadline (optional) and a tqdm bar over the search's stages (optional)."""

    def __init__(self, deadline: float | None = None, progress: bool = False, total: int = 1):
        self.end = None if deadline is None else time.perf_counter() + deadline
        self.bar: Any = None
        if progress:
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc="lookahead", delay=DELAY, leave=False, unit="stage")

    def expired(self) -> bool:
        """Whether the deadline has passed (False without one)."""
        return self.end is not None and time.perf_counter() >= self.end

    def step(self, stage: str) -> None:
        """One stage of the search is done; the next is ``stage``."""
        if self.bar is not None:
            self.bar.set_postfix_str(stage, refresh=False)
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None
