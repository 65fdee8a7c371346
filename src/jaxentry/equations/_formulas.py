"""Formulas beside the equations of motion, written once: aerodynamic acceleration, the
Sutton-Graves heating integrand, load factor, heat rate and Keplerian apsides.

The dimensionless forms (:func:`aero_acceleration`, :func:`heating_integrand`) are what
``_dynamics.py`` and the metrics' events use; the public functions in the user's units
(:func:`load_factor`, :func:`heat_rate`, :func:`keplerian_apsides`) are the same formulas
with the units put back.
"""

from __future__ import annotations

import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ..core._validate import as_float
from ..models._planet import Planet
from ..models._vehicle import Vehicle

__all__ = [
    "aero_acceleration",
    "heating_integrand",
    "load_factor",
    "heat_rate",
    "keplerian_apsides",
]


def aero_acceleration(rho, v, cl, cd):
    """|a_aero| = 0.5 rho v^2 sqrt(C_L^2 + C_D^2).

    Dimensionless with the paper's rho = (A/m) R rho_bar, or dimensional with rho times
    the area over mass [length/time^2].
    """
    return 0.5 * rho * v**2 * jnp.sqrt(cl**2 + cd**2)


def heating_integrand(rho, v):
    """sqrt(rho) v^3: the Sutton-Graves heat rate up to the constant k / sqrt(r_n)."""
    return jnp.sqrt(rho) * v**3


def load_factor(
    planet: Planet,
    vehicle: Vehicle,
    density: Float[ArrayLike, "*b"],
    speed: Float[ArrayLike, "*b"],
    lift_coefficient: Float[ArrayLike, "*b"],
    drag_coefficient: Float[ArrayLike, "*b"],
) -> Float[Array, "*b"]:
    """Aerodynamic load factor ``0.5 rho V^2 (A/m) sqrt(C_L^2 + C_D^2) / g0`` [Earth g]."""
    rho, v = as_float(density), as_float(speed)
    cl, cd = as_float(lift_coefficient), as_float(drag_coefficient)
    accel = aero_acceleration(rho * vehicle.area_over_mass, v, cl, cd)
    return accel / planet.standard_gravity


def heat_rate(
    planet: Planet,
    vehicle: Vehicle,
    density: Float[ArrayLike, "*b"],
    speed: Float[ArrayLike, "*b"],
) -> Float[Array, "*b"]:
    """Sutton-Graves stagnation heat rate ``k sqrt(rho / r_n) V^3`` [W/m^2 in SI]."""
    if vehicle.nose_radius is None:
        raise ValueError("heat_rate needs vehicle.nose_radius (> 0, length)")
    rho, v = as_float(density), as_float(speed)
    return planet.sutton_graves / jnp.sqrt(vehicle.nose_radius) * heating_integrand(rho, v)


def keplerian_apsides(
    planet: Planet,
    altitude: Float[ArrayLike, "*b"],
    speed: Float[ArrayLike, "*b"],
    flight_path_angle: Float[ArrayLike, "*b"],
) -> tuple[Float[Array, "*b"], Float[Array, "*b"], Float[Array, "*b"]]:
    """Periapsis and apoapsis altitudes [length] and specific energy [length^2/time^2].

    Of the Keplerian (drag-free, point-mass gravity) orbit through the state. The apoapsis
    is ``+inf`` for an unbound orbit (energy >= 0).
    """
    r = planet.radius + as_float(altitude)
    v, g = as_float(speed), as_float(flight_path_angle)
    mu = planet.mu
    energy = 0.5 * v**2 - mu / r
    h = r * v * jnp.cos(g)
    p = h**2 / mu  # semi-latus rectum
    ecc = jnp.sqrt(jnp.maximum(1.0 + 2.0 * energy * h**2 / mu**2, 0.0))
    r_p = p / (1.0 + ecc)
    bound = energy < 0
    a = -mu / (2.0 * jnp.where(bound, energy, -1.0))  # semi-major axis of a bound orbit
    r_a = jnp.where(bound, a * (1.0 + ecc), jnp.inf)
    return r_p - planet.radius, r_a - planet.radius, energy
