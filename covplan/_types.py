"""Type aliases shared by covplan's modules (defined once, imported everywhere)."""

from __future__ import annotations

import os
from collections.abc import Hashable
from typing import TypeAlias

import geopandas as gpd
from shapely.geometry.base import BaseGeometry

__all__ = ["BoundaryLike", "Node"]

#: A node of a graph: ``(row, col)`` on a covplan grid, any hashable on other graphs.
Node: TypeAlias = Hashable

#: What a boundary can be given as: a vector file path, a GeoDataFrame or
#: GeoSeries, or a shapely (Multi)Polygon.
BoundaryLike: TypeAlias = str | os.PathLike[str] | gpd.GeoDataFrame | gpd.GeoSeries | BaseGeometry
