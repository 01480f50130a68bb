"""Writing plans to files: GIS formats and ground-station missions.

* :func:`save_plan` — GeoJSON, GeoPackage, KML or CSV, chosen by the file's
  extension, written atomically (a temporary file in the same directory,
  then :func:`os.replace`), so a crash never leaves a half-written file;
* :func:`save_qgc_plan` — a QGroundControl ``.plan`` mission (JSON);
* :func:`save_waypoints` — the plain ``QGC WPL 110`` waypoint list that Mission
  Planner (ArduPilot) and QGroundControl read;
* :func:`save_fleet` — a fleet plan: one GIS file with a ``vehicle`` column, or
  one ``.plan`` / ``.waypoints`` mission per vehicle named after it.

Every waypoint is a cell centre of the plan's walk, reprojected to lon/lat
(WGS 84), so the grid must carry a CRS (``G.graph["crs"]``). A closed plan's
mission ends with return-to-launch; a one-way plan's (``plan.end`` another
node than its base, see ``end=`` of :func:`covplan.plan_coverage`) ends with
a landing (``LAND``, MAV_CMD 21) at the end cell's centre instead. A plan that
never leaves its base (``plan.walk == (base,)``, e.g. a battery too small
for any move and back) is refused with an :class:`~covplan.InfeasibleError`:
there is no flight to export.
"""

from __future__ import annotations

import json
import math
import os
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import geopandas as gpd
import networkx as nx
import numpy as np
import pandas as pd
import pyproj
import shapely

from covplan._errors import CovplanInputError, InfeasibleError
from covplan._files import atomic_path, atomic_write, check_output_path
from covplan._validate import check_number, did_you_mean
from covplan.airspace import no_fly_zones
from covplan.convert import _check_plan, plan_to_gdf, walk_coordinates
from covplan.fleet import FleetPlan
from covplan.grid import BoundaryLike, read_boundary
from covplan.plan import Plan

__all__ = ["FLEET_FORMATS", "save_fleet", "save_plan", "save_qgc_plan", "save_waypoints"]

#: Extensions :func:`save_plan` writes, and what each holds.
SAVE_FORMATS = {
    ".geojson": "waypoints (or legs with kind='legs'), lon/lat",
    ".gpkg": "two layers, 'waypoints' and 'legs'",
    ".kml": "two folders, 'waypoints' and 'legs', lon/lat",
    ".csv": "lon, lat, order and the waypoint attributes",
}

#: MAVLink commands and frames used in missions.
MAV_CMD_NAV_WAYPOINT = 16
MAV_CMD_NAV_RETURN_TO_LAUNCH = 20
MAV_CMD_NAV_LAND = 21
MAV_CMD_NAV_TAKEOFF = 22
MAV_FRAME_GLOBAL = 0
MAV_FRAME_MISSION = 2
MAV_FRAME_GLOBAL_RELATIVE_ALT = 3

#: QGroundControl's firmwareType values (MAV_AUTOPILOT).
FIRMWARE_TYPES = {"px4": 12, "ardupilot": 3}
#: QGroundControl's vehicleType values (MAV_TYPE).
VEHICLE_TYPES = {"fixedwing": 1, "multirotor": 2, "vtol": 22}


# --------------------------------------------------------------------------- helpers
def _check_flies(G: nx.Graph, plan: Plan, what: str) -> None:
    """Refuse a plan that never leaves its base: there is no flight to export."""
    if len(plan.walk) > 1:
        return
    base = plan.walk[0]
    trips = [
        float(G.adj[base][n].get("energy", 1.0)) + float(G.adj[n][base].get("energy", 1.0))
        for n in G.adj[base]
        if base in G.adj[n]
    ]
    cheapest = f"; the cheapest trip out and back costs {min(trips):g}" if trips else ""
    msg = (
        f"{what}: the plan stays at its base {base!r} (walk {plan.walk!r}, battery "
        f"{plan.battery:g}{cheapest}): there is no flight to export; plan again with a larger "
        "battery (or a smaller reserve)"
    )
    raise InfeasibleError(msg)


