"""Physical energy: the aircraft, its battery, apply_energy and the wind triangle.

Expected values are worked out by hand from the formulas of issue 16, with
the defaults written out as numbers (not read from covplan's constants).
"""

from __future__ import annotations

import copy
import itertools
import math

import networkx as nx
import numpy as np
import pytest
from _walks import check_walk
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import covplan
from covplan import (
    Battery,
    CovplanInputError,
    FixedWing,
    GraphSchemaError,
    InfeasibleError,
    Multirotor,
    apply_energy,
    evaluate,
    grid_from_dims,
    set_importance,
)
from covplan.energy import ground_speed

G0 = 9.80665


# --------------------------------------------------------------------------- power models
def test_fixed_wing_default_power_by_hand():
    uav = FixedWing()
    # defaults: airframe 3.0 kg, payload 0.5 kg, 16 m/s, L/D 12, eta 0.6, MTOW 6.5 kg
    assert (uav.airframe_kg, uav.payload_kg, uav.airspeed_ms) == (3.0, 0.5, 16.0)
    assert (uav.lift_to_drag, uav.efficiency, uav.max_takeoff_kg) == (12.0, 0.6, 6.5)
    assert uav.power_w(4.5) == pytest.approx(4.5 * G0 * 16.0 / 12.0 / 0.6)
    assert uav.power_w(4.5) == pytest.approx(98.0665)  # 4.5 kg: with a 150 Wh pack
    assert uav.airspeed_ms == 16.0


def test_multirotor_default_power_by_hand():
    uav = Multirotor()
    hover = (3.0 * G0) ** 1.5 / (0.6 * math.sqrt(2 * 1.225 * 4 * math.pi * 0.19**2))
    parasite = 0.5 * 1.225 * 1.0 * 0.05 * 10.0**3 / 0.7
    assert uav.power_w(3.0) == pytest.approx(hover + parasite)
    assert uav.power_w(3.0) == pytest.approx(296.02, abs=0.01)
    assert parasite == pytest.approx(43.75)
    assert uav.disk_area_m2 == pytest.approx(4 * math.pi * 0.19**2)


def test_multirotor_hover_power_grows_as_mass_to_the_three_halves():
    uav = Multirotor(drag_coefficient=1e-12)
    assert uav.power_w(4.0) / uav.power_w(1.0) == pytest.approx(8.0, rel=1e-9)


def test_battery_mass_and_usable_energy():
    b = Battery(300.0)
    assert (b.capacity_wh, b.specific_energy_wh_per_kg, b.usable_fraction) == (300.0, 150.0, 0.8)
    assert b.mass_kg == pytest.approx(2.0)
    assert b.usable_wh == pytest.approx(240.0)
    assert Battery(100.0, specific_energy_wh_per_kg=250.0, usable_fraction=1.0).usable_wh == 100.0


def test_dataclasses_are_frozen():
    with pytest.raises(AttributeError):
        FixedWing().airspeed_ms = 20.0  # type: ignore[misc]
    with pytest.raises(AttributeError):
        Battery(10.0).capacity_wh = 20.0  # type: ignore[misc]


def test_total_mass_includes_the_battery():
    assert FixedWing().total_mass_kg() == pytest.approx(3.5)
    assert FixedWing().total_mass_kg(Battery(300.0)) == pytest.approx(5.5)
    assert Multirotor(payload_kg=0.0).total_mass_kg(Battery(75.0)) == pytest.approx(2.7)


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: Battery(-5.0), r"Battery: capacity_wh=-5\.0 must be a finite number > 0"),
        (lambda: Battery(10.0, usable_fraction=1.5), r"usable_fraction=1\.5 .* <= 1"),
        (lambda: Battery("big"), r"capacity_wh='big' is not a number"),
        (lambda: FixedWing(airspeed_ms=0.0), r"FixedWing: airspeed_ms=0\.0 must be .* > 0"),
        (lambda: FixedWing(payload_kg=-1.0), r"payload_kg=-1\.0 must be a finite number >= 0"),
        (lambda: FixedWing(efficiency=1.2), r"efficiency=1\.2 .* <= 1"),
        (lambda: Multirotor(rotors=2.5), r"rotors=2\.5 must be a whole number"),
        (lambda: Multirotor(figure_of_merit=float("nan")), r"figure_of_merit=nan"),
    ],
)
def test_bad_parameters_raise_input_errors(make, match):
    with pytest.raises(CovplanInputError, match=match):
        make()


