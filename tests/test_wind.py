"""Wind fields: constant, gridded arrays, callables and NetCDF forecasts."""

from __future__ import annotations

import datetime as dt
import math

import numpy as np
import pytest

from covplan import CovplanInputError, FixedWing, GraphSchemaError, apply_energy, grid_from_dims
from covplan.datasets import HILO_AIRPORT, hawaii_grid
from covplan.grid import cell_at
from covplan.wind import WindField, wind_components, wind_field

xr = pytest.importorskip("xarray")
V = 16.0  # FixedWing's default airspeed


def _to_netcdf(ds, path):
    """Write with dask's synchronous scheduler, whatever Dask client another test left."""
    try:
        import dask
    except ImportError:  # pragma: no cover - dask is in dev
        ds.to_netcdf(path, engine="h5netcdf")
        return
    with dask.config.set(scheduler="synchronous"):
        ds.to_netcdf(path, engine="h5netcdf")


@pytest.mark.parametrize(
    ("from_deg", "u", "v"),
    [(0.0, 0.0, -1.0), (90.0, -1.0, 0.0), (180.0, 0.0, 1.0), (270.0, 1.0, 0.0)],
)
def test_meteorological_direction(from_deg, u, v):
    got = wind_components(1.0, from_deg)
    assert got == pytest.approx((u, v), abs=1e-12)


def test_trade_wind_components():
    u, v = wind_components(8.0, 70.0)
    assert u == pytest.approx(-8.0 * math.sin(math.radians(70)))
    assert v == pytest.approx(-8.0 * math.cos(math.radians(70)))
    assert u < 0 and v < 0  # from the east-north-east: blows west-south-west


def test_constant_field_description_and_params():
    w = wind_field(None, (8, 430))
    assert (w.kind, w.description) == ("constant", "8 m/s from 70°")
    assert dict(w.params) == {"speed_ms": 8.0, "from_deg": 70.0}
    u, _v = w.uv(np.zeros((2, 3)), np.zeros((2, 3)))
    assert u.shape == (2, 3) and np.allclose(u, wind_components(8, 70)[0])
    assert wind_field(None, w) is w


@pytest.mark.parametrize(
    ("wind", "match"),
    [
        ((-1.0, 0.0), r"wind=\(-1\.0, 0\.0\): the speed must be a finite number of m/s >= 0"),
        ((5.0, float("nan")), r"the direction a finite number of degrees"),
        ("calm", r"the wind forecast 'calm' does not exist"),
        (42, r"wind=42 is not a wind: pass \(speed_ms, from_deg\)"),
        ((1.0, 2.0, 3.0), r"is not a wind"),
    ],
)
def test_bad_winds(wind, match):
    with pytest.raises(CovplanInputError, match=match):
        wind_field(grid_from_dims(2, 2), wind)


# --------------------------------------------------------------------------- gridded arrays
@pytest.fixture
def G():
    return grid_from_dims(3, 4, cell_size=100.0)


def test_arrays_are_read_at_cell_centres_and_between_them(G):
    u = np.arange(12, dtype=float).reshape(3, 4)
    v = -u
    w = wind_field(G, (u, v))
    x = G.nodes[(1, 2)]["x"]
    y = G.nodes[(1, 2)]["y"]
    assert w.uv([x], [y])[0].tolist() == [6.0]
    # midpoint of (1, 2) and (1, 3): mean of 6 and 7; of (1, 2) and (2, 2): mean of 6 and 10
    assert w.uv([x + 50.0], [y])[0].tolist() == [6.5]
    assert w.uv([x], [y - 50.0])[1].tolist() == [-8.0]
    # beyond the outer cell centres: the edge value
    assert w.uv([-1_000.0], [G.nodes[(0, 0)]["y"]])[0].tolist() == [0.0]
    assert w.kind == "grid"


def test_apply_energy_uses_the_arrays_at_the_middle_of_each_move(G):
    u = np.zeros((3, 4))
    u[:, 2:] = -8.0  # an easterly over the two eastern columns only
    H = apply_energy(G, FixedWing(), wind=(u, np.zeros((3, 4))))
    # (0,0)->(0,1): both cells calm; (0,1)->(0,2): the middle sees -4; (0,2)->(0,3): -8
    assert H.edges[(0, 0), (0, 1)]["time_s"] == pytest.approx(100.0 / V)
    assert H.edges[(0, 1), (0, 2)]["time_s"] == pytest.approx(100.0 / (V - 4.0))
    assert H.edges[(0, 2), (0, 3)]["time_s"] == pytest.approx(100.0 / (V - 8.0))
    assert H.edges[(0, 3), (0, 2)]["time_s"] == pytest.approx(100.0 / (V + 8.0))


def test_array_errors(G):
    with pytest.raises(CovplanInputError, match=r"shapes \(2, 2\) and \(3, 4\); both must have"):
        wind_field(G, (np.zeros((2, 2)), np.zeros((3, 4))))
    bad = np.zeros((3, 4))
    bad[1, 1] = np.nan
    with pytest.raises(CovplanInputError, match=r"hold NaN or infinite values"):
        wind_field(G, (bad, np.zeros((3, 4))))
    with pytest.raises(GraphSchemaError, match=r"arrays need a covplan grid"):
        wind_field(None, (np.zeros((3, 4)), np.zeros((3, 4))))


