"""The records of a batch: maps, layers, scoring and runs (plain, frozen, picklable)."""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = ["EnergySpec", "LayerSpec", "MapSpec", "RunSpec", "Scoring"]


@dataclass(frozen=True)
class LayerSpec:
    """One importance layer of a map: a vector file whose ``column`` is laid on the grid.

    Parameters
    ----------
    kind
        ``"polygons"``, ``"lines"`` or ``"points"``: which ``importance_from_*``
        lays it.
    path
        The vector file.
    column
        The column holding the importance values.
    width, radius
        The buffer of a lines (full width) or points (radius) layer.
    how
        How the layer combines with the importance already there (``"max"``...).
    digest
        The file's content digest (part of the run id).
    layer
        The layer of a multi-layer file.

    Examples
    --------
    >>> layer = LayerSpec(kind="lines", path="/data/rifts.gpkg", column="importance", width=3000)
    >>> layer.canonical()["file"], layer.canonical()["width"]
    ('rifts.gpkg', 3000)
    """

    kind: str
    path: str
    column: str
    width: float | None = None
    radius: float | None = None
    how: str = "max"
    digest: str = ""
    layer: str | None = None

    def canonical(self) -> dict[str, Any]:
        """Return the layer as plain data for the run id (file name and digest, no folder).

        Returns
        -------
        dict
            The fields, ``path`` reduced to its file name.

        Examples
        --------
        >>> spec = LayerSpec(kind="points", path="a/b/peaks.gpkg", column="v", radius=500)
        >>> spec.canonical()["file"]
        'peaks.gpkg'
        """
        return {
            "kind": self.kind,
            "file": Path(self.path).name,
            "digest": self.digest,
            "column": self.column,
            "width": self.width,
            "radius": self.radius,
            "how": self.how,
        } | ({"layer": self.layer} if self.layer is not None else {})


@dataclass(frozen=True)
class MapSpec:
    """How to build one map: a built-in or a boundary file, with its options.

    Parameters
    ----------
    name
        The map's name in the batch.
    builtin
        The name of a built-in map, or None for a boundary file.
    boundary
        The boundary file of a map that is not built in.
    boundary_digest
        The boundary file's content digest (part of the run id).
    options
        A sorted tuple of ``(key, value)`` pairs of grid options, so that the
        spec is hashable: it is the key of the per-process graph cache.
    layers
        The importance layers, laid in order.
    no_fly
        The no-fly zone files as ``(path, digest)`` pairs (cells a zone meets
        are removed from the map).

    Examples
    --------
    >>> opts = (("cell_size", 5000.0),)
    >>> spec = MapSpec(name="hawaii", builtin="hawaii", options=opts)
    >>> spec.canonical()["options"], hash(spec) == hash(MapSpec("hawaii", "hawaii", options=opts))
    ([['cell_size', 5000.0]], True)
    """

    name: str
    builtin: str | None = None
    boundary: str | None = None
    boundary_digest: str = ""
    options: tuple[tuple[str, Any], ...] = ()
    layers: tuple[LayerSpec, ...] = ()
    no_fly: tuple[tuple[str, str], ...] = ()

    def canonical(self) -> dict[str, Any]:
        """Return the map as plain data for the run id.

        Returns
        -------
        dict
            The fields, file paths reduced to file names, layers canonical.

        Examples
        --------
        >>> MapSpec(name="paper-gaussian", builtin="paper-gaussian").canonical()["builtin"]
        'paper-gaussian'
        """
        out: dict[str, Any] = {
            "name": self.name,
            "builtin": self.builtin,
            "boundary": None if self.boundary is None else Path(self.boundary).name,
            "boundary_digest": self.boundary_digest,
            "options": [list(kv) for kv in self.options],
            "layers": [layer.canonical() for layer in self.layers],
        }
        if self.no_fly:  # (file name, digest) of each zone file
            out["no_fly"] = [[Path(path).name, digest] for path, digest in self.no_fly]
        return out


