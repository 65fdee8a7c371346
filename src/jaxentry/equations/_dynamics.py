"""The equations of motion. No other module writes a vector field.

All in the paper's dimensionless variables (see ``_problem.py``):

* :func:`time_vector_field` -- equations (2a), (2b), (3) in time, with downrange and the
  heating integral; ``equations="reduced"`` drops r against 1 in the gravity and
  centrifugal terms (the time form of (5a), (5b)).
* :func:`log_density_vector_field` -- the same equations with s = log(rho / rho_e) as the
  independent variable for an exponential atmosphere: (7a), (7b) for ``"reduced"``, and
  (4a), (4b) with 1 + r = 1 + r_e - eps * s for ``"full"``. Here theta (measured below the
  horizontal) enters through c = cos(theta), as in the paper.

Time-form state: y = (r, v, gamma, phi, w) -- altitude, speed, flight-path angle
(negative below the horizontal), downrange angle, and w = integral of sqrt(rho) v^3 dt
(Sutton-Graves heat load up to a constant).
Log-density-form state: y = (v, c, t, phi, w).

* :func:`three_dof_vector_field` -- 3-DOF point-mass flight over a rotating planet with
  J2 gravity, bank angle as the lateral control. State
  y = (r, v, gamma, lon, lat, psi, w): altitude, planet-relative speed and flight-path
  angle, planet-fixed longitude and geocentric latitude, heading (clockwise from north),
  heating integral. The first three are the planar state's, in the same scales.
"""

from __future__ import annotations

import jax.numpy as jnp
from jaxtyping import Array, Float

from ._problem import EntryProblem

__all__ = ["time_vector_field", "log_density_vector_field", "three_dof_vector_field", "EQUATIONS"]

EQUATIONS = ("full", "reduced")


def check_equations(equations: str) -> None:
    if equations not in EQUATIONS:
        raise ValueError(f"equations must be one of {EQUATIONS}; got {equations!r}")


def time_vector_field(
    t: Float[Array, ""], y: Float[Array, "5"], problem: EntryProblem, equations: str = "full"
) -> Float[Array, "5"]:
    """d/dt of (r, v, gamma, phi, w), dimensionless: equations (2a), (2b), (3)."""
    r, v, gamma, _, _ = y
    rho = problem.rho(r)
    cl, cd = problem.coefficients(v, rho, r, t, gamma)
    one_r = 1.0 + r if equations == "full" else jnp.ones_like(r)
    sg, cg = jnp.sin(gamma), jnp.cos(gamma)
    dr = v * sg
    dv = -0.5 * cd * rho * v**2 - sg / one_r**2
    dgamma = (0.5 * cl * rho * v**2 - cg / one_r**2 + v**2 * cg / one_r) / v
    dphi = v * cg / one_r
    dw = problem.heating_integrand(v, rho, r, t, gamma)
    return jnp.stack([dr, dv, dgamma, dphi, dw])


def log_density_vector_field(
    s: Float[Array, ""],
    y: Float[Array, "5"],
    eps: Float[Array, ""],
    problem: EntryProblem,
    equations: str = "reduced",
) -> Float[Array, "5"]:
    """d/ds of (v, c, t, phi, w) with s = log(rho / rho_e): (7a), (7b) or (4a), (4b).

    Every component carries the factor eps, which is what makes the series in eps work.
    ``eps`` is an argument (not read from the problem) so that the series can expand in it.
    """
    v, c, _, _, _ = y
    rho = problem.rho_entry * jnp.exp(s)
    r = problem.r_entry - eps * s
    sin_theta = jnp.sqrt(1.0 - c**2)
    cl, cd = problem.coefficients(v, rho, r, jnp.nan, -jnp.arctan2(sin_theta, c))
    one_r = 1.0 + r if equations == "full" else jnp.ones_like(r)
    # dv^2/ds = eps [2/(1+r)^2 - C_D rho v^2 / sin(theta)]
    dv = eps * (2.0 / one_r**2 - cd * rho * v**2 / sin_theta) / (2.0 * v)
    # dc/ds = eps [C_L rho / 2 - c / (v^2 (1+r)^2) + c / (1+r)]
    dc = eps * (0.5 * cl * rho - c / (v**2 * one_r**2) + c / one_r)
    # dt/ds = dt/dr * dr/ds = (-1 / (v sin)) * (-eps)
    dt = eps / (v * sin_theta)
    dphi = eps * c / (sin_theta * one_r)
    dw = eps * jnp.sqrt(rho) * v**2 / sin_theta
    return jnp.stack([dv, dc, dt, dphi, dw])