def _lonlat(G: nx.Graph, nodes: Any, what: str) -> tuple[np.ndarray, np.ndarray]:
    if G.graph.get("crs") is None:
        msg = (
            f"{what} needs lon/lat, but the grid has no CRS (G.graph['crs'] is None); build "
            "the grid from a georeferenced boundary (covplan.grid_from_boundary) or set "
            "G.graph['crs'] to the CRS of the node coordinates x, y"
        )
        raise CovplanInputError(msg)
    lon, lat = walk_coordinates(G, nodes, crs="EPSG:4326")
    bad = ~(np.isfinite(lon) & np.isfinite(lat) & (np.abs(lat) <= 90) & (np.abs(lon) <= 180))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        msg = (
            f"{what}: cell {nodes[i]!r} does not map to a valid lon/lat ({lon[i]}, {lat[i]}); "
            f"check that G.graph['crs'] ({G.graph['crs']!r}) is the CRS of the node x, y"
        )
        raise CovplanInputError(msg)
    return lon, lat


def _choice(value: Any, name: str, options: dict[str, int]) -> int:
    """An option by name, case, ``-`` and ``_`` ignored (``"PX4"``, ``"fixed-wing"``)."""
    key = str(value).lower().replace("-", "").replace("_", "")
    if key not in options:
        msg = f"{name}={value!r} must be one of {sorted(options)}{did_you_mean(key, options)}"
        raise CovplanInputError(msg)
    return options[key]


def _mission_nodes(plan: Plan) -> tuple[Any, ...]:
    """The walk without its first and last position (takeoff, and RTL or landing)."""
    return plan.walk[1:-1]


def _simplified(walk: tuple[Any, ...], xs: np.ndarray, ys: np.ndarray) -> list[int]:
    """Indices of the mission nodes kept when straight runs are merged.

    A waypoint is dropped when it lies on the straight segment between its
    neighbours in the walk (same direction in and out), since the vehicle
    flies over it anyway. Mission nodes are the walk's positions 1..n-2.
    """
    keep = []
    n = len(walk)
    for i in range(1, n - 1):
        dx1, dy1 = xs[i] - xs[i - 1], ys[i] - ys[i - 1]
        dx2, dy2 = xs[i + 1] - xs[i], ys[i + 1] - ys[i]
        cross = dx1 * dy2 - dy1 * dx2
        dot = dx1 * dx2 + dy1 * dy2
        scale = max(math.hypot(dx1, dy1) * math.hypot(dx2, dy2), 1e-12)
        if abs(cross) / scale < 1e-9 and dot > 0:
            continue
        keep.append(i)
    return keep


