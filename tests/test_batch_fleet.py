"""The batch's ``fleet`` axis: teams planned by plan_fleet in scenario files (issue 18)."""

from __future__ import annotations

import json

import pytest

from covplan import ScenarioError, Vehicle, evaluate_fleet, plan_fleet
from covplan.batch import parse_scenarios, run_batch
from covplan.batch.maps import _graph


def doc(**over) -> dict:
    sc = {
        "name": "team",
        "map": "paper-gaussian",
        "bases": [{"name": "hilo", "x": 13, "y": 8}, {"name": "kona", "x": 2, "y": 3}],
        "batteries": [10, 14],
        "methods": ["sequential", {"name": "lookahead", "params": {"iterations": 30}}],
        "fleet": [
            {"name": "hilo-kona", "vehicles": ["hilo", "kona", "hilo"]},
            {"name": "pair", "vehicles": 2},
        ],
    }
    sc.update(over)
    return {"scenario": [sc]}


def test_fleet_axis_expands_into_runs():
    runs = parse_scenarios(doc())
    # fleet x method x battery
    assert len(runs) == 2 * 2 * 2
    r = runs[0]
    assert (r.base_name, r.method, r.battery) == ("hilo-kona", "sequential", 10.0)
    assert [name for name, _ in r.fleet] == ["hilo", "kona", "hilo"]
    assert r.fleet[0][1] == r.base == (6, 13)  # x=13, y=8 on the 15 x 15 map
    pair = [x for x in runs if x.base_name == "pair"]
    assert [name for name, _ in pair[0].fleet] == ["hilo", "kona"]  # a count: bases in turn
    assert len({x.run_id for x in runs}) == len(runs)
    d = doc()
    d["scenario"][0].pop("fleet")
    d["scenario"][0]["methods"] = ["paper"]
    singles = parse_scenarios(d)  # without the axis: one flight per base, as before
    assert all(x.fleet is None for x in singles) and len(singles) == 2 * 2
    assert "fleet" not in singles[0].canonical()


@pytest.mark.parametrize(
    ("over", "match"),
    [
        (
            {"fleet": [{"name": "t", "vehicles": ["hilo", "hilx"]}]},
            r"field 'fleet\[0\]\.vehicles\[1\]': 'hilx' is not a base of this scenario; "
            r"name one of \['hilo', 'kona'\]; did you mean 'hilo'\?",
        ),
        (
            {"fleet": [{"name": "t", "vehicles": 0}]},
            r"field 'fleet\[0\]\.vehicles': 0 vehicles: give a count from 1 to 100",
        ),
        ({"fleet": [{"name": "t", "vehicles": "hilo"}]}, r"'hilo' must be a list of base names"),
        ({"fleet": [{"vehicles": 2}]}, r"field 'fleet\[0\]\.name': None: every fleet needs a name"),
        (
            {"fleet": [{"name": "t", "vehicles": 2}, {"name": "t", "vehicles": 3}]},
            r"fleet name 't' is used twice",
        ),
        ({"fleet": {"name": "t"}}, r"field 'fleet': .* must be a non-empty array of tables"),
        (
            {"fleet": [{"name": "t", "vehicles": 2, "size": 3}]},
            r"field 'fleet\[0\].size': unknown key 'size'; valid keys: name, vehicles",
        ),
        ({"methods": ["paper"]}, r"'paper' is not a fleet method .*choose one of"),
        (
            {"methods": [{"name": "lookahead", "params": {"itrations": 3}}]},
            r"field 'methods\[0\]\.params': method 'lookahead' does not accept it: unknown",
        ),
        (
            {"uav": "fixed-wing", "battery_wh": [100]},
            r"field 'fleet': a fleet axis with physical energy",
        ),
    ],
)
def test_fleet_axis_errors(over, match):
    d = doc(**over)
    sc = d["scenario"][0]
    if "uav" in over:
        sc.pop("batteries")
    with pytest.raises(ScenarioError, match=match):
        parse_scenarios(d)


def test_fleet_run_is_the_team_of_plan_fleet(tmp_path):
    runs = [
        r for r in parse_scenarios(doc(batteries=[10])) if r.method == "sequential"
    ]  # two fleets
    df = run_batch(runs, out=tmp_path, progress=False)
    assert list(df.status) == ["ok", "ok"]
    G = _graph(runs[0].map)
    for run, (_, row) in zip(runs, df.iterrows(), strict=True):
        assert row.base == run.base_name
        params = json.loads(row.params)
        assert [b[0] for b in params["fleet"]] == [name for name, _ in run.fleet]
        count: dict = {}
        vehicles = []
        for name, node in run.fleet:
            count[name] = count.get(name, 0) + 1
            vehicles.append(Vehicle(node, 10, name=f"{name}-{count[name]}"))
        fleet = plan_fleet(G, vehicles, method="sequential")
        team = evaluate_fleet(G, [p.walk for p in fleet.plans], [10] * len(vehicles))
        assert row.reward == team.reward
        assert row.distinct_cells == team.distinct_cells
        assert row.revisits == team.revisits
        assert row.paper_score == team.paper_score
        assert row.energy == pytest.approx(team.total_energy)
        assert row.moves == sum(len(p.walk) - 1 for p in fleet.plans)
    again = run_batch(runs, out=tmp_path, progress=False)  # resumed: nothing runs again
    assert list(again.reward) == list(df.reward)


def test_dry_run_lists_the_fleets(tmp_path, capsys):
    from covplan.cli import main

    path = tmp_path / "team.toml"
    path.write_text(
        "[[scenario]]\n"
        'name = "team"\nmap = "paper-gaussian"\n'
        'bases = [{ name = "hilo", x = 13, y = 8 }, { name = "kona", x = 2, y = 3 }]\n'
        'batteries = [10]\nmethods = ["sequential"]\n'
        'fleet = [{ name = "hk", vehicles = ["hilo", "kona", "hilo"] }]\n',
        encoding="utf-8",
    )
    assert main(["run", str(path), "--dry-run"]) == 0
    out = capsys.readouterr().out
    assert "1 runs in 1 scenarios" in out
    assert "fleets hk [hilo, kona, hilo]; methods sequential; batteries 10" in out
