"""Batch scenarios with physical energy: uav, battery_wh, wind, departures; no_fly per map."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import geopandas as gpd
import matplotlib.image as mpimg
import numpy as np
import pytest
from shapely.geometry import box

from covplan import Battery, FixedWing, Multirotor, ScenarioError, apply_energy, plan_coverage
from covplan.batch import load_scenarios, parse_scenarios, run_batch
from covplan.batch.maps import build_map
from covplan.datasets import HILO_AIRPORT, hawaii_grid
from covplan.grid import cell_at
from covplan.wind import wind_field

ROOT = Path(__file__).resolve().parents[1]
CELL = 20_000
HEAD = f"""
[[scenario]]
name = "w"
map = {{ builtin = "hawaii", cell_size = {CELL} }}
bases = [{{ name = "hilo", lon = {HILO_AIRPORT[0]}, lat = {HILO_AIRPORT[1]} }}]
methods = ["paper"]
"""
WH = "battery_wh = [100]\n"
TIMES = ["2026-12-15T06:00", "2026-12-15T12:00", "2026-12-15T15:00"]


def _forecast_module():
    spec = importlib.util.spec_from_file_location(
        "make_wind_forecast", ROOT / "scripts" / "make_wind_forecast.py"
    )
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)  # type: ignore[union-attr]
    return mod


def _load(tmp_path: Path, body: str):
    doc = tmp_path / "s.toml"
    doc.write_text(HEAD + body, encoding="utf-8")
    return load_scenarios(doc)


@pytest.fixture(scope="module")
def forecast(tmp_path_factory) -> Path:
    pytest.importorskip("xarray")
    return _forecast_module().write_forecast(tmp_path_factory.mktemp("fc") / "forecast.nc")


def test_parse_uav_battery_and_wind_axes(tmp_path):
    runs = _load(
        tmp_path,
        'uav = [{ kind = "fixed-wing" }, { kind = "multirotor", payload_kg = 1.0 }]\n'
        "battery_wh = [100, 150]\n"
        "wind = [{ speed = 0, from = 70 }, { speed = 8, from = 70 }]\n",
    )
    assert len(runs) == 2 * 2 * 2
    e = runs[-1].energy
    assert dict(e.uav) == {"kind": "multirotor", "payload_kg": 1.0}
    assert e.wind_arg() == ((8.0, 70.0), None) and e.labels() == (
        "multirotor (payload_kg=1)",
        "8 m/s from 70",
    )
    assert isinstance(e.aircraft(), Multirotor) and e.aircraft().payload_kg == 1.0
    # the planner's battery is the usable energy of each capacity, in Wh
    assert sorted({r.battery for r in runs}) == [Battery(100).usable_wh, Battery(150).usable_wh]
    assert all(r.battery == Battery(r.energy.battery_wh).usable_wh for r in runs)
    assert len({r.run_id for r in runs}) == len(runs)
    # a scenario in moves keeps its run ids: energy is not part of its canonical form
    moves = _load(tmp_path, "batteries = [4]\n")
    assert "energy" not in moves[0].canonical() and moves[0].energy is None


def test_run_in_a_constant_wind_equals_the_library(tmp_path):
    runs = _load(tmp_path, "battery_wh = [150]\nwind = { speed = 8, from = 70 }\n")
    df = run_batch(runs, out=tmp_path / "out", progress=False, figures=True)
    (row,) = df.itertuples()
    assert (row.status, row.uav, row.battery_wh, row.wind) == (
        "ok",
        "fixed-wing",
        150.0,
        "8 m/s from 70",
    )
    assert row.departure is None
    G = hawaii_grid(CELL)
    H = apply_energy(G, FixedWing(), Battery(150.0), wind=(8.0, 70.0))
    base = cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    plan = plan_coverage(H, base, Battery(150.0).usable_wh, method="paper")
    m = plan.metrics
    assert row.energy == pytest.approx(m.energy) and row.time_s == pytest.approx(m.time_s)
    assert row.moves == m.moves and row.reward == m.reward and 0 < row.energy <= row.battery
    # the run's GeoJSON and figure (an energy graph: Wh, directed)
    (geo,) = (tmp_path / "out" / "plans" / "w").glob("*.geojson")
    wp = gpd.read_file(geo)
    assert list(zip(wp["row"], wp["col"], strict=True)) == [tuple(n) for n in plan.walk]


def test_departures_read_the_forecast_at_each_time(tmp_path, forecast):
    body = (
        f'battery_wh = [150]\nwind = {{ file = "{forecast}" }}\ndepartures = {json.dumps(TIMES)}\n'
    )
    runs = _load(tmp_path, body)
    assert [r.energy.departure for r in runs] == [t + ":00" for t in TIMES]
    out = tmp_path / "out"
    df = run_batch(runs, out=out, progress=False, figures=True)
    assert list(df.status) == ["ok"] * 3 and list(df.departure) == [t + ":00" for t in TIMES]
    G = hawaii_grid(CELL)
    base = cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    mod = _forecast_module()
    for t, row in zip(TIMES, df.itertuples(), strict=True):
        # the wind at t in the synthetic forecast: the trade wind of its speed at that hour
        speed = float(
            np.interp(np.datetime64(t, "ns").astype(float), mod.TIMES.astype(float), mod.SPEEDS)
        )
        u, v = wind_field(G, str(forecast), at=t).uv([G.nodes[base]["x"]], [G.nodes[base]["y"]])
        assert float(np.hypot(u[0], v[0])) == pytest.approx(speed)
        H = apply_energy(G, FixedWing(), Battery(150.0), wind=str(forecast), at=t)
        m = plan_coverage(H, base, Battery(150.0).usable_wh, method="paper").metrics
        assert (row.reward, row.moves) == (m.reward, m.moves)
        assert row.energy == pytest.approx(m.energy)
    img = mpimg.imread(out / "departures_w.png")
    assert img.ndim == 3 and img.std() > 0.05


def test_no_fly_per_map(tmp_path):
    zones = tmp_path / "zones.gpkg"
    kilauea = box(-155.45, 19.25, -155.15, 19.55)
    gpd.GeoDataFrame({"name": ["park"]}, geometry=[kilauea], crs="EPSG:4326").to_file(zones)
    doc = tmp_path / "s.toml"
    doc.write_text(
        HEAD.replace(f"cell_size = {CELL} }}", f'cell_size = {CELL}, no_fly = ["zones.gpkg"] }}')
        + "batteries = [10]\n",
        encoding="utf-8",
    )
    (run,) = load_scenarios(doc)
    assert [Path(p).name for p, _ in run.map.no_fly] == ["zones.gpkg"]
    assert run.map.canonical()["no_fly"][0][0] == "zones.gpkg"
    R = build_map(run.map)
    G = hawaii_grid(CELL)
    gone = set(G) - set(R)
    assert gone and R.graph["no_fly"][0]["name"]
    df = run_batch([run], progress=False)
    assert df.status.iloc[0] == "ok"


@pytest.mark.parametrize(
    ("body", "field", "message"),
    [
        ('uav = "glider"\n' + WH, "uav", r"kind 'glider' is not an aircraft kind"),
        (
            'uav = { kind = "fixed-wing", payload = 1 }\n' + WH,
            "uav",
            r"'payload' is not a field of a fixed-wing aircraft \(did you mean 'payload_kg'\?\)",
        ),
        ("battery_wh = [100, -5]\n", r"battery_wh\[1\]", r"-5 must be a battery capacity in Wh"),
        ("battery_wh = [5000]\n", r"battery_wh\[0\]", r"with uav #1: .*max"),
        ('uav = "multirotor"\n', "battery_wh", r"missing; with uav, wind or departures"),
        (WH + "batteries = [10]\n", "batteries", r"drop batteries"),
        (WH + "wind = { speed = -1, from = 70 }\n", r"wind\.speed", r">= 0 m/s"),
        (WH + "wind = { speed = 5, from = 400 }\n", r"wind\.from", r"in \[0, 360\]"),
        (WH + "wind = { speed = 5 }\n", r"wind\.from", r"missing"),
        (WH + 'wind = { file = "nope.nc" }\n', r"wind\.file", r"'nope.nc' not found"),
        (WH + "wind = { speed = 5, from = 7, at = 2026-12-15T06:00:00 }\n",
         r"wind\.at", r"give file = \.\.\. too"),
        (WH + "wind = { speed = 5, from = 7, gust = 9 }\n", r"wind", r"gust"),
        (WH + 'departures = ["2026-12-15T06:00"]\n', "departures",
         r"read in a forecast; give wind = \{ file"),
        (WH + 'wind = { speed = 5, from = 7 }\ndepartures = ["06:00"]\n',
         r"departures\[0\]", r"'06:00' is not a time"),
        (WH + 'wind = { speed = 5, from = 7 }\ndepartures = ["2026-12-15T06:00"]\n',
         "wind", r"every wind must be a forecast file without at="),
    ],
)  # fmt: skip
def test_bad_energy_fields_are_caught_at_load(tmp_path, body, field, message):
    with pytest.raises(ScenarioError, match=rf"scenario 'w', field '{field}[^']*': .*{message}"):
        _load(tmp_path, body)


def test_departures_outside_the_forecast_are_caught_at_load(tmp_path, forecast):
    body = (
        "battery_wh = [100]\n"
        f'wind = {{ file = "{forecast}" }}\n'
        'departures = ["2026-12-15T06:00", "2026-12-16T06:00"]\n'
    )
    with pytest.raises(ScenarioError, match=r"scenario 'w', field 'departures': .*2026-12-16"):
        _load(tmp_path, body)


def test_every_problem_is_reported_and_nothing_runs(tmp_path):
    doc = tmp_path / "s.toml"
    doc.write_text(
        HEAD + 'uav = "glider"\nbattery_wh = [0]\nwind = { speed = 5, from = 999 }\n',
        encoding="utf-8",
    )
    with pytest.raises(ScenarioError) as exc:
        load_scenarios(doc)
    text = str(exc.value)
    for field in ("'uav'", "'battery_wh[0]'", "'wind.from'"):
        assert field in text


def test_bundled_example_scenarios_load(tmp_path, forecast):
    runs = load_scenarios(ROOT / "scenarios" / "hawaii_wind.toml")
    assert len(runs) == 8 and {r.energy.labels()[1] for r in runs} == {
        "0 m/s from 70",
        "8 m/s from 70",
    }
    text = (ROOT / "scenarios" / "hawaii_departures.toml").read_text(encoding="utf-8")
    (tmp_path / "hawaii_forecast.nc").write_bytes(forecast.read_bytes())
    (tmp_path / "d.toml").write_text(text, encoding="utf-8")
    runs = load_scenarios(tmp_path / "d.toml")
    assert len(runs) == 7 and runs[0].energy.departure == "2026-12-15T06:00:00"


def test_parse_scenarios_energy_doc():
    runs = parse_scenarios(
        {
            "scenario": [
                {
                    "name": "x",
                    "map": "paper-gaussian",
                    "bases": [{"name": "b", "x": 7, "y": 6}],
                    "methods": ["paper"],
                    "uav": {"kind": "multirotor"},
                    "battery_wh": 50,
                }
            ]
        }
    )
    assert len(runs) == 1 and runs[0].energy.battery_wh == 50.0


def test_batch_figures_skip_a_run_that_stays_at_its_base(tmp_path, capsys):
    runs = _load(tmp_path, "batteries = [1, 6]\n")
    df = run_batch(runs, out=tmp_path / "out", progress=False, figures=True)
    assert list(df.status) == ["ok", "ok"] and list(df.moves) == [0, df.moves.iloc[1]]
    assert df.moves.iloc[1] > 0
    err = capsys.readouterr().err
    assert f"run {runs[0].run_id} (w, hilo, battery 1) stays at its base" in err
    names = sorted(p.name for p in (tmp_path / "out" / "plans" / "w").iterdir())
    assert len(names) == 2 and all("_B6_" in n for n in names)
