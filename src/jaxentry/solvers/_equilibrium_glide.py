"""Equilibrium-glide aerocapture guidance (AMAT-style), with a predictor-corrector exit.

Two phases, as in the Aerocapture Mission Analysis Tool's guidance (A. P. Girija et al.,
AMAT, *J. Open Source Software* 6(67), 2021: ``Vehicle.propogateEquilibriumGlide``):

1. **equilibrium glide**: the vertical lift fraction that holds the flight on an
   equilibrium glide, corrected by the altitude rate and the dynamic pressure's excess
   over a reference::

       u_eg  = (g - v^2 / r) / L                   (L: the sensed lift acceleration)
       q_ref = (v^2 / r - g) / (u_ref C_L A / m)   (the onboard model's C_L, A/m)
       u     = u_eg - G_hdot hdot / q + G_q (q - q_ref) / q

   with ``q`` the dynamic pressure estimated from the sensed drag (``D / (C_D A / m)``),
   clipped to the corrector's bank bounds. The flight dives lift down while the air is
   thin, then holds a nearly level glide that bleeds the excess energy;
2. **exit**: once the flight is climbing faster than ``switch_altitude_rate`` and the
   onboard prediction flown at the most lift-up bank the corrector may command
   (``min_bank``) would, by the next cycle, exit below the target apoapsis, the law
   switches (for good) to its ``exit_law``, the constant-bank predictor-corrector
   :class:`~jaxentry.guidance.ApoapsisTargeting`, which steers the exit onto the target.

AMAT flies the exit phase full lift-up from the switch; here the corrector does, so the
apoapsis error is the corrector's (a fraction of a kilometre) rather than the switch's
cycle quantisation. The switch is a discrete event: derivatives through it hold the
switch cycle fixed (as for bank reversals), and flow through both phases' commands.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Bool, Float

from ..core._validate import Rule, as_float
from ..models._guidance import AbstractGuidance, Navigation, bank_of_lift_fraction
from ._predictor_corrector import ApoapsisTargeting, DensityMemory, _lift_fraction

__all__ = ["EquilibriumGlide", "GlideMemory"]


class GlideMemory(eqx.Module):
    """What :class:`EquilibriumGlide` remembers between cycles.

    Attributes:
        density: the exit law's density profile (:class:`DensityMemory`), or None.
        exit_phase: whether the law has switched to the exit phase.
        last_miss: the last cycle's switch prediction (its miss [length]).
        measured: whether ``last_miss`` holds a prediction (False before the first).
    """

    density: DensityMemory | None
    exit_phase: Bool[Array, ""]
    last_miss: Float[Array, ""]
    measured: Bool[Array, ""]


class EquilibriumGlide(AbstractGuidance):
    """Aerocapture guidance: an equilibrium glide, then the predictor-corrector's exit.

    Fly it with :func:`jaxentry.fly_guided` and ``final_speed=None``, as
    :class:`ApoapsisTargeting` (see the module's description for the law).

    Arguments:
        exit_law: the exit phase's :class:`ApoapsisTargeting`: its onboard model, target
            apoapsis, exit altitude, bank bounds and predictor settings serve both
            phases.
        altitude_rate_gain: ``G_hdot`` [mass/(length^2 time)] (Pa s/m in SI), >= 0:
            damps the altitude rate. AMAT's examples use 56 to 83 for their vehicles; on
            the guidance guide's Mars case (L/D 0.25, 130 kg/m^2, -9.4 deg) 75 keeps the
            flight lift up through the descent and it exits hyperbolic, while 0 to 10
            reach the target (``docs/guidance.md``): no default, it is the vehicle's.
        pressure_gain: ``G_q`` [-], >= 0 (AMAT's examples: 3 to 54): holds the dynamic
            pressure near ``q_ref``.
        reference_lift_fraction: ``u_ref`` in ``q_ref`` [-], in (0, 1] (AMAT: 0.75): the
            glide's reference is the dynamic pressure at which that fraction of the lift,
            pointed down, holds an equilibrium glide.
        switch_altitude_rate: the exit phase may start once the altitude rate exceeds
            this [length/time] (AMAT's ``hdot_threshold``; default -500, m/s in SI).
    """

    exit_law: ApoapsisTargeting
    altitude_rate_gain: Float[Array, ""] = eqx.field(converter=as_float)
    pressure_gain: Float[Array, ""] = eqx.field(converter=as_float)
    reference_lift_fraction: Float[Array, ""] = eqx.field(converter=as_float)
    switch_altitude_rate: Float[Array, ""] = eqx.field(converter=as_float)

    def __init__(
        self,
        exit_law: ApoapsisTargeting,
        *,
        altitude_rate_gain: ArrayLike,
        pressure_gain: ArrayLike,
        reference_lift_fraction: ArrayLike = 0.75,
        switch_altitude_rate: ArrayLike = -500.0,
    ):
        if not isinstance(exit_law, ApoapsisTargeting):
            raise ValueError(
                f"exit_law must be an ApoapsisTargeting; got {type(exit_law).__name__}"
            )
        self.exit_law = exit_law
        self.altitude_rate_gain = as_float(altitude_rate_gain)
        self.pressure_gain = as_float(pressure_gain)
        self.reference_lift_fraction = as_float(reference_lift_fraction)
        self.switch_altitude_rate = as_float(switch_altitude_rate)
        for rule, value in self._rules():
            rule.check(value)

    def _rules(self):
        return [
            (Rule("guidance.altitude_rate_gain", 0.0, np.inf, unit="mass/(length^2 time)"),
             self.altitude_rate_gain),
            (Rule("guidance.pressure_gain", 0.0, np.inf), self.pressure_gain),
            (Rule("guidance.reference_lift_fraction", 0.0, 1.0, lo_open=True),
             self.reference_lift_fraction),
            (Rule("guidance.switch_altitude_rate", unit="length/time"),
             self.switch_altitude_rate),
        ]  # fmt: skip

    def validity(self) -> list:
        """The exit law's rules and the gains'."""
        return self.exit_law.validity() + self._rules()

    def glide_lift_fraction(self, nav: Navigation) -> Float[Array, ""]:
        """The equilibrium-glide phase's vertical lift fraction ``cos|sigma|`` at
        ``nav``, clipped to the exit law's bank bounds."""
        law = self.exit_law
        planet, vehicle = law.planet, law.vehicle
        r = planet.radius + nav.altitude
        excess = nav.speed**2 / r - planet.mu / r**2  # centrifugal over gravity
        rho = planet.atmosphere.density(nav.altitude)
        cl, cd = vehicle.aero(eqx.tree_at(lambda c: c.density, nav.condition, rho))
        tiny = jnp.finfo(jnp.result_type(float)).tiny
        lift = jnp.maximum(nav.lift, tiny)
        q = jnp.maximum(nav.drag / (cd * vehicle.area_over_mass), tiny)
        q_ref = excess / (self.reference_lift_fraction * cl * vehicle.area_over_mass)
        u = -excess / lift - self.altitude_rate_gain * nav.altitude_rate / q
        u = u + self.pressure_gain * (q - q_ref) / q
        return jnp.clip(u, jnp.cos(law.max_bank), jnp.cos(law.min_bank))

    def initial_memory(self, nav: Navigation) -> GlideMemory:
        """The exit law's density memory; the glide phase; no prediction yet."""
        return GlideMemory(
            density=self.exit_law.initial_memory(nav),
            exit_phase=jnp.asarray(False),
            last_miss=jnp.zeros_like(nav.altitude),
            measured=jnp.asarray(False),
        )

    def command(self, nav: Navigation, memory: GlideMemory):
        """The bank magnitude [rad] of the phase the law is in after this cycle's switch
        test, and the memory after the cycle."""
        law = self.exit_law
        density = memory.density
        if density is not None:
            density = law.remember(density, nav)
        # the switch test: the prediction at the most lift-up bank the corrector may fly
        miss = law.miss(
            jax.lax.stop_gradient(nav),
            jnp.cos(jax.lax.stop_gradient(law.min_bank)),
            memory=jax.lax.stop_gradient(density),
            differentiable=False,
        )
        miss = jax.lax.stop_gradient(miss)
        next_miss = jnp.where(memory.measured, 2.0 * miss - memory.last_miss, miss)
        climbing = nav.altitude_rate > self.switch_altitude_rate
        exit_phase = memory.exit_phase | (climbing & (jnp.minimum(miss, next_miss) <= 0.0))
        u = jnp.where(exit_phase, _lift_fraction(law, nav, density), self.glide_lift_fraction(nav))
        memory = GlideMemory(density, exit_phase, miss, jnp.asarray(True))
        return bank_of_lift_fraction(u), memory

    def __call__(self, nav: Navigation) -> Float[Array, ""]:
        """The glide phase's command from ``nav`` alone (no memory, no switch)."""
        return bank_of_lift_fraction(self.glide_lift_fraction(nav))
