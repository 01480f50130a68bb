"""Scenario files: the TOML document validated and expanded into runs."""

from __future__ import annotations

import difflib
import hashlib
import math
import os
import re
import tomllib
from collections.abc import Iterator, Mapping, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import networkx as nx

from covplan._errors import CovplanError, CovplanInputError, ScenarioError
from covplan.batch.checks import _check_keys, _is_int, _is_name, _is_number, _number, _Problems
from covplan.batch.flights import ENERGY_KEYS, check_energy, parse_energy
from covplan.batch.maps import BOUNDARY_OPTIONS, BUILTIN_MAPS, _graph, _MapBuildError
from covplan.batch.methods import _parse_fleet_methods, _parse_methods, _probe_graph
from covplan.batch.specs import LayerSpec, MapSpec, RunSpec, Scoring
from covplan.metrics import evaluate
from covplan.uav import Battery

__all__ = ["BUNDLED", "load_scenarios", "parse_scenarios"]

_TOP_KEYS = ("defaults", "scenario")
_SCENARIO_KEYS = (
    "name", "map", "bases", "batteries", "methods", "reserve", "scoring", "fleet",
    *ENERGY_KEYS,
)  # fmt: skip
_MAP_KEYS = (
    "builtin",
    "name",
    "boundary",
    "layers",
    "no_fly",
    *sorted({k for opts in BUILTIN_MAPS.values() for k in opts} | set(BOUNDARY_OPTIONS)),
)
_LAYER_KEYS = ("kind", "path", "layer", "column", "width", "radius", "how")
_LAYER_KINDS = ("polygons", "lines", "points")
_BASE_KEYS = ("name", "row", "col", "x", "y", "lon", "lat")
_RANGE_KEYS = ("start", "stop", "step")
_SCORING_KEYS = ("revisit_penalty", "unspent_penalty", "alpha")
_MAX_BATTERIES = 100_000

#: Scenario files shipped with covplan (``covplan run paper``).
BUNDLED = ("paper", "hawaii")


