"""Public namespace ``jaxentry.atmosphere``: re-exports :mod:`jaxentry.models._atmosphere`,
:func:`us76` (``models/_us76.py``), :class:`Perturbed` (``models/_atmosphere_perturbed.py``)
and the GRAM profiles :func:`mars_gram`, :func:`venus_gram`, :func:`titan_gram`
(``models/_gram.py``)."""

from .models import _atmosphere as _impl
from .models._atmosphere import (
    AIR_GAS_CONSTANT,
    AIR_HEAT_CAPACITY_RATIO,
    AbstractAtmosphere,
    Exponential,
    Tabulated,
)
from .models._atmosphere_perturbed import Perturbed
from .models._gram import mars_gram, titan_gram, venus_gram
from .models._us76 import us76

__doc__ = _impl.__doc__

__all__ = [
    "AbstractAtmosphere",
    "Exponential",
    "Tabulated",
    "Perturbed",
    "us76",
    "mars_gram",
    "venus_gram",
    "titan_gram",
    "AIR_GAS_CONSTANT",
    "AIR_HEAT_CAPACITY_RATIO",
]