def test_power_of_a_bad_mass():
    with pytest.raises(CovplanInputError, match=r"total_mass_kg=0 must be a finite number > 0"):
        FixedWing().power_w(0)


# --------------------------------------------------------------------------- still air
@pytest.fixture
def grid():
    G = grid_from_dims(3, 4, cell_size=100.0, connectivity=8)
    set_importance(G, np.arange(12, dtype=float).reshape(3, 4))
    G.graph["no_fly"] = "zone A"
    return G


def _snapshot(G):
    return (
        copy.deepcopy(dict(G.graph)),
        [(n, dict(d)) for n, d in G.nodes(data=True)],
        [(u, v, dict(d)) for u, v, d in G.edges(data=True)],
        type(G),
    )


def test_still_air_energy_and_time_per_edge(grid):
    uav, bat = FixedWing(), Battery(150.0)
    before = _snapshot(grid)
    H = apply_energy(grid, uav, bat)
    assert _snapshot(grid) == before  # G unchanged
    assert type(H) is nx.Graph and H is not grid
    power = 4.5 * G0 * 16.0 / 12.0 / 0.6
    assert H.number_of_edges() == grid.number_of_edges()
    for u, v, d in H.edges(data=True):
        length = grid.edges[u, v]["length"]
        assert d["length"] == length
        assert d["time_s"] == pytest.approx(length / 16.0)
        assert d["energy"] == pytest.approx(power * length / 16.0 / 3600.0)
    # orthogonal 100 m: 6.25 s; diagonal 141.4 m
    assert H.edges[(0, 0), (0, 1)]["time_s"] == pytest.approx(6.25)
    assert H.edges[(0, 0), (1, 1)]["time_s"] == pytest.approx(100 * math.sqrt(2) / 16)


def test_schema_is_kept_and_attributes_are_set(grid):
    bat = Battery(150.0)
    H = apply_energy(grid, Multirotor(), bat)
    for key in ("crs", "cell_size", "shape", "origin", "connectivity", "name", "no_fly"):
        assert H.graph[key] == grid.graph[key]
    assert H.graph["uav"] == Multirotor() and H.graph["battery"] is bat
    assert H.graph["wind"] is None
    assert list(H.nodes) == list(grid.nodes)
    for n, d in H.nodes(data=True):
        assert d == grid.nodes[n] and d is not grid.nodes[n]
    H.nodes[(0, 0)]["importance"] = 99.0
    assert grid.nodes[(0, 0)]["importance"] == 0.0


def test_other_edge_attributes_are_kept(grid):
    grid.edges[(0, 0), (0, 1)]["road"] = "A1"
    H = apply_energy(grid, FixedWing(), wind=(3.0, 0.0))
    assert H.edges[(0, 0), (0, 1)]["road"] == "A1" and H.edges[(0, 1), (0, 0)]["road"] == "A1"


def test_no_battery_counts_the_aircraft_masses_only(grid):
    H = apply_energy(grid, FixedWing())
    assert H.edges[(0, 0), (0, 1)]["energy"] == pytest.approx(
        3.5 * G0 * 16.0 / 12.0 / 0.6 * 6.25 / 3600.0
    )
    assert H.graph["battery"] is None


def test_over_max_takeoff_mass_is_infeasible(grid):
    with pytest.raises(
        InfeasibleError,
        match=(
            r"the total mass 6\.7 kg \(airframe 2\.2 kg \+ payload 0\.5 kg \+ battery 4 kg "
            r"for 600 Wh\) is above the Multirotor's max_takeoff_kg=6; use a battery of at "
            r"most 495 Wh at 150 Wh/kg"
        ),
    ):
        apply_energy(grid, Multirotor(), Battery(600.0))
    with pytest.raises(InfeasibleError, match=r"max_takeoff_kg=3; lighten the payload"):
        apply_energy(grid, FixedWing(max_takeoff_kg=3.0))
    # at the limit it flies
    assert apply_energy(grid, Multirotor(), Battery(495.0)).number_of_edges() > 0