@dataclass(frozen=True)
class Scoring:
    """The scoring of :func:`covplan.metrics.evaluate` applied to every run.

    Parameters
    ----------
    revisit_penalty, unspent_penalty, alpha
        As in :func:`covplan.metrics.evaluate`.

    Examples
    --------
    >>> Scoring(revisit_penalty=50.0).revisit_penalty
    50.0
    """

    revisit_penalty: float = 100.0
    unspent_penalty: float = 1.0
    alpha: tuple[float, float, float] = (1.0, 1.0, 1.0)

    def kwargs(self) -> dict[str, Any]:
        """Return the keyword arguments for :func:`covplan.metrics.evaluate`.

        Returns
        -------
        dict
            ``alpha``, ``revisit_penalty`` and ``unspent_penalty``.

        Examples
        --------
        >>> Scoring().kwargs()
        {'alpha': (1.0, 1.0, 1.0), 'revisit_penalty': 100.0, 'unspent_penalty': 1.0}
        """
        return {
            "alpha": tuple(self.alpha),
            "revisit_penalty": self.revisit_penalty,
            "unspent_penalty": self.unspent_penalty,
        }


@dataclass(frozen=True)
class EnergySpec:
    """Physical energy of a run: the aircraft, its battery and the wind (a forecast's time).

    ``uav`` is the aircraft's ``kind`` and fields as sorted ``(key, value)``
    pairs; ``wind`` is ``()`` (still air), ``(("from", deg), ("speed", m/s))``
    or ``(("at", time), ("digest", sha1), ("file", path))`` (``at`` ``None``
    with a ``departure``, which is then the time read in the forecast).

    Attributes
    ----------
    uav
        The aircraft: its ``kind`` and fields as sorted ``(key, value)`` pairs.
    battery_wh
        The battery's capacity, Wh.
    wind
        ``()``, a constant wind or a forecast, as pairs (see above).
    departure
        The departure time read in a forecast, or ``None``.

    Examples
    --------
    >>> e = EnergySpec(uav=(("kind", "fixed-wing"),), battery_wh=150.0,
    ...                wind=(("from", 70.0), ("speed", 8.0)))
    >>> e.aircraft().airspeed_ms, e.wind_arg(), e.labels()
    (16.0, ((8.0, 70.0), None), ('fixed-wing', '8 m/s from 70'))
    """

    uav: tuple[tuple[str, Any], ...]
    battery_wh: float
    wind: tuple[tuple[str, Any], ...] = ()
    departure: str | None = None

    def aircraft(self) -> Any:
        """The :class:`~covplan.uav.FixedWing` or :class:`~covplan.uav.Multirotor`.

        Returns
        -------
        FixedWing or Multirotor
            The aircraft ``uav`` describes.

        Examples
        --------
        >>> EnergySpec(uav=(("kind", "multirotor"),), battery_wh=100.0).aircraft().kind
        'multirotor'

        """
        from covplan.flight import uav_from_spec

        return uav_from_spec(dict(self.uav))

    def wind_arg(self) -> tuple[Any, Any]:
        """``(wind, at)`` for :func:`covplan.apply_energy`.

        Returns
        -------
        tuple
            ``(wind, at)``: ``None`` in still air, ``(speed, from)`` or a forecast
            path, and the time to read it at (``None`` for a constant wind).

        Examples
        --------
        >>> EnergySpec(uav=(("kind", "multirotor"),), battery_wh=100.0).wind_arg()
        (None, None)

        """
        w = dict(self.wind)
        if not w:
            return None, None
        if "file" in w:
            return w["file"], self.departure if self.departure is not None else w.get("at")
        return (float(w["speed"]), float(w["from"])), None

    def labels(self) -> tuple[str, str]:
        """The ``uav`` and ``wind`` columns of results.csv.

        Returns
        -------
        tuple of str
            ``(uav, wind)`` labels for the results table.

        Examples
        --------
        >>> EnergySpec(uav=(("kind", "multirotor"),), battery_wh=100.0).labels()[0]
        'multirotor'

        """
        u = dict(self.uav)
        extra = ", ".join(f"{k}={v:g}" for k, v in self.uav if k != "kind")
        uav = f"{u['kind']}" + (f" ({extra})" if extra else "")
        w = dict(self.wind)
        if not w:
            wind = "still air"
        elif "file" in w:
            wind = Path(w["file"]).name + (f" at {w['at']}" if w.get("at") else "")
        else:
            wind = f"{w['speed']:g} m/s from {w['from']:g}"
        return uav, wind

    def canonical(self) -> dict[str, Any]:
        """Plain data for the run id (a forecast by file name and digest).

        Returns
        -------
        dict
            The fields as plain JSON values (what the run id is made from).

        Examples
        --------
        >>> EnergySpec(uav=(("kind", "multirotor"),), battery_wh=90).canonical()["battery_wh"]
        90
        """
        w = dict(self.wind)
        if "file" in w:
            w["file"] = Path(w["file"]).name
        return {
            "uav": [list(kv) for kv in self.uav],
            "battery_wh": self.battery_wh,
            "wind": w,
            "departure": self.departure,
        }


