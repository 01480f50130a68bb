"""covplan: UAV survey flight planning over areas of nonuniform importance.

Build a grid graph from a boundary, lay importance on it, plan a closed flight
from a base that fits the battery, score it, plot it and export it.

Examples
--------
>>> import covplan
>>> G = covplan.grid_from_shape(5, 5)
>>> G.number_of_nodes()
25
"""

from __future__ import annotations

__version__ = "0.1.0"

from covplan._errors import (
    BoundaryError,
    CovplanError,
    CovplanInputError,
    CovplanWarning,
    GraphSchemaError,
    ImportanceError,
    InfeasibleError,
    NodeNotInGraphError,
    OutsideGridError,
    ScenarioError,
    WalkError,
)
from covplan.airspace import restrict
from covplan.grid import (
    cell_at,
    grid_from_boundary,
    grid_from_shape,
    grid_to_gdf,
    read_boundary,
)
from covplan.gridio import load_grid, save_grid
from covplan.importance import (
    classify,
    gaussian_mixture,
    importance_from_lines,
    importance_from_polygons,
    importance_from_raster,
    random_levels,
    set_importance,
)
from covplan.metrics import Metrics, evaluate
from covplan.plan import Plan
from covplan.planners import plan_coverage

__all__ = [
    "BoundaryError",
    "CovplanError",
    "CovplanInputError",
    "CovplanWarning",
    "GraphSchemaError",
    "ImportanceError",
    "InfeasibleError",
    "Metrics",
    "NodeNotInGraphError",
    "OutsideGridError",
    "Plan",
    "ScenarioError",
    "WalkError",
    "__version__",
    "cell_at",
    "classify",
    "evaluate",
    "gaussian_mixture",
    "grid_from_boundary",
    "grid_from_shape",
    "grid_to_gdf",
    "importance_from_lines",
    "importance_from_polygons",
    "importance_from_raster",
    "load_grid",
    "plan_coverage",
    "random_levels",
    "read_boundary",
    "restrict",
    "save_grid",
    "set_importance",
]
