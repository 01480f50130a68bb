"""covplan: UAV survey flight planning over areas of nonuniform importance.

Build a grid graph from a boundary, lay importance on it, plan a closed flight
from a base that fits the battery, score it, plot it and export it.

Examples
--------
>>> import covplan
>>> G = covplan.grid_from_dims(5, 5)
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
from covplan.convert import grid_to_gdfs
from covplan.energy import apply_energy
from covplan.explore import explore, save_map
from covplan.fleet import FleetMetrics, FleetPlan, Vehicle, evaluate_fleet, plan_fleet
from covplan.grid import (
    cell_at,
    grid_from_boundary,
    grid_from_dims,
    read_boundary,
)
from covplan.gridio import load_grid, save_grid
from covplan.importance import (
    classify_importance,
    importance_from_gaussians,
    importance_from_lines,
    importance_from_polygons,
    importance_from_random,
    importance_from_raster,
    set_importance,
)
from covplan.io import save_fleet
from covplan.metrics import Metrics, evaluate
from covplan.plan import Plan
from covplan.planners import plan_coverage, refresh
from covplan.sizing import Sizing, size_battery
from covplan.uav import Battery, FixedWing, Multirotor
from covplan.visits import mark_visited, visit_times

__all__ = [
    "Battery",
    "BoundaryError",
    "CovplanError",
    "CovplanInputError",
    "CovplanWarning",
    "FixedWing",
    "FleetMetrics",
    "FleetPlan",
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
    "Vehicle",
    "WalkError",
    "__version__",
    "apply_energy",
    "cell_at",
    "classify_importance",
    "evaluate",
    "evaluate_fleet",
    "explore",
    "grid_from_boundary",
    "grid_from_dims",
    "grid_to_gdfs",
    "importance_from_gaussians",
    "importance_from_lines",
    "importance_from_polygons",
    "importance_from_random",
    "importance_from_raster",
    "load_grid",
    "mark_visited",
    "plan_coverage",
    "plan_fleet",
    "read_boundary",
    "refresh",
    "restrict",
    "save_fleet",
    "save_grid",
    "save_map",
    "set_importance",
    "size_battery",
    "visit_times",
]