def _digest(path: Path) -> str:
    """SHA-1 of a file's bytes (and of a shapefile's sidecar files)."""
    h = hashlib.sha1()
    files = [path]
    if path.suffix.lower() == ".shp":
        files = [
            path.with_suffix(ext)
            for ext in (".shp", ".shx", ".dbf", ".prj", ".cpg")
            if path.with_suffix(ext).exists()
        ]
    for f in files:
        h.update(f.suffix.encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def _file(
    value: Any, base_dir: Path, p: _Problems, sc: str | None, where: str
) -> tuple[str, str] | None:
    if not isinstance(value, str) or not value:
        p.add(sc, where, f"{value!r} is not a file path; write a path string")
        return None
    path = Path(value).expanduser()
    if not path.is_absolute():
        path = base_dir / path
    if not path.is_file():
        p.add(
            sc,
            where,
            f"file {str(path)!r} does not exist (relative paths are resolved against the "
            f"scenario file's folder {str(base_dir)!r})",
        )
        return None
    return str(path.resolve()), _digest(path)


def _parse_map(value: Any, base_dir: Path, p: _Problems, sc: str | None) -> MapSpec | None:
    builtins = list(BUILTIN_MAPS)
    if isinstance(value, str):
        if value not in BUILTIN_MAPS:
            close = difflib.get_close_matches(value, builtins, n=1, cutoff=0.5)
            hint = f"did you mean {close[0]!r}? " if close else ""
            p.add(
                sc,
                "map",
                f"{value!r} is not a built-in map ({', '.join(builtins)}); {hint}for a map of "
                "your own write map = { boundary = 'file', cell_size = 1000 }",
            )
            return None
        value = {"builtin": value}
    if not isinstance(value, Mapping):
        p.add(sc, "map", f"{value!r} must be a built-in name or a table")
        return None
    n0 = len(p.items)
    _check_keys(value, _MAP_KEYS, p, sc, "map")
    if len(p.items) > n0:
        return None
    builtin = value.get("builtin")
    boundary = value.get("boundary")
    if (builtin is None) == (boundary is None):
        p.add(sc, "map", "give exactly one of 'builtin' (a built-in map) and 'boundary' (a file)")
        return None
    opts: dict[str, Any] = {}
    layers: list[LayerSpec] = []
    digest = ""
    if builtin is not None:
        if builtin not in BUILTIN_MAPS:
            close = difflib.get_close_matches(str(builtin), builtins, n=1, cutoff=0.5)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            p.add(
                sc,
                "map.builtin",
                f"{builtin!r} is not a built-in map; choose one of {', '.join(builtins)}{hint}",
            )
            return None
        allowed = BUILTIN_MAPS[builtin]
        for key in value:
            if key not in ("builtin", "name", "no_fly", *allowed):
                what = ", ".join(allowed) if allowed else "none"
                p.add(
                    sc,
                    f"map.{key}",
                    f"the built-in map {builtin!r} has no option {key!r} (its options: {what})",
                )
        default_name = str(builtin)
        if builtin == "hawaii":
            default_name = f"hawaii-{float(value.get('cell_size', 10_000)):g}m"
    else:
        got = _file(boundary, base_dir, p, sc, "map.boundary")
        if "cell_size" not in value:
            p.add(sc, "map.cell_size", "a map from a boundary needs cell_size (metres)")
        for key in ("summit_radius", "rift_width"):
            if key in value:
                p.add(sc, f"map.{key}", f"{key!r} applies to the built-in maps only")
        if got is None:
            return None
        boundary, digest = got
        default_name = Path(boundary).stem
        layers_v = value.get("layers", [])
        if not isinstance(layers_v, list):
            p.add(sc, "map.layers", "must be an array of tables ([[scenario.map.layers]])")
            layers_v = []
        for i, lay in enumerate(layers_v):
            parsed = _parse_layer(lay, i, base_dir, p, sc)
            if parsed is not None:
                layers.append(parsed)
    for key in ("cell_size", "summit_radius", "rift_width", "default_importance"):
        if key in value:
            x = _number(value[key], p, sc, f"map.{key}", positive=key == "cell_size", minimum=0.0)
            if x is not None:
                opts[key] = x
    if builtin == "hawaii" and "cell_size" not in opts and "cell_size" not in value:
        opts["cell_size"] = 10_000.0  # hawaii_grid's default, spelled out for the run id
    if "connectivity" in value:
        if value["connectivity"] in (4, 8) and _is_int(value["connectivity"]):
            opts["connectivity"] = int(value["connectivity"])
        else:
            p.add(sc, "map.connectivity", f"{value['connectivity']!r} must be 4 or 8")
    if "keep_outside" in value:
        if isinstance(value["keep_outside"], bool):
            opts["keep_outside"] = value["keep_outside"]
        else:
            p.add(sc, "map.keep_outside", f"{value['keep_outside']!r} must be true or false")
    if "boundary_layer" in value:
        if isinstance(value["boundary_layer"], str) and value["boundary_layer"]:
            opts["boundary_layer"] = value["boundary_layer"]
        else:
            p.add(sc, "map.boundary_layer", f"{value['boundary_layer']!r} must be a layer name")
    if "crs" in value:
        import pyproj

        try:
            pyproj.CRS.from_user_input(value["crs"])
            opts["crs"] = str(value["crs"])
        except (pyproj.exceptions.CRSError, TypeError):
            p.add(sc, "map.crs", f"{value['crs']!r} is not a CRS; write e.g. 'EPSG:32605'")
    no_fly: list[tuple[str, str]] = []
    zones = value.get("no_fly", [])
    if not isinstance(zones, list):
        p.add(sc, "map.no_fly", f'{zones!r} must be a list of vector files, e.g. ["zones.gpkg"]')
        zones = []
    for i, zone in enumerate(zones):
        got_zone = _file(zone, base_dir, p, sc, f"map.no_fly[{i}]")
        if got_zone is not None:
            no_fly.append(got_zone)
    name = value.get("name", default_name)
    if not _is_name(name):
        p.add(sc, "map.name", f"{name!r} must be a non-empty one-line string")
        return None
    if len(p.items) > n0:
        return None
    return MapSpec(
        name=name,
        builtin=builtin,
        boundary=boundary,
        boundary_digest=digest,
        options=tuple(sorted(opts.items())),
        layers=tuple(layers),
        no_fly=tuple(no_fly),
    )


def _parse_layer(
    lay: Any, i: int, base_dir: Path, p: _Problems, sc: str | None
) -> LayerSpec | None:
    where = f"map.layers[{i}]"
    if not isinstance(lay, Mapping):
        p.add(sc, where, f"{lay!r} must be a table with kind, path and column")
        return None
    n0 = len(p.items)
    _check_keys(lay, _LAYER_KEYS, p, sc, where)
    kind = lay.get("kind")
    if kind not in _LAYER_KINDS:
        close = difflib.get_close_matches(str(kind), _LAYER_KINDS, n=1, cutoff=0.5)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        p.add(sc, f"{where}.kind", f"{kind!r} must be one of {', '.join(_LAYER_KINDS)}{hint}")
    got = _file(lay.get("path"), base_dir, p, sc, f"{where}.path")
    column = lay.get("column")
    if not isinstance(column, str) or not column:
        p.add(sc, f"{where}.column", f"{column!r} must name the column holding the importance")
    how = lay.get("how", "max")
    sub = lay.get("layer")
    if sub is not None and (not isinstance(sub, str) or not sub):
        p.add(sc, f"{where}.layer", f"{sub!r} must be the name of a layer of the file")
    if how not in ("max", "sum", "replace"):
        p.add(sc, f"{where}.how", f"{how!r} must be one of max, sum, replace")
    width = radius = None
    if kind == "lines":
        if "width" not in lay:
            p.add(sc, f"{where}.width", "a lines layer needs width (CRS units, e.g. metres)")
        else:
            width = _number(lay["width"], p, sc, f"{where}.width", minimum=0.0)
    elif "width" in lay:
        p.add(sc, f"{where}.width", "width applies to lines layers only")
    if kind == "points":
        radius = _number(lay.get("radius", 0.0), p, sc, f"{where}.radius", minimum=0.0)
    elif "radius" in lay:
        p.add(sc, f"{where}.radius", "radius applies to points layers only")
    if len(p.items) > n0 or got is None:
        return None
    return LayerSpec(
        kind=str(kind),
        path=got[0],
        column=str(column),
        width=width,
        radius=radius,
        how=str(how),
        digest=got[1],
        layer=sub,
    )


def _parse_batteries(value: Any, p: _Problems, sc: str | None) -> list[float]:
    if isinstance(value, Mapping):
        n0 = len(p.items)
        _check_keys(value, _RANGE_KEYS, p, sc, "batteries")
        for key in _RANGE_KEYS:
            if key not in value:
                p.add(sc, f"batteries.{key}", "a battery range needs start, stop and step")
        if len(p.items) > n0:
            return []
        start = _number(value["start"], p, sc, "batteries.start", minimum=0.0)
        stop = _number(value["stop"], p, sc, "batteries.stop", minimum=0.0)
        step = _number(value["step"], p, sc, "batteries.step", positive=True)
        if start is None or stop is None or step is None:
            return []
        if stop < start:
            p.add(sc, "batteries.stop", f"stop={stop:g} is below start={start:g}")
            return []
        count = math.floor((stop - start) / step + 1e-9) + 1
        if count > _MAX_BATTERIES:
            p.add(sc, "batteries.step", f"the range has {count} batteries; use a larger step")
            return []
        return [round(start + k * step, 9) for k in range(count)]
    if not isinstance(value, list) or not value:
        p.add(
            sc,
            "batteries",
            f"{value!r} must be a non-empty list of numbers or a range "
            "{ start = 20, stop = 60, step = 10 }",
        )
        return []
    out = []
    for i, b in enumerate(value):
        x = _number(b, p, sc, f"batteries[{i}]", minimum=0.0)
        if x is not None:
            out.append(x)
    seen: set[float] = set()
    for i, x in enumerate(out):
        if x in seen:
            p.add(sc, f"batteries[{i}]", f"battery {x:g} is listed twice")
        seen.add(x)
    return out


def _named_tables(
    value: Any,
    axis: str,
    what: str,
    keys: Sequence[str],
    example: str,
    p: _Problems,
    sc: str | None,
) -> Iterator[tuple[str, Mapping, Any, int]]:
    """The tables of an array like ``bases`` as ``(where, table, name, n0)``.

    Reports (and skips) a value that is not a non-empty array and entries that
    are not tables; checks each table's keys and that its ``name`` is a
    one-line string not used before. ``n0`` is the count of problems before
    the entry's checks (an entry is kept only when none came since).
    """
    if not isinstance(value, list) or not value:
        p.add(sc, axis, f"{value!r} must be a non-empty array of tables like {example}")
        return
    names: set[str] = set()
    for i, t in enumerate(value):
        where = f"{axis}[{i}]"
        if not isinstance(t, Mapping):
            p.add(sc, where, f"{t!r} must be a table like {example}")
            continue
        n0 = len(p.items)
        _check_keys(t, keys, p, sc, where)
        name = t.get("name")
        if not _is_name(name):
            p.add(sc, f"{where}.name", f"{name!r}: every {what} needs a name (a one-line string)")
        elif name in names:
            p.add(sc, f"{where}.name", f"{what} name {name!r} is used twice")
        else:
            names.add(str(name))
        yield where, t, name, n0


def _parse_bases(value: Any, p: _Problems, sc: str | None) -> list[tuple[str, str, tuple]]:
    """Bases as ``(name, kind, values)`` with kind ``rowcol``, ``xy`` or ``lonlat``."""
    out = []
    example = "{ name = 'hilo', row = 6, col = 13 }"
    for where, b, name, n0 in _named_tables(value, "bases", "base", _BASE_KEYS, example, p, sc):
        pairs = [
            pair
            for pair in (("row", "col"), ("x", "y"), ("lon", "lat"))
            if pair[0] in b or pair[1] in b
        ]
        if len(pairs) != 1 or not all(k in b for k in pairs[0]):
            p.add(
                sc,
                where,
                "give the base's position as exactly one pair: row/col (covplan cells), "
                "x/y (the paper's [x, y]) or lon/lat (degrees)",
            )
            continue
        (k1, k2) = pairs[0]
        v1, v2 = b[k1], b[k2]
        if pairs[0] == ("lon", "lat"):
            lon = _number(v1, p, sc, f"{where}.lon")
            lat = _number(v2, p, sc, f"{where}.lat")
            if lon is not None and not -180 <= lon <= 180:
                p.add(sc, f"{where}.lon", f"{lon:g} is not a longitude (-180..180)")
            if lat is not None and not -90 <= lat <= 90:
                p.add(sc, f"{where}.lat", f"{lat:g} is not a latitude (-90..90)")
            vals: tuple = (lon, lat)
        else:
            for k, v in ((k1, v1), (k2, v2)):
                if not _is_int(v):
                    p.add(sc, f"{where}.{k}", f"{v!r} must be a whole number (a grid index)")
            vals = (v1, v2)
        if len(p.items) == n0:
            kind = {"row": "rowcol", "x": "xy", "lon": "lonlat"}[k1]
            out.append((str(name), kind, vals))
    return out


def _parse_fleets(
    value: Any, bases: list[str], p: _Problems, sc: str | None
) -> list[tuple[str, list[str]]]:
    """The ``fleet`` axis: ``(name, [base name per vehicle])`` per team.

    Each team is ``{ name = "...", vehicles = ["hilo", "kona", "hilo"] }`` (a
    base of the scenario per vehicle) or ``{ name = "...", vehicles = 3 }``
    (that many vehicles, taking the scenario's bases in turn).
    """
    example = "{ name = 'team', vehicles = ['hilo', 'kona'] }"
    out: list[tuple[str, list[str]]] = []
    keys = ("name", "vehicles")
    for where, f, name, n0 in _named_tables(value, "fleet", "fleet", keys, example, p, sc):
        vs = f.get("vehicles")
        members: list[str] = []
        if _is_int(vs) and not isinstance(vs, bool):
            if int(vs) < 1 or int(vs) > 100:
                p.add(sc, f"{where}.vehicles", f"{vs!r} vehicles: give a count from 1 to 100")
            elif bases:
                members = [bases[j % len(bases)] for j in range(int(vs))]
        elif isinstance(vs, list) and vs:
            for j, b in enumerate(vs):
                if not isinstance(b, str) or b not in bases:
                    close = difflib.get_close_matches(str(b), bases, n=1, cutoff=0.5)
                    hint = f"; did you mean {close[0]!r}?" if close else ""
                    p.add(
                        sc,
                        f"{where}.vehicles[{j}]",
                        f"{b!r} is not a base of this scenario; name one of {bases}{hint}",
                    )
                else:
                    members.append(b)
        else:
            p.add(
                sc,
                f"{where}.vehicles",
                f"{vs!r} must be a list of base names (one per vehicle) or a count, "
                "e.g. vehicles = ['hilo', 'kona'] or vehicles = 3",
            )
        if len(p.items) == n0:
            out.append((str(name), members))
    return out


def _resolve_base(
    G: nx.Graph, spec: MapSpec, base: tuple[str, str, tuple], i: int, p: _Problems, sc: str
) -> tuple[int, int] | None:
    from covplan._errors import OutsideGridError
    from covplan.datasets import paper_base

    name, kind, vals = base
    where = f"bases[{i}]"
    rows, cols = (int(s) for s in G.graph.get("shape", (0, 0)))
    if kind == "lonlat":
        from covplan.grid import cell_at

        if G.graph.get("crs") is None:
            p.add(
                sc,
                where,
                f"base {name!r} is given by lon/lat but map {spec.name!r} has no CRS; "
                "give it by row/col or x/y",
            )
            return None
        try:
            return cell_at(G, vals[0], vals[1], crs="EPSG:4326")
        except OutsideGridError as exc:
            p.add(sc, where, f"base {name!r} is outside map {spec.name!r}: {exc}")
            return None
    if kind == "xy":
        x, y = vals
        if not (0 <= x < cols and 0 <= y < rows):
            p.add(
                sc,
                where,
                f"base {name!r} [x={x}, y={y}] is outside map {spec.name!r} "
                f"(the paper's x runs 0..{cols - 1} east, y 0..{rows - 1} north)",
            )
            return None
        node = paper_base(x, y, rows=rows)
        what = f"[x={x}, y={y}] (cell {node})"
    else:
        node = (int(vals[0]), int(vals[1]))
        what = f"(row={node[0]}, col={node[1]})"
    if node in G:
        return node
    from covplan._validate import check_node

    hint = ""
    try:
        check_node(G, node)
    except CovplanInputError as exc:
        m = re.search(r"the nearest node is .*$", str(exc))
        hint = f"; {m.group(0)}" if m else ""
    p.add(
        sc,
        where,
        f"base {name!r} {what} is outside map {spec.name!r} "
        f"({rows} x {cols} raster, rows 0..{rows - 1}, cols 0..{cols - 1}){hint}",
    )
    return None


def _parse_scoring(value: Any, p: _Problems, sc: str | None) -> Scoring | None:
    if not isinstance(value, Mapping):
        p.add(sc, "scoring", f"{value!r} must be a table")
        return None
    n0 = len(p.items)
    _check_keys(value, _SCORING_KEYS, p, sc, "scoring")
    kw: dict[str, Any] = {}
    for key in ("revisit_penalty", "unspent_penalty"):
        if key in value:
            kw[key] = _number(value[key], p, sc, f"scoring.{key}")
    if "alpha" in value:
        a = value["alpha"]
        if isinstance(a, list) and len(a) == 3 and all(_is_number(x) for x in a):
            kw["alpha"] = tuple(float(x) for x in a)
        else:
            p.add(sc, "scoring.alpha", f"{a!r} must be a list of three numbers [a1, a2, a3]")
    if len(p.items) > n0:
        return None
    scoring = Scoring(**kw)
    try:  # evaluate's own checks of the scoring, as every run will meet them
        evaluate(_probe_graph(), [(0, 0)], 0.0, **scoring.kwargs())
    except CovplanError as exc:
        p.add(sc, "scoring", f"{exc}")
        return None
    return scoring


def _source_dir(source: str | os.PathLike[str] | None) -> Path:
    return Path(source).resolve().parent if source else Path.cwd()


def parse_scenarios(
    data: Mapping[str, Any],
    *,
    base_dir: str | os.PathLike[str] | None = None,
    source: str = "<scenarios>",
) -> list[RunSpec]:
    """Validate a parsed scenario document and expand it into runs.

    Parameters
    ----------
    data
        The document, as :func:`tomllib.load` returns it: a ``scenario``
        array of tables and an optional ``defaults`` table.
    base_dir
        The folder relative file paths are resolved against (default: the
        current directory).
    source
        How to name the document in error messages (e.g. its path).

    Returns
    -------
    list of RunSpec
        One per (scenario, base, method, battery), in that nesting order.

    Raises
    ------
    ScenarioError
        Listing every problem of the document, each naming the scenario and
        the field.

    Examples
    --------
    >>> runs = parse_scenarios({"scenario": [{
    ...     "name": "demo", "map": "paper-gaussian",
    ...     "bases": [{"name": "hilo", "x": 13, "y": 8}],
    ...     "batteries": {"start": 20, "stop": 40, "step": 10}, "methods": ["paper"]}]})
    >>> [(r.base, r.battery) for r in runs]
    [((6, 13), 20.0), ((6, 13), 30.0), ((6, 13), 40.0)]
    """
    p = _Problems(source)
    root = Path(base_dir).resolve() if base_dir is not None else Path.cwd()
    if not isinstance(data, Mapping):
        p.add(None, "", "a scenario document must be a table")
        p.raise_if_any()
    _check_keys(data, _TOP_KEYS, p, None, "")
    defaults = data.get("defaults", {})
    if not isinstance(defaults, Mapping):
        p.add(None, "defaults", "must be a table ([defaults])")
        defaults = {}
    _check_keys(defaults, [k for k in _SCENARIO_KEYS if k != "name"], p, None, "defaults")
    scenarios = data.get("scenario")
    if not isinstance(scenarios, list) or not scenarios:
        p.add(
            None,
            "scenario",
            "the file defines no scenario; add at least one [[scenario]] table",
        )
        p.raise_if_any()
    runs: list[RunSpec] = []
    names: set[str] = set()
    for i, raw in enumerate(scenarios):  # type: ignore[arg-type]
        if not isinstance(raw, Mapping):
            p.add(f"#{i + 1}", "", "a scenario must be a table ([[scenario]])")
            continue
        sc_name = raw.get("name")
        label = str(sc_name) if _is_name(sc_name) else f"#{i + 1}"
        _check_keys(raw, _SCENARIO_KEYS, p, label, "")
        sc = {k: v for k, v in defaults.items() if k in _SCENARIO_KEYS} | dict(raw)
        if isinstance(defaults.get("scoring"), Mapping) and isinstance(raw.get("scoring"), Mapping):
            sc["scoring"] = dict(defaults["scoring"]) | dict(raw["scoring"])
        physical = any(k in sc for k in ENERGY_KEYS)
        needed = ("map", "bases", "methods") + (() if physical else ("batteries",))
        for key in needed:
            if key not in sc:
                p.add(label, key, f"missing; every scenario needs {key} (or a [defaults] {key})")
        if any(key not in sc for key in needed):
            continue
        n0 = len(p.items)
        spec = _parse_map(sc["map"], root, p, label)
        if not _is_name(sc_name):
            if "name" in raw:
                p.add(label, "name", f"{sc_name!r} must be a non-empty one-line string")
            sc_name = spec.name if spec is not None else label
        sc_name = str(sc_name)
        label = sc_name
        if sc_name in names:
            p.add(label, "name", f"scenario name {sc_name!r} is used twice; name each scenario")
        names.add(sc_name)
        bases = _parse_bases(sc["bases"], p, label)
        energies = parse_energy(sc, root, p, label)
        batteries = _parse_batteries(sc["batteries"], p, label) if not physical else []
        if energies:
            batteries = sorted({Battery(e.battery_wh).usable_wh for e in energies})
        fleets = None
        if "fleet" in sc:
            if physical:
                p.add(
                    label,
                    "fleet",
                    "a fleet axis with physical energy (uav, battery_wh, wind, departures) "
                    "is not supported yet; plan the fleet in moves (batteries)",
                )
            fleets = _parse_fleets(sc["fleet"], [b[0] for b in bases], p, label)
            methods = _parse_fleet_methods(sc["methods"], p, label)
        else:
            methods = _parse_methods(sc["methods"], p, label)
        reserve = _number(sc.get("reserve", 0.0), p, label, "reserve", minimum=0.0)
        scoring = _parse_scoring(sc.get("scoring", {}), p, label)
        if reserve is not None:
            for j, b in enumerate(batteries):
                if b < reserve:
                    p.add(label, f"batteries[{j}]", f"battery {b:g} is below reserve {reserve:g}")
        if spec is None:
            continue
        try:
            G = _graph(spec)
        except _MapBuildError as exc:
            p.add(label, exc.field, str(exc))
            continue
        except OSError as exc:
            p.add(label, "map", f"cannot read the map's files ({exc})")
            continue
        nodes = [_resolve_base(G, spec, b, j, p, label) for j, b in enumerate(bases)]
        if energies:
            check_energy(G, energies, p, label)
        if len(p.items) > n0 or reserve is None or scoring is None:
            continue
        flights: list[tuple[float, Any]] = (
            [(b, None) for b in batteries]
            if energies is None
            else [(Battery(e.battery_wh).usable_wh, e) for e in energies]
        )
        if fleets is not None:
            where = {b[0]: node for b, node in zip(bases, nodes, strict=True)}
            for fname, members in fleets:
                team = tuple((m, where[m]) for m in members)
                for method, params in methods:
                    for battery, _ in flights:
                        runs.append(
                            RunSpec(
                                scenario=sc_name,
                                map=spec,
                                base_name=fname,
                                base=team[0][1],  # type: ignore[arg-type]
                                battery=battery,
                                method=method,
                                params=params,
                                reserve=reserve,
                                scoring=scoring,
                                fleet=team,  # type: ignore[arg-type]
                            )
                        )
            continue
        for (bname, _, _), node in zip(bases, nodes, strict=True):
            for method, params in methods:
                for battery, energy in flights:
                    runs.append(
                        RunSpec(
                            scenario=sc_name,
                            map=spec,
                            base_name=bname,
                            base=node,  # type: ignore[arg-type]
                            battery=battery,
                            method=method,
                            params=params,
                            reserve=reserve,
                            scoring=scoring,
                            energy=energy,
                        )
                    )
    p.raise_if_any()
    return runs


def _scenario_path(path: str | os.PathLike[str]) -> tuple[Path, Any]:
    """The scenario file, or a bundled one by name (``paper``, ``hawaii``)."""
    p = Path(path)
    if p.is_file():
        return p, None
    stem = str(path).removesuffix(".toml")
    if stem in BUNDLED and not p.parent.name:
        ref = resources.files("covplan") / "data" / "scenarios" / f"{stem}.toml"
        if ref.is_file():
            return p, ref
    if p.is_dir():
        msg = f"scenario file {str(p)!r} is a folder; pass a .toml file"
    else:
        msg = (
            f"scenario file {str(p)!r} does not exist; pass the path of a TOML file "
            f"or a bundled scenario name ({', '.join(BUNDLED)})"
        )
    raise ScenarioError(msg)


def load_scenarios(path: str | os.PathLike[str]) -> list[RunSpec]:
    """Read and validate a TOML scenario file into runs.

    Parameters
    ----------
    path
        A TOML file, or the name of a bundled scenario file: ``"paper"`` (the
        paper's 15 x 15 experiment) or ``"hawaii"`` (the real island).

    Returns
    -------
    list of RunSpec
        The Cartesian product scenario x base x method x battery.

    Raises
    ------
    ScenarioError
        The file is missing, is not valid TOML (the message gives the line),
        or has problems (every one is listed, naming the scenario and field;
        an unknown key names the closest valid key). Nothing runs then.

    Examples
    --------
    >>> runs = load_scenarios("paper")
    >>> len(runs), runs[0].scenario, runs[0].base_name, runs[0].base, runs[0].battery
    (24, 'paper-gaussian', 'mauna-loa', (8, 7), 20.0)
    """
    p, bundled = _scenario_path(path)
    try:
        text = bundled.read_text(encoding="utf-8") if bundled else p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        msg = f"cannot read scenario file {str(p)!r}: {exc}"
        raise ScenarioError(msg) from exc
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        why = str(exc)
        if not re.search(r"\bline \d+", why):  # "at end of document": say which line that is
            last = text.count("\n") + (0 if text.endswith("\n") else 1)
            why += f" (the file ends at line {last}: an unclosed bracket, string or table?)"
        msg = f"{p}: TOML syntax error: {why}"
        raise ScenarioError(msg) from None
    if bundled is not None:
        with resources.as_file(bundled) as real:
            return parse_scenarios(data, base_dir=Path(real).parent, source=str(p))
    return parse_scenarios(data, base_dir=_source_dir(p), source=str(p))
