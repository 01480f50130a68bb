"""The physical-energy fields of a scenario: ``uav``, ``battery_wh``, ``wind``, ``departures``.

Each is a scenario axis (a value or a list of values); the runs are their
Cartesian product with the bases and methods. With any of them the moves
cost watt-hours (:func:`covplan.apply_energy`) and ``battery_wh`` replaces
``batteries``; ``uav`` defaults to ``"fixed-wing"``.
"""

from __future__ import annotations

import datetime as dt
import hashlib
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import networkx as nx

from covplan._errors import CovplanError
from covplan.batch.checks import _check_keys, _is_number, _Problems
from covplan.batch.specs import EnergySpec

__all__: list[str] = []

#: The scenario keys of physical energy.
ENERGY_KEYS = ("uav", "battery_wh", "wind", "departures")
_WIND_KEYS = ("speed", "from", "file", "at")
_MAX_AXIS = 10_000


def _as_list(value: Any) -> list[Any]:
    return list(value) if isinstance(value, list) else [value]


def _time_text(value: Any) -> str | None:
    """A TOML datetime or an ISO string as ``YYYY-MM-DDTHH:MM[:SS]``; None if neither."""
    if isinstance(value, dt.datetime):
        return value.replace(tzinfo=None).isoformat()
    if isinstance(value, dt.date):
        return dt.datetime(value.year, value.month, value.day).isoformat()
    if isinstance(value, str):
        try:
            return dt.datetime.fromisoformat(value).replace(tzinfo=None).isoformat()
        except ValueError:
            return None
    return None


def _parse_uavs(value: Any, p: _Problems, sc: str) -> list[tuple[tuple[str, Any], ...]]:
    from covplan.flight import uav_from_spec

    out: list[tuple[tuple[str, Any], ...]] = []
    items = _as_list(value)
    for j, item in enumerate(items):
        where = "uav" if not isinstance(value, list) else f"uav[{j}]"
        if not isinstance(item, str | Mapping):
            p.add(sc, where, f'{item!r} must be a kind ("fixed-wing") or a table {{ kind = ... }}')
            continue
        try:
            uav = uav_from_spec(dict(item) if isinstance(item, Mapping) else item)
        except CovplanError as exc:
            p.add(sc, where, str(exc).replace("the aircraft: ", ""))
            continue
        table = {"kind": uav.kind} | (
            {k: float(v) for k, v in item.items() if k != "kind"}
            if isinstance(item, Mapping)
            else {}
        )
        out.append(tuple(sorted(table.items())))
    return out


def _parse_capacities(value: Any, p: _Problems, sc: str) -> list[float]:
    items = _as_list(value)
    out: list[float] = []
    if not items or len(items) > _MAX_AXIS:
        p.add(sc, "battery_wh", f"must be a number or a list of 1 to {_MAX_AXIS} numbers (Wh)")
        return out
    for j, v in enumerate(items):
        where = "battery_wh" if not isinstance(value, list) else f"battery_wh[{j}]"
        if not _is_number(v) or not math.isfinite(float(v)) or float(v) <= 0:
            p.add(sc, where, f"{v!r} must be a battery capacity in Wh > 0, e.g. 150")
        else:
            out.append(float(v))
    return out


def _parse_winds(
    value: Any, base_dir: Path, p: _Problems, sc: str
) -> list[tuple[tuple[str, Any], ...]]:
    out: list[tuple[tuple[str, Any], ...]] = []
    for j, w in enumerate(_as_list(value)):
        where = "wind" if not isinstance(value, list) else f"wind[{j}]"
        if not isinstance(w, Mapping):
            p.add(
                sc, where, f"{w!r} must be a table: {{ speed = 8, from = 70 }} or {{ file = ... }}"
            )
            continue
        n0 = len(p.items)
        _check_keys(w, _WIND_KEYS, p, sc, where)
        if "file" in w:
            if "speed" in w or "from" in w:
                p.add(sc, where, "give either speed and from, or a forecast file, not both")
            path = (base_dir / str(w["file"])).resolve()
            if not isinstance(w["file"], str) or not path.is_file():
                p.add(sc, f"{where}.file", f"forecast file {str(w['file'])!r} not found")
                continue
            at = None
            if "at" in w:
                at = _time_text(w["at"])
                if at is None:
                    p.add(sc, f"{where}.at", f"{w['at']!r} is not a time, e.g. 2026-12-15T08:00")
            if len(p.items) == n0:
                digest = hashlib.sha1(path.read_bytes()).hexdigest()
                out.append((("at", at), ("digest", digest), ("file", str(path))))
            continue
        if "at" in w:
            p.add(sc, f"{where}.at", "at= picks a time in a forecast; give file = ... too")
        for key, lo, hi in (("speed", 0.0, math.inf), ("from", 0.0, 360.0)):
            v = w.get(key)
            if v is None:
                p.add(sc, f"{where}.{key}", "missing; a wind is { speed = m/s, from = degrees }")
            elif not _is_number(v) or not lo <= float(v) <= hi:
                bounds = ">= 0 m/s" if key == "speed" else "in [0, 360] degrees from north"
                p.add(sc, f"{where}.{key}", f"{v!r} must be a number {bounds}")
        if len(p.items) == n0:
            out.append((("from", float(w["from"])), ("speed", float(w["speed"]))))
    return out