# --------------------------------------------------------------------------- GIS files
def save_plan(
    G: nx.Graph,
    plan: Plan,
    path: str | os.PathLike[str],
    *,
    kind: str = "waypoints",
    crs: Any = "EPSG:4326",
) -> Path:
    """Write a plan to a GIS file, the format chosen by the extension.

    Parameters
    ----------
    G
        The graph the plan was made on.
    plan
        A :class:`~covplan.plan.Plan`.
    path
        ``.geojson`` (waypoints, or legs with ``kind="legs"``, lon/lat as
        RFC 7946 asks), ``.gpkg`` (two layers ``waypoints`` and ``legs``, in
        ``crs``), ``.kml`` (two folders ``waypoints`` and ``legs``, lon/lat)
        or ``.csv`` (columns ``lon``, ``lat``, ``order`` first, then the
        waypoint attributes of :func:`~covplan.convert.plan_to_gdf`).
    kind
        For ``.geojson``: ``"waypoints"`` (points) or ``"legs"`` (lines).
        ``.gpkg`` and ``.kml`` always hold both; ``.csv`` only waypoints.
    crs
        The CRS of a ``.gpkg`` (lon/lat by default; ``None`` keeps the grid's).

    Returns
    -------
    pathlib.Path
        The written file. It is written to a temporary file in the same
        directory and then renamed into place, so it is either the old file
        or the complete new one, never a partial one.

    Raises
    ------
    CovplanInputError
        An extension not in the list above, a missing directory, a path that
        is a directory, or a grid without CRS for a lon/lat format.
    InfeasibleError
        The plan never leaves its base (nothing to export).

    Examples
    --------
    >>> import tempfile, pathlib, json
    >>> from covplan.datasets import hawaii_grid, HILO_AIRPORT
    >>> from covplan.grid import cell_at
    >>> from covplan.plan import make_plan
    >>> G = hawaii_grid(10_000)
    >>> b = cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    >>> n = (b[0], b[1] - 1)
    >>> p = make_plan(G, [b, n, b], battery=2, method="manual", targets=[n])
    >>> out = save_plan(G, p, pathlib.Path(tempfile.mkdtemp()) / "plan.geojson")
    >>> len(json.loads(out.read_text())["features"])
    3
    """
    path = check_output_path(path, "the plan")
    ext = path.suffix.lower()
    if ext not in SAVE_FORMATS:
        known = ", ".join(SAVE_FORMATS)
        hint = ""
        if ext in (".plan", ".waypoints", ".txt"):
            hint = "; for ground stations use covplan.io.save_qgc_plan (.plan) or save_waypoints"
        msg = (
            f"save_plan: cannot write {str(path)!r}: the extension {ext or '(none)'!r} "
            f"is not one of {known}{hint}"
        )
        raise CovplanInputError(msg)
    if kind not in ("waypoints", "legs"):
        msg = f"save_plan: kind={kind!r} must be 'waypoints' (points) or 'legs' (lines)"
        raise CovplanInputError(msg)
    if kind == "legs" and ext == ".csv":
        msg = (
            "save_plan: a .csv holds waypoints only (lon, lat, order); "
            "use .geojson or .gpkg for legs"
        )
        raise CovplanInputError(msg)
    _check_plan(G, plan, "save_plan")
    _check_flies(G, plan, "save_plan")
    if ext in (".kml", ".csv", ".geojson"):
        _lonlat(G, plan.walk, f"writing {ext}")
        crs = "EPSG:4326"
    if ext == ".geojson":
        gdf = plan_to_gdf(G, plan, crs=crs, kind=kind)
        with atomic_path(path) as tmp:
            gdf.to_file(tmp, driver="GeoJSON", engine="pyogrio")
    elif ext == ".gpkg":
        wp = plan_to_gdf(G, plan, crs=crs, kind="waypoints")
        legs = plan_to_gdf(G, plan, crs=crs, kind="legs")
        with atomic_path(path) as tmp, warnings.catch_warnings():
            # a grid without CRS is written in its own units on purpose
            warnings.filterwarnings(
                "ignore", message="'crs' was not provided", category=UserWarning
            )
            wp.to_file(tmp, driver="GPKG", layer="waypoints", engine="pyogrio")
            if len(legs):
                legs.to_file(tmp, driver="GPKG", layer="legs", engine="pyogrio", mode="a")
    elif ext == ".kml":
        wp = plan_to_gdf(G, plan, crs=crs, kind="waypoints")
        legs = plan_to_gdf(G, plan, crs=crs, kind="legs")
        with atomic_path(path) as tmp:
            _write_kml(tmp, wp, legs, name=_plan_name(G, plan))
    else:
        wp = plan_to_gdf(G, plan, crs=crs, kind="waypoints")
        frame = wp.drop(columns="geometry")
        frame.insert(0, "lat", wp.geometry.y.to_numpy())
        frame.insert(0, "lon", wp.geometry.x.to_numpy())
        cols = ["lon", "lat", "order"] + [
            c for c in frame.columns if c not in ("lon", "lat", "order")
        ]
        text = frame[cols].to_csv(index=False, float_format="%.9g", lineterminator="\n")
        atomic_write(path, text)
    return path


def _plan_name(G: nx.Graph, plan: Plan) -> str:
    m = plan.metrics
    return (
        f"covplan {plan.method} plan over {G.graph.get('name', 'grid')}: battery {plan.battery:g}, "
        f"{m.moves} moves, reward {m.reward:g}"
    )


def _gdal_kml_writable() -> bool:
    try:
        import pyogrio

        return "w" in pyogrio.list_drivers().get("KML", "")
    except Exception:  # pragma: no cover - pyogrio is a dependency
        return False


def _write_kml(path: Path, wp: gpd.GeoDataFrame, legs: gpd.GeoDataFrame, *, name: str) -> None:
    """KML with two folders; GDAL's KML driver when it can write, else plain XML."""
    wp = wp.copy()
    wp.insert(0, "Name", [f"{o} {leg}" for o, leg in zip(wp["order"], wp["leg"], strict=True)])
    wp["first_visit"] = wp["first_visit"].astype(int)
    wp["target"] = wp["target"].astype(int)
    legs = legs.copy()
    legs.insert(0, "Name", legs["leg"].astype(str))
    if _gdal_kml_writable():
        wp.to_file(path, driver="KML", layer="waypoints", engine="pyogrio")
        if len(legs):
            legs.to_file(path, driver="KML", layer="legs", engine="pyogrio", mode="a")
        return
    _write_kml_xml(path, {"waypoints": wp, "legs": legs}, name=name)


