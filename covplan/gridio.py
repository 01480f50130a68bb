"""Saving a grid graph to a GeoPackage and loading it back, exactly.

:func:`save_grid` writes plain GeoPackage layers that QGIS (or any GIS)
opens as they are:

* ``cells`` — one square polygon per node, in node order, with a column per
  node attribute (``x``, ``y``, ``importance``, ``inside``, ``visits``,
  ``last_visit``, ...) and, for ``(row, col)`` keys, ``row`` and ``col``;
* ``edges`` — one line per edge (per arc of a DiGraph) between the two cell
  centres (without a spatial index, which would add a quarter to the file),
  with ``u_row``, ``u_col``, ``v_row``, ``v_col`` (or ``u``, ``v`` as JSON
  for other keys) and a column per edge attribute (``length``,
  ``energy``, ``time_s``, ...);
* ``graph`` — a table without geometry: one row per graph attribute, its
  value as JSON (``crs``, ``cell_size``, ``shape``, ``origin``, ``no_fly``...);
* ``covplan_schema`` — one JSON row: the graph class and how each column is
  encoded, so :func:`load_grid` restores every type.

A column whose values all have one type (float, int, bool or str; missing on
some nodes allowed, stored as NULL) is a column of that type. Any other
attribute — ``None`` among numbers, tuples, lists, dicts, mixed types — is a
text column of tagged JSON (a tuple stays a tuple). Numpy scalars are stored
as the Python number they hold. A value no file can hold (a callable, an open
forecast object) is stored as its description (``repr``) and loaded as that
string with a :class:`~covplan.CovplanWarning`. Node order is kept; the
round trip gives a graph equal attribute by attribute
(:func:`networkx.utils.graphs_equal`), of the same class.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import sqlite3
import warnings
from collections.abc import Hashable
from pathlib import Path
from typing import Any

import geopandas as gpd
import networkx as nx
import numpy as np
import pandas as pd
import pyogrio
import shapely

from covplan._errors import CovplanInputError, CovplanWarning, GraphSchemaError
from covplan._files import atomic_path

__all__ = ["load_grid", "save_grid"]

FORMAT = "covplan-grid"
VERSION = 1
_MISSING = object()
_NATIVE = {float: "float", int: "int", bool: "bool", str: "str"}
_RESERVED = {"fid", "geometry", "row", "col", "key", "u", "v", "u_row", "u_col", "v_row", "v_col"}


# --------------------------------------------------------------------------- values
def _encode(value: Any, lost: list[str], where: str) -> Any:
    """A JSON-ready form of ``value``: tuples and dicts tagged, the unknown described."""
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, int | float):
        return value
    if isinstance(value, np.generic) and isinstance(value.item(), bool | int | float | str):
        return value.item()
    if isinstance(value, tuple):
        return {"__tuple__": [_encode(v, lost, where) for v in value]}
    if isinstance(value, list):
        return [_encode(v, lost, where) for v in value]
    if isinstance(value, dict):
        return {"__dict__": [[_encode(k, lost, where), _encode(v, lost, where)]
                             for k, v in value.items()]}  # fmt: skip
    lost.append(where)
    return {"__repr__": repr(value), "__type__": type(value).__qualname__}


def _decode(value: Any, lost: list[str], where: str) -> Any:
    if isinstance(value, list):
        return [_decode(v, lost, where) for v in value]
    if isinstance(value, dict):
        if "__tuple__" in value:
            return tuple(_decode(v, lost, where) for v in value["__tuple__"])
        if "__dict__" in value:
            return {_decode(k, lost, where): _decode(v, lost, where) for k, v in value["__dict__"]}
        if "__repr__" in value:
            lost.append(f"{where} (a {value['__type__']})")
            return value["__repr__"]
    return value


def _dumps(value: Any, lost: list[str], where: str) -> str:
    return json.dumps(_encode(value, lost, where), ensure_ascii=False, allow_nan=True)


def _loads(text: str, lost: list[str], where: str) -> Any:
    return _decode(json.loads(text), lost, where)


def _columns(
    records: list[dict[str, Any]], what: str, lost: list[str]
) -> tuple[dict[str, Any], dict[str, str]]:
    """Columns of a layer from per-feature attribute dicts, and each column's encoding."""
    names: dict[str, None] = {}
    for rec in records:
        names.update(dict.fromkeys(rec))
    cols: dict[str, Any] = {}
    kinds: dict[str, str] = {}
    extra = [name for name in names if not isinstance(name, str) or name in _RESERVED]
    for name in names:
        if name in extra:
            continue
        values = [rec.get(name, _MISSING) for rec in records]
        present = [v for v in values if v is not _MISSING]
        types = {type(v.item() if isinstance(v, np.generic) else v) for v in present}
        if len(types) == 1 and next(iter(types)) in _NATIVE:
            kind = _NATIVE[next(iter(types))]
            nan = kind == "float" and any(math.isnan(v) for v in present)
            if len(present) < len(values):
                kind += "?"  # NULL is a missing attribute
            big = kind.startswith("int") and any(abs(int(v)) >= 2**63 for v in present)
            if not big and not (nan and kind.endswith("?")):  # else NULL would be ambiguous
                column = [None if v is _MISSING else v for v in values]
                nullable = {"int?": "Int64", "bool?": "boolean", "str?": object, "float?": float}
                cols[name] = pd.array(column, dtype=nullable[kind]) if "?" in kind else column
                kinds[name] = kind
                continue
        cols[name] = [None if v is _MISSING else _dumps(v, lost, f"{what} {name!r}")
                      for v in values]  # fmt: skip
        kinds[name] = "json"
    if extra:
        cols["covplan_extra"] = [
            _dumps({k: rec[k] for k in extra if k in rec}, lost, f"{what} attributes")
            for rec in records
        ]
        kinds["covplan_extra"] = "extra"
    return cols, kinds


