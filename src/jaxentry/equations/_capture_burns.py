"""The propulsive burns that finish an aerocapture: from the exit orbit to the target orbit.

After the atmospheric pass the vehicle is on the Keplerian exit orbit (periapsis ``r_p``
inside or just above the atmosphere, apoapsis ``r_a``). Two impulsive burns on the line of
apsides take it to the target orbit ``(r_p*, r_a*)``, as AMAT and the aerocapture
literature count them (e.g. Girija et al., "AMAT: A Python package for rapid conceptual
design of aerocapture and atmospheric entry missions", *JOSS* 6(67), 2021):

1. at the exit apoapsis, the **periapsis raise** from ``r_p`` to ``r_p*``:
   ``dv1 = v_a(r_a, r_p*) - v_a(r_a, r_p)``;
2. at the new periapsis, the **apoapsis correction** from ``r_a`` to ``r_a*``:
   ``dv2 = v_p(r_p*, r_a*) - v_p(r_p*, r_a)``,

with the vis-viva speeds at the apsides ``v_a(r_a, r_p) = sqrt(2 mu r_p / (r_a (r_a + r_p)))``
and ``v_p(r_p, r_a) = sqrt(2 mu r_a / (r_p (r_a + r_p)))``. The cost is ``|dv1| + |dv2|``.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Bool, Float

from ..core._validate import as_float, concrete_array
from ..models._planet import Planet

__all__ = ["CaptureBurns", "capture_burns"]


class CaptureBurns(eqx.Module):
    """The two burns from an exit orbit to the target orbit [length/time].

    Attributes:
        periapsis_raise: ``dv1`` at the exit apoapsis (> 0 raises the periapsis).
        apoapsis_correction: ``dv2`` at the new periapsis (> 0 raises the apoapsis).
        total: ``|dv1| + |dv2|``; ``+inf`` where the exit orbit is unbound (no capture).
        captured: the exit orbit is bound (finite apoapsis above the surface).
    """

    periapsis_raise: Float[Array, "*b"]
    apoapsis_correction: Float[Array, "*b"]
    total: Float[Array, "*b"]
    captured: Bool[Array, "*b"]


def _apsis_speed(mu, r, r_other):
    """Vis-viva speed at apsis ``r`` of the orbit whose other apsis is ``r_other``."""
    return jnp.sqrt(2.0 * mu * r_other / (r * (r + r_other)))


def capture_burns(
    planet: Planet,
    periapsis_altitude: Float[ArrayLike, "*b"],
    apoapsis_altitude: Float[ArrayLike, "*b"],
    *,
    target_periapsis_altitude: Float[ArrayLike, "*b"],
    target_apoapsis_altitude: Float[ArrayLike, "*b"] | None = None,
) -> CaptureBurns:
    """The periapsis-raise and apoapsis-correction burns after an aerocapture.

    Arguments:
        planet: gives ``mu`` [length^3/time^2] and the radius [length].
        periapsis_altitude, apoapsis_altitude: the exit orbit's apsides [length], e.g.
            :class:`jaxentry.Metrics`' ``exit_periapsis_altitude`` and
            ``exit_apoapsis_altitude`` (``+inf`` apoapsis: unbound, not captured).
        target_periapsis_altitude: the target orbit's periapsis [length], above the
            atmosphere.
        target_apoapsis_altitude: the target orbit's apoapsis [length] (default: the exit
            apoapsis, so only the periapsis is raised).

    Returns a :class:`CaptureBurns` in length/time (m/s in SI), broadcast over the
    arguments; jit-, vmap- and grad-able (finite gradients where captured). Where the
    exit orbit is unbound, or its apoapsis is below the surface, the burns are ``+inf``
    and ``captured`` is False.
    """
    mu, radius = planet.mu, planet.radius
    rp = radius + as_float(periapsis_altitude)
    ra = radius + as_float(apoapsis_altitude)
    rp_t = radius + as_float(target_periapsis_altitude)
    rc = concrete_array(rp_t)
    if rc is not None and not (rc > radius).all():
        raise ValueError(
            f"target_periapsis_altitude must be > 0 (above the surface); got {rc - float(radius)}"
        )
    ra_t = ra if target_apoapsis_altitude is None else radius + as_float(target_apoapsis_altitude)
    rt = concrete_array(ra_t) if target_apoapsis_altitude is not None else None
    if rt is not None and not (jnp.isfinite(rt) & (rt > radius)).all():
        raise ValueError(
            f"target_apoapsis_altitude must be finite and > 0; got {rt - float(radius)}"
        )
    if rt is not None and rc is not None and not (rt >= rc).all():
        raise ValueError(
            "target_apoapsis_altitude must be at least target_periapsis_altitude; got "
            f"{rt - float(radius)} and {rc - float(radius)}"
        )
    captured = jnp.isfinite(ra) & (ra > radius) & (rp > 0.0)
    # stand-ins where not captured, so that values and gradients stay finite there
    ra_s = jnp.where(captured, ra, 2.0 * radius)
    rp_s = jnp.where(captured, rp, radius)
    ra_ts = jnp.where(jnp.isfinite(ra_t), ra_t, 2.0 * radius)
    dv1 = _apsis_speed(mu, ra_s, rp_t) - _apsis_speed(mu, ra_s, rp_s)
    dv2 = _apsis_speed(mu, rp_t, ra_ts) - _apsis_speed(mu, rp_t, ra_s)
    inf = jnp.inf
    dv1 = jnp.where(captured, dv1, inf)
    dv2 = jnp.where(captured, dv2, inf)
    total = jnp.where(captured, jnp.abs(dv1) + jnp.abs(dv2), inf)
    return CaptureBurns(dv1, dv2, total, captured)
