"""Battery sizing: physics of the sweep, every row's plan checked independently, errors."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from _walks import check_walk, reward_of
from scipy.optimize import brentq, minimize_scalar

import covplan
from covplan import (
    Battery,
    CovplanInputError,
    FixedWing,
    Multirotor,
    apply_energy,
    evaluate,
    grid_from_dims,
    plan_coverage,
    set_importance,
    size_battery,
)
from covplan.sizing import COLUMNS

G_ACC = 9.80665


def _grid(rows: int = 5, cols: int = 6, cell: float = 1_000.0):
    rng = np.random.default_rng(3)
    imp = rng.choice([0.0, 1.0, 10.0, 100.0], size=(rows, cols), p=[0.3, 0.5, 0.15, 0.05])
    return set_importance(grid_from_dims(rows, cols, cell_size=cell), imp)


# --- physics -------------------------------------------------------------------------------


def _endurance(uav, c: float) -> float:
    return uav.endurance_s(Battery(c))


def _stationary(uav) -> float:
    """Battery mass (kg) where dT/dc = 0, from the model's a m^1.5 + b (independent algebra)."""
    rho, A = uav.air_density_kg_m3, uav.rotors * math.pi * (uav.rotor_diameter_m / 2) ** 2
    a = G_ACC**1.5 / (uav.figure_of_merit * math.sqrt(2 * rho * A))
    b = 0.5 * rho * uav.drag_coefficient * uav.frontal_area_m2 * uav.airspeed_ms**3 / uav.efficiency
    m0 = uav.airframe_kg + uav.payload_kg

    def f(mb: float) -> float:
        m = m0 + mb
        return a * m**1.5 + b - 1.5 * a * mb * m**0.5

    return brentq(f, 1e-6, 100.0, xtol=1e-12)


def _numerical_peak(uav) -> float:
    """Capacity (Wh) of the largest endurance, by a bounded scalar search on endurance_s."""
    res = minimize_scalar(
        lambda c: -_endurance(uav, c),
        bounds=(1.0, 10_000.0),
        method="bounded",
        options={"xatol": 1e-6},
    )
    return float(res.x)


def test_multirotor_endurance_rises_peaks_and_falls():
    uav = dataclasses.replace(Multirotor(), max_takeoff_kg=100.0)
    caps = np.arange(50.0, 3_001.0, 50.0)
    t = np.array([_endurance(uav, c) for c in caps])
    k = int(np.argmax(t))
    assert 0 < k < len(caps) - 1
    assert np.all(np.diff(t[: k + 1]) > 0) and np.all(np.diff(t[k:]) < 0)


def test_hover_only_peak_is_two_thirds_of_the_takeoff_mass():
    uav = dataclasses.replace(Multirotor(), max_takeoff_kg=100.0, frontal_area_m2=1e-12)
    c = _numerical_peak(uav)
    mb = c / 150.0
    m = uav.airframe_kg + uav.payload_kg + mb
    assert mb / m == pytest.approx(2 / 3, rel=1e-5)
    assert mb == pytest.approx(2 * (uav.airframe_kg + uav.payload_kg), rel=1e-5)


def test_parasite_term_moves_the_peak_to_the_stationary_condition():
    uav = dataclasses.replace(Multirotor(), max_takeoff_kg=100.0)
    mb_root = _stationary(uav)
    c = _numerical_peak(uav)
    assert c / 150.0 == pytest.approx(mb_root, rel=1e-5)
    m = uav.airframe_kg + uav.payload_kg + mb_root
    assert mb_root / m > 2 / 3 + 0.01  # heavier than the hover-only peak
    assert mb_root == pytest.approx(6.01, abs=0.005)  # the value the sizing docstring states


def test_sizing_table_endurance_follows_the_model():
    uav = Multirotor()
    s = size_battery(
        _grid(2, 2),
        (0, 0),
        uav,
        [100, 300, 800],
        method="paper",
        refine=False,
        max_takeoff_kg=100.0,
    )
    expected = [uav.power_w(uav.total_mass_kg(Battery(c))) for c in (100, 300, 800)]
    for i, (c, p) in enumerate(zip((100, 300, 800), expected, strict=True)):
        row = s.table.iloc[i]
        assert row["endurance_min"] == pytest.approx(0.8 * c * 60 / p)
        assert row["range_km"] == pytest.approx(0.8 * c * 3600 / p * 10.0 / 1000)
        assert row["takeoff_kg"] == pytest.approx(2.7 + c / 150)