def _restore(
    frame: dict[str, list[Any]], n: int, kinds: dict[str, str], lost: list[str], what: str
) -> list[dict[str, Any]]:
    """Per-feature attribute dicts from a layer's columns (the inverse of :func:`_columns`)."""
    dicts: list[dict[str, Any]] = [{} for _ in range(n)]
    cast = {"float": float, "int": int, "bool": bool, "str": str}
    for name, kind in kinds.items():
        col = frame[name]
        base = kind.rstrip("?")
        if base in cast:
            f = cast[base]
            optional = kind.endswith("?")
            for d, v in zip(dicts, col, strict=True):
                if v is None and optional:
                    continue  # NULL: a missing attribute
                d[name] = float("nan") if v is None and base == "float" else f(v)
        elif kind == "json":
            for d, v in zip(dicts, col, strict=True):
                if v is not None:  # NULL: a missing attribute
                    d[name] = _loads(v, lost, f"{what} {name!r}")
        else:  # the attributes whose names cannot be columns
            for d, v in zip(dicts, col, strict=True):
                d.update(_loads(v, lost, f"{what} attributes"))
    return dicts


def _open_sqlite(path: Path) -> contextlib.closing[sqlite3.Connection]:
    """The GeoPackage as a read-only SQLite database."""
    return contextlib.closing(sqlite3.connect(path.resolve().as_uri() + "?mode=ro", uri=True))


def _table(db: sqlite3.Connection, layer: str, columns: list[str]) -> dict[str, list[Any]]:
    """Columns of a GeoPackage table read with SQLite itself, in feature (fid) order.

    SQLite gives every value its stored type (NULL as ``None``, integers
    exact), which a data frame reader would turn into floats where NULLs
    occur.
    """
    names = ", ".join('"' + c.replace('"', '""') + '"' for c in columns)
    rows = db.execute(f'SELECT {names} FROM "{layer}" ORDER BY fid').fetchall()
    return {c: [r[i] for r in rows] for i, c in enumerate(columns)}


