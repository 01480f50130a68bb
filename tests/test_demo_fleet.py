"""`covplan demo --fleet N`: a team of sorties from Hilo and Kona airports (issue 18)."""

from __future__ import annotations

import json

from covplan import Vehicle, plan_fleet
from covplan.cli import main
from covplan.datasets import HILO_AIRPORT, KONA_AIRPORT, hawaii_grid
from covplan.grid import cell_at


def test_demo_fleet_writes_the_team(tmp_path, capsys):
    args = ["demo", "--fleet", "3", "--out", str(tmp_path), "--cell-size", "20000"]
    args += ["--battery", "120", "--fleet-method", "sequential", "--quiet"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "3 flights (sequential)" in out and "hilo-2" in out and "kona-1" in out
    info = json.loads((tmp_path / "metrics.json").read_text())
    names = [v["name"] for v in info["vehicles"]]
    assert names == ["hilo-1", "kona-1", "hilo-2"]
    missions = [f"fleet-{n}.plan" for n in names if info["vehicles"][names.index(n)]["moves"]]
    for name in ["fleet.png", "fleet.geojson", *missions, "metrics.json"]:
        assert (tmp_path / name).is_file(), name
        assert name in info["files"]
    for name in missions:
        mission = json.loads((tmp_path / name).read_text())
        assert mission["fileType"] == "Plan" and mission["mission"]["items"]
    # the same fleet planned again: the figures of the summary are its metrics
    G = hawaii_grid(20000)
    hilo = cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    kona = cell_at(G, *KONA_AIRPORT, crs="EPSG:4326")
    battery = 120 * 1000 / 20000
    team = [
        Vehicle(hilo, battery, name="hilo-1"),
        Vehicle(kona, battery, name="kona-1"),
        Vehicle(hilo, battery, name="hilo-2"),
    ]
    fleet = plan_fleet(G, team, method="sequential")
    m = fleet.metrics
    assert info["team"]["reward"] == m.reward
    assert info["team"]["distinct_cells"] == m.distinct_cells
    assert [v["reward"] for v in info["vehicles"]] == list(m.vehicle_rewards)
    assert [v["energy"] for v in info["vehicles"]] == list(m.energy)
    assert all(v["energy"] <= battery for v in info["vehicles"])
    assert [tuple(v["base"]) for v in info["vehicles"]] == [hilo, kona, hilo]


def test_demo_fleet_bad_count_exits_2(tmp_path, capsys):
    assert main(["demo", "--fleet", "0", "--out", str(tmp_path), "--quiet"]) == 2
    assert "fleet=0 is not a whole number of vehicles >= 1" in capsys.readouterr().err