def test_fixed_wing_range_rises_and_saturates():
    uav = FixedWing()
    s = size_battery(
        _grid(2, 2),
        (0, 0),
        uav,
        np.arange(100, 5_001, 100),
        method="paper",
        refine=False,
        max_takeoff_kg=1_000.0,
    )
    r = s.table["range_km"].to_numpy()
    k = G_ACC * uav.airspeed_ms / uav.lift_to_drag / uav.efficiency  # W per kg
    limit = 0.8 * 150.0 * 3600.0 / k * uav.airspeed_ms / 1000.0
    assert limit == pytest.approx(317.2, abs=0.1)
    assert np.all(np.diff(r) > 0)
    assert np.all(np.diff(r, 2) < 0)  # concave
    assert np.all(r < limit) and r[-1] > 0.9 * limit


# --- every row's plan, independently ------------------------------------------------------


@pytest.mark.parametrize(
    ("uav", "wind", "method"),
    [
        (Multirotor(), None, "paper"),
        (FixedWing(), None, "lookahead"),
        (FixedWing(), (6.0, 70.0), "paper"),
        (Multirotor(), (4.0, 200.0), "lookahead"),
        (Multirotor(), None, "auto"),
    ],
)
def test_every_row_is_a_valid_flight_never_below_its_own_plan(uav, wind, method):
    G = _grid(4, 5)
    base = (2, 2)
    s = size_battery(
        G, base, uav, [20, 60, 150, 500], wind=wind, method=method, reserve_fraction=0.1
    )
    assert list(s.table.columns) == list(COLUMNS)
    assert len(s.plans) == len(s.table)
    assert s.table["capacity_wh"].is_monotonic_increasing
    for i, plan in enumerate(s.plans):
        row = s.table.iloc[i]
        if not row["feasible"]:
            assert plan is None
            continue
        battery = s.battery_of(i)
        H = apply_energy(G, s.uav, battery, wind=wind)
        assert row["usable_wh"] == battery.usable_wh
        assert row["budget_wh"] == pytest.approx(0.9 * battery.usable_wh)
        energy = check_walk(H, plan.walk, base, row["budget_wh"])
        assert row["reward"] == reward_of(H, plan.walk)
        m = evaluate(H, plan.walk, battery.usable_wh)
        assert row["reward"] == m.reward and row["cells"] == len(set(plan.walk))
        assert row["unspent_wh"] == pytest.approx(battery.usable_wh - energy)
        assert row["paper_score"] == pytest.approx(m.paper_score)
        assert row["reward_per_kg"] == pytest.approx(m.reward / battery.mass_kg)
        alone = plan_coverage(H, base, row["budget_wh"], method=method)
        assert row["reward"] >= alone.metrics.reward
        if plan.info["sizing"] == "cold":
            assert plan.walk == alone.walk
            assert "sizing_fallback" not in plan.info


