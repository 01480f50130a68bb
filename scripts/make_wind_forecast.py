"""Write a tiny synthetic wind forecast over the Island of Hawaiʻi (NetCDF, no network).

The batch example ``scenarios/hawaii_departures.toml`` reads the wind of each
departure time from ``scenarios/hawaii_forecast.nc``; this script writes it.
It is **synthetic**: a trade wind from 70° whose speed follows a made-up day,
calm at dawn and strongest in the afternoon (3, 5, 9, 11, 8, 5 m/s at 03:00,
06:00, ..., 18:00 UTC of 15 December 2026), the same everywhere on a 4 × 4
lon/lat grid around the island, as ``u10``/``v10`` with ``time``,
``latitude`` and ``longitude`` like a weather model's file. It is only there
to show a departure-time axis, not to forecast anything.

Run: ``python scripts/make_wind_forecast.py [OUT.nc]`` (default
``scenarios/hawaii_forecast.nc``); needs ``xarray`` and ``h5netcdf`` (the
``wind`` extra). The output is the same on every run.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
#: The forecast's times (UTC) and the trade wind's speed at each, m/s.
TIMES = np.array([f"2026-12-15T{h:02d}:00" for h in (3, 6, 9, 12, 15, 18)], dtype="datetime64[ns]")
SPEEDS = np.array([3.0, 5.0, 9.0, 11.0, 8.0, 5.0])
#: The direction the wind blows from, degrees clockwise from north.
FROM_DEG = 70.0


def write_forecast(path: str | Path) -> Path:
    """Write the forecast to ``path`` and return it."""
    import xarray as xr

    lon = np.linspace(-156.2, -154.7, 4)
    lat = np.linspace(20.4, 18.8, 4)
    rad = np.deg2rad(FROM_DEG)
    # the air moves *to* FROM_DEG + 180: u = -s sin(from), v = -s cos(from)
    u = -SPEEDS[:, None, None] * np.sin(rad) * np.ones((1, lat.size, lon.size))
    v = -SPEEDS[:, None, None] * np.cos(rad) * np.ones((1, lat.size, lon.size))
    ds = xr.Dataset(
        {
            "u10": (("time", "latitude", "longitude"), u, {"units": "m s-1"}),
            "v10": (("time", "latitude", "longitude"), v, {"units": "m s-1"}),
        },
        coords={"time": TIMES, "latitude": lat, "longitude": lon},
        attrs={"title": "synthetic trade wind over Hawaii (covplan example, not a forecast)"},
    )
    out = Path(path)
    ds.to_netcdf(out, engine="h5netcdf")
    return out


if __name__ == "__main__":
    target = sys.argv[1] if len(sys.argv) > 1 else ROOT / "scenarios" / "hawaii_forecast.nc"
    print(write_forecast(target))
