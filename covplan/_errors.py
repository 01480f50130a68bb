"""covplan's exception and warning hierarchy.

Every error covplan raises on purpose is a :class:`CovplanError`. Errors about
bad input also subclass :class:`ValueError` (or the networkx exception that is
the truth, e.g. :class:`networkx.NodeNotFound`) so generic handlers still work.
"""

from __future__ import annotations

import networkx as nx

__all__ = [
    "BoundaryError",
    "CovplanError",
    "CovplanInputError",
    "CovplanWarning",
    "GraphSchemaError",
    "ImportanceError",
    "InfeasibleError",
    "NodeNotInGraphError",
    "OutsideGridError",
    "ScenarioError",
    "WalkError",
]


class CovplanError(Exception):
    """Base class of every error covplan raises on purpose.

    Examples
    --------
    >>> from covplan import CovplanError, grid_from_dims
    >>> try:
    ...     grid_from_dims(0, 3)
    ... except CovplanError as exc:
    ...     print(type(exc).__name__, "-", exc)
    CovplanInputError - rows=0 must be a whole number >= 1
    """


class CovplanInputError(CovplanError, ValueError):
    """An argument has a bad value; the message names it and how to fix it.

    Examples
    --------
    >>> from covplan import grid_from_dims
    >>> grid_from_dims(2, 3, connectivity=6)
    Traceback (most recent call last):
    ...
    covplan._errors.CovplanInputError: connectivity=6 ...
    >>> issubclass(CovplanInputError, ValueError)
    True
    """


class BoundaryError(CovplanInputError):
    """A boundary (file, frame or geometry) cannot be used to build a grid.

    Examples
    --------
    >>> from covplan import read_boundary
    >>> read_boundary("missing.gpkg")
    Traceback (most recent call last):
    ...
    covplan._errors.BoundaryError: boundary file 'missing.gpkg' does not exist; ...
    """


class ImportanceError(CovplanInputError):
    """Importance values of the wrong shape, negative or not finite.

    Examples
    --------
    >>> from covplan import grid_from_dims, set_importance
    >>> set_importance(grid_from_dims(1, 2), [[-1, 0]])
    Traceback (most recent call last):
    ...
    covplan._errors.ImportanceError: set_importance: 1 importance value(s) are negative ...
    """


class GraphSchemaError(CovplanInputError):
    """A graph lacks an attribute covplan needs (``importance``, ``energy``...).

    Examples
    --------
    >>> import networkx as nx
    >>> from covplan import evaluate
    >>> evaluate(nx.path_graph(3), [0, 1, 0], 5)
    Traceback (most recent call last):
    ...
    covplan._errors.GraphSchemaError: edge 0 -> 1 has no 'energy' attribute; ...
    """


class WalkError(CovplanInputError):
    """A walk is not a valid closed flight on the graph.

    Examples
    --------
    >>> from covplan import evaluate, grid_from_dims
    >>> evaluate(grid_from_dims(2, 2), [(0, 0), (1, 1), (0, 0)], 5)
    Traceback (most recent call last):
    ...
    covplan._errors.WalkError: step 0 of the walk, (0, 0) -> (1, 1), is not an edge ...
    """


class ScenarioError(CovplanInputError):
    """A scenario file or scenario definition is invalid.

    Examples
    --------
    >>> from covplan.batch import parse_scenarios
    >>> parse_scenarios("x = 1")
    Traceback (most recent call last):
    ...
    covplan._errors.ScenarioError: <scenarios>: ...
    """


class OutsideGridError(CovplanInputError):
    """A coordinate lies outside every cell of the grid.

    Examples
    --------
    >>> from covplan import cell_at, grid_from_dims
    >>> cell_at(grid_from_dims(2, 3), 1e9, 1e9)
    Traceback (most recent call last):
    ...
    covplan._errors.OutsideGridError: the point (1000000000.0, 1000000000.0) lies outside ...
    """


class NodeNotInGraphError(CovplanInputError, nx.NodeNotFound):
    """A node (e.g. the base) is not in the graph.

    Examples
    --------
    >>> import networkx as nx
    >>> from covplan import grid_from_dims, plan_coverage
    >>> plan_coverage(grid_from_dims(2, 3), (5, 5), 4)
    Traceback (most recent call last):
    ...
    covplan._errors.NodeNotInGraphError: base (5, 5) is not a node of the graph; ...
    >>> issubclass(NodeNotInGraphError, nx.NodeNotFound)
    True
    """


class InfeasibleError(CovplanError):
    """The request is well formed but cannot be satisfied.

    Examples
    --------
    >>> from covplan import Battery, Multirotor
    >>> Multirotor().check_takeoff(Battery(4_000.0))
    Traceback (most recent call last):
    ...
    covplan._errors.InfeasibleError: the total mass 29.4 kg ...
    """


class CovplanWarning(UserWarning):
    """Something was repaired or assumed; the message says what.

    Examples
    --------
    >>> import warnings
    >>> from shapely.geometry import Polygon
    >>> from covplan import grid_from_boundary
    >>> bowtie = Polygon([(0, 0), (300, 300), (300, 0), (0, 300)])
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     G = grid_from_boundary(bowtie, 100, crs="EPSG:32605")
    >>> caught[0].category.__name__
    'CovplanWarning'
    """
