"""jaxentry: differentiable JAX solvers for planar atmospheric entry.

Exact solves of the full equations with diffrax, and the series solution of
"Series Solution of Equations for Re-Entry Vehicles with Variable Lift and Drag
Coefficients" to any order; jit-compiled, vmap-able and differentiable.
"""

from . import (
    _config,  # noqa: F401  (float64 by default)
    aero,
    atmosphere,
    paper,
    planets,
)
from ._exact import solve_exact
from ._planet import Planet
from ._problem import EntryProblem
from ._state import EntryState
from ._status import Status, status_message
from ._trajectory import SeriesDiagnostics, Trajectory
from ._vehicle import Vehicle

__version__ = "0.1.0"

__all__ = [
    "EntryProblem",
    "EntryState",
    "Planet",
    "SeriesDiagnostics",
    "Status",
    "Trajectory",
    "Vehicle",
    "aero",
    "atmosphere",
    "paper",
    "planets",
    "solve_exact",
    "status_message",
    "__version__",
]