def test_bad_arguments(grid):
    with pytest.raises(CovplanInputError, match=r"uav='drone' is not an aircraft"):
        apply_energy(grid, "drone")
    with pytest.raises(CovplanInputError, match=r"battery=100 is not a covplan\.Battery"):
        apply_energy(grid, FixedWing(), 100)
    with pytest.raises(CovplanInputError, match=r"at='2026-01-01' picks a time"):
        apply_energy(grid, FixedWing(), at="2026-01-01")
    with pytest.raises(CovplanInputError, match=r"G must be a networkx Graph"):
        apply_energy(nx.MultiGraph(), FixedWing())


def test_edges_need_a_length():
    G = nx.Graph()
    G.add_edge("a", "b", energy=1.0)
    with pytest.raises(GraphSchemaError, match=r"edge 'a'-'b' has length None"):
        apply_energy(G, FixedWing())


def test_wind_needs_coordinates():
    G = nx.Graph()
    G.add_edge("a", "b", length=10.0)
    with pytest.raises(GraphSchemaError, match=r"node 'a' has no finite 'x', 'y'"):
        apply_energy(G, FixedWing(), wind=(1.0, 0.0))


# --------------------------------------------------------------------------- the wind triangle
V = 16.0  # FixedWing's default airspeed


@pytest.fixture
def line4():
    return grid_from_dims(4, 4, cell_size=250.0)


@pytest.mark.parametrize("w", [1.0, 5.0, 12.0])
def test_wind_from_the_east_west_over_east(line4, w):
    still = apply_energy(line4, FixedWing())
    H = apply_energy(line4, FixedWing(), wind=(w, 90.0))
    east = H.edges[(1, 1), (1, 2)]["energy"]  # (1, 2) is east of (1, 1): against the wind
    west = H.edges[(1, 2), (1, 1)]["energy"]  # downwind
    assert west / east == pytest.approx((V - w) / (V + w))
    assert east == pytest.approx(still.edges[(1, 1), (1, 2)]["energy"] * V / (V - w))
    assert H.edges[(1, 1), (1, 2)]["time_s"] == pytest.approx(250.0 / (V - w))
    assert H.edges[(1, 2), (1, 1)]["time_s"] == pytest.approx(250.0 / (V + w))


@pytest.mark.parametrize("w", [1.0, 5.0, 12.0])
def test_crosswind_north_south_moves(line4, w):
    still = apply_energy(line4, FixedWing())
    H = apply_energy(line4, FixedWing(), wind=(w, 90.0))
    base = still.edges[(1, 1), (2, 1)]["energy"]
    for u, v in [((1, 1), (2, 1)), ((2, 1), (1, 1))]:  # south, then north
        assert H.edges[u, v]["energy"] / base == pytest.approx(V / math.sqrt(V * V - w * w))


def test_northerly_wind_mirrors(line4):
    H = apply_energy(line4, FixedWing(), wind=(4.0, 0.0))  # from the north, blows south
    south = H.edges[(1, 1), (2, 1)]["time_s"]  # row + 1 is south: downwind
    north = H.edges[(2, 1), (1, 1)]["time_s"]
    assert south == pytest.approx(250.0 / (V + 4.0)) and north == pytest.approx(250.0 / (V - 4.0))


def test_diagonal_move_by_hand():
    G = grid_from_dims(2, 2, cell_size=100.0, connectivity=8)
    H = apply_energy(G, FixedWing(), wind=(6.0, 0.0))  # w = (0, -6)
    # (1, 0) -> (0, 1): north-east, d = (1, 1)/sqrt(2); w.d = -6/sqrt(2) = -4.2426...
    along = -6.0 / math.sqrt(2)
    g = along + math.sqrt(V * V - (36.0 - along * along))
    assert H.edges[(1, 0), (0, 1)]["time_s"] == pytest.approx(100 * math.sqrt(2) / g)


