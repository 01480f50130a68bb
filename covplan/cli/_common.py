"""Options shared by ``covplan demo`` and ``covplan plan``: the aircraft, the wind, the battery."""

from __future__ import annotations

import argparse
import math
from typing import Any

__all__ = ["add_energy_arguments", "energy_rows", "method_label", "parse_lonlat", "parse_wind"]


def method_label(info: dict[str, Any]) -> str:
    """``auto (optimal)`` when ``auto`` chose a method, else the method.

    Examples
    --------
    >>> method_label({"method": "auto", "method_used": "optimal"})
    'auto (optimal)'
    """
    if info["method_used"] != info["method"]:
        return f"{info['method']} ({info['method_used']})"
    return str(info["method"])


def _pair(text: str, what: str, example: str) -> tuple[float, float]:
    parts = text.split(",")
    try:
        a, b = (float(p) for p in parts)
    except ValueError:
        msg = f"{text!r} is not {what}: two numbers separated by a comma, e.g. {example}"
        raise argparse.ArgumentTypeError(msg) from None
    if not (math.isfinite(a) and math.isfinite(b)):
        msg = f"{text!r}: {what} must be finite numbers, e.g. {example}"
        raise argparse.ArgumentTypeError(msg)
    return a, b


def parse_wind(text: str) -> tuple[float, float]:
    """``SPEED,FROM`` (m/s, degrees clockwise from north the wind blows from).

    Examples
    --------
    >>> parse_wind("8,70")
    (8.0, 70.0)
    """
    speed, from_deg = _pair(text, "SPEED,FROM", "8,70 (8 m/s from the east-north-east)")
    if speed < 0:
        msg = f"{text!r}: the wind speed {speed:g} m/s must be >= 0, e.g. 8,70"
        raise argparse.ArgumentTypeError(msg)
    if not 0 <= from_deg <= 360:
        msg = f"{text!r}: the direction {from_deg:g} must be in [0, 360] degrees from north"
        raise argparse.ArgumentTypeError(msg)
    return speed, from_deg


def parse_lonlat(text: str) -> tuple[float, float]:
    """``LON,LAT`` in degrees (WGS 84).

    Examples
    --------
    >>> parse_lonlat("-156.43,20.89")
    (-156.43, 20.89)
    """
    lon, lat = _pair(text, "LON,LAT", "-156.43,20.89")
    if not (-180 <= lon <= 180 and -90 <= lat <= 90):
        msg = (
            f"{text!r}: longitude {lon:g} must be in [-180, 180] and latitude {lat:g} in "
            "[-90, 90] (LON first, then LAT)"
        )
        raise argparse.ArgumentTypeError(msg)
    return lon, lat


def add_energy_arguments(parser: argparse.ArgumentParser, *, battery: bool) -> None:
    """Add ``--uav`` and ``--wind`` (and with ``battery``, ``--battery KM | --battery-wh WH``).

    Examples
    --------
    >>> p = argparse.ArgumentParser()
    >>> add_energy_arguments(p, battery=True)
    >>> a = p.parse_args(["--battery-wh", "150", "--wind", "8,70"])
    >>> a.battery, a.battery_wh, a.wind, a.uav
    (None, 150.0, (8.0, 70.0), None)
    """
    if battery:
        group = parser.add_mutually_exclusive_group(required=True)
        group.add_argument(
            "--battery",
            type=float,
            metavar="KM",
            help=(
                "battery as a flight range in km: range / cell size moves, or with --uav/--wind "
                "the energy to fly that range in still air"
            ),
        )
        group.add_argument(
            "--battery-wh",
            type=float,
            metavar="WH",
            help=(
                "battery capacity in Wh: covplan.Battery(WH), its mass carried, "
                "its usable fraction (0.8) planned with; moves cost Wh (fixed-wing unless --uav)"
            ),
        )
    parser.add_argument(
        "--uav",
        default=None,
        metavar="KIND|FILE.toml",
        help=(
            "the aircraft: fixed-wing, multirotor, or a TOML file with kind = ... and its "
            "fields; moves then cost watt-hours"
        ),
    )
    parser.add_argument(
        "--wind",
        type=parse_wind,
        default=None,
        metavar="SPEED,FROM",
        help="a constant wind: m/s and the direction it blows from, degrees (e.g. 8,70)",
    )


def energy_rows(info: dict[str, Any]) -> list[tuple[str, str]]:
    """Summary rows for the battery, and in Wh the aircraft, wind, energy and flight time.

    Examples
    --------
    >>> energy_rows({"energy_unit": "moves", "battery_km": 150, "battery": 60.0,
    ...              "metrics": {"energy": 58.0, "time_s": 0.0}})
    [('battery', '150 km = 60 moves')]
    """
    m = info["metrics"]
    if info["energy_unit"] == "moves":
        return [("battery", f"{info['battery_km']:g} km = {info['battery']:g} moves")]
    uav = info["uav"]
    wind = info.get("wind")
    if wind is None:
        wind_text = "still air"
    elif "speed_ms" in wind:
        wind_text = f"{wind['speed_ms']:g} m/s from {wind['from_deg']:g}°"
    else:
        wind_text = str(wind.get("source"))
    if "battery_wh" in info:
        battery = f"{info['battery_wh']:g} Wh ({info['usable_wh']:.1f} Wh usable)"
    else:
        battery = f"{info['battery_km']:g} km in still air = {info['battery']:.1f} Wh"
    return [
        ("aircraft", f"{uav['kind']}, {uav['airspeed_ms']:g} m/s cruise"),
        ("wind", wind_text),
        ("battery", battery),
        ("energy", f"{m['energy']:.1f} Wh"),
        ("flight time", f"{m['time_s'] / 60:.1f} min"),
    ]