# --------------------------------------------------------------------------- callables
def test_callable_is_called_at_move_midpoints(G):
    seen = []

    def f(x, y):
        seen.append((np.asarray(x).copy(), np.asarray(y).copy()))
        return np.where(x > 150.0, -6.0, 0.0), 0.0

    H = apply_energy(G, FixedWing(), wind=f)
    assert len(seen) == 1  # one vectorised call for all the moves
    xs, _ys = seen[0]
    assert len(xs) == 2 * G.number_of_edges()
    # cells (0,0) at x=50 and (0,1) at x=150: middle 100, calm; (0,1)-(0,2): middle 200
    assert H.edges[(0, 0), (0, 1)]["time_s"] == pytest.approx(100.0 / V)
    assert H.edges[(0, 1), (0, 2)]["time_s"] == pytest.approx(100.0 / (V - 6.0))
    assert H.graph["wind"].kind == "function"
    assert "f" in H.graph["wind"].description


def test_callable_giving_nan_is_an_error(G):
    with pytest.raises(CovplanInputError, match=r"gives a value that is not finite"):
        apply_energy(G, FixedWing(), wind=lambda x, y: (x * np.nan, y))


def test_at_is_only_for_forecasts(G):
    with pytest.raises(CovplanInputError, match=r"at='2026-06-01' picks a time in a forecast"):
        wind_field(G, (5.0, 90.0), at="2026-06-01")
    with pytest.raises(CovplanInputError, match=r"already a WindField"):
        wind_field(G, WindField("constant", "calm"), at="2026-06-01")


# --------------------------------------------------------------------------- NetCDF forecasts
TIMES = np.array(["2026-06-01T00:00", "2026-06-01T06:00"], dtype="datetime64[ns]")


def _xy_forecast(G, path, u0=(-4.0, -12.0)):
    """A forecast on the grid's own x/y: a uniform easterly of u0[i] at TIMES[i]."""
    xs = np.array([0.0, 200.0, 400.0])
    ys = np.array([300.0, 0.0])
    u = np.stack([np.full((2, 3), a) for a in u0])
    ds = xr.Dataset(
        {"u10": (("time", "y", "x"), u), "v10": (("time", "y", "x"), np.zeros_like(u))},
        coords={"time": TIMES, "y": ys, "x": xs},
    )
    _to_netcdf(ds, path)
    return path


def test_forecast_interpolated_in_time(G, tmp_path):
    path = _xy_forecast(G, tmp_path / "wind.nc")
    H = apply_energy(G, FixedWing(), wind=path, at="2026-06-01T03:00")
    # half-way between -4 and -12: an easterly of 8 m/s
    assert H.edges[(0, 1), (0, 2)]["time_s"] == pytest.approx(100.0 / (V - 8.0))
    assert H.edges[(0, 2), (0, 1)]["time_s"] == pytest.approx(100.0 / (V + 8.0))
    w = H.graph["wind"]
    assert w.kind == "forecast"
    assert w.description == "forecast u10/v10 from wind.nc at 2026-06-01T03:00"
    at_start = apply_energy(G, FixedWing(), wind=str(path), at=np.datetime64("2026-06-01T00:00"))
    assert at_start.edges[(0, 1), (0, 2)]["time_s"] == pytest.approx(100.0 / (V - 4.0))
    hst = dt.timezone(dt.timedelta(hours=-10))
    w2 = wind_field(G, path, at=dt.datetime(2026, 5, 31, 17, 0, tzinfo=hst))  # 03:00 UTC
    assert w2.uv([100.0], [100.0])[0].tolist() == pytest.approx([-8.0])
    with pytest.raises(CovplanInputError, match=r"is outside the forecast wind\.nc's times"):
        wind_field(G, path, at=dt.datetime(2026, 6, 1, 1, 30, tzinfo=hst))  # 11:30 UTC


def test_forecast_time_errors(G, tmp_path):
    path = _xy_forecast(G, tmp_path / "wind.nc")
    with pytest.raises(CovplanInputError, match=r"has 2 times from 2026-06-01T00:00.* pick"):
        wind_field(G, path)
    with pytest.raises(CovplanInputError, match=r"at='2026-06-02' is outside the forecast"):
        wind_field(G, path, at="2026-06-02")
    with pytest.raises(CovplanInputError, match=r"at='noon' is not a time"):
        wind_field(G, path, at="noon")


def test_forecast_as_a_dataset_without_time(G):
    ds = xr.Dataset(
        {"u": (("y", "x"), np.full((2, 2), 3.0)), "v": (("y", "x"), np.full((2, 2), -3.0))},
        coords={"y": [0.0, 300.0], "x": [0.0, 400.0]},
    )
    w = wind_field(G, ds)
    assert w.uv([10.0], [10.0])[0].tolist() == [3.0] and w.params["at"] is None
    with pytest.raises(CovplanInputError, match=r"has no time axis"):
        wind_field(G, ds, at="2026-06-01")


