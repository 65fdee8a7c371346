"""The one diffrax call of the time-domain solvers, and what they share around it.

``solve_exact`` and ``metrics`` both integrate ``_dynamics.time_vector_field`` as a
``lax.scan`` of event-terminated segments. This module holds the pieces they share: the
traced input check and sanitisation, the initial state, the step-size controller, the
``diffeqsolve`` call itself, and the mapping of a segment's end to a :class:`Status`.
"""

from __future__ import annotations

from typing import Protocol

import diffrax
import equinox as eqx
import jax.numpy as jnp
from jaxtyping import Array, Bool, Float

from ..core._status import Status
from ..core._validity import entry_items, holds, planet_items, vehicle_items
from ..equations._dynamics import time_vector_field
from ..equations._problem import EntryProblem
from ..models._state import EntryState

RUNNING = -1  # not a Status: "this segment ended at a non-terminal event"


class SolveOptions(Protocol):
    """What :func:`integrate` reads from a solver's static options."""

    solver: diffrax.AbstractSolver
    rtol: float
    atol: float
    max_steps: int
    adjoint: diffrax.AbstractAdjoint
    equations: str
    dtmax: float | None


def default_min_speed(planet):
    """The default minimum speed: 1e-3 of the circular speed sqrt(mu / R) [length/time]."""
    return 1e-3 * planet.circular_speed


def default_max_time(planet):
    """The default time limit: 20 T, T = sqrt(R^3 / mu) [time] (about 3 orbital periods)."""
    return 20.0 * planet.time_scale


def working_eps() -> float:
    """Machine epsilon of the default float dtype (float64 unless JAXENTRY_FLOAT32=1)."""
    return float(jnp.finfo(jnp.result_type(float)).eps)


def root_tolerance() -> float:
    """Relative tolerance for event root finding at the working precision."""
    return max(1e-12, 1e3 * working_eps())


def problem_items(problem: EntryProblem) -> list:
    """The validity items of a problem's entry state, vehicle and planet."""
    return (
        entry_items(problem.entry) + vehicle_items(problem.vehicle) + planet_items(problem.planet)
    )


def input_ok(problem: EntryProblem, alts, ts, floor, limits=()) -> Bool[Array, ""]:
    """Traced validity of the inputs: the same items that raise when concrete
    (:mod:`jaxentry.core._validity`), plus the requested outputs and ``limits`` items."""
    e = problem.entry
    ok = holds(problem_items(problem) + list(limits))
    ok &= e.altitude > floor
    if alts is not None:
        ok &= jnp.all(jnp.isfinite(alts)) & (alts[0] <= e.altitude) & (alts[-1] > floor)
        if alts.shape[0] > 1:
            ok &= jnp.all(jnp.diff(alts) < 0)
    if ts is not None:
        ok &= jnp.all(jnp.isfinite(ts)) & jnp.all(ts >= 0)
        if ts.shape[0] > 1:
            ok &= jnp.all(jnp.diff(ts) > 0)
    return ok


def sanitise(problem: EntryProblem, ok) -> EntryProblem:
    """Replace the entry state of invalid inputs by a benign one (it is never integrated)."""
    e = problem.entry
    safe = EntryState(
        jnp.where(ok, e.altitude, 1.0),
        jnp.where(ok, e.speed, 1.0),
        jnp.where(ok, e.flight_path_angle, -0.1),
    )
    am = jnp.where(ok, problem.vehicle.area_over_mass, 1.0)
    problem = eqx.tree_at(lambda p: p.entry, problem, safe)
    return eqx.tree_at(lambda p: p.vehicle.area_over_mass, problem, am)


def initial_state(problem: EntryProblem) -> Float[Array, "5"]:
    """(r, v, gamma, phi, w) at entry, dimensionless."""
    z = jnp.zeros_like(problem.r_entry)
    return jnp.stack([problem.r_entry, problem.v_entry, problem.entry.flight_path_angle, z, z])


def cond_floor(t, y, args, **kwargs):
    """Event condition: altitude above the floor (``args.r_floor``, dimensionless)."""
    return y[0] - args.r_floor


def cond_speed(t, y, args, **kwargs):
    """Event condition: speed above the minimum (``args.v_min``, dimensionless)."""
    return y[1] - args.v_min


def integrate(event: diffrax.Event, args, t0, t1, y0, opts: SolveOptions, ts=None):
    """One event-terminated ``diffeqsolve`` of the time-form equations.

    ``args.problem`` must be the :class:`EntryProblem`. Returns (solution, saved ts, saved
    ys, final t, final y); the saved ones are ``None`` without ``ts``. A NaN state fails
    fast: the controller's ``dtmin`` with ``force_dtmin=False`` ends that solve (and only
    that element of a batch) instead of rejecting steps until ``max_steps``.
    """

    def vf(t, y, a):
        return time_vector_field(t, y, a.problem, opts.equations)

    controller = diffrax.PIDController(
        rtol=opts.rtol,
        atol=opts.atol,
        dtmin=max(1e-11, 100 * working_eps()),
        force_dtmin=False,
        dtmax=opts.dtmax,
    )
    saveat = (
        diffrax.SaveAt(t1=True)
        if ts is None
        else diffrax.SaveAt(subs=[diffrax.SubSaveAt(ts=ts), diffrax.SubSaveAt(t1=True)])
    )
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(vf),
        opts.solver,
        t0=t0,
        t1=t1,
        dt0=None,
        y0=y0,
        args=args,
        saveat=saveat,
        stepsize_controller=controller,
        event=event,
        max_steps=opts.max_steps,
        adjoint=opts.adjoint,
        throw=False,
    )
    if ts is None:
        return sol, None, None, sol.ts[-1], sol.ys[-1]
    return sol, sol.ts[0], sol.ys[0], sol.ts[1][-1], sol.ys[1][-1]


def end_status(sol, y, codes) -> Array:
    """Status of a segment's end.

    ``codes[i]`` is the status that event ``i`` means (``RUNNING`` for a non-terminal
    one). No event means the time limit; solver failures and a non-finite end state
    override the event.
    """
    status = jnp.asarray(RUNNING)
    mask = list(sol.event_mask)
    for m, code in zip(mask[::-1], tuple(codes)[::-1], strict=True):
        status = jnp.where(m, code, status)
    any_event = jnp.any(jnp.stack([jnp.asarray(m) for m in mask]))
    res = sol.result
    ok = (res == diffrax.RESULTS.successful) | (res == diffrax.RESULTS.event_occurred)
    status = jnp.where(any_event, status, Status.TIME_LIMIT)
    status = jnp.where(res == diffrax.RESULTS.max_steps_reached, Status.MAX_STEPS, status)
    other = ~ok & (res != diffrax.RESULTS.max_steps_reached)
    status = jnp.where(other, Status.SOLVER_FAILED, status)
    return jnp.where(jnp.all(jnp.isfinite(y)), status, Status.NONFINITE)