@dataclass(frozen=True)
class RunSpec:
    """One run of a batch: a map, a base, a battery, a method and the scoring.

    Parameters
    ----------
    scenario
        The scenario's name.
    map
        The map to build.
    base_name, base
        The base's name and its node ``(row, col)``.
    battery
        The starting battery (with ``energy``: the usable energy of
        ``energy.battery_wh``, in Wh).
    method, params
        The planner and its parameters.
    reserve
        The energy kept at landing.
    scoring
        The scoring the run is evaluated with.
    energy
        An :class:`EnergySpec`: the map's moves cost watt-hours for that
        aircraft, battery and wind; ``None``: moves as the map has them.
    fleet
        A fleet run (the scenario's ``fleet`` axis): one ``(base name, (row,
        col))`` per vehicle, each with ``battery``, planned together by
        :func:`covplan.plan_fleet` with ``method``; ``base_name`` is then
        the fleet's name and ``base`` its first vehicle's. ``None``: one
        flight from ``base``.

    Attributes
    ----------
    run_id
        16 hex digits, the SHA-1 of the canonical JSON of every other field;
        results are matched to runs by it when a batch resumes.

    Examples
    --------
    >>> m = MapSpec(name="paper-gaussian", builtin="paper-gaussian")
    >>> a = RunSpec("paper", m, "summit", (8, 7), 30, "paper")
    >>> b = RunSpec("paper", m, "summit", (8, 7), 40, "paper")
    >>> len(a.run_id), a.run_id == RunSpec("paper", m, "summit", (8, 7), 30.0, "paper").run_id
    (16, True)
    >>> a.run_id == b.run_id  # another battery, another run
    False
    """

    scenario: str
    map: MapSpec
    base_name: str
    base: tuple[int, int]
    battery: float
    method: str
    params: Mapping[str, Any] = field(default_factory=dict)
    reserve: float = 0.0
    scoring: Scoring = field(default_factory=Scoring)
    energy: EnergySpec | None = None
    fleet: tuple[tuple[str, tuple[int, int]], ...] | None = None
    run_id: str = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "params", dict(self.params))
        object.__setattr__(self, "base", (int(self.base[0]), int(self.base[1])))
        object.__setattr__(self, "battery", float(self.battery))
        object.__setattr__(self, "reserve", float(self.reserve))
        if self.fleet is not None:
            fleet = tuple((str(n), (int(b[0]), int(b[1]))) for n, b in self.fleet)
            object.__setattr__(self, "fleet", fleet)
        blob = json.dumps(self.canonical(), sort_keys=True, separators=(",", ":"))
        object.__setattr__(self, "run_id", hashlib.sha1(blob.encode()).hexdigest()[:16])

    def canonical(self) -> dict[str, Any]:
        """Return every input of the run as plain JSON-able data (what ``run_id`` hashes).

        Returns
        -------
        dict
            ``scenario``, ``map``, ``base``, ``battery``, ``method``,
            ``params``, ``reserve`` and ``scoring`` (and ``energy``,
            ``fleet`` when set).

        Examples
        --------
        >>> m = MapSpec(name="paper-gaussian", builtin="paper-gaussian")
        >>> RunSpec("paper", m, "summit", (8, 7), 30, "paper").canonical()["base"]
        {'name': 'summit', 'node': [8, 7]}
        """
        out: dict[str, Any] = {
            "scenario": self.scenario,
            "map": self.map.canonical(),
            "base": {"name": self.base_name, "node": list(self.base)},
            "battery": self.battery,
            "method": self.method,
            "params": dict(self.params),
            "reserve": self.reserve,
            "scoring": {
                "revisit_penalty": float(self.scoring.revisit_penalty),
                "unspent_penalty": float(self.scoring.unspent_penalty),
                "alpha": [float(a) for a in self.scoring.alpha],
            },
        }
        if self.energy is not None:  # moves-only runs keep the ids they always had
            out["energy"] = self.energy.canonical()
        if self.fleet is not None:  # single-flight runs keep theirs too
            out["fleet"] = [{"name": n, "node": list(b)} for n, b in self.fleet]
        return out
