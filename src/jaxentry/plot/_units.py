"""Unit words for axis labels, from the planet's unit system (SI or ft-slug-s).

A :class:`~jaxentry.Planet` says its unit system through ``standard_gravity``, the
standard Earth gravity written in its units: 9.80665 (m/s^2) for SI, 32.174 (ft/s^2) for
the paper's ft-slug-s presets. Every figure of :mod:`jaxentry.plot` labels its axes in
words of that system ("km", "km/s", "W/cm²"; "1000 ft", "ft/s", "BTU/(ft²·s)").
"""

from __future__ import annotations

import dataclasses
import math
import re

import jax
import numpy as np

from ..models._planet import Planet
from ..models._planets import EARTH, EARTH_1963, MARS, TITAN, VENUS

__all__ = [
    "Units",
    "SI",
    "FT_SLUG_S",
    "FT_SLUG_S_BTU",
    "units_of",
    "quantity",
    "planet_name",
    "length_words",
]

#: ft.lbf per BTU (International Table BTU): ft-slug-s power per area -> BTU/(ft² s).
_FT_LBF_PER_BTU = 778.169262
_FT_PER_NMI = 1852.0 / 0.3048


@dataclasses.dataclass(frozen=True)
class Units:
    """Display units of one unit system: for each kind of quantity, a word and the factor
    from the user's units to the displayed ones (displayed = value * factor).

    Attributes:
        system: ``"SI"`` or ``"ft-slug-s"``.
        length: the user's length unit ("m", "ft"), for values shown as given.
        mass: the user's mass unit ("kg", "slug").
        altitude: ``(word, factor)``; so are ``speed``, ``speed_error``, ``downrange``,
            ``time``, ``heat_rate``, ``heat_load``, ``energy``, ``ballistic`` and
            ``pressure``.
    """

    system: str
    length: str
    mass: str
    altitude: tuple[str, float]
    speed: tuple[str, float]
    speed_error: tuple[str, float]
    downrange: tuple[str, float]
    time: tuple[str, float]
    heat_rate: tuple[str, float]
    heat_load: tuple[str, float]
    energy: tuple[str, float]
    ballistic: tuple[str, float]
    pressure: tuple[str, float]

    def with_heat(self, rate: tuple[str, float], load: tuple[str, float] | None = None) -> Units:
        """These units with the heat rate (and the heat load) shown as ``(word, factor)``:
        for a heating model whose output is not power per area in the user's units, e.g.
        Betts' Shuttle rate, printed in BTU/(ft²·s) in ft-slug-s problems
        (``FT_SLUG_S.with_heat(("BTU/(ft²·s)", 1.0), ("BTU/ft²", 1.0))``, which is
        :data:`FT_SLUG_S_BTU`); pass it as a figure's ``units=``."""
        return dataclasses.replace(
            self, heat_rate=rate, heat_load=self.heat_load if load is None else load
        )


#: SI (m, kg, s), shown as km, km/s, W/cm², kJ/cm².
SI = Units(
    system="SI",
    length="m",
    mass="kg",
    altitude=("km", 1e-3),
    speed=("km/s", 1e-3),
    speed_error=("m/s", 1.0),
    downrange=("km", 1e-3),
    time=("s", 1.0),
    heat_rate=("W/cm²", 1e-4),
    heat_load=("kJ/cm²", 1e-7),
    energy=("km²/s²", 1e-6),
    ballistic=("kg/m²", 1.0),
    pressure=("kPa", 1e-3),
)

#: ft-slug-s (the paper's units), shown as 1000 ft, ft/s, BTU/(ft²·s), BTU/ft².
FT_SLUG_S = Units(
    system="ft-slug-s",
    length="ft",
    mass="slug",
    altitude=("1000 ft", 1e-3),
    speed=("ft/s", 1.0),
    speed_error=("ft/s", 1.0),
    downrange=("nmi", 1.0 / _FT_PER_NMI),
    time=("s", 1.0),
    heat_rate=("BTU/(ft²·s)", 1.0 / _FT_LBF_PER_BTU),
    heat_load=("BTU/ft²", 1.0 / _FT_LBF_PER_BTU),
    energy=("ft²/s²", 1.0),
    ballistic=("slug/ft²", 1.0),
    pressure=("lbf/ft²", 1.0),
)

#: ft-slug-s with the heat rate and load shown as given, for a heating model that returns
#: BTU/(ft²·s) (Betts' Shuttle rate, :func:`jaxentry.problems.shuttle_heat_rate`)
#: rather than ft-slug-s power per area: a figure's ``units=``.
FT_SLUG_S_BTU = FT_SLUG_S.with_heat(("BTU/(ft²·s)", 1.0), ("BTU/ft²", 1.0))

_SYSTEMS = {"si": SI, "ft-slug-s": FT_SLUG_S, "ft": FT_SLUG_S, "imperial": FT_SLUG_S}
_G0 = ((9.80665, SI), (32.174049, FT_SLUG_S))


def units_of(planet: Planet | None = None, units: str | Units | None = None) -> Units:
    """The display units of ``planet``'s unit system, or of ``units`` if given.

    Arguments:
        planet: a :class:`~jaxentry.Planet`; its ``standard_gravity`` (9.80665 for SI,
            32.174 for ft-slug-s) tells the system. None: SI, unless ``units`` is given.
        units: ``"SI"``, ``"ft-slug-s"`` (also ``"imperial"``) or a :class:`Units`; wins
            over ``planet``.

    Raises:
        ValueError: for an unknown ``units`` name, or a planet whose standard gravity is
            neither system's (pass ``units=`` then).
    """
    if isinstance(units, Units):
        return units
    if units is not None:
        try:
            return _SYSTEMS[str(units).lower()]
        except KeyError:
            raise ValueError(f"units must be 'SI' or 'ft-slug-s'; got {units!r}") from None
    if planet is None:
        return SI
    g0 = np.asarray(planet.standard_gravity, dtype=float)
    if g0.ndim == 0:
        for value, system in _G0:
            if math.isclose(float(g0), value, rel_tol=1e-3):
                return system
    raise ValueError(
        f"cannot tell the unit system of a planet with standard_gravity {g0}: pass "
        "units='SI' or units='ft-slug-s'"
    )


