"""The nondimensionalisation, in one place.

The paper's scales: length R (planet radius), time T = sqrt(R^3 / mu), speed
v_c = R / T = sqrt(mu / R) (circular speed), density rho = (A/m) R rho_bar, and the small
parameter eps = H / R (H the density scale height of an exponential atmosphere).
No other module converts between dimensional and dimensionless quantities.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Float

from ..core._validity import check_temperature
from ..models._aero import FlightCondition
from ..models._atmosphere import Exponential
from ..models._planet import Planet
from ..models._state import EntryState
from ..models._state_3d import EntryState3D
from ..models._vehicle import Vehicle
from ._formulas import heating_integrand

__all__ = ["EntryProblem"]


class EntryProblem(eqx.Module):
    """Planet, vehicle and entry state, with the paper's dimensionless view of them.

    Every float is a leaf, so ``jax.vmap`` and ``jax.grad`` see all of them.
    """

    planet: Planet
    vehicle: Vehicle
    entry: EntryState | EntryState3D

    def __check_init__(self):
        # every solve builds its problem here, before compiling: a model in Mach needs an
        # atmosphere with temperature (a structural check, so it holds under jit too)
        check_temperature(self.planet.atmosphere, ("vehicle.aero", self.vehicle.aero))

    # -- scales -------------------------------------------------------------------------
    @property
    def length_scale(self) -> Float[Array, ""]:
        """R [length]."""
        return self.planet.radius

    @property
    def time_scale(self) -> Float[Array, ""]:
        """T = sqrt(R^3 / mu) [time]."""
        return self.planet.time_scale

    @property
    def speed_scale(self) -> Float[Array, ""]:
        """v_c = sqrt(mu / R) [length/time]."""
        return self.planet.circular_speed

    @property
    def density_scale(self) -> Float[Array, ""]:
        """The density whose dimensionless value is 1: 1 / ((A/m) R) [mass/length^3]."""
        return 1.0 / (self.vehicle.area_over_mass * self.planet.radius)

    @property
    def eps(self) -> Float[Array, ""]:
        """eps = H / R for an exponential atmosphere (the series' small parameter)."""
        atm = self.planet.atmosphere
        if not isinstance(atm, Exponential):
            raise ValueError(
                "planet.atmosphere must be jaxentry.atmosphere.Exponential for the series "
                f"solution (it expands in eps = H/R); got {type(atm).__name__}"
            )
        return atm.scale_height / self.planet.radius

    # -- conversions --------------------------------------------------------------------
    def r_of_altitude(self, altitude):
        """Dimensionless altitude r = h / R."""
        return altitude / self.planet.radius

    def v_of_speed(self, speed):
        """Dimensionless speed v = speed / v_c."""
        return speed / self.speed_scale

    def t_of_time(self, time):
        """Dimensionless time t = time / T."""
        return time / self.time_scale

    def rho_of_density(self, density):
        """Dimensionless density rho = (A/m) R rho_bar."""
        return density / self.density_scale

    def altitude_of_r(self, r):
        """Dimensional altitude [length] of dimensionless r."""
        return r * self.planet.radius

    def speed_of_v(self, v):
        """Dimensional speed [length/time] of dimensionless v."""
        return v * self.speed_scale

    def time_of_t(self, t):
        """Dimensional time [time] of dimensionless t."""
        return t * self.time_scale

    def density_of_rho(self, rho):
        """Dimensional density [mass/length^3] of dimensionless rho."""
        return rho * self.density_scale

    @property
    def acceleration_scale(self) -> Float[Array, ""]:
        """R / T^2 = mu / R^2 [length/time^2]: a dimensionless acceleration times this."""
        return self.planet.radius / self.time_scale**2

    @property
    def r_entry(self):
        return self.r_of_altitude(self.entry.altitude)

    @property
    def v_entry(self):
        return self.v_of_speed(self.entry.speed)

    @property
    def entry_density(self):
        """Dimensional density at the entry altitude [mass/length^3]."""
        return self.planet.atmosphere.density(self.entry.altitude)

    @property
    def rho_entry(self):
        """Dimensionless density at entry."""
        return self.rho_of_density(self.entry_density)

    def rho(self, r):
        """Dimensionless density at dimensionless altitude r."""
        return self.rho_of_density(self.planet.atmosphere.density(r * self.planet.radius))

    # -- aerodynamics in dimensionless variables ----------------------------------------
    @property
    def rotation_rate(self) -> Float[Array, ""]:
        """Dimensionless rotation rate omega T (the 3-DOF model)."""
        return self.planet.rotation_rate * self.time_scale

    def condition(self, v, rho, r, t, gamma) -> FlightCondition:
        """The dimensional flight condition at dimensionless v, rho, r, t.

        Its Mach number is the speed over the atmosphere's speed of sound at the altitude
        where the atmosphere has a temperature (``has_temperature``), else NaN.
        """
        atmosphere = self.planet.atmosphere
        speed = v * self.speed_scale
        altitude = r * self.planet.radius
        if getattr(atmosphere, "has_temperature", False):
            mach = speed / atmosphere.speed_of_sound(altitude)
        else:
            mach = jnp.full_like(speed, jnp.nan)
        return FlightCondition(
            speed=speed,
            density=rho * self.density_scale,
            altitude=altitude,
            entry_speed=self.entry.speed,
            entry_density=self.entry_density,
            time=t * self.time_scale,
            flight_path_angle=gamma,
            circular_speed=self.speed_scale,
            radius=self.planet.radius,
            mach=mach,
        )

    # -- heating in dimensionless variables ---------------------------------------------
    @property
    def heat_integrand_unit(self) -> Float[Array, ""]:
        """The user's units of one dimensionless heating integrand: sqrt(rho_s) v_c^3
        [mass^1/2 length^3/2 / time^3] for Sutton-Graves (the integrand is sqrt(rho) v^3),
        and for a heating model the Sutton-Graves rate at unit nose radius, k sqrt(rho_s)
        v_c^3 [power/area] (so that its integrand is of the same size)."""
        base = jnp.sqrt(self.density_scale) * self.speed_scale**3
        return base if self.vehicle.heating is None else self.planet.sutton_graves * base

    @property
    def heat_rate_scale(self) -> Float[Array, ""]:
        """The heat rate [power/area] of a unit dimensionless heating integrand: the
        Sutton-Graves k / sqrt(r_n) times :attr:`heat_integrand_unit`, the unit itself for
        a heating model, NaN for a vehicle without heating."""
        vehicle = self.vehicle
        if vehicle.heating is not None:
            return self.heat_integrand_unit
        if vehicle.nose_radius is None:
            return jnp.asarray(jnp.nan)
        k = self.planet.sutton_graves / jnp.sqrt(vehicle.nose_radius)
        return k * self.heat_integrand_unit

    def heating_integrand(self, v, rho, r, t, gamma):
        """The dimensionless heat rate that the heating integral integrates: sqrt(rho)
        v^3 (Sutton-Graves up to k / sqrt(r_n)), or the vehicle's heating model over
        :attr:`heat_integrand_unit`."""
        heating = self.vehicle.heating
        if heating is None:
            return heating_integrand(rho, v)
        q = heating(self.condition(v, rho, r, t, gamma), self.vehicle)
        return jnp.asarray(q) / self.heat_integrand_unit

    def coefficients(self, v, rho, r, t, gamma):
        """(C_L, C_D) at dimensionless speed v, density rho, altitude r, time t."""
        cl, cd = self.vehicle.aero(self.condition(v, rho, r, t, gamma))
        return jnp.asarray(cl), jnp.asarray(cd)
