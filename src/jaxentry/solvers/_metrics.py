"""Trajectory metrics: loads, heating, range, skip-out and capture, exit orbit.

:func:`metrics` integrates the full equations (2a), (2b), (3) from entry to the end of the
flight (the floor, an exit through the atmospheric interface, the minimum speed or the time
limit) as a ``lax.scan`` of event-terminated ``diffeqsolve`` segments. Besides the
terminating events, each segment ends at the next **extremum** of the trajectory, found
as a root-found event with a real-valued condition:

* a peak of the aerodynamic load factor, where ``d n / d t = 0`` (down-crossing);
* a peak of the Sutton-Graves heat rate, where ``d q / d t = 0`` (down-crossing);
* a periapsis (altitude minimum, the flight-path angle crosses 0 upwards) and an apex
  (altitude maximum, downwards).

``d n / d t`` is the exact derivative along the solution: the Jacobian-vector product of
the load with the vector field :func:`jaxentry.equations._dynamics.time_vector_field`. Peaks are
therefore the solver's own, to the root finder's tolerance, and differentiable (the
event time has a derivative because the condition is real-valued). The global peaks are
the largest over all extrema and end points found.
"""

from __future__ import annotations

import diffrax
from jaxtyping import ArrayLike, Float

from ..core._status import NORMAL_END, Outcome
from ..core._validity import check, check_one_flight, entry_items, planet_items, vehicle_items
from ..equations._formulas import heat_rate, keplerian_apsides, load_factor
from ..equations._problem import EntryProblem
from ..models._planet import Planet
from ..models._programs import AbstractSchedule
from ..models._state import EntryState
from ..models._state_3d import EntryState3D
from ..models._vehicle import Vehicle
from ._flight import fly
from ._hints import forward_mode_hint
from ._limits import Limits, resolve_limits
from ._metrics_result import Metrics, Metrics3D
from ._options import SolverOptions, resolve_options
from ._state_model import state_model

__all__ = [
    "Metrics",
    "MetricsOptions",
    "NORMAL_END",
    "Outcome",
    "metrics",
    "load_factor",
    "heat_rate",
    "keplerian_apsides",
]

#: The options of :func:`metrics`: the one options object of every time-domain solve
#: (the old name, kept).
MetricsOptions = SolverOptions


@forward_mode_hint
def metrics(
    planet: Planet,
    vehicle: Vehicle,
    entry: EntryState | EntryState3D,
    *,
    bank: AbstractSchedule | Float[ArrayLike, ""] | None = None,
    limits: Limits | None = None,
    options: SolverOptions | None = None,
    floor_altitude: Float[ArrayLike, ""] | None = None,
    exit_altitude: Float[ArrayLike, ""] | None = None,
    interface_altitude: Float[ArrayLike, ""] | None = None,
    min_speed: Float[ArrayLike, ""] | None = None,
    max_time: Float[ArrayLike, ""] | None = None,
    equations: str | None = None,
    solver: diffrax.AbstractSolver | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    max_steps: int | None = None,
    dtmax: float | None = None,
    max_events: int | None = None,
    stop_at_apex: bool | None = None,
    adjoint: diffrax.AbstractAdjoint | None = None,
    **option_kwargs,
) -> Metrics | Metrics3D:
    """Loads, heating, range and capture of one flight (jit-, vmap- and grad-able).

    Arguments:
        planet, vehicle, entry: the problem, in the user's consistent units. Heating
            metrics need ``vehicle.nose_radius``. An :class:`~jaxentry.EntryState3D`
            flies the 3-DOF model over the rotating, oblate planet (diffrax path) and
            returns a :class:`~jaxentry.Metrics3D` (with ``crossrange`` and the final
            longitude, latitude and heading).
        bank: the 3-DOF model's bank angle [rad], a number or a schedule (as for
            :func:`~jaxentry.solve_exact`); default 0. Only for an ``EntryState3D``.
        limits: a :class:`~jaxentry.Limits`; or give its fields as keywords:
            ``floor_altitude``: the flight ends here [length] (default: the ground);
            ``exit_altitude``: the flight ends climbing through this altitude [length]
            (default: the interface altitude; set it above the interface to follow a
            skip further); ``interface_altitude``: the top of the atmosphere for capture
            [length] (default: the entry altitude; climbing back above it is a skip, not
            captured); ``min_speed``: the flight ends below this speed [length/time]
            (default 1e-3 of the circular speed); ``max_time``: time limit [time] (default
            20 T, T = sqrt(R^3 / mu)).
        options: a :class:`~jaxentry.SolverOptions` (``MetricsOptions`` is the same
            class); or give its fields as keywords (``rtol``, ``atol``, ``max_steps``,
            ``dtmax``, ``max_events``, ``equations``, ``solver``, ``adjoint``,
            ``stop_at_apex``, ``stepsize_controller``, ``root_finder``, ``dt0``).

    Returns:
        :class:`Metrics`. A failed solve or bad traced input gives a non-normal ``status``
        (for example ``Status.INVALID_INPUT``) and NaN floats, never a silent NaN.

    Raises:
        ValueError: for bad concrete input, naming the argument and its allowed range.
    """
    keywords = dict(
        equations=equations, solver=solver, rtol=rtol, atol=atol, max_steps=max_steps,
        dtmax=dtmax, max_events=max_events, stop_at_apex=stop_at_apex, adjoint=adjoint,
        **option_kwargs,
    )  # fmt: skip
    opts = resolve_options(options, keywords, "metrics")
    lim = resolve_limits(
        limits,
        dict(floor_altitude=floor_altitude, exit_altitude=exit_altitude,
             interface_altitude=interface_altitude, min_speed=min_speed, max_time=max_time),
        "metrics",
    )  # fmt: skip
    check_one_flight(entry, "metrics")
    check(entry_items(entry) + vehicle_items(vehicle) + planet_items(planet))
    resolved = lim.check(planet, entry)
    model = state_model(entry, bank, opts, planet.atmosphere)
    return fly(EntryProblem(planet, vehicle, entry), resolved, opts, model=model)