def _write_kml_xml(path: Path, layers: dict[str, gpd.GeoDataFrame], *, name: str) -> None:
    """Write KML 2.2 with the standard library (fallback when GDAL lacks KML)."""
    ns = "http://www.opengis.net/kml/2.2"
    ET.register_namespace("", ns)

    def el(parent: ET.Element, tag: str, text: str | None = None) -> ET.Element:
        e = ET.SubElement(parent, f"{{{ns}}}{tag}")
        if text is not None:
            e.text = text
        return e

    root = ET.Element(f"{{{ns}}}kml")
    doc = el(root, "Document")
    el(doc, "name", name)
    for layer, gdf in layers.items():
        if not len(gdf):
            continue
        folder = el(doc, "Folder")
        el(folder, "name", layer)
        fields = [c for c in gdf.columns if c not in ("geometry", "Name")]
        for rec, geom in zip(gdf.to_dict("records"), gdf.geometry, strict=True):
            pm = el(folder, "Placemark")
            el(pm, "name", str(rec["Name"]))
            ext = el(pm, "ExtendedData")
            for f in fields:
                d = ET.SubElement(ext, f"{{{ns}}}Data", name=f)
                el(d, "value", str(rec[f]))
            coords = " ".join(f"{x:.9f},{y:.9f},0" for x, y in geom.coords)
            g = el(pm, "Point" if geom.geom_type == "Point" else "LineString")
            el(g, "coordinates", coords)
    ET.ElementTree(root).write(path, encoding="UTF-8", xml_declaration=True)


# --------------------------------------------------------------------------- missions
def _mission_points(
    G: nx.Graph, plan: Plan, simplify: bool, what: str
) -> tuple[tuple[float, float], list[tuple[float, float]], tuple[float, float] | None]:
    """Home (lat, lon), the (lat, lon) of each mission waypoint, and the landing's.

    The landing is ``None`` for a closed plan (return to launch), else the
    (lat, lon) of the end of the one-way flight.
    """
    _check_plan(G, plan, what)
    _check_flies(G, plan, what)
    lon, lat = _lonlat(G, plan.walk, what)
    if simplify:
        xs, ys = walk_coordinates(G, plan.walk, crs=None)
        idx = _simplified(plan.walk, xs, ys)
    else:
        idx = list(range(1, len(plan.walk) - 1))
    home = (float(lat[0]), float(lon[0]))
    land = None if plan.closed else (float(lat[-1]), float(lon[-1]))
    return home, [(float(lat[i]), float(lon[i])) for i in idx], land


def _mission_args(
    altitude: Any, hold: Any, acceptance_radius: Any, pass_radius: Any, home_altitude: Any
) -> tuple[float, float, float, float, float]:
    alt = check_number(altitude, "altitude", above=True)
    if alt > 10_000:
        msg = (
            f"altitude={altitude!r} m is above 10 000 m; give the flight altitude above "
            "the base in metres, e.g. 120"
        )
        raise CovplanInputError(msg)
    h = check_number(hold, "hold")
    acc = check_number(acceptance_radius, "acceptance_radius")
    pas = check_number(pass_radius, "pass_radius")
    home = check_number(
        home_altitude, "home_altitude", minimum=None, meaning="metres above mean sea level"
    )
    return alt, h, acc, pas, home