def test_digraph_with_two_arcs_per_edge(line4):
    H = apply_energy(line4, Multirotor(), Battery(100.0), wind=(3.0, 200.0))
    assert type(H) is nx.DiGraph
    assert H.number_of_edges() == 2 * line4.number_of_edges()
    for u, v in line4.edges:
        assert H.has_edge(u, v) and H.has_edge(v, u)
        assert H.edges[u, v]["energy"] != pytest.approx(H.edges[v, u]["energy"])
    assert H.graph["wind"].kind == "constant"
    assert H.graph["wind"].description == "3 m/s from 200°"


@pytest.mark.parametrize("w", [V, V + 0.5, 30.0])
def test_arcs_vanish_at_or_above_the_airspeed(line4, w):
    H = apply_energy(line4, FixedWing(), wind=(w, 90.0))
    for u, v in line4.edges:
        (r1, c1), (r2, c2) = u, v
        if r1 == r2:  # east-west edge: only the downwind (westward) arc is left
            west_cell, east_cell = (u, v) if c1 < c2 else (v, u)
            assert not H.has_edge(west_cell, east_cell)  # eastward, into the wind
            assert H.has_edge(east_cell, west_cell)
        else:  # a crosswind of at least V: no arc at all
            assert not H.has_edge(u, v) and not H.has_edge(v, u)
    assert H.number_of_nodes() == line4.number_of_nodes()


def test_arcs_just_below_the_airspeed_exist(line4):
    H = apply_energy(line4, FixedWing(), wind=(V - 1e-6, 90.0))
    assert H.number_of_edges() == 2 * line4.number_of_edges()


def test_ground_speed_function():
    g = ground_speed(10.0, [0.0, 3.0, -10.0, 0.0], [0.0, 4.0, 0.0, 10.0], [1.0] * 4, [0.0] * 4)
    # still; w=(3,4) on east: 3 + sqrt(100 - 16); headwind = V: none; crosswind = V: none
    assert g[:2] == pytest.approx([10.0, 3.0 + math.sqrt(84.0)])
    assert np.isnan(g[2]) and np.isnan(g[3])


def test_reapplying_on_a_digraph(line4):
    H = apply_energy(line4, FixedWing(), wind=(5.0, 90.0))
    H2 = apply_energy(H, Multirotor())  # still air, directed input stays directed
    assert type(H2) is nx.DiGraph and H2.number_of_edges() == H.number_of_edges()
    assert H2.edges[(1, 1), (1, 2)]["time_s"] == pytest.approx(25.0)


# --------------------------------------------------------------------------- metrics
def test_metrics_report_watt_hours_and_seconds(line4):
    set_importance(line4, np.ones((4, 4)))
    H = apply_energy(line4, FixedWing(), Battery(150.0), wind=(5.0, 90.0))
    walk = [(0, 0), (0, 1), (0, 2), (1, 2), (1, 1), (1, 0), (0, 0)]
    m = evaluate(H, walk, 10.0)
    arcs = list(itertools.pairwise(walk))
    assert m.energy == pytest.approx(sum(H.edges[a]["energy"] for a in arcs))
    assert m.time_s == pytest.approx(sum(H.edges[a]["time_s"] for a in arcs))
    # two moves east at V - 5, two west at V + 5, two north-south at sqrt(V² - 25)
    t = 2 * 250 / 11 + 2 * 250 / 21 + 2 * 250 / math.sqrt(V * V - 25)
    assert m.time_s == pytest.approx(t)
    assert m.unspent == pytest.approx(10.0 - m.energy)
    assert evaluate(line4, walk, 10.0).time_s == 0.0  # unit energies carry no time


def test_plan_metrics_on_an_energy_graph(line4):
    set_importance(line4, np.arange(16, dtype=float).reshape(4, 4))
    bat = Battery(20.0)
    H = apply_energy(line4, Multirotor(), bat)
    plan = covplan.plan_coverage(H, (0, 0), bat.usable_wh, method="paper")
    assert plan.metrics.time_s == pytest.approx(250.0 / 10.0 * plan.metrics.moves)
    assert plan.metrics.battery == pytest.approx(16.0)


# --------------------------------------------------------------------------- planners in wind
#: Every planner: each plans on the wind's DiGraph.
PLANNERS = ["paper", "optimal", "lookahead", "auto"]


