"""The ``methods`` field of a scenario: planner names and their parameters."""

from __future__ import annotations

import difflib
import functools
import inspect
import json
import math
from collections.abc import Iterator, Mapping
from typing import Any

import networkx as nx

from covplan._errors import CovplanError
from covplan.batch.checks import _check_keys, _closest, _Problems

_METHOD_KEYS = ("name", "params")

__all__: list[str] = []


def _planner_params(method: str) -> tuple[set[str] | None, bool, str | None]:
    """A planner's keyword parameters, whether it passes other keys on, or a problem.

    The parameters are the named keyword parameters after ``(G, base,
    battery)``; a ``**scoring`` catch-all adds the scoring keywords of
    :func:`covplan.metrics.evaluate` (and nothing else), any other catch-all
    (``**params`` of a planner that hands them on) lets every key through to
    the trial plans of :func:`_probe`. ``(None, True, None)`` when the
    signature cannot be read (anything goes).
    """
    from covplan.planners import _resolve

    try:
        fn = _resolve(method)
    except CovplanError as exc:
        return None, True, str(exc)
    except Exception as exc:  # a registered planner that does not import
        return None, True, f"method {method!r} cannot be loaded ({type(exc).__name__}: {exc})"
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return None, True, None
    names = {
        q.name
        for q in list(sig.parameters.values())[3:]
        if q.kind in (inspect.Parameter.KEYWORD_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
    }
    names -= {"reserve", "scoring"}
    var_kw = False
    for q in sig.parameters.values():
        if q.kind is inspect.Parameter.VAR_KEYWORD:
            if q.name == "scoring":
                names |= _scoring_names()
            else:
                var_kw = True
    return names, var_kw, None


@functools.cache
def _scoring_names() -> frozenset[str]:
    """The scoring keywords of :func:`covplan.metrics.evaluate` (``alpha`` and the penalties)."""
    from covplan.metrics import evaluate

    return frozenset(
        q.name
        for q in inspect.signature(evaluate).parameters.values()
        if q.kind is inspect.Parameter.KEYWORD_ONLY
    )


#: The trial flights of :func:`_probe`: a battery that gives ``auto`` its exact
#: solver and one that gives it the heuristic, on a two-cell corridor.
_PROBE_BATTERIES = (2.0, 50.0)


@functools.cache
def _probe_graph() -> nx.Graph:
    from covplan.grid import grid_from_dims
    from covplan.importance import set_importance

    return set_importance(grid_from_dims(1, 2), [[0.0, 1.0]])


@functools.lru_cache(maxsize=256)
def _probe_json(method: str, params_json: str) -> str | None:
    from covplan.planners import plan_coverage

    G = _probe_graph()
    params = json.loads(params_json)
    for battery in _PROBE_BATTERIES:
        try:
            plan_coverage(G, (0, 0), battery, method=method, **params)
        except Exception as exc:  # the planner's own check of its parameters
            return str(exc) if isinstance(exc, CovplanError) else f"{type(exc).__name__}: {exc}"
    return None


def _probe(method: str, params: Mapping[str, Any]) -> list[tuple[str | None, str]]:
    """What the planner says of ``params``, as ``(key or None, message)`` pairs.

    The planner plans two trial flights on a two-cell corridor with the
    parameters, so that its own validation of names and values (the one a
    run would meet) runs at load. A failure is blamed on the parameters only
    when the same trials without them succeed; a key that fails on its own
    is named, else the whole table is.
    """
    if not params or _probe_json(method, "{}") is not None:
        return []

    def said(sub: Mapping[str, Any]) -> str | None:
        return _probe_json(method, json.dumps(dict(sub), sort_keys=True))

    if said(params) is None:
        return []
    alone = [(key, msg) for key in params if (msg := said({key: params[key]})) is not None]
    if alone:
        return [(key, msg) for key, msg in alone]
    return [(None, str(said(params)))]


def _jsonable(v: Any) -> bool:
    if isinstance(v, str | bool | int | float):
        return not isinstance(v, float) or math.isfinite(v)
    if isinstance(v, list):
        return all(_jsonable(x) for x in v)
    if isinstance(v, dict):
        return all(isinstance(k, str) and _jsonable(x) for k, x in v.items())
    return False


def _method_tables(
    value: Any, p: _Problems, sc: str | None, example: str, kind: str = ""
) -> Iterator[tuple[str, Mapping, int]]:
    """The entries of a ``methods`` list as ``(where, table, n0)``; a name is ``{name = ...}``.

    Reports (and skips) a value that is not a non-empty list and entries that
    are neither a name nor a table; checks each table's keys. ``n0`` is the
    count of problems before the entry's checks (an entry is kept only when
    none came since).
    """
    if isinstance(value, str | Mapping):
        value = [value]
    if not isinstance(value, list) or not value:
        p.add(sc, "methods", f"{value!r} must be a non-empty list like [{example!r}]")
        return
    for i, m in enumerate(value):
        where = f"methods[{i}]"
        if isinstance(m, str):
            m = {"name": m}
        if not isinstance(m, Mapping):
            p.add(
                sc,
                where,
                f"{m!r} must be a {kind}method name or {{ name = {example!r}, params = {{...}} }}",
            )
            continue
        n0 = len(p.items)
        _check_keys(m, _METHOD_KEYS, p, sc, where)
        yield where, m, n0


def _keep_method(
    name: str,
    params: Mapping,
    where: str,
    p: _Problems,
    sc: str | None,
    n0: int,
    seen: set[str],
    out: list[tuple[str, dict]],
) -> None:
    """Append ``(name, params)`` to ``out`` unless listed before or a problem came since ``n0``."""
    ident = json.dumps([name, params], sort_keys=True, default=str)
    if ident in seen:
        p.add(sc, where, f"method {name!r} with these params is listed twice")
    seen.add(ident)
    if len(p.items) == n0:
        out.append((name, dict(params)))


def _parse_methods(value: Any, p: _Problems, sc: str | None) -> list[tuple[str, dict]]:
    from covplan.planners import METHODS

    out: list[tuple[str, dict]] = []
    seen: set[str] = set()
    for where, m, n0 in _method_tables(value, p, sc, "paper"):
        name = m.get("name")
        params = m.get("params", {})
        if not isinstance(name, str) or name not in METHODS:
            close = difflib.get_close_matches(str(name), list(METHODS), n=1, cutoff=0.5)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            p.add(
                sc,
                f"{where}.name",
                f"{name!r} is not a planning method; choose one of {sorted(METHODS)}{hint}",
            )
            continue
        if not isinstance(params, Mapping):
            p.add(sc, f"{where}.params", f"{params!r} must be a table of the method's parameters")
            continue
        accepted, var_kw, problem = _planner_params(name)
        if problem:
            p.add(sc, f"{where}.name", problem)
            continue
        for key, v in params.items():
            if key in ("reserve", "method", "battery", "base", "scoring"):
                p.add(
                    sc,
                    f"{where}.params.{key}",
                    f"{key!r} is not a method parameter; write it as a scenario key "
                    "(reserve, batteries, bases, scoring)",
                )
            elif key in _scoring_names():
                p.add(
                    sc,
                    f"{where}.params.{key}",
                    f"{key!r} is a scoring keyword, the same for every method; write it in "
                    f"the scenario's scoring table, e.g. scoring = {{ {key} = ... }}",
                )
            elif accepted is not None and key not in accepted and not var_kw:
                valid = sorted(accepted) or ["(none)"]
                p.add(
                    sc,
                    f"{where}.params.{key}",
                    f"method {name!r} has no parameter {key!r}; {_closest(key, valid)}",
                )
            elif (
                accepted
                and key not in accepted
                and (close := difflib.get_close_matches(key, sorted(accepted), n=1, cutoff=0.75))
            ):
                # a planner with **kwargs may pass unknown keys on; a near miss of one of
                # its named parameters is still a typo
                p.add(
                    sc,
                    f"{where}.params.{key}",
                    f"method {name!r} has no parameter {key!r}; did you mean {close[0]!r}?",
                )
            elif not _jsonable(v):
                p.add(sc, f"{where}.params.{key}", f"{v!r} must be a number, string, bool or list")
        if len(p.items) == n0:
            for key, msg in _probe(name, params):
                at = f"{where}.params" if key is None else f"{where}.params.{key}"
                p.add(sc, at, f"method {name!r} does not accept it: {msg}")
        _keep_method(name, params, where, p, sc, n0, seen, out)
    return out


def _parse_fleet_methods(value: Any, p: _Problems, sc: str | None) -> list[tuple[str, dict]]:
    """``methods`` of a scenario with a ``fleet`` axis: :func:`covplan.plan_fleet` methods.

    Names from :data:`covplan.fleet.FLEET_METHODS`; the parameters are tried
    on a one-cell fleet so that a parameter :func:`covplan.plan_fleet` does
    not take is reported at load.
    """
    from covplan.fleet import FLEET_METHODS, Vehicle, plan_fleet

    out: list[tuple[str, dict]] = []
    seen: set[str] = set()
    for where, m, n0 in _method_tables(value, p, sc, "lookahead", "fleet "):
        name, params = m.get("name"), m.get("params", {})
        if not isinstance(name, str) or name not in FLEET_METHODS:
            close = difflib.get_close_matches(str(name), list(FLEET_METHODS), n=1, cutoff=0.5)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            p.add(
                sc,
                f"{where}.name",
                f"{name!r} is not a fleet method (the scenario has a fleet axis); "
                f"choose one of {sorted(FLEET_METHODS)}{hint}",
            )
            continue
        if not isinstance(params, Mapping):
            p.add(sc, f"{where}.params", f"{params!r} must be a table of the method's parameters")
            continue
        for key, v in params.items():
            if key in ("reserve", "method", "vehicles", "visited"):
                p.add(
                    sc,
                    f"{where}.params.{key}",
                    f"{key!r} is not a method parameter here; write it as a scenario key",
                )
            elif not _jsonable(v):
                p.add(sc, f"{where}.params.{key}", f"{v!r} must be a number, string, bool or list")
        if len(p.items) == n0:
            try:
                plan_fleet(_probe_graph(), [Vehicle((0, 0), 0.0)], method=name, **params)
            except CovplanError as exc:
                p.add(sc, f"{where}.params", f"method {name!r} does not accept it: {exc}")
        _keep_method(name, params, where, p, sc, n0, seen, out)
    return out