@pytest.mark.parametrize(
    ("uav", "wind", "method", "seed"),
    [
        (FixedWing(), None, "paper", 5),
        (Multirotor(), None, "lookahead", 3),
        (FixedWing(), (6.0, 70.0), "lookahead", 3),
        (Multirotor(), (4.0, 200.0), "auto", 5),
    ],
)
def test_shared_legs_give_the_walk_of_every_plan_alone(uav, wind, method, seed, monkeypatch):
    """The sweep reuses the legs of earlier rows; every row's walk is still its walk alone.

    ``share=False`` plans every row alone (``plan_coverage`` on the row's graph, as
    the test above checks); with the shared legs the walks are the same.
    """
    import covplan.planners._legs as legs_module

    routed = []
    route, rebuild = legs_module.Tours._route, legs_module.path_from_distances

    def counted_route(self, a, b):
        got = route(self, a, b)
        if got:  # each leg counts once, by the search that found it
            routed.append((a, b))
        return got

    def counted_rebuild(*args, **kwargs):
        routed.append(args[2:4])
        return rebuild(*args, **kwargs)

    def counted(find):
        def found(self, a, b):
            got = find(self, a, b)
            if got:
                routed.append((a, b))
            return got

        return found

    monkeypatch.setattr(legs_module.Tours, "_route", counted_route)
    monkeypatch.setattr(legs_module, "path_from_distances", counted_rebuild)
    # the legs found from predecessor arrays (whole energies; a DiGraph's reach) count too
    for name in ("_lex_leg", "_sub_leg"):
        monkeypatch.setattr(legs_module.Tours, name, counted(getattr(legs_module.Tours, name)))
    imp = np.random.default_rng(seed).choice([0.0, 1.0, 10.0, 100.0], size=(5, 6))
    G = set_importance(grid_from_dims(5, 6, cell_size=1_000.0), imp)
    base = (2, 3)
    caps = [15, 30, 60] if isinstance(uav, FixedWing) else [40, 80, 160]
    kw = {"wind": wind, "method": method, "refine": False}
    shared = size_battery(G, base, uav, caps, **kw)
    n_shared = len(routed)
    routed.clear()
    own = size_battery(G, base, uav, caps, share=False, **kw)
    if method != "paper":  # lookahead routes legs: the sweep routed fewer
        assert n_shared < len(routed)
    assert shared.table["feasible"].all()
    for i, plan in enumerate(shared.plans):
        H = apply_energy(G, shared.uav, shared.battery_of(i), wind=wind)
        assert plan.info["sizing"] == own.plans[i].info["sizing"]
        assert "sizing_fallback" not in plan.info
        assert plan.walk == own.plans[i].walk
        assert plan.metrics == own.plans[i].metrics
        check_walk(H, plan.walk, base, shared.table["budget_wh"].iloc[i])


def test_infeasible_rows_are_marked_with_the_reason():
    s = size_battery(_grid(2, 2), (0, 0), Multirotor(), [100, 495, 496, 900], method="paper")
    assert s.table["feasible"].tolist() == [True, True, False, False]
    assert s.plans[2] is None and s.plans[3] is None
    assert "above the Multirotor's max_takeoff_kg=6" in s.table["reason"][2]
    assert s.table["reason"][0] == ""
    assert math.isnan(s.table["reward"][3]) and math.isnan(s.table["endurance_min"][3])
    assert s.table["takeoff_kg"][3] == pytest.approx(2.7 + 6.0)
    lifted = size_battery(
        _grid(2, 2), (0, 0), Multirotor(), [900], max_takeoff_kg=9.0, method="paper"
    )
    assert lifted.table["feasible"].tolist() == [True] and lifted.uav.max_takeoff_kg == 9.0
    none = size_battery(_grid(2, 2), (0, 0), Multirotor(), [900], method="paper")
    assert none.best is None and none.best_plan is None


def test_battery_template_keeps_its_chemistry():
    tpl = Battery(1.0, specific_energy_wh_per_kg=250.0, usable_fraction=0.9)
    s = size_battery(
        _grid(2, 2), (0, 0), FixedWing(), [100, 200], battery=tpl, method="paper", refine=False
    )
    assert s.table["battery_kg"].tolist() == [0.4, 0.8]
    assert s.table["usable_wh"].tolist() == [90.0, 180.0]
    assert s.battery_of(1) == Battery(200.0, specific_energy_wh_per_kg=250.0, usable_fraction=0.9)


# --- the best row -------------------------------------------------------------------------


def _knee(caps, rewards, frac):
    """The knee rule of the docs, written again: first i with max(next 10 %, next) < (1+f) R_i."""
    for i in range(len(caps)):
        later = [
            rewards[j] for j in range(i + 1, len(caps)) if j == i + 1 or caps[j] <= 1.1 * caps[i]
        ]
        if not later or max(later) < (1 + frac) * rewards[i]:
            return i
    return None


@pytest.mark.parametrize("objective", ["reward", "reward_per_kg", "knee"])
def test_best_is_the_argmax_of_its_objective(objective):
    G = _grid(6, 6)
    s = size_battery(
        G,
        (0, 0),
        FixedWing(),
        [20, 40, 60, 80, 120, 200, 300, 500],
        method="paper",
        objective=objective,
        knee_fraction=0.1,
    )
    t = s.table
    feas = t[t["feasible"]]
    best = s.best
    if objective == "knee":
        k = _knee(feas["capacity_wh"].tolist(), feas["reward"].tolist(), 0.1)
        assert best["capacity_wh"] == feas["capacity_wh"].iloc[k]
    else:
        top = feas[objective].max()
        assert best[objective] == top
        assert best["capacity_wh"] == feas[feas[objective] == top]["capacity_wh"].min()
    assert s.best_plan is s.plans[int(best.name)]