def parse_energy(
    sc: Mapping[str, Any], base_dir: Path, p: _Problems, label: str
) -> list[EnergySpec] | None:
    """The physical energies of a scenario (their product), or None when it plans in moves."""
    if not any(k in sc for k in ENERGY_KEYS):
        return None
    n0 = len(p.items)
    if "batteries" in sc:
        p.add(
            label,
            "batteries",
            "a scenario with uav/wind/battery_wh gives its battery as battery_wh (Wh); "
            "drop batteries (moves)",
        )
    if "battery_wh" not in sc:
        p.add(label, "battery_wh", "missing; with uav, wind or departures give battery_wh = [...]")
    uavs = _parse_uavs(sc.get("uav", "fixed-wing"), p, label)
    capacities = _parse_capacities(sc.get("battery_wh", []), p, label) if "battery_wh" in sc else []
    winds = _parse_winds(sc["wind"], base_dir, p, label) if "wind" in sc else [()]
    departures: list[str | None] = [None]
    if "departures" in sc:
        raw = sc["departures"]
        if not isinstance(raw, list) or not raw or len(raw) > _MAX_AXIS:
            p.add(label, "departures", 'must be a list of times, e.g. ["2026-12-15T06:00"]')
            raw = []
        departures = []
        for j, t in enumerate(raw):
            text = _time_text(t)
            if text is None:
                p.add(label, f"departures[{j}]", f"{t!r} is not a time, e.g. 2026-12-15T08:00")
            departures.append(text)
        if "wind" not in sc:
            p.add(
                label,
                "departures",
                "departure times are read in a forecast; give wind = { file = ... }",
            )
        for j, w in enumerate(winds):
            d = dict(w)
            if "file" not in d or d.get("at") is not None:
                where = "wind" if not isinstance(sc.get("wind"), list) else f"wind[{j}]"
                p.add(
                    label,
                    where,
                    "with departures every wind must be a forecast file without at= "
                    "(the departure is the time read)",
                )
    if len(p.items) > n0:
        return None
    from covplan.flight import uav_from_spec
    from covplan.uav import Battery

    for i, u in enumerate(uavs):
        aircraft = uav_from_spec(dict(u))
        for j, wh in enumerate(capacities):
            try:
                aircraft.check_takeoff(Battery(wh))
            except CovplanError as exc:
                where = (
                    "battery_wh" if not isinstance(sc["battery_wh"], list) else f"battery_wh[{j}]"
                )
                p.add(label, where, f"with uav #{i + 1}: {exc}")
    if len(p.items) > n0:
        return None
    return [
        EnergySpec(uav=u, battery_wh=wh, wind=w, departure=d)
        for u in uavs
        for w in winds
        for d in departures
        for wh in capacities
    ]


def check_energy(G: nx.Graph, energies: list[EnergySpec], p: _Problems, label: str) -> None:
    """Read every forecast at its time on the map (as the runs will), before anything runs."""
    from covplan.wind import wind_field

    seen: set[tuple[Any, Any]] = set()
    for e in energies:
        wind, at = e.wind_arg()
        if not isinstance(wind, str) or (wind, at) in seen:
            continue
        seen.add((wind, at))
        where = "departures" if e.departure is not None else "wind"
        try:
            wind_field(G, wind, at=at)
        except CovplanError as exc:
            p.add(label, where, str(exc))
