"""Keyword parameters of the planners: which a method accepts, and the error for any other.

Interface: :func:`keyword_names` ``(*planners) -> list[str]`` (the sorted
union of the keyword parameters of planner functions, without ``G``,
``base``, ``battery``, ``reserve`` and ``end``) and :func:`check_keywords`
``(method, given, accepted)``, which raises a
:class:`~covplan.CovplanInputError` naming the first unknown keyword, the
method and the accepted parameters, with a did-you-mean hint.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Iterable
from typing import Any

from covplan._errors import CovplanInputError
from covplan._validate import did_you_mean

__all__ = ["check_keywords", "keyword_names"]

_COMMON = frozenset({"G", "base", "battery", "reserve", "end"})
_KINDS = (inspect.Parameter.KEYWORD_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)


def keyword_names(*planners: Callable[..., Any]) -> list[str]:
    """The sorted keyword parameters of ``planners`` besides ``G, base, battery, reserve, end``."""
    names: set[str] = set()
    for planner in planners:
        for p in inspect.signature(planner).parameters.values():
            if p.kind in _KINDS and p.name not in _COMMON:
                names.add(p.name)
    return sorted(names)


def takes_any_keyword(planner: Callable[..., Any]) -> bool:
    """Whether ``planner`` has a ``**kwargs`` parameter (it then checks its keywords itself)."""
    kinds = (p.kind for p in inspect.signature(planner).parameters.values())
    return inspect.Parameter.VAR_KEYWORD in kinds


def check_keywords(method: str, given: Iterable[str], accepted: Iterable[str]) -> None:
    """Raise :class:`CovplanInputError` when a keyword of ``given`` is not in ``accepted``.

    The message names the unknown keywords, the method and its parameters,
    and the closest parameter to each unknown one that has a close match.

    Examples
    --------
    >>> check_keywords("paper", ["k"], ["k", "beam"])
    >>> try:
    ...     check_keywords("paper", ["kk"], ["k", "beam"])
    ... except CovplanInputError as e:
    ...     for part in str(e).split("; "):
    ...         print(part)
    unknown parameter(s) ['kk'] for method='paper'
    its parameters are ['beam', 'k'] (and reserve)
    'kk' (did you mean 'k'?)
    """
    ok = sorted(accepted)
    unknown = sorted(k for k in given if k not in ok)
    if unknown:
        hints = "".join(f"; {name!r}{hint}" for name in unknown if (hint := did_you_mean(name, ok)))
        msg = (
            f"unknown parameter(s) {unknown} for method={method!r}; "
            f"its parameters are {ok} (and reserve){hints}"
        )
        raise CovplanInputError(msg)