# --------------------------------------------------------------------------- save
def save_grid(G: nx.Graph, path: str | os.PathLike[str]) -> Path:
    """Write a grid graph, with every attribute, to a GeoPackage.

    Parameters
    ----------
    G
        A covplan grid graph (``Graph`` or ``DiGraph``): nodes with ``x``,
        ``y``; ``G.graph["cell_size"]``. Restricted grids, visit state and
        wind energies are kept as they are.
    path
        The ``.gpkg`` file, written atomically (a temporary file, then
        renamed into place).

    Returns
    -------
    pathlib.Path
        The file: layers ``cells``, ``edges``, ``graph`` and
        ``covplan_schema`` (see the module docstring).

    Raises
    ------
    CovplanInputError
        The path does not end in ``.gpkg``, its directory is missing, or G
        is a multigraph.
    GraphSchemaError
        A node lacks ``x``/``y`` or G lacks ``cell_size``.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from covplan.grid import grid_from_dims
    >>> G = grid_from_dims(2, 3)
    >>> out = save_grid(G, pathlib.Path(tempfile.mkdtemp()) / "grid.gpkg")
    >>> H = load_grid(out)
    >>> nx.utils.graphs_equal(G, H), list(H) == list(G)
    (True, True)
    """
    path = Path(path)
    if path.suffix.lower() != ".gpkg":
        msg = f"save_grid: {str(path)!r} must be a GeoPackage file ending in .gpkg"
        raise CovplanInputError(msg)
    if G.is_multigraph():
        msg = "save_grid: multigraphs are not supported; collapse parallel edges first"
        raise CovplanInputError(msg)
    size = G.graph.get("cell_size")
    if not size:
        msg = "save_grid needs G.graph['cell_size'] (the side of a cell); is G a covplan grid?"
        raise GraphSchemaError(msg)
    nodes = list(G)
    node_data = [G.nodes[n] for n in nodes]
    try:
        xs = np.array([d["x"] for d in node_data], dtype=float)
        ys = np.array([d["y"] for d in node_data], dtype=float)
    except KeyError:
        bad = next(n for n, d in zip(nodes, node_data, strict=True) if "x" not in d or "y" not in d)
        msg = f"save_grid: node {bad!r} has no 'x'/'y' (its cell centre); is G a covplan grid?"
        raise GraphSchemaError(msg) from None
    lost: list[str] = []
    rowcol = all(
        isinstance(n, tuple) and len(n) == 2 and all(type(v) is int for v in n) for n in nodes
    )
    half = float(size) / 2.0
    cell_cols, node_kinds = _columns([dict(d) for d in node_data], "node attribute", lost)
    keys = (
        {"row": [n[0] for n in nodes], "col": [n[1] for n in nodes]}
        if rowcol
        else {"key": [_dumps(n, lost, "node key") for n in nodes]}
    )
    cells = gpd.GeoDataFrame(
        {**keys, **cell_cols},
        geometry=shapely.box(xs - half, ys - half, xs + half, ys + half),
        crs=G.graph.get("crs"),
    )
    edges = [e for e in G.edges(data=True)]  # list() would count the edges first
    index = {n: i for i, n in enumerate(nodes)}
    iu = np.array([index[u] for u, _, _ in edges], dtype=np.int64)
    iv = np.array([index[v] for _, v, _ in edges], dtype=np.int64)
    coords = np.stack(
        [np.column_stack([xs[iu], ys[iu]]), np.column_stack([xs[iv], ys[iv]])], axis=1
    ).reshape(-1, 2, 2)
    edge_cols, edge_kinds = _columns([dict(d) for _, _, d in edges], "edge attribute", lost)
    if rowcol:
        ends = {
            "u_row": [u[0] for u, _, _ in edges],
            "u_col": [u[1] for u, _, _ in edges],
            "v_row": [v[0] for _, v, _ in edges],
            "v_col": [v[1] for _, v, _ in edges],
        }
    else:
        ends = {"u": [_dumps(u, lost, "edge key") for u, _, _ in edges],
                "v": [_dumps(v, lost, "edge key") for _, v, _ in edges]}  # fmt: skip
    lines = gpd.GeoDataFrame(
        {**ends, **edge_cols},
        geometry=shapely.linestrings(coords) if len(edges) else [],
        crs=G.graph.get("crs"),
    )
    graph = pd.DataFrame(
        {
            "name": [str(k) for k in G.graph],
            "value": [_dumps(v, lost, f"graph attribute {k!r}") for k, v in G.graph.items()],
        }
    )
    if any(not isinstance(k, str) for k in G.graph):
        msg = "save_grid: graph attribute names must be strings"
        raise CovplanInputError(msg)
    schema = {
        "format": FORMAT,
        "version": VERSION,
        "directed": G.is_directed(),
        "keys": "rowcol" if rowcol else "json",
        "nodes": node_kinds,
        "edges": edge_kinds,
        "lost": lost,
    }
    meta = pd.DataFrame({"schema": [json.dumps(schema, ensure_ascii=False)]})
    with atomic_path(path) as tmp, warnings.catch_warnings():
        # a grid without CRS is written in its own units on purpose
        warnings.filterwarnings("ignore", message="'crs' was not provided", category=UserWarning)
        cells.to_file(tmp, driver="GPKG", layer="cells", engine="pyogrio")
        lines.to_file(
            tmp,
            driver="GPKG",
            layer="edges",
            engine="pyogrio",
            geometry_type="LineString",
            layer_options={"SPATIAL_INDEX": "NO"},
        )
        pyogrio.write_dataframe(graph, tmp, layer="graph", driver="GPKG")
        pyogrio.write_dataframe(meta, tmp, layer="covplan_schema", driver="GPKG")
    return path