def test_refinement_finds_the_lightest_battery_for_the_best_reward():
    G = _grid(6, 6)
    s = size_battery(G, (0, 0), FixedWing(), [20, 100, 200, 400], method="paper")
    t = s.table
    grid_rows = t[~t["refined"]]
    assert grid_rows["capacity_wh"].tolist() == [20.0, 100.0, 200.0, 400.0]
    refined = t[t["refined"]]
    assert len(refined) >= 1
    best = s.best
    top = t["reward"].max()
    assert best["reward"] == top and bool(best["refined"])
    below = t[t["capacity_wh"] < best["capacity_wh"]]
    assert (below["reward"] < top).all()
    gap = best["capacity_wh"] - below["capacity_wh"].max()
    step = 200.0 - 100.0 if best["capacity_wh"] < 200 else 400.0 - 200.0
    assert gap <= step / 16 + 1e-9


def test_progress_bar(capsys):
    size_battery(_grid(2, 2), (0, 0), FixedWing(), [50, 100], method="paper", progress=True)
    assert "size_battery" in capsys.readouterr().err


def test_scaled_budget_on_one_graph_gives_the_same_paper_walk():
    """The paper planner on another battery's graph with the budget scaled: the same walk.

    The energies of every move scale with the power (graph of ``ref`` = graph of
    ``b`` times ``k``); ``W = γ − λ·d / e₀`` counts moves (``e₀`` the cheapest
    move), so it ranks the cells as on ``b``'s own graph with the same ``λ``.
    """
    from covplan.datasets import HILO_AIRPORT, hawaii_grid

    G = hawaii_grid(cell_size=5_000)
    base = covplan.cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    uav, ref, b = FixedWing(), Battery(100.0), Battery(350.0)
    k = uav.power_w(uav.total_mass_kg(ref)) / uav.power_w(uav.total_mass_kg(b))
    own = plan_coverage(apply_energy(G, uav, b), base, b.usable_wh, method="paper")
    H = apply_energy(G, uav, ref)
    scaled = plan_coverage(H, base, b.usable_wh * k, method="paper")
    assert len(own.targets) > 5
    assert scaled.walk == own.walk and scaled.targets == own.targets


# --- bad input ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"capacities_wh": []}, "capacities_wh is empty"),
        ({"capacities_wh": [100, -5]}, r"capacities_wh\[1\]=-5 must be a finite number > 0"),
        ({"capacities_wh": [100, "big"]}, r"capacities_wh\[1\]='big' is not a number"),
        ({"capacities_wh": "100"}, "is not a sequence of capacities"),
        ({"capacities_wh": [float("nan")]}, r"capacities_wh\[0\]=nan must be"),
        ({"objective": "rewrd"}, r"objective='rewrd' must be one of .*did you mean 'reward'"),
        ({"method": "papr"}, r"did you mean 'paper'"),
        ({"reserve_fraction": 1.0}, "leaves nothing to fly"),
        ({"reserve_fraction": -0.1}, "reserve_fraction=-0.1 must be"),
        ({"max_takeoff_kg": 0}, "max_takeoff_kg=0 must be a finite number > 0"),
        ({"uav": "drone"}, "uav='drone' is not an aircraft"),
        ({"battery": 300}, "battery=300 is not a covplan.Battery"),
        ({"refine_tol_wh": 0}, "refine_tol_wh=0 must be"),
    ],
)
def test_bad_inputs(kwargs, match):
    args = {"uav": FixedWing(), "capacities_wh": [100]} | kwargs
    uav, caps = args.pop("uav"), args.pop("capacities_wh")
    with pytest.raises(CovplanInputError, match=match):
        size_battery(_grid(2, 2), (0, 0), uav, caps, **args)


def test_bad_base():
    with pytest.raises(covplan.NodeNotInGraphError, match=r"base \(9, 9\) is not a node"):
        size_battery(_grid(2, 2), (9, 9), FixedWing(), [100])


# --- the figure ---------------------------------------------------------------------------