def test_forecast_missing_variables_and_extra_dims(G):
    ds = xr.Dataset({"speed": (("y", "x"), np.ones((2, 2)))}, coords={"y": [0, 1], "x": [0, 1]})
    with pytest.raises(CovplanInputError, match=r"has no wind components \(u10/v10, u/v, U/V\)"):
        wind_field(G, ds)
    lev = xr.Dataset(
        {
            "u": (("level", "y", "x"), np.ones((2, 2, 2))),
            "v": (("level", "y", "x"), np.ones((2, 2, 2))),
        },
        coords={"level": [850, 500], "y": [0, 1], "x": [0, 1]},
    )
    with pytest.raises(CovplanInputError, match=r"dimensions \['level'\].*ds\.isel\(level=0\)"):
        wind_field(G, lev)


def test_lonlat_forecast_on_hawaii(tmp_path):
    """An ERA5-like file: longitude 0–360, latitude descending, 'valid_time'."""
    G = hawaii_grid(10_000)
    lon = np.arange(203.5, 206.01, 0.25)  # 156.5 W .. 154 W
    lat = np.arange(20.5, 18.74, -0.25)
    # u grows eastward: u = lon - 205 (m/s), v = 0
    u = np.broadcast_to(lon - 205.0, (1, len(lat), len(lon))).copy()
    ds = xr.Dataset(
        {
            "u10": (("valid_time", "latitude", "longitude"), u),
            "v10": (("valid_time", "latitude", "longitude"), np.zeros_like(u)),
        },
        coords={"valid_time": TIMES[:1], "latitude": lat, "longitude": lon},
    )
    path = tmp_path / "era5.nc"
    _to_netcdf(ds, path)
    w = wind_field(G, path)
    base = cell_at(G, *HILO_AIRPORT, crs="EPSG:4326")
    x, y = G.nodes[base]["x"], G.nodes[base]["y"]
    got_u, got_v = w.uv([x], [y])
    assert got_u[0] == pytest.approx(360.0 + HILO_AIRPORT[0] - 205.0, abs=0.06)
    assert got_v[0] == 0.0
    H = apply_energy(G, FixedWing(), wind=path)
    assert H.number_of_edges() == 2 * G.number_of_edges()


def test_lonlat_forecast_needs_a_crs(G):
    ds = xr.Dataset(
        {"u": (("lat", "lon"), np.ones((2, 2))), "v": (("lat", "lon"), np.ones((2, 2)))},
        coords={"lat": [19.0, 20.0], "lon": [-156.0, -155.0]},
    )
    with pytest.raises(GraphSchemaError, match=r"in longitude/latitude but the grid has no CRS"):
        wind_field(G, ds)


def test_unreadable_file(tmp_path, G):
    p = tmp_path / "bad.nc"
    p.write_text("not netcdf")
    with pytest.raises(CovplanInputError, match=r"cannot read the wind forecast"):
        wind_field(G, p)


# --------------------------------------------------------------------------- plots
def test_plot_wind_draws_a_quiver_to_scale():
    import matplotlib.pyplot as plt

    from covplan.plot import plot_wind

    G = grid_from_dims(10, 20, cell_size=100.0)
    H = apply_energy(G, FixedWing(), wind=(8.0, 70.0))
    fig, ax = plot_wind(H, arrows=10)
    (q,) = [c for c in ax.collections if c.get_gid() == "wind"]
    assert q.N == 5 * 10  # every 2nd cell of 10 x 20
    u0, v0 = wind_components(8.0, 70.0)
    assert np.allclose(q.U, u0) and np.allclose(q.V, v0)
    assert [a.get_gid() for a in ax.get_children()].count("wind-key") == 1
    assert ax.get_title() == "wind: 8 m/s from 70°"
    plt.close(fig)
    fig, ax = plot_wind(G, lambda x, y: (x * 0 + 1.0, y * 0), arrows=40, title="t")
    (q,) = [c for c in ax.collections if c.get_gid() == "wind"]
    assert G.number_of_nodes() == q.N and ax.get_title() == "t"
    plt.close(fig)


def test_plot_wind_needs_a_wind():
    from covplan.plot import plot_wind

    with pytest.raises(CovplanInputError, match=r"plot_wind: the graph carries no wind"):
        plot_wind(grid_from_dims(2, 2))


def test_plot_plan_shows_the_graph_wind():
    import matplotlib.pyplot as plt

    import covplan
    from covplan.plot import plot_plan

    G = covplan.set_importance(grid_from_dims(4, 4, cell_size=100.0), np.ones((4, 4)))
    H = apply_energy(G, FixedWing(), covplan.Battery(50.0), wind=(5.0, 90.0))
    plan = covplan.plan_coverage(H, (0, 0), 0.5, method="paper")
    fig, ax = plot_plan(H, plan, wind=True)
    assert "wind" in [c.get_gid() for c in ax.collections]
    plt.close(fig)
    with pytest.raises(CovplanInputError, match=r"plot_plan: the graph carries no wind"):
        plot_plan(G, covplan.plan_coverage(G, (0, 0), 2, method="paper"), wind=True)
