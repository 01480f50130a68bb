"""The aircraft and its battery: masses, airspeed and power in cruise.

* :class:`FixedWing` — level flight at airspeed ``V``: lift equals weight and
  thrust equals drag ``D = m g / (L/D)``, so the electrical power is
  ``P = m g V / (L/D) / η`` (the power required for level flight, e.g.
  J. D. Anderson, *Aircraft Performance and Design*, McGraw-Hill 1999, §5.4,
  divided by the propulsion efficiency ``η``);
* :class:`Multirotor` — momentum theory: the ideal hover power
  ``(m g)^{3/2} / sqrt(2 ρ A)`` over the rotors' disk area ``A``, divided by
  the figure of merit ``FM`` (J. G. Leishman, *Principles of Helicopter
  Aerodynamics*, 2nd ed., Cambridge 2006, §2.3–2.7), used as a conservative
  stand-in for the induced power in forward flight (which is lower than in
  hover at cruise speeds), plus the parasite power of the body
  ``½ ρ C_D A_f V³ / η``;
* :class:`Battery` — capacity, pack specific energy and the usable fraction
  (the rest is the reserve a pack must not be drained below).

The battery's mass is part of the mass the aircraft carries: see
:meth:`FixedWing.total_mass_kg`. The defaults describe a typical small
survey aircraft of each kind (a 3.5 kg electric fixed wing with an L/D of
12 cruising at 16 m/s; a 2.7 kg quadcopter with 15-inch rotors cruising at
10 m/s); override any of them.

Examples
--------
>>> uav = FixedWing()
>>> round(uav.power_w(uav.total_mass_kg(Battery(150.0))), 1)
98.1
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

from covplan._errors import CovplanInputError, InfeasibleError

__all__ = ["GRAVITY", "SEA_LEVEL_AIR_DENSITY", "Battery", "FixedWing", "Multirotor"]

#: Standard gravity, m/s².
GRAVITY = 9.80665
#: Air density of the ISA standard atmosphere at sea level, kg/m³.
SEA_LEVEL_AIR_DENSITY = 1.225


def _positive(owner: str, name: str, value: Any, *, maximum: float | None = None) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float):
        msg = f"{owner}: {name}={value!r} is not a number; pass a finite number > 0"
        raise CovplanInputError(msg)
    v = float(value)
    if not math.isfinite(v) or v <= 0 or (maximum is not None and v > maximum):
        top = f" and <= {maximum:g}" if maximum is not None else ""
        msg = f"{owner}: {name}={value!r} must be a finite number > 0{top}"
        raise CovplanInputError(msg)


def _non_negative(owner: str, name: str, value: Any) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float):
        msg = f"{owner}: {name}={value!r} is not a number; pass a finite number >= 0"
        raise CovplanInputError(msg)
    if not math.isfinite(float(value)) or float(value) < 0:
        msg = f"{owner}: {name}={value!r} must be a finite number >= 0"
        raise CovplanInputError(msg)


@dataclass(frozen=True)
class Battery:
    """A battery pack: what it stores, what it weighs, what may be used.

    Parameters
    ----------
    capacity_wh
        Nominal energy of the pack, Wh.
    specific_energy_wh_per_kg
        Energy per kilogram of pack (150 Wh/kg: a lithium-polymer pack with
        its casing and wiring; lithium-ion cells reach 200–250).
    usable_fraction
        The share of the capacity a flight may use (0.8: land with 20 % left,
        the usual rule to spare the pack and keep a margin).

    Examples
    --------
    >>> b = Battery(300.0)
    >>> b.mass_kg, b.usable_wh
    (2.0, 240.0)
    """

    capacity_wh: float
    specific_energy_wh_per_kg: float = 150.0
    usable_fraction: float = 0.8

    def __post_init__(self) -> None:
        _positive("Battery", "capacity_wh", self.capacity_wh)
        _positive("Battery", "specific_energy_wh_per_kg", self.specific_energy_wh_per_kg)
        _positive("Battery", "usable_fraction", self.usable_fraction, maximum=1.0)

    @property
    def mass_kg(self) -> float:
        """Mass of the pack, kg: capacity over specific energy.

        Examples
        --------
        >>> Battery(75.0, specific_energy_wh_per_kg=250.0).mass_kg
        0.3
        """
        return float(self.capacity_wh) / float(self.specific_energy_wh_per_kg)

    @property
    def usable_wh(self) -> float:
        """Energy a flight may use, Wh (the planners' battery after ``apply_energy``).

        Examples
        --------
        >>> Battery(100.0, usable_fraction=0.9).usable_wh
        90.0
        """
        return float(self.capacity_wh) * float(self.usable_fraction)


class _Aircraft:
    """What both kinds share: masses, the take-off check, time and energy."""

    kind: ClassVar[str]
    airframe_kg: float
    payload_kg: float
    airspeed_ms: float
    max_takeoff_kg: float

    def _check(self) -> None:
        owner = type(self).__name__
        for name, value in vars(self).items():
            if name == "payload_kg":
                _non_negative(owner, name, value)
            else:
                _positive(owner, name, value)

    def power_w(self, total_mass_kg: float) -> float:  # pragma: no cover - overridden
        raise NotImplementedError

    def total_mass_kg(self, battery: Battery | None = None) -> float:
        """Airframe, payload and battery, kg (no battery: the first two only).

        Parameters
        ----------
        battery
            The battery carried, or None.

        Returns
        -------
        float
            The total mass, kg.

        Examples
        --------
        >>> FixedWing().total_mass_kg(Battery(150.0))
        4.5
        """
        m = float(self.airframe_kg) + float(self.payload_kg)
        return m + (battery.mass_kg if battery is not None else 0.0)

    def check_takeoff(self, battery: Battery | None = None) -> float:
        """Check that the aircraft with ``battery`` can take off.

        Parameters
        ----------
        battery
            The battery carried, or None (airframe and payload only).

        Returns
        -------
        float
            The total mass, kg, when it is at most ``max_takeoff_kg``.

        Raises
        ------
        InfeasibleError
            The total mass is above ``max_takeoff_kg``; the message names the
            masses, the limit and the largest battery that would fly.

        Examples
        --------
        >>> Multirotor().check_takeoff(Battery(4_000.0))
        Traceback (most recent call last):
        ...
        covplan._errors.InfeasibleError: the total mass 29.4 kg (airframe 2.2 kg ...
        """
        total = self.total_mass_kg(battery)
        limit = float(self.max_takeoff_kg)
        if total <= limit:
            return total
        name = type(self).__name__
        parts = f"airframe {self.airframe_kg:g} kg + payload {self.payload_kg:g} kg"
        if battery is None:
            msg = (
                f"the total mass {total:.3g} kg ({parts}) is above the {name}'s "
                f"max_takeoff_kg={limit:g}; lighten the payload or raise max_takeoff_kg"
            )
            raise InfeasibleError(msg)
        room = limit - float(self.airframe_kg) - float(self.payload_kg)
        fix = (
            f"use a battery of at most {room * battery.specific_energy_wh_per_kg:.0f} Wh "
            f"at {battery.specific_energy_wh_per_kg:g} Wh/kg, a lighter payload, or a UAV "
            "with a higher max_takeoff_kg"
            if room > 0
            else "the airframe and payload alone reach it: lighten the payload"
        )
        msg = (
            f"the total mass {total:.3g} kg ({parts} + battery {battery.mass_kg:.3g} kg "
            f"for {battery.capacity_wh:g} Wh) is above the {name}'s max_takeoff_kg={limit:g}; "
            f"{fix}"
        )
        raise InfeasibleError(msg)

    def endurance_s(self, battery: Battery) -> float:
        """Return the seconds of cruise in still air on the battery's usable energy.

        Parameters
        ----------
        battery
            The battery carried.

        Returns
        -------
        float
            The endurance, s.

        Raises
        ------
        InfeasibleError
            The aircraft with ``battery`` is above ``max_takeoff_kg``.

        Examples
        --------
        >>> round(FixedWing().endurance_s(Battery(150.0)) / 60)
        73
        """
        p = self.power_w(self.check_takeoff(battery))
        return battery.usable_wh * 3600.0 / p

    def _mass(self, total_mass_kg: Any) -> float:
        _positive(type(self).__name__ + ".power_w", "total_mass_kg", total_mass_kg)
        return float(total_mass_kg)


@dataclass(frozen=True)
class FixedWing(_Aircraft):
    """An electric fixed-wing UAV in level cruise.

    Parameters
    ----------
    airframe_kg
        Empty mass with motor, avionics and wiring, without battery or
        payload, kg.
    payload_kg
        Camera or sensor, kg.
    airspeed_ms
        Cruise airspeed held on every move, m/s.
    max_takeoff_kg
        Maximum take-off mass, kg.
    lift_to_drag
        Lift-to-drag ratio ``L/D`` in cruise.
    efficiency
        Propulsion efficiency ``η`` from battery to thrust power (propeller ×
        motor × speed controller).

    Examples
    --------
    >>> uav = FixedWing()
    >>> round(uav.power_w(3.5), 2)  # 3.5 * 9.80665 * 16 / 12 / 0.6
    76.27
    """

    kind: ClassVar[str] = "fixed-wing"

    airframe_kg: float = 3.0
    payload_kg: float = 0.5
    airspeed_ms: float = 16.0
    max_takeoff_kg: float = 6.5
    lift_to_drag: float = 12.0
    efficiency: float = 0.6

    def __post_init__(self) -> None:
        self._check()
        _positive("FixedWing", "efficiency", self.efficiency, maximum=1.0)

    def power_w(self, total_mass_kg: float) -> float:
        """Electrical power in level cruise, W: ``m g V / (L/D) / η``.

        Parameters
        ----------
        total_mass_kg
            The mass flown, kg (:meth:`total_mass_kg`).

        Returns
        -------
        float
            The power drawn from the battery, W.

        Raises
        ------
        CovplanInputError
            ``total_mass_kg`` not a finite number > 0.

        Examples
        --------
        >>> FixedWing(lift_to_drag=10.0, efficiency=0.5, airspeed_ms=20.0).power_w(5.0)
        196.133
        """
        m = self._mass(total_mass_kg)
        v, ld, eta = float(self.airspeed_ms), float(self.lift_to_drag), float(self.efficiency)
        return m * GRAVITY * v / ld / eta


@dataclass(frozen=True)
class Multirotor(_Aircraft):
    """An electric multirotor UAV in forward cruise.

    Parameters
    ----------
    airframe_kg, payload_kg, airspeed_ms, max_takeoff_kg
        As for :class:`FixedWing`.
    rotors
        Number of rotors.
    rotor_diameter_m
        Diameter of one rotor, m (0.38 m: 15-inch propellers).
    figure_of_merit
        Hover figure of merit ``FM`` of the rotors with their motors and
        speed controllers: ideal induced power over electrical power.
    drag_coefficient, frontal_area_m2
        ``C_D`` and the frontal area ``A_f`` of the body, m².
    efficiency
        Efficiency ``η`` with which the rotors turn electrical power into the
        power that overcomes the body's drag.
    air_density_kg_m3
        Air density ``ρ`` (1.225, sea level; about 0.82 at 4 000 m, the
        summits of Mauna Loa and Mauna Kea).

    Raises
    ------
    CovplanInputError
        A mass, speed, size or coefficient that is not a finite number > 0,
        ``rotors`` not a whole number >= 1, ``figure_of_merit`` or
        ``efficiency`` above 1.

    Examples
    --------
    >>> uav = Multirotor()
    >>> round(uav.power_w(3.0), 1)
    296.0
    """

    kind: ClassVar[str] = "multirotor"

    airframe_kg: float = 2.2
    payload_kg: float = 0.5
    airspeed_ms: float = 10.0
    max_takeoff_kg: float = 6.0
    rotors: int = 4
    rotor_diameter_m: float = 0.38
    figure_of_merit: float = 0.6
    drag_coefficient: float = 1.0
    frontal_area_m2: float = 0.05
    efficiency: float = 0.7
    air_density_kg_m3: float = SEA_LEVEL_AIR_DENSITY

    def __post_init__(self) -> None:
        self._check()
        if not isinstance(self.rotors, int) or isinstance(self.rotors, bool):
            msg = f"Multirotor: rotors={self.rotors!r} must be a whole number >= 1, e.g. 4"
            raise CovplanInputError(msg)
        _positive("Multirotor", "figure_of_merit", self.figure_of_merit, maximum=1.0)
        _positive("Multirotor", "efficiency", self.efficiency, maximum=1.0)

    @property
    def disk_area_m2(self) -> float:
        """Total disk area ``A`` of the rotors, m².

        Examples
        --------
        >>> round(Multirotor(rotors=1, rotor_diameter_m=2.0).disk_area_m2, 4)
        3.1416
        """
        return self.rotors * math.pi * (float(self.rotor_diameter_m) / 2.0) ** 2

    def power_w(self, total_mass_kg: float) -> float:
        """Electrical power in cruise, W: hover induced plus body parasite power.

        ``(m g)^{3/2} / (FM · sqrt(2 ρ A)) + ½ ρ C_D A_f V³ / η``.

        Parameters
        ----------
        total_mass_kg
            The mass flown, kg (:meth:`total_mass_kg`).

        Returns
        -------
        float
            The power drawn from the battery, W.

        Raises
        ------
        CovplanInputError
            ``total_mass_kg`` not a finite number > 0.

        Examples
        --------
        >>> uav = Multirotor(rotors=1, rotor_diameter_m=2 / 3.141592653589793 ** 0.5,
        ...                  figure_of_merit=1.0, air_density_kg_m3=0.5, drag_coefficient=1.0,
        ...                  frontal_area_m2=0.1, efficiency=1.0, airspeed_ms=10.0)
        >>> round(uav.power_w(1 / 9.80665), 6)  # 1 / sqrt(2 * 0.5 * 1) + 0.5 * 0.5 * 0.1 * 1000
        26.0
        """
        m = self._mass(total_mass_kg)
        rho = float(self.air_density_kg_m3)
        induced = (m * GRAVITY) ** 1.5 / (
            float(self.figure_of_merit) * math.sqrt(2.0 * rho * self.disk_area_m2)
        )
        parasite = (
            0.5
            * rho
            * float(self.drag_coefficient)
            * float(self.frontal_area_m2)
            * float(self.airspeed_ms) ** 3
            / float(self.efficiency)
        )
        return induced + parasite