def save_qgc_plan(
    G: nx.Graph,
    plan: Plan,
    path: str | os.PathLike[str],
    *,
    altitude: float = 120.0,
    firmware: str = "px4",
    vehicle: str | None = None,
    cruise_speed: float | None = None,
    hover_speed: float = 5.0,
    hold: float = 0.0,
    acceptance_radius: float = 0.0,
    pass_radius: float = 0.0,
    home_altitude: float = 0.0,
    simplify: bool = False,
    boundary: BoundaryLike | None = None,
) -> Path:
    """Write a QGroundControl ``.plan`` mission flying the plan's walk.

    The mission is a takeoff at the base, one waypoint per position of the
    walk between leaving and reaching the base (every cell centre, in
    order; with ``simplify=True`` the waypoints in the middle of straight
    runs are dropped, the track flown is the same), then return-to-launch.
    A one-way plan (``plan.end`` is not its base) ends with a landing at its
    end instead: a ``LAND`` item (command 21, frame 3, params ``[0, 0, 0,
    null, lat, lon, 0]``) at the end cell's centre, after the waypoints
    between leaving the base and reaching the end.
    The file follows QGroundControl's plan format: top-level ``fileType:
    "Plan"``, ``version: 1``, ``groundStation``, ``mission``, ``geoFence``
    and ``rallyPoints``; the mission has ``version: 2``,
    ``plannedHomePosition`` ``[lat, lon, alt]``, ``firmwareType``,
    ``vehicleType``, ``cruiseSpeed``, ``hoverSpeed`` and ``items``:
    ``SimpleItem``s with ``command`` (22 takeoff, 16 waypoint, 20
    return-to-launch or 21 land), ``frame`` (3, altitude relative to home, for takeoff
    and waypoints; 2, the mission frame, for return-to-launch, as
    QGroundControl writes it), ``autoContinue``, ``doJumpId`` (1, 2, ...)
    and 7 ``params``: for a waypoint ``[hold, acceptance radius, pass radius,
    yaw (null: unchanged), lat, lon, alt]``.

    The ``geoFence`` section (``version: 2``, ``circles``, ``polygons``) is
    filled when the grid has no-fly zones (``G.graph["no_fly"]``, from
    :func:`covplan.restrict`) or a ``boundary`` is given: one inclusion
    polygon per part of the boundary (without a boundary, the rectangle of
    the grid's raster, which holds every cell), its holes and every part of
    every zone as exclusion polygons. Each is ``{"version": 1, "inclusion":
    bool, "polygon": [[lat, lon], ...]}`` with the ring's vertices, the
    closing vertex not repeated, as QGroundControl writes them; a zone's
    holes are not written (the fence excludes them too). Without zones or
    boundary the section is empty.

    Parameters
    ----------
    G, plan
        The graph (with a CRS) and the plan made on it.
    path
        The ``.plan`` file to write (atomically).
    altitude
        Flight altitude above the base, metres (120 m: the usual legal limit).
    firmware
        ``"px4"`` (firmwareType 12) or ``"ardupilot"`` (3).
    vehicle
        ``"multirotor"`` (vehicleType 2), ``"fixedwing"`` (1) or ``"vtol"`` (22);
        by default the kind of the graph's aircraft (``G.graph["uav"]``), else
        ``"multirotor"``.
    cruise_speed, hover_speed
        m/s, for QGroundControl's time estimate of the mission. The cruise
        speed is by default the airspeed of the graph's aircraft
        (``G.graph["uav"]``, set by :func:`covplan.apply_energy`), else 15.
    hold, acceptance_radius, pass_radius
        Waypoint params 1–3 (s, m, m; 0 lets the autopilot decide).
    home_altitude
        Altitude of the planned home position above mean sea level (m).
    simplify
        Merge straight runs (fewer items, same track). Autopilots store a
        limited number of mission items (a few hundred on some ArduPilot
        boards), so long walks on fine grids may need it.
    boundary
        The survey area for the geofence's inclusion polygon: a file path,
        GeoDataFrame/GeoSeries or a shapely geometry in G's CRS. The walk
        flies cell centres inside it, but a move between two centres near a
        ragged edge can cross it; buffer the boundary if the autopilot's
        breach action is strict.

    Returns
    -------
    pathlib.Path
        The written file.

    Raises
    ------
    CovplanInputError
        A grid without CRS, a non-positive altitude or speed, an unknown
        firmware or vehicle, a path that is a directory or in a missing one.
    InfeasibleError
        The plan never leaves its base (nothing to fly).

    Examples
    --------
    >>> import tempfile, pathlib, json
    >>> from covplan.datasets import hawaii_grid, HILO_AIRPORT
    >>> from covplan.grid import cell_at
    >>> from covplan.plan import make_plan
    >>> G = hawaii_grid(10_000)
    >>> b = cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    >>> n = (b[0], b[1] - 1)
    >>> p = make_plan(G, [b, n, b], battery=2, method="manual", targets=[n])
    >>> out = save_qgc_plan(G, p, pathlib.Path(tempfile.mkdtemp()) / "m.plan")
    >>> [i["command"] for i in json.loads(out.read_text())["mission"]["items"]]
    [22, 16, 20]

    One way, landing at the neighbour's neighbour:

    >>> far = (b[0], b[1] - 2)
    >>> p = make_plan(G, [b, n, far], battery=2, method="manual", end=far)
    >>> items = json.loads(save_qgc_plan(G, p, out).read_text())["mission"]["items"]
    >>> [i["command"] for i in items]
    [22, 16, 21]
    """
    alt, h, acc, pas, home_alt = _mission_args(
        altitude, hold, acceptance_radius, pass_radius, home_altitude
    )
    path = check_output_path(path, "the mission")
    fw = _choice(firmware, "firmware", FIRMWARE_TYPES)
    uav = getattr(G, "graph", {}).get("uav")
    if vehicle is None:
        vehicle = "fixedwing" if getattr(uav, "kind", None) == "fixed-wing" else "multirotor"
    vt = _choice(vehicle, "vehicle", VEHICLE_TYPES)
    if cruise_speed is None:
        cruise_speed = float(getattr(uav, "airspeed_ms", 15.0))
    cruise = check_number(cruise_speed, "cruise_speed", above=True, meaning="m/s")
    hover = check_number(hover_speed, "hover_speed", above=True, meaning="m/s")
    (hlat, hlon), points, land = _mission_points(G, plan, simplify, "save_qgc_plan")

    def item(jump: int, command: int, frame: int, params: list[Any]) -> dict[str, Any]:
        return {
            "AMSLAltAboveTerrain": None,
            "Altitude": params[6],
            "AltitudeMode": 1,
            "autoContinue": True,
            "command": command,
            "doJumpId": jump,
            "frame": frame,
            "params": params,
            "type": "SimpleItem",
        }

    items = [
        item(
            1, MAV_CMD_NAV_TAKEOFF, MAV_FRAME_GLOBAL_RELATIVE_ALT, [0, 0, 0, None, hlat, hlon, alt]
        )
    ]
    for lat, lon in points:
        items.append(
            item(
                len(items) + 1,
                MAV_CMD_NAV_WAYPOINT,
                MAV_FRAME_GLOBAL_RELATIVE_ALT,
                [h, acc, pas, None, lat, lon, alt],
            )
        )
    if land is None:
        rtl = item(
            len(items) + 1, MAV_CMD_NAV_RETURN_TO_LAUNCH, MAV_FRAME_MISSION, [0, 0, 0, 0, 0, 0, 0]
        )
        rtl["Altitude"] = 0
        items.append(rtl)
    else:  # a one-way flight lands at its end
        items.append(
            item(
                len(items) + 1,
                MAV_CMD_NAV_LAND,
                MAV_FRAME_GLOBAL_RELATIVE_ALT,
                [0, 0, 0, None, land[0], land[1], 0],
            )
        )
    doc = {
        "fileType": "Plan",
        "geoFence": _geofence(G, boundary),
        "groundStation": "QGroundControl",
        "mission": {
            "cruiseSpeed": cruise,
            "firmwareType": fw,
            "globalPlanAltitudeMode": 1,
            "hoverSpeed": hover,
            "items": items,
            "plannedHomePosition": [hlat, hlon, home_alt],
            "vehicleType": vt,
            "version": 2,
        },
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    }
    atomic_write(path, json.dumps(doc, indent=4, allow_nan=False) + "\n")
    return path