def _cross(a, b):
    return jnp.stack(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def three_dof_vector_field(
    t: Float[Array, ""], y: Float[Array, "7"], problem: EntryProblem, bank
) -> Float[Array, "7"]:
    """d/dt of (r, v, gamma, lon, lat, psi, w), dimensionless, over a rotating planet.

    Written with the accelerations as vectors in the local (up, east, north) frame, then
    projected, so every term is visible: gravity with J2 (up and north components of the
    gradient of mu/r (1 - J2 (R/r)^2 P2(sin lat))), Coriolis -2 omega x v, centripetal
    -omega x (omega x r), drag along -v and lift L (cos(sigma) e_gamma + sin(sigma)
    e_psi), so a positive bank sigma turns right (heading grows). ``bank`` is a schedule
    of the flight condition giving sigma [rad]. The transport terms of the rotating local
    frame are v^2 cos(gamma) / (1 + r) in gamma and v cos(gamma) sin(psi) tan(lat) / (1 + r)
    in psi (Vinh, Busemann & Culp 1980, Hypersonic and Planetary Entry Flight Mechanics,
    ch. 2, in the same variables).
    """
    r, v, gamma, _, lat, psi, _ = y
    rho = problem.rho(r)
    cond = problem.condition(v, rho, r, t, gamma)
    cl, cd = problem.vehicle.aero(cond)
    sigma = bank(cond)
    one_r = 1.0 + r
    j2 = problem.planet.j2
    omega = problem.rotation_rate
    sg, cg = jnp.sin(gamma), jnp.cos(gamma)
    sp, cp = jnp.sin(psi), jnp.cos(psi)
    sl, cl_ = jnp.sin(lat), jnp.cos(lat)
    zero = jnp.zeros_like(r)
    # gravity (up, east, north): grad of the J2 potential, radius 1
    g_up = -(1.0 - 1.5 * j2 * (3.0 * sl**2 - 1.0) / one_r**2) / one_r**2
    g_north = -3.0 * j2 * sl * cl_ / one_r**4
    gravity = jnp.stack([g_up, zero, g_north])
    u_v = jnp.stack([sg, cg * sp, cg * cp])  # unit velocity
    e_gamma = jnp.stack([cg, -sg * sp, -sg * cp])
    e_psi = jnp.stack([zero, cp, -sp])
    w_vec = omega * jnp.stack([sl, zero, cl_])
    pos = jnp.stack([one_r, zero, zero])
    coriolis = -2.0 * _cross(w_vec, v * u_v)
    centripetal = -_cross(w_vec, _cross(w_vec, pos))
    q = 0.5 * rho * v**2
    aero = -cd * q * u_v + cl * q * (jnp.cos(sigma) * e_gamma + jnp.sin(sigma) * e_psi)
    acc = gravity + coriolis + centripetal + aero
    dr = v * sg
    dv = jnp.dot(acc, u_v)
    dgamma = (jnp.dot(acc, e_gamma) + v**2 * cg / one_r) / v
    dpsi = (jnp.dot(acc, e_psi) + v**2 * cg**2 * sp * jnp.tan(lat) / one_r) / (v * cg)
    dlon = v * cg * sp / (one_r * cl_)
    dlat = v * cg * cp / one_r
    dw = problem.heating_integrand(v, rho, r, t, gamma)
    return jnp.stack([dr, dv, dgamma, dlon, dlat, dpsi, dw])