@st.composite
def wind_cases(draw):
    rows = draw(st.integers(2, 5))
    cols = draw(st.integers(2, 5))
    seed = draw(st.integers(0, 10_000))
    rng = np.random.default_rng(seed)
    kind = draw(st.sampled_from(["constant", "arrays"]))
    if kind == "constant":
        wind = (draw(st.floats(0.0, 20.0)), draw(st.floats(0.0, 360.0)))
    else:
        wind = (rng.normal(0, 7, (rows, cols)), rng.normal(0, 7, (rows, cols)))
    levels = rng.choice([0.0, 1.0, 10.0, 100.0], size=(rows, cols))
    base = (int(rng.integers(rows)), int(rng.integers(cols)))
    moves = draw(st.floats(0.0, 14.0))
    reserve_share = draw(st.sampled_from([0.0, 0.1]))
    return rows, cols, wind, levels, base, moves, reserve_share


def _check_planner_in_wind(method, case):
    rows, cols, wind, levels, base, moves, reserve_share = case
    G = set_importance(grid_from_dims(rows, cols, cell_size=400.0), levels)
    uav = Multirotor()
    H = apply_energy(G, uav, Battery(100.0), wind=wind)
    per_move = uav.power_w(uav.total_mass_kg(Battery(100.0))) * 40.0 / 3600.0  # still air
    battery = moves * per_move
    reserve = reserve_share * battery
    plan = covplan.plan_coverage(H, base, battery, method=method, reserve=reserve)
    energy = check_walk(H, plan.walk, base, battery - reserve)
    assert plan.metrics.energy == pytest.approx(energy)
    assert plan.metrics.time_s == pytest.approx(
        sum(H.edges[a]["time_s"] for a in itertools.pairwise(plan.walk))
    )


@pytest.mark.parametrize("method", PLANNERS)
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(case=wind_cases())
def test_planners_in_random_wind_fly_existing_arcs_within_the_battery(method, case):
    _check_planner_in_wind(method, case)


# --------------------------------------------------------------------------- the docs page
def test_energy_docs_page_prints_what_it_shows(capsys):
    """docs/energy.md: each python block prints the text block that follows it."""
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[1] / "docs" / "energy.md").read_text(encoding="utf-8")
    pairs = re.findall(r"```python\n(.*?)```\n\n```text\n(.*?)```", text, re.DOTALL)
    assert len(pairs) == 5
    ns: dict = {"__name__": "__docs__"}
    for i, (code, shown) in enumerate(pairs, 1):
        exec(compile(code, f"energy.md block {i}", "exec"), ns)
        assert capsys.readouterr().out == shown, f"block {i}"


# --------------------------------------------------------------------------- exports
@pytest.mark.parametrize(
    ("uav", "vehicle_type", "speed"),
    [(FixedWing(), 1, 16.0), (Multirotor(airspeed_ms=12.0), 2, 12.0), (None, 2, 15.0)],
)
def test_qgc_plan_takes_cruise_speed_and_vehicle_from_the_uav(tmp_path, uav, vehicle_type, speed):
    import json

    from covplan.datasets import HILO_AIRPORT, hawaii_grid
    from covplan.io import save_qgc_plan
    from covplan.plan import make_plan

    G = hawaii_grid(10_000)
    H = G if uav is None else apply_energy(G, uav, wind=(5.0, 70.0))
    b = covplan.cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    n = (b[0], b[1] - 1)
    p = make_plan(H, [b, n, b], battery=1e6, method="manual", targets=[n])
    mission = json.loads(save_qgc_plan(H, p, tmp_path / "m.plan").read_text())["mission"]
    assert mission["cruiseSpeed"] == speed and mission["vehicleType"] == vehicle_type
    given = json.loads(
        save_qgc_plan(H, p, tmp_path / "g.plan", cruise_speed=20, vehicle="vtol").read_text()
    )["mission"]
    assert given["cruiseSpeed"] == 20 and given["vehicleType"] == 22


