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
from covplan.energy import apply_energy
from covplan.explore import explore, save_map
from covplan.grid import (
    cell_at,
    grid_from_boundary,
    grid_from_shape,
    grid_to_gdf,
    read_boundary,
)
from covplan.importance import (
    classify,
    gaussian_mixture,
    importance_from_lines,
    importance_from_polygons,
    random_levels,
    set_importance,
)
from covplan.metrics import Metrics, evaluate
from covplan.plan import Plan
from covplan.planners import plan_coverage
from covplan.sizing import Sizing, size_battery
from covplan.uav import Battery, FixedWing, Multirotor

__all__ = [
    "Battery",
    "BoundaryError",
    "CovplanError",
    "CovplanInputError",
    "CovplanWarning",
    "FixedWing",
    "GraphSchemaError",
    "ImportanceError",
    "InfeasibleError",
    "Metrics",
    "Multirotor",
    "NodeNotInGraphError",
    "OutsideGridError",
    "Plan",
    "ScenarioError",
    "Sizing",
    "WalkError",
    "__version__",
    "apply_energy",
    "cell_at",
    "classify",
    "evaluate",
    "explore",
    "gaussian_mixture",
    "grid_from_boundary",
    "grid_from_shape",
    "grid_to_gdf",
    "importance_from_lines",
    "importance_from_polygons",
    "plan_coverage",
    "random_levels",
    "read_boundary",
    "save_map",
    "set_importance",
    "size_battery",
]
