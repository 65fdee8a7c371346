"""The entry state and the sign convention used everywhere in jaxentry.

Convention (written down once): the flight-path angle ``gamma`` is the angle between the
velocity and the local horizontal, in radians, **negative below the horizontal**
(descending). The paper's theta is measured below the horizontal: ``theta = -gamma``.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ..core._validate import as_float

__all__ = ["EntryState"]


class EntryState(eqx.Module):
    """The state at the entry interface.

    Arguments:
        altitude: altitude above the surface [length], >= 0.
        speed: speed [length/time], > 0.
        flight_path_angle: flight-path angle gamma [rad], negative below the horizontal.

    Values are checked by the solvers (which know the planet), not here, so that an
    ``EntryState`` of tracers or of a batch can always be built.
    """

    altitude: Float[Array, "*batch"] = eqx.field(converter=as_float)
    speed: Float[Array, "*batch"] = eqx.field(converter=as_float)
    flight_path_angle: Float[Array, "*batch"] = eqx.field(converter=as_float)

    @classmethod
    def from_degrees(
        cls,
        altitude: Float[ArrayLike, "*batch"],
        speed: Float[ArrayLike, "*batch"],
        flight_path_angle_deg: Float[ArrayLike, "*batch"],
    ) -> EntryState:
        """Build with the flight-path angle in degrees (negative below the horizontal)."""
        return cls(altitude, speed, jnp.deg2rad(as_float(flight_path_angle_deg)))

    @property
    def flight_path_angle_deg(self) -> Float[Array, "*batch"]:
        """Flight-path angle in degrees, negative below the horizontal."""
        return jnp.rad2deg(self.flight_path_angle)
