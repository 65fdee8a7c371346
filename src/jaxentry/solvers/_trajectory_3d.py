"""The 3-DOF solution type: the planar ``Trajectory`` fields and the lateral ones."""

from __future__ import annotations

import jax.numpy as jnp
from jaxtyping import Array, Bool, Float, Int

from ._trajectory import AbstractTrajectory

__all__ = ["Trajectory3D"]

#: the per-point state fields, in table order
POINT_FIELDS = (
    "altitude",
    "speed",
    "flight_path_angle",
    "time",
    "downrange",
    "heat_integral",
    "longitude",
    "latitude",
    "heading",
    "crossrange",
    "dynamic_pressure",
)


class Trajectory3D(AbstractTrajectory):
    """States of a 3-DOF solve at the requested outputs, in the user's units.

    Every field of :class:`~jaxentry.Trajectory` is here with the same meaning and
    units (so code written for planar trajectories reads these), plus the lateral state.

    Attributes:
        altitude, speed, flight_path_angle, time, heat_integral, reached, status: as in
            :class:`~jaxentry.Trajectory`; speed and flight-path angle are
            planet-relative.
        downrange: along-track distance [length] on the sphere of the planet's radius,
            along the great circle through the entry point in the entry heading, in
            (-pi R, pi R].
        crossrange: distance [length] from that great circle, positive to the right of
            the entry heading.
        longitude: planet-fixed longitude [rad], east positive, continuous (not wrapped).
        latitude: geocentric latitude [rad].
        heading: planet-relative heading [rad], clockwise from north, continuous.
        dynamic_pressure: 0.5 rho v^2 with the planet-relative speed
            [mass/(length time^2)].
        final_*: the state where the solve ended.
        mach: the Mach number at each output (planet-relative speed over the local speed
            of sound), where the planet's atmosphere has a temperature (e.g.
            ``planets.EARTH_US76``); ``None`` otherwise.
    """

    altitude: Float[Array, "*batch n"]
    speed: Float[Array, "*batch n"]
    flight_path_angle: Float[Array, "*batch n"]
    time: Float[Array, "*batch n"]
    downrange: Float[Array, "*batch n"]
    heat_integral: Float[Array, "*batch n"]
    longitude: Float[Array, "*batch n"]
    latitude: Float[Array, "*batch n"]
    heading: Float[Array, "*batch n"]
    crossrange: Float[Array, "*batch n"]
    dynamic_pressure: Float[Array, "*batch n"]
    reached: Bool[Array, "*batch n"]
    status: Int[Array, "*batch"]
    final_altitude: Float[Array, "*batch"]
    final_speed: Float[Array, "*batch"]
    final_flight_path_angle: Float[Array, "*batch"]
    final_time: Float[Array, "*batch"]
    final_downrange: Float[Array, "*batch"]
    final_longitude: Float[Array, "*batch"]
    final_latitude: Float[Array, "*batch"]
    final_heading: Float[Array, "*batch"]
    final_crossrange: Float[Array, "*batch"]
    mach: Float[Array, "*batch n"] | None = None

    def _point_fields(self) -> tuple[str, ...]:
        return POINT_FIELDS + (("mach",) if self.mach is not None else ())

    @property
    def latitude_deg(self) -> Float[Array, "*batch n"]:
        """Latitude in degrees."""
        return jnp.rad2deg(self.latitude)

    @property
    def longitude_deg(self) -> Float[Array, "*batch n"]:
        """Longitude in degrees."""
        return jnp.rad2deg(self.longitude)

    @property
    def heading_deg(self) -> Float[Array, "*batch n"]:
        """Heading in degrees, clockwise from north."""
        return jnp.rad2deg(self.heading)
