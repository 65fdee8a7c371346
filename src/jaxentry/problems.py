"""Public namespace ``jaxentry.problems``: re-exports
:mod:`jaxentry.studies._optimal_entry_problems` (``import jaxentry.problems``: not
imported by ``import jaxentry``)."""

from .studies import _optimal_entry_problems as _impl
from .studies._optimal_entry_problems import (
    OptimalEntryProblem,
    shuttle_aero,
    shuttle_heat_rate,
    shuttle_max_crossrange,
)

__doc__ = _impl.__doc__

__all__ = [
    "OptimalEntryProblem",
    "shuttle_max_crossrange",
    "shuttle_aero",
    "shuttle_heat_rate",
]