# --------------------------------------------------------------------------- load
def load_grid(path: str | os.PathLike[str]) -> nx.Graph:
    """Read a grid graph written by :func:`save_grid`.

    Parameters
    ----------
    path
        The ``.gpkg`` file.

    Returns
    -------
    networkx.Graph or networkx.DiGraph
        The graph as it was saved: the same class, node keys and order,
        edges (arcs), and every node, edge and graph attribute with its type.

    Raises
    ------
    CovplanInputError
        The file is missing or is not a grid written by :func:`save_grid`.

    Warns
    -----
    CovplanWarning
        An attribute was a value no file can hold (e.g. a wind given as a
        function); it is loaded as its description.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from covplan.grid import grid_from_dims
    >>> G = grid_from_dims(1, 2)
    >>> G.graph["survey"] = ("2026-12-15", 3)
    >>> H = load_grid(save_grid(G, pathlib.Path(tempfile.mkdtemp()) / "g.gpkg"))
    >>> H.graph["survey"], H.graph["shape"]
    (('2026-12-15', 3), (1, 2))
    """
    path = Path(path)
    if not path.is_file():
        msg = f"load_grid: {str(path)!r} does not exist; pass a GeoPackage written by save_grid"
        raise CovplanInputError(msg)
    try:
        layers = {str(name) for name, _ in pyogrio.list_layers(path)}
    except Exception as exc:
        msg = f"load_grid: {str(path)!r} is not a GeoPackage ({type(exc).__name__}: {exc})"
        raise CovplanInputError(msg) from exc
    if not {"cells", "edges", "graph", "covplan_schema"} <= layers:
        msg = (
            f"load_grid: {str(path)!r} has layers {sorted(layers)}, not those of a grid saved "
            "by covplan.save_grid (cells, edges, graph, covplan_schema)"
        )
        raise CovplanInputError(msg)
    try:
        with _open_sqlite(path) as db:
            schema = json.loads(_table(db, "covplan_schema", ["schema"])["schema"][0])
    except (sqlite3.Error, ValueError, IndexError) as exc:
        msg = f"load_grid: {str(path)!r} has no readable covplan_schema table ({exc})"
        raise CovplanInputError(msg) from exc
    if schema.get("format") != FORMAT or schema.get("version", 0) > VERSION:
        msg = (
            f"load_grid: {str(path)!r} holds format {schema.get('format')!r} version "
            f"{schema.get('version')!r}; this covplan reads {FORMAT!r} up to version {VERSION}"
        )
        raise CovplanInputError(msg)
    lost: list[str] = []
    key_cols = {"rowcol": (["row", "col"], ["u_row", "u_col", "v_row", "v_col"])}
    node_keys, edge_keys = key_cols.get(schema["keys"], (["key"], ["u", "v"]))
    with _open_sqlite(path) as db:
        cells = _table(db, "cells", [*node_keys, *schema["nodes"]])
        edges = _table(db, "edges", [*edge_keys, *schema["edges"]])
        graph = _table(db, "graph", ["name", "value"])
    if schema["keys"] == "rowcol":
        nodes: list[Hashable] = list(zip(cells["row"], cells["col"], strict=True))
        us: list[Hashable] = list(zip(edges["u_row"], edges["u_col"], strict=True))
        vs: list[Hashable] = list(zip(edges["v_row"], edges["v_col"], strict=True))
    else:
        nodes = [_loads(k, lost, "node key") for k in cells["key"]]
        us = [_loads(k, lost, "edge key") for k in edges["u"]]
        vs = [_loads(k, lost, "edge key") for k in edges["v"]]
    G: nx.Graph = nx.DiGraph() if schema["directed"] else nx.Graph()
    for name, value in zip(graph["name"], graph["value"], strict=True):
        G.graph[name] = _loads(value, lost, f"graph attribute {name!r}")
    node_data = _restore(cells, len(nodes), schema["nodes"], lost, "node attribute")
    G.add_nodes_from(zip(nodes, node_data, strict=True))
    edge_data = _restore(edges, len(us), schema["edges"], lost, "edge attribute")
    G.add_edges_from(zip(us, vs, edge_data, strict=True))
    if lost:
        what = ", ".join(sorted(set(lost)))
        warnings.warn(
            f"load_grid: {str(path)!r}: {what} could not be stored in a file and "
            "is loaded as its description (a string); set it again if you need it",
            CovplanWarning,
            stacklevel=2,
        )
    return G