def _geofence(G: nx.Graph, boundary: BoundaryLike | None) -> dict[str, Any]:
    """The ``geoFence`` section of a ``.plan``: inclusion area, exclusion zones."""
    zones = no_fly_zones(G)
    polygons: list[dict[str, Any]] = []
    if boundary is None and not len(zones):
        return {"circles": [], "polygons": polygons, "version": 2}
    crs = G.graph.get("crs")
    if crs is None:
        _lonlat(G, [], "the geofence of save_qgc_plan")  # raises: no CRS
    to_lonlat = pyproj.Transformer.from_crs(crs, "EPSG:4326", always_xy=True)

    def ring(coords: Any, inclusion: bool) -> None:
        xy = np.asarray(coords)[:-1, :2]  # a closed ring: drop the repeated vertex
        lon, lat = to_lonlat.transform(xy[:, 0], xy[:, 1])
        pts = [[float(a), float(b)] for a, b in zip(lat, lon, strict=True)]
        polygons.append({"inclusion": inclusion, "polygon": pts, "version": 1})

    if boundary is None:
        size, (x0, y0), (rows, cols) = G.graph["cell_size"], G.graph["origin"], G.graph["shape"]
        area = [shapely.box(x0, y0 - rows * size, x0 + cols * size, y0)]
    else:
        area = list(read_boundary(boundary, crs=crs).to_crs(crs).geometry)
    for poly in shapely.get_parts(area):
        ring(poly.exterior.coords, True)
        for hole in poly.interiors:
            ring(hole.coords, False)
    for poly in shapely.get_parts(shapely.get_parts(zones.geometry.values)):
        if poly.geom_type == "Polygon":
            ring(poly.exterior.coords, False)
    return {"circles": [], "polygons": polygons, "version": 2}


