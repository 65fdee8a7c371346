"""Where a flight ends: one limits object, its defaults resolved in one place.

:class:`Limits` holds the user's limits (each may be None: the default) in the user's
units; they are array leaves, so changing them does not recompile and they may be traced
or batched. :meth:`Limits.resolve` turns them into a :class:`ResolvedLimits` of arrays,
the only place the defaults are written:

* floor altitude: 0 (the ground);
* interface altitude: the entry altitude;
* exit altitude (``solve_exact``'s skip altitude): the interface altitude;
* minimum speed: 1e-3 of the circular speed sqrt(mu / R);
* time limit: 20 T, T = sqrt(R^3 / mu) (about three orbital periods).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import equinox as eqx
from jaxtyping import Array, ArrayLike, Float

from ..core._validate import as_float
from ..core._validity import check, check_below, limit_items
from ..models._planet import Planet
from ..models._state import EntryState
from ..models._state_3d import EntryState3D

__all__ = ["Limits", "ResolvedLimits", "resolve_limits", "LIMIT_NAMES"]


def _optional_float(x):
    return None if x is None else as_float(x)


def default_min_speed(planet: Planet) -> Float[Array, ""]:
    """The default minimum speed: 1e-3 of the circular speed sqrt(mu / R) [length/time]."""
    return 1e-3 * planet.circular_speed


def default_max_time(planet: Planet) -> Float[Array, ""]:
    """The default time limit: 20 T, T = sqrt(R^3 / mu) [time] (about 3 orbital periods)."""
    return 20.0 * planet.time_scale


class ResolvedLimits(eqx.Module):
    """Every limit of a flight as an array [user's units]; see :class:`Limits`."""

    floor_altitude: Float[Array, "*b"]
    exit_altitude: Float[Array, "*b"]
    interface_altitude: Float[Array, "*b"]
    min_speed: Float[Array, "*b"]
    max_time: Float[Array, "*b"]

    def items(self) -> list:
        """The validity items of the limits (for the concrete and the traced checks)."""
        return limit_items(
            floor=self.floor_altitude,
            exit_altitude=self.exit_altitude,
            interface=self.interface_altitude,
            min_speed=self.min_speed,
            max_time=self.max_time,
        )


class Limits(eqx.Module):
    """Where a flight ends [user's units]; None means the default.

    Attributes:
        floor_altitude: the flight ends descending through this altitude [length]
            (default 0, the ground).
        exit_altitude: the flight ends climbing through this altitude [length] (default:
            the interface altitude): a skip-out. ``solve_exact``'s ``skip_altitude``. In
            ``metrics``, an entry at or above it that is climbing ends at once (a skip-out
            at time 0).
        interface_altitude: the top of the atmosphere for capture [length] (default: the
            entry altitude); climbing back above it is a skip. Read by ``metrics``.
        min_speed: the flight ends below this speed [length/time] (default 1e-3 of the
            circular speed).
        max_time: time limit [time] (default 20 T, T = sqrt(R^3 / mu)).
    """

    floor_altitude: Float[ArrayLike, ""] | None = eqx.field(default=None, converter=_optional_float)
    exit_altitude: Float[ArrayLike, ""] | None = eqx.field(default=None, converter=_optional_float)
    interface_altitude: Float[ArrayLike, ""] | None = eqx.field(
        default=None, converter=_optional_float
    )
    min_speed: Float[ArrayLike, ""] | None = eqx.field(default=None, converter=_optional_float)
    max_time: Float[ArrayLike, ""] | None = eqx.field(default=None, converter=_optional_float)

    def resolve(self, planet: Planet, entry: EntryState | EntryState3D) -> ResolvedLimits:
        """Every limit as an array, the defaults filled in (the one place they are)."""
        floor = as_float(0.0) if self.floor_altitude is None else self.floor_altitude
        interface = entry.altitude if self.interface_altitude is None else self.interface_altitude
        exit_alt = interface if self.exit_altitude is None else self.exit_altitude
        vmin = default_min_speed(planet) if self.min_speed is None else self.min_speed
        tmax = default_max_time(planet) if self.max_time is None else self.max_time
        return ResolvedLimits(floor, exit_alt, as_float(interface), vmin, tmax)

    def check(self, planet: Planet, entry: EntryState | EntryState3D) -> ResolvedLimits:
        """Resolve, and raise ``ValueError`` (naming the limit) for bad concrete values."""
        resolved = self.resolve(planet, entry)
        check(resolved.items())
        check_below("floor_altitude", resolved.floor_altitude, "entry.altitude", entry.altitude)
        return resolved


#: The fields of :class:`Limits`, the keywords :func:`resolve_limits` accepts.
LIMIT_NAMES = (
    "floor_altitude",
    "exit_altitude",
    "interface_altitude",
    "min_speed",
    "max_time",
)


def resolve_limits(limits: Limits | None, keywords: Mapping[str, Any], where: str) -> Limits:
    """The limits of a call: ``limits`` or the flat keywords (not both).

    ``keywords`` maps :data:`LIMIT_NAMES` to the caller's keyword values (None: not given).
    """
    given = {k: v for k, v in keywords.items() if v is not None}
    unknown = sorted(set(given) - set(LIMIT_NAMES))
    if unknown:
        raise TypeError(f"{where}() got unexpected limit keyword(s) {unknown}")
    if limits is None:
        return Limits(**given)
    if not isinstance(limits, Limits):
        raise ValueError(f"limits must be a jaxentry.Limits; got {type(limits)!r}")
    if given:
        raise ValueError(
            f"{where}(): give either limits or limit keywords ({sorted(given)}), not both"
        )
    return limits
