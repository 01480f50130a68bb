"""Building the graph of a map spec, and the per-process cache of built graphs."""

from __future__ import annotations

import threading
from collections import OrderedDict
from pathlib import Path
from typing import Any

import networkx as nx

from covplan._errors import CovplanError, ScenarioError
from covplan.batch.specs import EnergySpec, LayerSpec, MapSpec

__all__ = ["BOUNDARY_OPTIONS", "BUILTIN_MAPS", "build_map"]

#: Built-in maps and the options each accepts (besides ``builtin`` and ``name``).
BUILTIN_MAPS: dict[str, tuple[str, ...]] = {
    "hawaii": ("cell_size", "connectivity", "keep_outside", "summit_radius", "rift_width"),
    "paper-gaussian": (),
    "paper-hawaii": ("summit_radius", "rift_width"),
}
#: Options of a map built from a boundary file.
BOUNDARY_OPTIONS = (
    "cell_size",
    "crs",
    "connectivity",
    "keep_outside",
    "default_importance",
    "boundary_layer",
)
_LAYER_GEOMS = {
    "polygons": {"Polygon", "MultiPolygon"},
    "lines": {"LineString", "MultiLineString", "LinearRing"},
    "points": {"Point"},
}


class _MapBuildError(ScenarioError):
    """A map could not be built; ``field`` names the part of the map at fault."""

    def __init__(self, field_name: str, message: str) -> None:
        super().__init__(message)
        self.field = field_name


def _read_layer(layer: LayerSpec, index: int) -> Any:
    import geopandas as gpd

    where = f"map.layers[{index}]"
    try:
        gdf = gpd.read_file(layer.path, layer=layer.layer)
    except Exception as exc:
        what = f"layer {layer.layer!r} of file" if layer.layer else "layer file"
        msg = f"cannot read {what} {layer.path!r} ({type(exc).__name__}: {exc})"
        raise _MapBuildError(where, msg) from exc
    kinds = set(gdf.geometry.dropna().geom_type) if len(gdf) else set()
    wrong = sorted(kinds - _LAYER_GEOMS[layer.kind])
    if wrong:
        want = "/".join(sorted(_LAYER_GEOMS[layer.kind] - {"LinearRing"}))
        msg = (
            f"layer kind {layer.kind!r} needs {want} features but {Path(layer.path).name!r} "
            f"holds {', '.join(wrong)}; set kind to match the file"
        )
        raise _MapBuildError(f"{where}.kind", msg)
    return gdf


def build_map(spec: MapSpec) -> nx.Graph:
    """Build the graph of a map spec (a fresh graph each call).

    Parameters
    ----------
    spec
        A :class:`MapSpec`, usually ``run.map`` of a :class:`RunSpec`.

    Returns
    -------
    networkx.Graph
        A covplan grid graph with importance; ``G.graph["name"]`` is the
        spec's name.

    Raises
    ------
    ScenarioError
        The boundary or a layer cannot be read or used; the message names the
        field of the map at fault.

    Examples
    --------
    >>> G = build_map(MapSpec("gauss", builtin="paper-gaussian"))
    >>> G.number_of_nodes(), G.graph["name"]
    (225, 'gauss')
    """
    from covplan import datasets, importance
    from covplan.grid import grid_from_boundary

    opts = dict(spec.options)
    try:
        if spec.builtin == "hawaii":
            G = datasets.hawaii_grid(**opts)
        elif spec.builtin == "paper-gaussian":
            G = datasets.paper_gaussian_map()
        elif spec.builtin == "paper-hawaii":
            G = datasets.paper_hawaii_map(**opts)
        elif spec.builtin is None and spec.boundary is not None:
            default = float(opts.pop("default_importance", 1.0))
            cell_size = opts.pop("cell_size")
            source: Any = spec.boundary
            if "boundary_layer" in opts:
                import geopandas as gpd

                source = gpd.read_file(spec.boundary, layer=opts.pop("boundary_layer"))
            G = grid_from_boundary(source, cell_size, name=spec.name, **opts)
            importance.set_importance(
                G, {n: (default if ins else 0.0) for n, ins in G.nodes(data="inside")}
            )
        else:
            msg = f"map {spec.name!r} has neither a known builtin nor a boundary"
            raise _MapBuildError("map", msg)
    except _MapBuildError:
        raise
    except CovplanError as exc:
        raise _MapBuildError("map", str(exc)) from exc
    except Exception as exc:  # e.g. a boundary_layer the file does not have
        msg = f"cannot build the map from {spec.boundary!r} ({type(exc).__name__}: {exc})"
        raise _MapBuildError("map.boundary", msg) from exc
    for i, layer in enumerate(spec.layers):
        gdf = _read_layer(layer, i)
        try:
            if layer.kind == "polygons":
                importance.importance_from_polygons(G, gdf, layer.column, how=layer.how)
            elif layer.kind == "lines":
                importance.importance_from_lines(
                    G, gdf, layer.column, width=float(layer.width or 0.0), how=layer.how
                )
            else:
                importance.importance_from_points(
                    G, gdf, layer.column, radius=float(layer.radius or 0.0), how=layer.how
                )
        except CovplanError as exc:
            raise _MapBuildError(f"map.layers[{i}]", str(exc)) from exc
    for i, (path, _) in enumerate(spec.no_fly):
        from covplan.airspace import restrict

        try:
            G = restrict(G, path)
        except CovplanError as exc:
            raise _MapBuildError(f"map.no_fly[{i}]", str(exc)) from exc
        except Exception as exc:  # an unreadable file
            msg = f"cannot read no-fly file {path!r} ({type(exc).__name__}: {exc})"
            raise _MapBuildError(f"map.no_fly[{i}]", msg) from exc
    G.graph["name"] = spec.name
    return G


_GRAPHS: OrderedDict[MapSpec, nx.Graph] = OrderedDict()
_GRAPHS_LOCK = threading.Lock()
_GRAPHS_MAX = 8


def _graph(spec: MapSpec) -> nx.Graph:
    """The graph of a map, built once per process (a small LRU cache, thread-safe).

    Planners never mutate their input graph, so runs share it.
    """
    with _GRAPHS_LOCK:
        G = _GRAPHS.get(spec)
        if G is not None:
            _GRAPHS.move_to_end(spec)
            return G
        G = build_map(spec)
        _GRAPHS[spec] = G
        while len(_GRAPHS) > _GRAPHS_MAX:
            _GRAPHS.popitem(last=False)
        return G


_ENERGY_GRAPHS: OrderedDict[tuple[MapSpec, EnergySpec], nx.Graph] = OrderedDict()


def _energy_graph(spec: MapSpec, energy: EnergySpec) -> nx.Graph:
    """The map with the run's physical energies (:func:`covplan.apply_energy`), cached."""
    from covplan.energy import apply_energy
    from covplan.uav import Battery

    key = (spec, energy)
    G = _graph(spec)
    with _GRAPHS_LOCK:
        H = _ENERGY_GRAPHS.get(key)
        if H is not None:
            _ENERGY_GRAPHS.move_to_end(key)
            return H
        wind, at = energy.wind_arg()
        H = apply_energy(G, energy.aircraft(), Battery(energy.battery_wh), wind=wind, at=at)
        _ENERGY_GRAPHS[key] = H
        while len(_ENERGY_GRAPHS) > _GRAPHS_MAX:
            _ENERGY_GRAPHS.popitem(last=False)
        return H


def _clear_graphs() -> None:
    """Empty this process's graph caches (the workers of a pool build their own)."""
    with _GRAPHS_LOCK:
        _GRAPHS.clear()
        _ENERGY_GRAPHS.clear()