def save_waypoints(
    G: nx.Graph,
    plan: Plan,
    path: str | os.PathLike[str],
    *,
    altitude: float = 120.0,
    hold: float = 0.0,
    acceptance_radius: float = 0.0,
    pass_radius: float = 0.0,
    home_altitude: float = 0.0,
    simplify: bool = False,
) -> Path:
    """Write the plan as a ``QGC WPL 110`` waypoint file (Mission Planner, QGC).

    The first line is ``QGC WPL 110``; then one tab-separated line per item:
    ``index, current, frame, command, p1, p2, p3, p4, lat, lon, alt,
    autocontinue``. Item 0 is the home position (the base, frame 0, absolute
    altitude ``home_altitude``, current 1); then a takeoff (22), the
    waypoints (16) and return-to-launch (20), all at ``altitude`` metres
    relative to home (frame 3), as in :func:`save_qgc_plan`. A one-way plan
    ends with a landing (21, frame 3, altitude 0) at its end cell instead of
    the return-to-launch.

    Parameters
    ----------
    G, plan, path, altitude, hold, acceptance_radius, pass_radius, home_altitude, simplify
        As for :func:`save_qgc_plan`.

    Returns
    -------
    pathlib.Path
        The written file.

    Raises
    ------
    CovplanInputError
        As for :func:`save_qgc_plan`.
    InfeasibleError
        The plan never leaves its base (nothing to fly).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from covplan.datasets import hawaii_grid, HILO_AIRPORT
    >>> from covplan.grid import cell_at
    >>> from covplan.plan import make_plan
    >>> G = hawaii_grid(10_000)
    >>> b = cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    >>> n = (b[0], b[1] - 1)
    >>> p = make_plan(G, [b, n, b], battery=2, method="manual", targets=[n])
    >>> out = save_waypoints(G, p, pathlib.Path(tempfile.mkdtemp()) / "m.waypoints")
    >>> lines = out.read_text().splitlines()
    >>> lines[0], [line.split("\\t")[3] for line in lines[1:]]
    ('QGC WPL 110', ['16', '22', '16', '20'])
    >>> far = (b[0], b[1] - 2)
    >>> p = make_plan(G, [b, n, far], battery=2, method="manual", end=far)
    >>> lines = save_waypoints(G, p, out).read_text().splitlines()
    >>> [line.split("\\t")[3] for line in lines[1:]]
    ['16', '22', '16', '21']
    """
    alt, h, acc, pas, home_alt = _mission_args(
        altitude, hold, acceptance_radius, pass_radius, home_altitude
    )
    path = check_output_path(path, "the waypoints")
    (hlat, hlon), points, land = _mission_points(G, plan, simplify, "save_waypoints")
    rows: list[str] = []

    def add(
        current: int, frame: int, command: int, p14: tuple, lat: float, lon: float, z: float
    ) -> None:
        params = "\t".join(f"{v:g}" for v in p14)
        rows.append(
            f"{len(rows)}\t{current}\t{frame}\t{command}\t{params}\t"
            f"{lat:.8f}\t{lon:.8f}\t{z:.6f}\t1"
        )

    add(1, MAV_FRAME_GLOBAL, MAV_CMD_NAV_WAYPOINT, (0, 0, 0, 0), hlat, hlon, home_alt)
    add(0, MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_CMD_NAV_TAKEOFF, (0, 0, 0, 0), hlat, hlon, alt)
    for lat, lon in points:
        add(0, MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_CMD_NAV_WAYPOINT, (h, acc, pas, 0), lat, lon, alt)
    if land is None:
        add(0, MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_CMD_NAV_RETURN_TO_LAUNCH, (0, 0, 0, 0), 0, 0, 0)
    else:  # a one-way flight lands at its end
        add(0, MAV_FRAME_GLOBAL_RELATIVE_ALT, MAV_CMD_NAV_LAND, (0, 0, 0, 0), *land, 0)
    text = "QGC WPL 110\n" + "".join(r + "\n" for r in rows)
    atomic_write(path, text)
    return path


# --------------------------------------------------------------------------- fleets
#: Extensions :func:`save_fleet` writes: one GIS file for the team, or one mission per vehicle.
FLEET_FORMATS = {
    ".geojson": "every vehicle's waypoints (or legs), a 'vehicle' column, lon/lat",
    ".gpkg": "two layers, 'waypoints' and 'legs', a 'vehicle' column",
    ".plan": "one QGroundControl mission per vehicle, <stem>-<vehicle>.plan",
    ".waypoints": "one QGC WPL 110 file per vehicle, <stem>-<vehicle>.waypoints",
}


