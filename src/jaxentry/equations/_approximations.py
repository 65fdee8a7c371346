"""Closed-form approximations: the paper's constant-coefficient series and the classical forms.

Every function takes ``(planet, vehicle, entry, altitudes)`` like the solvers, works in
the paper's dimensionless variables through :class:`~jaxentry.EntryProblem` (so it needs
an :class:`~jaxentry.atmosphere.Exponential` atmosphere: eps = H / R), and is a pure JAX
function (jit, vmap and grad apply). The coefficients are constants: by default the aero
model's C_L and C_D at the entry condition; ``lift=`` / ``drag=`` override them.

Notation: s = log(rho / rho_e), rho the dimensionless density (A/m) R rho_bar, theta the
angle below the horizontal, v the speed in circular speeds.

* :func:`constant_coefficient_terms` -- f1, h1, f2, h2 of (19a)-(20b) in closed form for
  constant C_L, C_D. Assumptions: those of the series (reduced equations (7a), (7b):
  r << 1, exponential atmosphere, eps * rho small, no skip).
* :func:`cos_theta_22` -- (22), the series' cos(theta) to first order in eps.
* :func:`cos_theta_24` -- (24), to second order.
* :func:`speed_series` -- the matching speed terms, v = v_e + eps f1 (+ eps^2 f2).
* :func:`loh_cos_theta` -- Loh's second-order theory, (21) (Loh 1962, J. Aerospace Sci.
  29). Assumes constant C_L and that (1 - 1/v^2) cos(theta) / rho, the gravity-minus-
  centrifugal term, varies little; (21) is implicit in theta and uses the local speed.
* :func:`wang_ting_cos_theta` -- Wang and Ting (1962, Astronaut. Acta 8), (23), taken as
  printed. Constant C_L, C_D; accurate to O(eps^2) terms according to the paper.
* :func:`allen_eggers_speed` -- Allen and Eggers (NACA Rept. 1381): ballistic entry with
  gravity and lift neglected, so the path is straight (theta = theta_e) and
  v = v_e exp(-eps C_D (rho - rho_e) / (2 sin(theta_e))). Assumes drag >> gravity (steep,
  fast entry); its first order in eps is the drag part of (19a).
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ..core._validate import as_float
from ..models._planet import Planet
from ..models._state import EntryState
from ..models._vehicle import Vehicle
from ._problem import EntryProblem

__all__ = [
    "ClosedFormTerms",
    "constant_coefficient_terms",
    "cos_theta_22",
    "cos_theta_24",
    "speed_series",
    "loh_cos_theta",
    "wang_ting_cos_theta",
    "allen_eggers_speed",
]


class ClosedFormTerms(NamedTuple):
    """Constant-coefficient terms at the outputs (dimensionless; see the module docstring).

    ``eps``, ``v_e``, ``cos_e``, ``sin_e`` (entry), ``lift``, ``drag`` (the constants used),
    and per output ``s``, ``rho``, ``f1``, ``h1``, ``f2``, ``h2``.
    """

    eps: Float[Array, ""]
    v_e: Float[Array, ""]
    cos_e: Float[Array, ""]
    sin_e: Float[Array, ""]
    lift: Float[Array, ""]
    drag: Float[Array, ""]
    s: Float[Array, " n"]
    rho: Float[Array, " n"]
    f1: Float[Array, " n"]
    h1: Float[Array, " n"]
    f2: Float[Array, " n"]
    h2: Float[Array, " n"]


def _setup(planet, vehicle, entry, altitudes, lift, drag):
    problem = EntryProblem(planet, vehicle, entry)
    eps = problem.eps  # raises ValueError for a non-exponential atmosphere
    ve, rho_e = problem.v_entry, problem.rho_entry
    gamma_e = entry.flight_path_angle
    cl_e, cd_e = problem.coefficients(ve, rho_e, problem.r_entry, 0.0, gamma_e)
    cl = cl_e if lift is None else as_float(lift)
    cd = cd_e if drag is None else as_float(drag)
    rho = problem.rho(problem.r_of_altitude(as_float(altitudes)))
    s = jnp.log(rho / rho_e)
    return problem, eps, ve, rho_e, jnp.cos(gamma_e), -jnp.sin(gamma_e), cl, cd, rho, s


def constant_coefficient_terms(
    planet: Planet,
    vehicle: Vehicle,
    entry: EntryState,
    altitudes: Float[ArrayLike, " n"],
    *,
    lift: Float[ArrayLike, ""] | None = None,
    drag: Float[ArrayLike, ""] | None = None,
) -> ClosedFormTerms:
    """(19a)-(20b) in closed form for constant C_L = ``lift`` and C_D = ``drag``.

    With d = rho - rho_e and J = integral_{rho_e}^{rho} log(rho/rho_e) d rho = rho s - d:

        f1 = s / v_e - v_e C_D d / (2 sin_e)
        h1 = (1 - 1/v_e^2) cos_e s + C_L d / 2                                  [(22)]
        f2 = -f1^2 / (2 v_e) - C_D J / (v_e sin_e) + v_e C_D^2 d^2 / (4 sin_e^2)
             - v_e cos_e^2 (1 - 1/v_e^2) C_D J / (2 sin_e^3) - v_e cos_e C_D C_L d^2 / (8 sin_e^3)
        h2 = K (d - rho_e s) + [(1 - 1/v_e^2)^2 / 2 + 1 / v_e^4] cos_e s^2,
             K = (1 - 1/v_e^2) C_L / 2 - cos_e C_D / (v_e^2 sin_e)                [(24)]
    """
    _, eps, ve, rho_e, ce, se, cl, cd, rho, s = _setup(
        planet, vehicle, entry, altitudes, lift, drag
    )
    a = 1.0 - 1.0 / ve**2
    d = rho - rho_e
    j = rho * s - d
    f1 = s / ve - ve * cd * d / (2.0 * se)
    h1 = a * ce * s + 0.5 * cl * d
    f2 = (
        -(f1**2) / (2.0 * ve)
        - cd * j / (ve * se)
        + ve * cd**2 * d**2 / (4.0 * se**2)
        - ve * ce**2 * a * cd * j / (2.0 * se**3)
        - ve * ce * cd * cl * d**2 / (8.0 * se**3)
    )
    k = 0.5 * a * cl - ce * cd / (ve**2 * se)
    h2 = -(k * rho_e * s - k * d - (0.5 * a**2 + 1.0 / ve**4) * ce * s**2)  # (24) as printed
    return ClosedFormTerms(eps, ve, ce, se, cl, cd, s, rho, f1, h1, f2, h2)


def cos_theta_22(planet, vehicle, entry, altitudes, *, lift=None, drag=None) -> Float[Array, " n"]:
    """(22): cos(theta) = cos(theta_e) + eps [(1 - 1/v_e^2) cos(theta_e) s + C_L (rho-rho_e)/2]."""
    t = constant_coefficient_terms(planet, vehicle, entry, altitudes, lift=lift, drag=drag)
    return t.cos_e + t.eps * t.h1


def cos_theta_24(planet, vehicle, entry, altitudes, *, lift=None, drag=None) -> Float[Array, " n"]:
    """(24): (22) plus the paper's eps^2 term for constant coefficients."""
    t = constant_coefficient_terms(planet, vehicle, entry, altitudes, lift=lift, drag=drag)
    return t.cos_e + t.eps * t.h1 + t.eps**2 * t.h2