def test_plot_battery_sizing_marks_best_and_shades_infeasible():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from covplan.plot import plot_battery_sizing

    s = size_battery(_grid(3, 3), (0, 0), FixedWing(), [50, 150, 300, 600], method="paper")
    fig, ax = plot_battery_sizing(s)
    gids = {a.get_gid() for a in ax.get_children()}
    assert {"reward", "best", "infeasible"} <= gids
    (span,) = [a for a in ax.patches if a.get_gid() == "infeasible"]
    x0 = span.get_x()
    assert x0 == pytest.approx((6.5 - 3.5) * 150.0)  # the largest battery that takes off: 450 Wh
    (star,) = [a for a in ax.lines if a.get_gid() == "best"]
    assert star.get_xdata()[0] == s.best["capacity_wh"]
    (rng,) = [a for a in ax.sizing_range_ax.lines if a.get_gid() == "range"]
    feas = s.table[s.table["feasible"]]
    assert list(rng.get_ydata()) == pytest.approx(feas["range_km"].tolist())
    plt.close(fig)
    with pytest.raises(CovplanInputError, match=r"needs the result of covplan\.size_battery"):
        plot_battery_sizing(s.table)


# --- covplan size -------------------------------------------------------------------------


def _size(*argv, cwd):
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    env = {"PYTHONPATH": str(root), "PATH": "/usr/bin:/bin", "MPLBACKEND": "Agg"}
    return subprocess.run(
        [sys.executable, "-m", "covplan.cli", "size", *argv],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )


def test_cli_size_writes_the_table_figure_and_best_plan(tmp_path):
    import json
    from pathlib import Path

    import pandas as pd

    maui = Path(__file__).resolve().parents[1] / "data" / "hawaii" / "maui.gpkg"
    uav = tmp_path / "quad.toml"
    uav.write_text('kind = "fixed-wing"\nairframe_kg = 2.5\n')
    r = _size(
        str(maui),
        "--base=-156.43,20.89",
        "--uav",
        str(uav),
        "--capacities",
        "50:450:100",
        "--wind",
        "8,70",
        "--cell-size",
        "5000",
        "--method",
        "paper",
        "--out",
        "out",
        cwd=tmp_path,
    )
    assert r.returncode == 0, r.stderr
    out = tmp_path / "out"
    names = {p.name for p in out.iterdir()}
    assert {
        "sizing.csv",
        "sizing.png",
        "plan.png",
        "plan.geojson",
        "plan.plan",
        "plan.waypoints",
    } <= names
    table = pd.read_csv(out / "sizing.csv")
    assert list(table.columns) == list(COLUMNS)
    assert table["capacity_wh"][~table["refined"]].tolist() == [50.0, 150.0, 250.0, 350.0, 450.0]
    assert table["takeoff_kg"][0] == pytest.approx(2.5 + 0.5 + 50 / 150)
    assert table["reward"].max() > 1  # every cell of the file's grid is worth 1
    assert "best battery" in r.stdout and "size_battery" in r.stderr  # the progress bar
    mission = json.loads((out / "plan.plan").read_text())
    assert mission["fileType"] == "Plan"


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (
            ["--uav", "quadcopter", "--capacities", "50:100:50"],
            "--uav 'quadcopter' is neither multirotor, fixed-wing nor an existing .toml",
        ),
        (["--uav", "multirotor", "--capacities", "50:100"], "--capacities '50:100' is not a list"),
        (["--uav", "multirotor", "--capacities", "100:50:10"], "STOP >= START"),
        (["--uav", "multirotor", "--capacities", "0,100"], r"capacities_wh\[0\]=0.0 must be"),
        (
            ["--uav", "bad.toml", "--capacities", "100"],
            r"'airframe' is not a parameter of "
            r"Multirotor \(did you mean 'airframe_kg'\?\)",
        ),
        (["--uav", "multirotor", "--capacities", "100", "--wind", "8"], "--wind '8' must be two"),
    ],
)
def test_cli_size_errors_exit_2(tmp_path, argv, match, capsys, monkeypatch):
    import re

    from covplan.cli import main

    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.toml").write_text('kind = "multirotor"\nairframe = 2.0\n')
    code = main(
        ["size", "hawaii", "--base=-155.048,19.72", "--cell-size", "20000", "--out", "o", *argv]
    )
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("covplan size: error: ")
    assert re.search(match, err), err
