"""Public namespace ``jaxentry.planets``: re-exports :mod:`jaxentry.models._planets`."""

from .models import _planets as _impl
from .models._planets import (
    EARTH,
    EARTH_1963,
    EARTH_US76,
    MARS,
    MARS_GRAM,
    SUTTON_GRAVES_FT_SLUG_PER_SI,
    TITAN,
    TITAN_GRAM,
    VENUS,
    VENUS_GRAM,
)

__doc__ = _impl.__doc__

__all__ = [
    "EARTH_1963",
    "EARTH",
    "EARTH_US76",
    "MARS",
    "MARS_GRAM",
    "VENUS",
    "VENUS_GRAM",
    "TITAN",
    "TITAN_GRAM",
    "SUTTON_GRAVES_FT_SLUG_PER_SI",
]