_PRESETS = (
    ("Earth", EARTH),
    ("Earth (1963, ft-slug-s)", EARTH_1963),
    ("Mars", MARS),
    ("Venus", VENUS),
    ("Titan", TITAN),
)


def planet_name(planet: Planet, units: Units | None = None) -> str:
    """The preset's name ("Earth", "Mars", ...), or "planet of radius R" for another."""
    u = units_of(planet) if units is None else units
    try:
        r, mu = float(planet.radius), float(planet.mu)
    except (TypeError, ValueError):  # a batch of planets
        return "planets (a batch)"
    for name, preset in _PRESETS:
        if math.isclose(r, float(preset.radius)) and math.isclose(mu, float(preset.mu)):
            same = _same(preset.atmosphere, planet.atmosphere)
            return name if same else f"{name} (another atmosphere)"
    return f"planet of radius {length_words(r, u)}"


def length_words(value: float, units: Units) -> str:
    """A length in words: "120 km" (SI), "200,000 ft" (ft-slug-s)."""
    x, word = (value / 1e3, "km") if units.system == "SI" else (value, "ft")
    text = f"{x:,.0f}" if float(x).is_integer() and abs(x) < 1e15 else f"{x:,.4g}"
    return f"{text} {word}"


def _same(a, b) -> bool:
    """Same type and the same leaves (to a relative 1e-12)."""
    la, ta = jax.tree_util.tree_flatten(a)
    lb, tb = jax.tree_util.tree_flatten(b)
    if ta != tb:
        return False
    return all(
        np.shape(x) == np.shape(y) and np.allclose(x, y, rtol=1e-12, atol=0.0)
        for x, y in zip(la, lb, strict=True)
    )


_AT = re.compile(r"^(speed|angle)@([-+0-9.eE]+)$")


def quantity(name: str, units: Units) -> tuple[str, float]:
    """``(axis label with units, factor)`` for a :class:`~jaxentry.Metrics` field or a
    Monte Carlo output name (``"speed@H"``, ``"angle@H"``); angles are shown in degrees.

    An unknown name is labelled by itself with factor 1.
    """
    alt, spd, t = units.altitude, units.speed, units.time
    deg = ("deg", 180.0 / math.pi)
    table = {
        "peak_load_factor": ("peak load factor", ("g", 1.0)),
        "peak_load_altitude": ("altitude at peak load", alt),
        "peak_load_speed": ("speed at peak load", spd),
        "peak_load_time": ("time of peak load", t),
        "peak_heat_rate": ("peak heat rate", units.heat_rate),
        "peak_heat_rate_altitude": ("altitude at peak heat rate", alt),
        "peak_heat_rate_speed": ("speed at peak heat rate", spd),
        "peak_heat_rate_time": ("time of peak heat rate", t),
        "heat_load": ("heat load", units.heat_load),
        "peak_dynamic_pressure": ("peak dynamic pressure", units.pressure),
        "peak_dynamic_pressure_altitude": ("altitude at peak dynamic pressure", alt),
        "peak_dynamic_pressure_speed": ("speed at peak dynamic pressure", spd),
        "peak_dynamic_pressure_time": ("time of peak dynamic pressure", t),
        "peak_stagnation_pressure": ("peak stagnation pressure", units.pressure),
        "min_altitude": ("lowest altitude", alt),
        "min_altitude_speed": ("speed at the lowest altitude", spd),
        "downrange": ("downrange", units.downrange),
        "time_of_flight": ("time of flight", t),
        "final_altitude": ("final altitude", alt),
        "final_speed": ("final speed", spd),
        "final_flight_path_angle": ("final flight-path angle", deg),
        "capture_margin": ("capture margin", alt),
        "exit_apoapsis_altitude": ("exit apoapsis altitude", alt),
        "exit_periapsis_altitude": ("exit periapsis altitude", alt),
        "exit_energy": ("exit specific energy", units.energy),
        # the 3-DOF model's (Metrics3D)
        "crossrange": ("crossrange", units.downrange),
        "final_longitude": ("final longitude", deg),
        "final_latitude": ("final latitude", deg),
        "final_heading": ("final heading", deg),
        # a guided flight's end (GuidedFlight) and an aerocapture's burns
        "range_error": ("range error (short of the target > 0)", units.downrange),
        "crossrange_error": ("crossrange error (target to the right > 0)", units.downrange),
        "miss_distance": ("miss distance", units.downrange),
        "final_time": ("time of flight", t),
        "reversals": ("bank reversals", ("count", 1.0)),
        "delta_v": ("capture delta-v", units.speed_error),
        "periapsis_raise": ("periapsis-raise burn", units.speed_error),
        "apoapsis_correction": ("apoapsis-correction burn", units.speed_error),
    }
    if name in table:
        text, (word, scale) = table[name]
        return f"{text} [{word}]", scale
    m = _AT.match(name)
    if m is not None:
        where = length_words(float(m.group(2)), units)
        if m.group(1) == "speed":
            return f"speed at {where} [{spd[0]}]", spd[1]
        return f"flight-path angle at {where} [deg]", deg[1]
    return name, 1.0