def save_fleet(
    G: nx.Graph,
    fleet: FleetPlan,
    path: str | os.PathLike[str],
    *,
    kind: str = "waypoints",
    crs: Any = "EPSG:4326",
    **mission: Any,
) -> list[Path]:
    """Write a fleet plan: one GIS file with a ``vehicle`` column, or a mission per vehicle.

    Vehicles whose flight never leaves the base are left out (there is no
    flight to export).

    Parameters
    ----------
    G
        The graph the fleet was planned on.
    fleet
        A :class:`covplan.FleetPlan`.
    path
        ``.geojson`` (waypoints, or legs with ``kind="legs"``) or ``.gpkg``
        (layers ``waypoints`` and ``legs``): the rows of
        :func:`~covplan.convert.plan_to_gdf` for every vehicle, with columns
        ``vehicle`` (its name) and ``vehicle_index`` first. ``.plan`` or
        ``.waypoints``: one file per vehicle beside ``path``, named
        ``<stem>-<vehicle name>.plan`` (:func:`save_qgc_plan`) or
        ``.waypoints`` (:func:`save_waypoints`).
    kind, crs
        As for :func:`save_plan`.
    **mission
        For ``.plan`` / ``.waypoints``: the keyword arguments of
        :func:`save_qgc_plan` / :func:`save_waypoints` (``altitude=`` ...).

    Returns
    -------
    list of pathlib.Path
        The files written (each atomically).

    Raises
    ------
    CovplanInputError
        An extension not in :data:`FLEET_FORMATS`, ``fleet`` not a
        FleetPlan, mission keywords with a GIS format.
    InfeasibleError
        No vehicle leaves its base.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> import geopandas as gpd
    >>> from covplan import Vehicle, plan_fleet
    >>> from covplan.datasets import hawaii_grid, HILO_AIRPORT
    >>> from covplan.grid import cell_at
    >>> G = hawaii_grid(10_000)
    >>> b = cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    >>> fleet = plan_fleet(G, [Vehicle(b, 4), Vehicle(b, 4)], method="sequential")
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> (out,) = save_fleet(G, fleet, folder / "team.geojson")
    >>> sorted(set(gpd.read_file(out)["vehicle"]))
    ['vehicle1', 'vehicle2']
    >>> [p.name for p in save_fleet(G, fleet, folder / "team.plan")]
    ['team-vehicle1.plan', 'team-vehicle2.plan']
    """
    if not isinstance(fleet, FleetPlan):
        msg = f"save_fleet: fleet={fleet!r} is not a FleetPlan; pass plan_fleet's result"
        raise CovplanInputError(msg)
    path = check_output_path(path, "the fleet plan")
    ext = path.suffix.lower()
    if ext not in FLEET_FORMATS:
        msg = (
            f"save_fleet: cannot write {str(path)!r}: the extension {ext or '(none)'!r} "
            f"is not one of {', '.join(FLEET_FORMATS)}"
        )
        raise CovplanInputError(msg)
    flying = [(i, n, p) for i, (n, p) in enumerate(zip(fleet.names, fleet.plans, strict=True))
              if len(p.walk) > 1]  # fmt: skip
    if not flying:
        _check_flies(G, fleet.plans[0], "save_fleet")
    if ext in (".plan", ".waypoints"):
        writer = save_qgc_plan if ext == ".plan" else save_waypoints
        return [
            writer(G, p, path.with_name(f"{path.stem}-{name}{ext}"), **mission)
            for _, name, p in flying
        ]
    if mission:
        msg = f"save_fleet: {sorted(mission)} are mission options, for .plan or .waypoints only"
        raise CovplanInputError(msg)
    if kind not in ("waypoints", "legs"):
        msg = f"save_fleet: kind={kind!r} must be 'waypoints' (points) or 'legs' (lines)"
        raise CovplanInputError(msg)
    if ext == ".geojson":
        _lonlat(G, [n for _, _, p in flying for n in p.walk], "writing .geojson")
        crs = "EPSG:4326"

    def table(what: str) -> gpd.GeoDataFrame:
        parts = []
        for i, name, p in flying:
            gdf = plan_to_gdf(G, p, crs=crs, kind=what)
            gdf.insert(0, "vehicle_index", i)
            gdf.insert(0, "vehicle", name)
            parts.append(gdf)
        return gpd.GeoDataFrame(pd.concat(parts, ignore_index=True), crs=parts[0].crs)

    if ext == ".geojson":
        gdf = table(kind)
        with atomic_path(path) as tmp:
            gdf.to_file(tmp, driver="GeoJSON", engine="pyogrio")
        return [path]
    wp, legs = table("waypoints"), table("legs")
    with atomic_path(path) as tmp, warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="'crs' was not provided", category=UserWarning)
        wp.to_file(tmp, driver="GPKG", layer="waypoints", engine="pyogrio")
        legs.to_file(tmp, driver="GPKG", layer="legs", engine="pyogrio", mode="a")
    return [path]