# --------------------------------------------------------------------------- the bulk build
def _public_apply_energy(G, uav, battery, field):
    """apply_energy through networkx's public API only: one arc at a time, add_edges_from."""
    power = uav.power_w(uav.total_mass_kg(battery))
    V = uav.airspeed_ms
    directed = field is not None or G.is_directed()
    if directed:
        arcs = [(u, v, d) for u, nbrs in G.adjacency() for v, d in nbrs.items()]
    else:
        arcs = list(G.edges(data=True))
    new = []
    for u, v, d in arcs:
        g = V
        if field is not None:
            (x1, y1), (x2, y2) = ((G.nodes[n]["x"], G.nodes[n]["y"]) for n in (u, v))
            dx, dy = np.array([x2 - x1]), np.array([y2 - y1])
            dist = np.hypot(dx, dy)
            ex, ey = (dx / dist, dy / dist) if dist[0] > 0 else ([0.0], [0.0])
            wu, wv = field.uv(np.array([(x1 + x2) / 2.0]), np.array([(y1 + y2) / 2.0]))
            g = float(ground_speed(V, wu, wv, ex, ey)[0])
            if math.isnan(g):
                continue  # the wind makes this move impossible
        t = d["length"] / g
        new.append((u, v, {**d, "energy": power * t / 3600.0, "time_s": t}))
    H = nx.DiGraph() if directed else nx.Graph()
    H.graph.update(G.graph)
    H.graph.update(uav=uav, battery=battery, wind=field)
    H.add_nodes_from(G.nodes(data=True))
    H.add_edges_from(new)
    return H


def _bulk_cases():
    from covplan.datasets import hawaii_grid
    from covplan.wind import wind_field

    G8 = grid_from_dims(3, 4, cell_size=100.0, connectivity=8)
    G8.edges[(0, 0), (0, 1)]["road"] = "A1"
    G8.add_edge((2, 3), (2, 3), length=0.0, energy=0.0)  # a self-loop: no direction
    D = grid_from_dims(3, 3, cell_size=100.0).to_directed()
    D.remove_edge((1, 1), (1, 2))
    del D.edges[(0, 0), (0, 1)]["energy"]
    island = hawaii_grid(10_000)  # the neighbour order of G.copy()

    def swirl(x, y):  # about the middle of the island, some arcs vanish near the coast
        return 3e-4 * (y - 2_170_000.0), -3e-4 * (x - 240_000.0)

    return {
        "graph still": (G8, None),
        "graph trade wind": (G8, (6.0, 70.0)),
        "graph strong wind": (G8, (18.0, 90.0)),  # above the airspeed: arcs vanish
        "digraph still": (D, None),
        "digraph wind": (D, (5.0, 200.0)),
        "island still": (island, None),
        "island field": (island, wind_field(island, swirl)),
        "island arrays": (island, wind_field(island, _raster_wind(island, swirl))),
    }


def _raster_wind(G, f):
    """``f`` sampled at the cell centres of G's raster: ``(u, v)`` arrays of its shape."""
    rows, cols = G.graph["shape"]
    size = G.graph["cell_size"]
    x0, y0 = G.graph["origin"]
    xc = x0 + (np.arange(cols) + 0.5) * size
    yc = y0 - (np.arange(rows) + 0.5) * size
    return f(*np.meshgrid(xc, yc))


@pytest.mark.parametrize("case", list(_bulk_cases()))
def test_bulk_result_equals_the_public_api_build(case):
    from test_nxbulk import assert_same_graph

    from covplan.wind import wind_field

    G, wind = _bulk_cases()[case]
    field = None if wind is None else wind_field(G, wind)
    uav, bat = FixedWing(), Battery(150.0)
    before = _snapshot(G)
    H = apply_energy(G, uav, bat, wind=field)
    ref = _public_apply_energy(G, uav, bat, field)
    assert_same_graph(H, ref)
    if case == "graph strong wind":
        assert 0 < H.number_of_edges() < 2 * G.number_of_edges()
    # a new graph: changing it leaves G as it was
    for n, d in H.nodes(data=True):
        assert d is not G.nodes[n]
        d["importance"] = -1.0
    for u, v, d in H.edges(data=True):
        assert d is not G.adj[u][v]
        d["length"] = -1.0
    H.remove_node(next(iter(H)))
    assert _snapshot(G) == before
