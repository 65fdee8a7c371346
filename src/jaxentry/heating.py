"""Public namespace ``jaxentry.heating``: heat-rate correlations for
``Vehicle(heating=...)`` (re-exports :mod:`jaxentry.models._heating`)."""

from .models import _heating as _impl
from .models._heating import AbstractHeating, AngleOfAttackHeating, HeatRateFunction

__doc__ = _impl.__doc__

__all__ = ["AbstractHeating", "HeatRateFunction", "AngleOfAttackHeating"]
