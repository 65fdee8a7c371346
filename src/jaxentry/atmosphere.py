"""Public namespace ``jaxentry.atmosphere``: re-exports :mod:`jaxentry.models._atmosphere` and
:func:`us76` (``models/_us76.py``) and :class:`Perturbed` (``models/_atmosphere_perturbed.py``)."""

from .models import _atmosphere as _impl
from .models._atmosphere import (
    AIR_GAS_CONSTANT,
    AIR_HEAT_CAPACITY_RATIO,
    AbstractAtmosphere,
    Exponential,
    Tabulated,
)
from .models._atmosphere_perturbed import Perturbed
from .models._us76 import us76

__doc__ = _impl.__doc__

__all__ = [
    "AbstractAtmosphere",
    "Exponential",
    "Tabulated",
    "Perturbed",
    "us76",
    "AIR_GAS_CONSTANT",
    "AIR_HEAT_CAPACITY_RATIO",
]
