"""Heat-rate correlations the flights integrate and watch, beyond Sutton-Graves.

A vehicle's heating is Sutton-Graves by default (``Vehicle(nose_radius=...)``, the
planet's constant). A :class:`AbstractHeating` model on ``Vehicle(heating=...)`` replaces
it: the metrics flight then reports that correlation's peak heat rate and heat load, and
``solve_exact``'s ``heat_integral`` is its heat load. The model sees the dimensional
flight condition and the vehicle (so a correlation may read the vehicle's angle-of-attack
program, which a lift-program optimisation changes).
"""

from __future__ import annotations

import abc
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import equinox as eqx
from jaxtyping import Array

from ._aero import FlightCondition

if TYPE_CHECKING:  # pragma: no cover
    from ._vehicle import Vehicle

__all__ = ["AbstractHeating", "HeatRateFunction", "AngleOfAttackHeating"]


class AbstractHeating(eqx.Module):
    """A heat-rate correlation: ``model(condition, vehicle) -> q`` [power/area, the
    user's units], at the dimensional :class:`~jaxentry.aero.FlightCondition`."""

    @abc.abstractmethod
    def __call__(self, condition: FlightCondition, vehicle: Vehicle) -> Array:
        """The heat rate [power/area] at ``condition``."""

    def check(self, vehicle: Vehicle) -> None:
        """Raise ``ValueError`` (naming ``heating``) if this model cannot be used with
        ``vehicle``; called when the vehicle is built (nothing to check by default)."""


class HeatRateFunction(AbstractHeating):
    """A heat rate of the flight condition alone: ``fn(condition) -> q`` [power/area].

    Arguments:
        fn: held static (define it once at module level), e.g. a Sutton-Graves rate with
            another constant, ``lambda c: k * jnp.sqrt(c.density / r_n) * c.speed**3``.
    """

    fn: Callable[[FlightCondition], Any] = eqx.field(static=True)

    def __call__(self, condition, vehicle):
        return self.fn(condition)


class AngleOfAttackHeating(AbstractHeating):
    """A heat rate of density, speed and angle of attack, the angle read from the
    vehicle's own :class:`~jaxentry.programs.AngleOfAttack` program at the condition (so
    a program optimisation sees the heat rate change with it).

    Arguments:
        correlation: ``fn(density [mass/length^3], speed [length/time], alpha [rad]) ->
            q [power/area]``, held static; e.g. Betts' Shuttle leading-edge rate,
            :func:`jaxentry.problems.shuttle_heat_rate`.
    """

    correlation: Callable[[Array, Array, Array], Any] = eqx.field(static=True)

    def check(self, vehicle):
        from ._programs import AngleOfAttack

        if not isinstance(vehicle.aero, AngleOfAttack):
            raise ValueError(
                "heating=AngleOfAttackHeating needs vehicle.aero to be an AngleOfAttack "
                f"program (it reads the angle of attack); got {type(vehicle.aero).__name__}"
            )

    def __call__(self, condition, vehicle):
        alpha = vehicle.aero.angle(condition)
        return self.correlation(condition.density, condition.speed, alpha)
