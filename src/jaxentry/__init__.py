"""jaxentry: differentiable JAX solvers for planar atmospheric entry.

Exact solves of the full equations with diffrax, and the series solution of
"Series Solution of Equations for Re-Entry Vehicles with Variable Lift and Drag
Coefficients" to any order; jit-compiled, vmap-able and differentiable.
"""

from importlib import metadata as _metadata

from . import (
    _config,  # noqa: F401  (float64 by default)
    aero,
    approximations,
    atmosphere,
    dispersions,
    guidance,
    heating,
    paper,
    planets,
    programs,
)
from .core._status import (
    CorridorStatus,
    Outcome,
    Status,
    corridor_status_message,
    outcome_message,
    status_message,
)
from .core._validate import Rule
from .equations._capture_burns import CaptureBurns, capture_burns
from .equations._formulas import dynamic_pressure, stagnation_pressure
from .equations._problem import EntryProblem
from .equations._radiative import TauberSutton, radiative_heat_rate
from .models._aero import LiftSign
from .models._planet import Planet
from .models._state import EntryState
from .models._state_3d import EntryState3D
from .models._vehicle import Vehicle
from .solvers._exact import solve_exact
from .solvers._guided import GuidedFlight, fly_guided
from .solvers._limits import Limits
from .solvers._metrics import (
    Metrics,
    MetricsOptions,
    heat_rate,
    keplerian_apsides,
    load_factor,
    metrics,
)
from .solvers._metrics_result import Metrics3D
from .solvers._options import SolverOptions
from .solvers._series import (
    PaperTerms,
    SeriesTerms,
    series_terms,
    series_terms_paper,
    solve_series,
    solve_series_orders,
)
from .solvers._trajectory import SeriesDiagnostics, Trajectory
from .solvers._trajectory_3d import Trajectory3D
from .studies._corridor import Corridor, CorridorLimit, corridor
from .studies._fit import FitResult, FitTarget, fit_lift_program
from .studies._grid import Grid
from .studies._monte_carlo import MonteCarloResult, monte_carlo
from .studies._optimise import (
    Constraint,
    OptimiseResult,
    final_altitude_window,
    final_speed_window,
    max_dynamic_pressure,
    max_heat_rate,
    max_load_factor,
    no_skip_out,
    optimise_program,
)
from .studies._path_constraints import PathConstraint, heat_rate_path
from .studies._reference import TrackingReference, tracking_reference
from .studies._sensitivity import (
    LinearCovariance,
    Sensitivities,
    linear_covariance,
    sensitivities,
    set_parameters,
)
from .studies._sweep import MetricsFn, SweepResult, SweepRun, sweep

try:  # the version is written once, in pyproject.toml
    __version__ = _metadata.version("jaxentry")
except _metadata.PackageNotFoundError:  # pragma: no cover - running from an uninstalled tree
    __version__ = "0+unknown"

__all__ = [
    "EntryProblem",
    "EntryState",
    "EntryState3D",
    "Metrics",
    "Metrics3D",
    "MetricsFn",
    "MetricsOptions",
    "Outcome",
    "SweepResult",
    "SweepRun",
    "Grid",
    "FitResult",
    "FitTarget",
    "Planet",
    "SeriesDiagnostics",
    "Status",
    "Trajectory",
    "Trajectory3D",
    "Vehicle",
    "aero",
    "approximations",
    "atmosphere",
    "capture_burns",
    "CaptureBurns",
    "dispersions",
    "guidance",
    "heating",
    "fly_guided",
    "GuidedFlight",
    "tracking_reference",
    "TrackingReference",
    "paper",
    "planets",
    "programs",
    "fit_lift_program",
    "Constraint",
    "OptimiseResult",
    "final_altitude_window",
    "final_speed_window",
    "max_heat_rate",
    "PathConstraint",
    "heat_rate_path",
    "max_dynamic_pressure",
    "max_load_factor",
    "no_skip_out",
    "optimise_program",
    "LinearCovariance",
    "MonteCarloResult",
    "Sensitivities",
    "linear_covariance",
    "monte_carlo",
    "sensitivities",
    "set_parameters",
    "heat_rate",
    "radiative_heat_rate",
    "TauberSutton",
    "dynamic_pressure",
    "stagnation_pressure",
    "keplerian_apsides",
    "load_factor",
    "metrics",
    "solve_exact",
    "solve_series",
    "solve_series_orders",
    "series_terms",
    "series_terms_paper",
    "SeriesTerms",
    "PaperTerms",
    "sweep",
    "status_message",
    "outcome_message",
    "corridor_status_message",
    "Limits",
    "Rule",
    "SolverOptions",
    "Corridor",
    "CorridorLimit",
    "CorridorStatus",
    "LiftSign",
    "corridor",
    "__version__",
]
