"""Public namespace ``jaxentry.atmosphere``: re-exports :mod:`jaxentry.models._atmosphere`."""

from .models import _atmosphere as _impl
from .models._atmosphere import (
    AbstractAtmosphere,
    Exponential,
    Tabulated,
)

__doc__ = _impl.__doc__

__all__ = [
    "AbstractAtmosphere",
    "Exponential",
    "Tabulated",
]
