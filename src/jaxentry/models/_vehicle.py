"""The vehicle: a point mass with an area-to-mass ratio and an aero model."""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ..core._validate import Rule, as_float, check_positive
from ..core._validity import check
from ._aero import AbstractAero
from ._heating import AbstractHeating

__all__ = ["Vehicle"]


def _optional_float(x):
    return None if x is None else as_float(x)


class Vehicle(eqx.Module):
    """A point-mass entry vehicle.

    Arguments:
        area_over_mass: reference area over mass A/m [length^2/mass].
        aero: lift and drag model, :class:`jaxentry.aero.AbstractAero`.
        nose_radius: effective nose radius [length] for stagnation-point heating
            (Sutton-Graves, with the planet's ``sutton_graves`` constant); ``None`` if
            heating is not wanted or ``heating`` gives it.
        heating: another heat-rate correlation, :class:`jaxentry.heating.AbstractHeating`
            (the metrics' peak heat rate and heat load, and ``solve_exact``'s
            ``heat_integral``, are then that correlation's); at most one of
            ``nose_radius`` and ``heating``.
    """

    area_over_mass: Float[Array, ""] = eqx.field(converter=as_float)
    aero: AbstractAero
    nose_radius: Float[Array, ""] | None = eqx.field(converter=_optional_float, default=None)
    heating: AbstractHeating | None = None

    def validity(self) -> list:
        """``(Rule, value)`` items: area over mass > 0 and, if given, nose radius > 0."""
        items = [
            (Rule("area_over_mass", 0.0, lo_open=True, unit="(length^2/mass)"), self.area_over_mass)
        ]
        if self.nose_radius is not None:
            items.append(
                (Rule("nose_radius", 0.0, lo_open=True, unit="(length)"), self.nose_radius)
            )
        return items

    def __check_init__(self):
        check(self.validity())
        if self.heating is not None:
            if not isinstance(self.heating, AbstractHeating):
                raise TypeError(
                    "heating must be a jaxentry.heating.AbstractHeating model or None; got "
                    f"{type(self.heating).__name__}"
                )
            if self.nose_radius is not None:
                raise ValueError(
                    "give nose_radius (Sutton-Graves heating) or heating (another "
                    "correlation), not both"
                )
            self.heating.check(self)

    @property
    def has_heating(self) -> bool:
        """Whether the flights compute a heat rate (a nose radius or a heating model)."""
        return self.nose_radius is not None or self.heating is not None

    @classmethod
    def from_ballistic_coefficient(
        cls,
        ballistic_coefficient: Float[ArrayLike, ""],
        aero: AbstractAero,
        *,
        drag_coefficient: Float[ArrayLike, ""] | None = None,
        nose_radius: Float[ArrayLike, ""] | None = None,
    ) -> Vehicle:
        """Build from the ballistic coefficient B = m / (C_D A) [mass/length^2].

        ``drag_coefficient`` is the C_D that B refers to; it defaults to the aero model's
        reference drag (its constant C_D, or C_D0 of a polar).
        """
        check_positive("ballistic_coefficient", ballistic_coefficient, unit="(mass/length^2)")
        cd = aero.reference_drag() if drag_coefficient is None else as_float(drag_coefficient)
        if cd is None:
            raise ValueError(
                "drag_coefficient must be given (> 0) for an aero model without a reference C_D"
            )
        check_positive("drag_coefficient", cd)
        return cls(1.0 / (as_float(ballistic_coefficient) * cd), aero, nose_radius)

    def ballistic_coefficient(self, drag_coefficient: Float[ArrayLike, ""] | None = None):
        """m / (C_D A) [mass/length^2] for ``drag_coefficient`` (default: reference C_D)."""
        cd = self.aero.reference_drag() if drag_coefficient is None else drag_coefficient
        if cd is None:
            raise ValueError("drag_coefficient must be given for this aero model")
        return 1.0 / (self.area_over_mass * jnp.asarray(cd))
