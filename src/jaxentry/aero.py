"""Public namespace ``jaxentry.aero``: re-exports :mod:`jaxentry.models._aero`."""

from .models import _aero as _impl
from .models._aero import (
    AbstractAero,
    Constant,
    FlightCondition,
    FromCallable,
    ParabolicPolar,
    Polynomial,
    Tabulated,
)

__doc__ = _impl.__doc__

__all__ = [
    "FlightCondition",
    "AbstractAero",
    "Constant",
    "Polynomial",
    "ParabolicPolar",
    "Tabulated",
    "FromCallable",
]
