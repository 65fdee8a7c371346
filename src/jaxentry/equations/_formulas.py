"""Formulas beside the equations of motion, written once: aerodynamic acceleration, the
Sutton-Graves heating integrand, load factor, heat rate, Keplerian apsides, the
Tauber-Sutton radiative heat rate and the dynamic and stagnation pressures.

The dimensionless forms (:func:`aero_acceleration`, :func:`heating_integrand`) are what
``_dynamics.py`` and the metrics' events use; the public functions in the user's units
(:func:`load_factor`, :func:`heat_rate`, :func:`keplerian_apsides`) are the same formulas
with the units put back. :func:`dynamic_pressure` and :func:`stagnation_pressure` take any
consistent units; :class:`TauberSutton` and :func:`radiative_heat_rate` are SI only.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from ..core._validate import Rule, as_float
from ..models._planet import Planet
from ..models._vehicle import Vehicle

__all__ = [
    "aero_acceleration",
    "heating_integrand",
    "load_factor",
    "heat_rate",
    "keplerian_apsides",
    "dynamic_pressure",
    "stagnation_pressure",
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


def positive_part(x):
    """``(x > 0, x where > 0 else 1)``: a safe base for powers (finite values and gradients)."""
    pos = x > 0
    return pos, jnp.where(pos, x, 1.0)


# --- Pressures ------------------------------------------------------------------------


def dynamic_pressure(
    density: Float[ArrayLike, "*b"], speed: Float[ArrayLike, "*b"]
) -> Float[Array, "*b"]:
    """Free-stream dynamic pressure ``q = rho V^2 / 2`` [mass/(length time^2)]: Pa in SI,
    lbf/ft^2 in ft-slug-s (any consistent units)."""
    return 0.5 * as_float(density) * as_float(speed) ** 2


def _pitot_pressure_coefficient(gamma):
    """``C_p,max`` of the hypersonic limit, ``4/(g+1) [(g+1)^2/(4g)]^(g/(g-1))``, written
    ``4/(g+1) exp((g-1)/4 * log1p(x)/x)`` with ``x = (g-1)^2/(4g)`` so that ``g -> 1`` tends
    smoothly to the Newtonian 2."""
    x = (gamma - 1.0) ** 2 / (4.0 * gamma)
    pos, x_s = positive_part(x)
    ratio = jnp.where(pos, jnp.log1p(x_s) / x_s, 1.0)
    return 4.0 / (gamma + 1.0) * jnp.exp(0.25 * (gamma - 1.0) * ratio)


def stagnation_pressure(
    density: Float[ArrayLike, "*b"],
    speed: Float[ArrayLike, "*b"],
    gamma_ratio: Float[ArrayLike, ""] = 1.4,
) -> Float[Array, "*b"]:
    """Stagnation-point pressure behind a normal shock in the hypersonic limit [pressure].

    ``p0 = C_p,max * rho V^2 / 2`` with

    ``C_p,max = 4/(gamma+1) * [(gamma+1)^2 / (4 gamma)]^(gamma/(gamma-1))``,

    the maximum pressure coefficient of the modified Newtonian law (Anderson, *Hypersonic
    and High-Temperature Gas Dynamics*, 2nd ed., AIAA 2006, sec. 3.2 ("modified Newtonian"):
    the Rayleigh pitot formula, NACA Report 1135 eq. 100, as the free-stream Mach number tends
    to infinity, where the free-stream pressure is negligible against ``rho V^2``). For
    ``gamma = 1.4`` ``C_p,max = 1.8394`` and ``p0 = 0.9197 rho V^2``; ``gamma -> 1`` gives
    the Newtonian ``p0 = rho V^2``. The thin-shock-layer estimate ``rho V^2 (1 - eps/2)``,
    ``eps = (gamma-1)/(gamma+1)``, is within 0.4 % of it for ``gamma = 1.4``.

    Arguments:
        density: free-stream density [mass/length^3].
        speed: free-stream speed [length/time]; any consistent units (Pa in SI).
        gamma_ratio: ratio of specific heats, >= 1 (default 1.4, calorically perfect air;
            the equilibrium air behind a strong entry shock behaves more like 1.1-1.2, which
            gives 0.95-0.98 rho V^2).
    """
    Rule("gamma_ratio", 1.0, np.inf).check(gamma_ratio)
    gamma = as_float(gamma_ratio)
    return _pitot_pressure_coefficient(gamma) * dynamic_pressure(density, speed)