def speed_series(
    planet, vehicle, entry, altitudes, *, order: int = 2, lift=None, drag=None
) -> Float[Array, " n"]:
    """The constant-coefficient series speed v_e + eps f1 (+ eps^2 f2) [length/time]."""
    if order not in (1, 2):
        raise ValueError(f"order must be 1 or 2 for the closed form; got {order!r}")
    t = constant_coefficient_terms(planet, vehicle, entry, altitudes, lift=lift, drag=drag)
    v = t.v_e + t.eps * t.f1 + (t.eps**2 * t.f2 if order == 2 else 0.0)
    return v * planet.circular_speed


def loh_cos_theta(
    planet: Planet,
    vehicle: Vehicle,
    entry: EntryState,
    altitudes: Float[ArrayLike, " n"],
    *,
    speed: Float[ArrayLike, " n"] | None = None,
    lift: Float[ArrayLike, ""] | None = None,
) -> Float[Array, " n"]:
    """Loh's (21): cos(theta) = cos(theta_e) + eps [(1 - 1/v^2) cos(theta) (rho - rho_e)/rho
    + C_L (rho - rho_e) / 2].

    (21) holds the local v and theta. It is linear in cos(theta), so it is solved exactly:
    cos(theta) = [cos(theta_e) + eps C_L (rho - rho_e)/2] / [1 - eps (1 - 1/v^2)(1 - rho_e/rho)].
    ``speed`` [length/time] is the local speed at each altitude (from a solve, say); by
    default the entry speed (v = v_e, as in the paper's comparison with (22)).
    """
    problem, eps, ve, rho_e, ce, _, cl, _, rho, _ = _setup(
        planet, vehicle, entry, altitudes, lift, None
    )
    v = ve if speed is None else problem.v_of_speed(as_float(speed))
    a = 1.0 - 1.0 / v**2
    return (ce + eps * 0.5 * cl * (rho - rho_e)) / (1.0 - eps * a * (1.0 - rho_e / rho))


def wang_ting_cos_theta(
    planet: Planet,
    vehicle: Vehicle,
    entry: EntryState,
    altitudes: Float[ArrayLike, " n"],
    *,
    lift: Float[ArrayLike, ""] | None = None,
    drag: Float[ArrayLike, ""] | None = None,
) -> Float[Array, " n"]:
    """Wang and Ting's (23), as printed in the paper:

    cos(theta) = (22) - eps^2 cos(theta_e) / (v_e^2 sin(theta_e)) (C_L / 2)
                 [C_D rho_e log(rho/rho_e) - (rho - rho_e)].
    """
    _, eps, ve, rho_e, ce, se, cl, cd, rho, s = _setup(
        planet, vehicle, entry, altitudes, lift, drag
    )
    first = ce + eps * ((1.0 - 1.0 / ve**2) * ce * s + 0.5 * cl * (rho - rho_e))
    return first - eps**2 * ce / (ve**2 * se) * 0.5 * cl * (cd * rho_e * s - (rho - rho_e))


def allen_eggers_speed(
    planet: Planet,
    vehicle: Vehicle,
    entry: EntryState,
    altitudes: Float[ArrayLike, " n"],
    *,
    drag: Float[ArrayLike, ""] | None = None,
) -> Float[Array, " n"]:
    """Allen and Eggers' ballistic speed [length/time] (flight-path angle fixed at entry's):

    v = v_e exp(-eps C_D (rho - rho_e) / (2 sin(theta_e))), i.e. in the user's units
    V = V_e exp(-C_D (A/m) H (rho_bar - rho_bar_e) / (2 sin(theta_e))).
    """
    _, eps, _, rho_e, _, se, _, cd, rho, _ = _setup(planet, vehicle, entry, altitudes, None, drag)
    return entry.speed * jnp.exp(-eps * cd * (rho - rho_e) / (2.0 * se))
