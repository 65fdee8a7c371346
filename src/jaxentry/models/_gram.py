"""Mars, Venus and Titan mean atmospheres from NASA's Global Reference Atmospheric Models.

:func:`mars_gram`, :func:`venus_gram` and :func:`titan_gram` build a
:class:`~jaxentry.atmosphere.Tabulated` with temperatures from the mean profiles of
Mars-GRAM 2010, Venus-GRAM 2005 and Titan-GRAM, shipped as ``jaxentry/data/*_gram.csv``
(provenance in each file's header), each read once.
"""

from __future__ import annotations

import functools

import jax
import numpy as np

from ._atmosphere import Tabulated
from ._us76 import read_data_table

__all__ = ["mars_gram", "venus_gram", "titan_gram"]


@functools.cache
def gram_table(body: str) -> dict[str, np.ndarray]:
    """The shipped GRAM mean profile of ``body`` (``"mars"``, ``"venus"`` or ``"titan"``),
    read once: ``altitude`` [m], ``temperature`` [K], ``pressure`` [Pa], ``density``
    [kg/m^3], ``speed_of_sound`` [m/s] (GRAM's own columns; read-only numpy arrays)."""
    if body not in ("mars", "venus", "titan"):
        raise ValueError(f"body must be 'mars', 'venus' or 'titan'; got {body!r}")
    return read_data_table(f"{body}_gram.csv")


def gas_properties(body: str) -> tuple[float, float]:
    """The constant gas constant [J/(kg K)] and ratio of specific heats that the GRAM
    model of ``body`` uses for its speed of sound: ``p / (rho T)`` at the table's lowest
    altitude, and the median of ``a^2 rho / p`` over the table (GRAM's gamma is constant
    to 1e-4: 1.30 for Mars, 1.289 for Venus, 1.40 for Titan)."""
    t = gram_table(body)
    gas = float(t["pressure"][0] / (t["density"][0] * t["temperature"][0]))
    gamma = float(np.median(t["speed_of_sound"] ** 2 * t["density"] / t["pressure"]))
    return gas, gamma


@functools.cache
def _gram_model(body: str) -> Tabulated:
    t = gram_table(body)
    gas, gamma = gas_properties(body)
    with jax.ensure_compile_time_eval():  # concrete arrays even if first called under jit
        return Tabulated(
            t["altitude"],
            t["density"],
            t["temperature"],
            gas_constant=gas,
            heat_capacity_ratio=gamma,
        )


def mars_gram() -> Tabulated:
    """The Mars-GRAM 2010 mean atmosphere of Mars, 0 to 125 km every 1 km.

    A :class:`Tabulated` with temperatures (SI: ``density`` in kg/m^3, ``temperature`` in
    K, ``speed_of_sound`` in m/s of an altitude in metres), built from the profile shipped
    as ``jaxentry/data/mars_gram.csv`` (read once; its header gives the source and the
    file it was copied from). Density is a natural cubic spline in log-density through
    the nodes, temperature a monotone cubic; outside the table density continues
    exponentially with the end scale height and temperature is held at its end value.
    Heights are GRAM's, read as heights above the planet's radius.

    The speed of sound is ``sqrt(gamma R T)`` with GRAM's constant ``gamma = 1.300`` and the
    table's ``R = p / (rho T)`` at the ground, 188.92 J/(kg K), held constant: GRAM's own
    speed of sound agrees to 0.2 % below 60 km and 3.3 % up to 125 km
    (``tests/test_gram.py``); higher up the mean molar mass falls, where Mach numbers are
    hypersonic anyway.

    :data:`jaxentry.planets.MARS`'s exponential (0.020 kg/m^3 and 11.1 km, the fact sheet's
    surface values) is 1.5 times this density at the ground, 5 times at 60 km and 32 times
    at 100 km; :data:`jaxentry.planets.MARS_GRAM` is ``MARS`` with this model.
    """
    return _gram_model("mars")


def venus_gram() -> Tabulated:
    """The Venus-GRAM 2005 mean atmosphere of Venus (VIRA below 100 km), 0 to 250 km.

    A :class:`Tabulated` with temperatures (SI: ``density`` in kg/m^3, ``temperature`` in
    K, ``speed_of_sound`` in m/s of an altitude in metres), built from the profile shipped
    as ``jaxentry/data/venus_gram.csv`` (read once; its header gives the source and the
    file it was copied from). Density is a natural cubic spline in log-density through
    the nodes, temperature a monotone cubic; outside the table density continues
    exponentially with the end scale height and temperature is held at its end value.
    Heights are GRAM's, read as heights above the planet's radius.

    The speed of sound is ``sqrt(gamma R T)`` with GRAM's constant ``gamma = 1.289`` and the
    table's ``R = p / (rho T)`` at the ground, 193.30 J/(kg K), held constant: GRAM's own
    speed of sound agrees to 0.9 % below 100 km (up to 81 % above 100 km, where hydrogen and
    helium take over) (``tests/test_gram.py``); higher up the mean molar mass falls, where
    Mach numbers are hypersonic anyway.

    Every 1 km. :data:`jaxentry.planets.VENUS_GRAM` is :data:`jaxentry.planets.VENUS`
    with this model.
    """
    return _gram_model("venus")


def titan_gram() -> Tabulated:
    """The Titan-GRAM mean (recommended) atmosphere of Titan, 0 to 2200 km.

    A :class:`Tabulated` with temperatures (SI: ``density`` in kg/m^3, ``temperature`` in
    K, ``speed_of_sound`` in m/s of an altitude in metres), built from the profile shipped
    as ``jaxentry/data/titan_gram.csv`` (read once; its header gives the source and the
    file it was copied from). Density is a natural cubic spline in log-density through
    the nodes, temperature a monotone cubic; outside the table density continues
    exponentially with the end scale height and temperature is held at its end value.
    Heights are GRAM's, read as heights above the planet's radius.

    The speed of sound is ``sqrt(gamma R T)`` with GRAM's constant ``gamma = 1.400`` and the
    table's ``R = p / (rho T)`` at the ground, 288.93 J/(kg K), held constant: GRAM's own
    speed of sound agrees to 1.9 % up to 800 km and 2.3 % up to 1000 km
    (``tests/test_gram.py``); higher up the mean molar mass falls, where Mach numbers are
    hypersonic anyway.

    Nodes every 0.5 to 10 km. :data:`jaxentry.planets.TITAN_GRAM` is
    :data:`jaxentry.planets.TITAN` with this model.
    """
    return _gram_model("titan")
