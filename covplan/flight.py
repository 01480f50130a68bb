"""The energy a plan is made with: a battery in moves, or an aircraft, its battery and the wind.

The command line (``covplan plan``, ``covplan demo``) and the batch runner
describe a flight with a few plain values; :func:`uav_from_spec` turns an
aircraft given as a kind, a table or a TOML file into a
:class:`~covplan.uav.FixedWing` / :class:`~covplan.uav.Multirotor`, and
:func:`flight_graph` gives the graph to plan on and the battery in its units.

The combinations, exactly:

=============================  ===============================================
given                          energy of a move, battery given to the planner
=============================  ===============================================
``battery_km`` only            1 per move; ``battery_km * 1000 / cell_size``
                               moves (the range flown over cell centres)
``battery_km`` and an          Wh from :func:`~covplan.energy.apply_energy`
aircraft and/or wind           with no battery mass (the airframe includes the
                               pack); the energy to fly ``battery_km`` in still
                               air at cruise: ``P × battery_km / V``
``battery_wh``                 Wh from :func:`~covplan.energy.apply_energy`
(aircraft and/or wind          with ``Battery(battery_wh)`` carried (its mass
optional)                      counts); ``Battery(battery_wh).usable_wh``
=============================  ===============================================

Without an aircraft, physical energy uses ``FixedWing()`` (the default
survey aircraft).
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import fields
from pathlib import Path
from typing import Any

import networkx as nx

from covplan._errors import CovplanInputError
from covplan._validate import did_you_mean
from covplan.uav import Battery, FixedWing, Multirotor

__all__ = ["UAV_KINDS", "flight_graph", "uav_from_spec"]

#: Aircraft kinds by name.
UAV_KINDS: dict[str, type[FixedWing] | type[Multirotor]] = {
    "fixed-wing": FixedWing,
    "multirotor": Multirotor,
}


def uav_from_spec(spec: Any) -> FixedWing | Multirotor:
    """An aircraft from a kind, a table of its parameters or a TOML file.

    Parameters
    ----------
    spec
        An aircraft (returned as is); a kind (``"fixed-wing"`` or
        ``"multirotor"``, the defaults of that kind); a mapping with
        ``kind`` and any of the kind's fields (e.g. ``{"kind":
        "fixed-wing", "payload_kg": 1.0}``); or the path of a ``.toml``
        file holding such a table at its top level.

    Returns
    -------
    FixedWing or Multirotor
        The aircraft the spec describes.

    Raises
    ------
    CovplanInputError
        An unknown kind or field, a value that is not a number, a missing
        or unreadable TOML file.

    Examples
    --------
    >>> uav_from_spec("multirotor").airspeed_ms
    10.0
    >>> uav_from_spec({"kind": "fixed-wing", "airspeed_ms": 18}).airspeed_ms
    18.0
    """
    if isinstance(spec, FixedWing | Multirotor):
        return spec
    if isinstance(spec, Path) or (isinstance(spec, str) and spec.endswith(".toml")):
        path = Path(spec)
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except FileNotFoundError:
            msg = f"aircraft file {str(path)!r} not found; give a .toml file or a kind {_kinds()}"
            raise CovplanInputError(msg) from None
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
            msg = f"aircraft file {str(path)!r} is not readable TOML: {exc}"
            raise CovplanInputError(msg) from None
        return _from_table(data, f"aircraft file {str(path)!r}")
    if isinstance(spec, str):
        return _from_table({"kind": spec}, "the aircraft")
    if isinstance(spec, Mapping):
        return _from_table(spec, "the aircraft")
    msg = f"aircraft {spec!r} is not a kind {_kinds()}, a table with 'kind' or a .toml file"
    raise CovplanInputError(msg)


def _kinds() -> str:
    return "(" + ", ".join(repr(k) for k in UAV_KINDS) + ")"


def _from_table(table: Mapping[str, Any], where: str) -> FixedWing | Multirotor:
    kind = table.get("kind")
    if kind not in UAV_KINDS:
        hint = did_you_mean(str(kind), UAV_KINDS) if isinstance(kind, str) else ""
        msg = f"{where}: kind {kind!r} is not an aircraft kind {_kinds()}{hint}"
        raise CovplanInputError(msg)
    cls = UAV_KINDS[kind]
    names = [f.name for f in fields(cls) if f.init]
    kwargs: dict[str, Any] = {}
    for key, value in table.items():
        if key == "kind":
            continue
        if key not in names:
            msg = (
                f"{where}: {key!r} is not a field of a {kind} aircraft"
                f"{did_you_mean(str(key), names)}; its fields are {', '.join(names)}"
            )
            raise CovplanInputError(msg)
        if isinstance(value, bool) or not isinstance(value, int | float):
            msg = f"{where}: {key} = {value!r} must be a number"
            raise CovplanInputError(msg)
        kwargs[key] = int(value) if key == "rotors" else float(value)
    try:
        return cls(**kwargs)
    except (TypeError, ValueError) as exc:
        msg = f"{where}: {exc}"
        raise CovplanInputError(msg) from None


def flight_graph(
    G: nx.Graph,
    *,
    battery_km: float | None = None,
    battery_wh: float | None = None,
    uav: Any = None,
    wind: Any = None,
    at: Any = None,
) -> tuple[nx.Graph, float, dict[str, Any]]:
    """The graph to plan on, the battery in its energy units and a description.

    Parameters
    ----------
    G
        A covplan grid (``G.graph["cell_size"]`` in metres).
    battery_km, battery_wh
        Exactly one: a flight range in km, or a battery capacity in Wh (see
        the module's table for what each means with and without an aircraft).
    uav
        An aircraft or anything :func:`uav_from_spec` takes; ``None``: moves
        cost 1 unless ``battery_wh`` or ``wind`` asks for physical energy
        (then ``FixedWing()``).
    wind
        A wind for :func:`~covplan.energy.apply_energy` (``(speed_ms,
        from_deg)``, a forecast file, ...).
    at
        The time to read a forecast at.

    Returns
    -------
    (graph, battery, info)
        ``G`` itself (moves) or the new graph of
        :func:`~covplan.energy.apply_energy`; the battery for the planner;
        and plain data for ``metrics.json``: ``energy_unit`` (``"moves"`` or
        ``"Wh"``) and, when physical, ``uav`` (kind and fields),
        ``battery_wh``/``usable_wh`` or ``battery_km``, ``wind``.

    Raises
    ------
    CovplanInputError
        Neither or both batteries, a battery < 0 or not finite, a bad
        aircraft or wind.
    InfeasibleError
        The aircraft with its battery is above its maximum take-off mass.

    Examples
    --------
    >>> from covplan.grid import grid_from_dims
    >>> G = grid_from_dims(2, 2, cell_size=1_000.0)
    >>> flight_graph(G, battery_km=10)[1]
    10.0
    >>> H, wh, info = flight_graph(G, battery_wh=100, wind=(5, 90))
    >>> wh, info["energy_unit"], info["uav"]["kind"], H.is_directed()
    (80.0, 'Wh', 'fixed-wing', True)
    """
    from covplan.energy import apply_energy

    if (battery_km is None) == (battery_wh is None):
        msg = "give exactly one battery: a range in km (battery_km) or a capacity (battery_wh)"
        raise CovplanInputError(msg)
    for name, value in (("battery_km", battery_km), ("battery_wh", battery_wh)):
        if value is not None and (not float(value) >= 0 or float(value) == float("inf")):
            msg = f"{name}={value!r} must be a finite number >= 0, e.g. 150"
            raise CovplanInputError(msg)
    physical = uav is not None or wind is not None or battery_wh is not None
    if not physical:
        assert battery_km is not None
        cell = float(G.graph.get("cell_size", 1.0))
        return G, float(battery_km) * 1000.0 / cell, {"energy_unit": "moves"}
    aircraft = uav_from_spec("fixed-wing" if uav is None else uav)
    info: dict[str, Any] = {
        "energy_unit": "Wh",
        "uav": {"kind": aircraft.kind}
        | {f.name: getattr(aircraft, f.name) for f in fields(aircraft) if f.init},
        "wind": None if wind is None else _wind_info(wind, at),
    }
    if battery_wh is not None:
        pack = Battery(float(battery_wh))
        H = apply_energy(G, aircraft, pack, wind=wind, at=at)
        info |= {"battery_wh": pack.capacity_wh, "usable_wh": pack.usable_wh}
        return H, float(pack.usable_wh), info
    assert battery_km is not None
    H = apply_energy(G, aircraft, None, wind=wind, at=at)
    power = aircraft.power_w(aircraft.check_takeoff(None))
    energy = power * float(battery_km) * 1000.0 / float(aircraft.airspeed_ms) / 3600.0
    info |= {"battery_km": float(battery_km), "battery_energy_wh": energy}
    return H, energy, info


def _wind_info(wind: Any, at: Any) -> dict[str, Any]:
    if isinstance(wind, tuple | list) and len(wind) == 2:
        try:
            return {"speed_ms": float(wind[0]), "from_deg": float(wind[1])}
        except (TypeError, ValueError):
            pass
    return {"source": str(wind)} | ({"at": str(at)} if at is not None else {})
