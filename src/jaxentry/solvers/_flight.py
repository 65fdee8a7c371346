"""The metrics flight: loads, heating, range, skip-out and capture, exit orbit.

:func:`fly` (behind :func:`jaxentry.metrics`) integrates the full equations (2a), (2b),
(3) from entry to the end of the flight (the floor, an exit through the atmospheric
interface, the minimum speed or the time limit) as a ``lax.scan`` of event-terminated
``diffeqsolve`` segments. Besides the terminating events, each segment ends at the next
**extremum** of the trajectory, found as a root-found event with a real-valued condition:

* a peak of the aerodynamic load factor, where ``d n / d t = 0`` (down-crossing);
* a peak of the heat rate (Sutton-Graves, or the vehicle's heating model), where
  ``d q / d t = 0`` (down-crossing);
* a periapsis (altitude minimum, the flight-path angle crosses 0 upwards) and an apex
  (altitude maximum, downwards).

``d n / d t`` is the exact derivative along the solution: the Jacobian-vector product of
the load with the vector field :func:`jaxentry.equations._dynamics.time_vector_field`. Peaks are
therefore the solver's own, to the root finder's tolerance, and differentiable (the
event time has a derivative because the condition is real-valued). The global peaks are
the largest over all extrema and end points found.
"""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Bool

from ..core._status import NORMAL_END, RUNNING, Outcome, Status
from ..core._validity import finite_leaves, holds
from ..equations._formulas import (
    _pitot_pressure_coefficient,
    aero_acceleration,
    keplerian_apsides,
)
from ..equations._problem import EntryProblem
from ._events import EXIT, FLOOR, MIN_SPEED, VERTICAL, EventSpec, EventTable, exit_level
from ._limits import ResolvedLimits
from ._metrics_result import Metrics, Metrics3D
from ._options import SolverOptions
from ._segments import input_ok, integrate
from ._state_model import AbstractStateModel, Planar

__all__ = ["fly", "EVENTS"]

_RUNNING = RUNNING
_ROOT_TOL = 1e-11  # on the conditions below, O(1) near their roots


class _Args(eqx.Module):
    problem: EntryProblem
    r_floor: Array
    r_exit: Array
    v_min: Array
    t_arm: Array  # per armed event (_ARMED): disarmed before this time
    model: AbstractStateModel
    equations: str = eqx.field(static=True)


def _aero_rates(t, y, problem: EntryProblem):
    """Dimensionless (aerodynamic acceleration, heating integrand, dynamic pressure) at
    (t, y)."""
    r, v, gamma = y[0], y[1], y[2]
    rho = problem.rho(r)
    cl, cd = problem.coefficients(v, rho, r, t, gamma)
    heat = problem.heating_integrand(v, rho, r, t, gamma)
    return jnp.stack([aero_acceleration(rho, v, cl, cd), heat, 0.5 * rho * v**2])


def _rates_dot(t, y, args: _Args):
    """d log(rates) / dt along the solution, per unit speed, times a typical H / R."""
    f = args.model.vector_field(t, y, args.problem, args.equations)

    def g(tt, yy):
        return _aero_rates(tt, yy, args.problem)

    val, d = jax.jvp(g, (t, y), (jnp.ones_like(t), f))
    # O(1) near the peaks, so that the root finder's tolerance on the condition means the
    # same at every speed
    return 1e-3 * d / (val * y[1])


def _armed(t, value, t_arm, after):
    # The event that ended the previous segment is disarmed until t_arm, just after it: a
    # constant of the sign its condition has after the crossing, so that it cannot fire
    # twice at the same root. The other events stay armed.
    return jnp.where(t >= t_arm, value, after)


def _load_peak(t, y, args, **kwargs):
    return _armed(t, _rates_dot(t, y, args)[0], args.t_arm[0], -1.0)


def _heat_peak(t, y, args, **kwargs):
    return _armed(t, _rates_dot(t, y, args)[1], args.t_arm[1], -1.0)


def _periapsis(t, y, args, **kwargs):
    return _armed(t, y[2], args.t_arm[2], 1.0)


def _apex(t, y, args, **kwargs):
    return _armed(t, y[2], args.t_arm[3], -1.0)


#: The events of the metrics flight: the terminal ones, then the extrema that end a
#: segment (a load or heat-rate peak: d/dt = 0 crossed downwards; a periapsis: the
#: flight-path angle crosses 0 upwards; an apex: downwards).
EVENTS = EventTable(
    [
        FLOOR,
        EXIT,
        MIN_SPEED,
        VERTICAL,
        EventSpec("load_peak", _load_peak, False, _RUNNING),
        EventSpec("heat_peak", _heat_peak, False, _RUNNING),
        EventSpec("periapsis", _periapsis, True, _RUNNING),
        EventSpec("apex", _apex, False, _RUNNING),
    ]
)
#: The extremum events, disarmed just after they fire (the order of ``_Args.t_arm``).
_ARMED = ("load_peak", "heat_peak", "periapsis", "apex")


class _Acc(eqx.Module):
    """What the segment scan carries besides the state."""

    load: Array  # (value, t, r, v)
    heat: Array
    pressure: Array  # the dynamic pressure's (the fast kernel only; NaN on this path)
    rmin: Array  # (r, v)
    apex_max: Array  # highest apex after the first periapsis (-inf if none)
    seen_peri: Array
    n_apex: Array


def _update(acc: _Acc, t, y, problem, mask: dict | None, running):
    """Fold the state at a segment's end into the accumulators (``mask`` None: an end
    point, no extremum event)."""
    rates = _aero_rates(t, y, problem)
    apex = False if mask is None else mask["apex"]
    peri = False if mask is None else mask["periapsis"]
    new_load = running & (rates[0] > acc.load[0])
    load = jnp.where(new_load, jnp.stack([rates[0], t, y[0], y[1]]), acc.load)
    new_heat = running & (rates[1] > acc.heat[0])
    heat = jnp.where(new_heat, jnp.stack([rates[1], t, y[0], y[1]]), acc.heat)
    new_min = running & (y[0] < acc.rmin[0])
    rmin = jnp.where(new_min, jnp.stack([y[0], y[1]]), acc.rmin)
    is_apex = running & apex & acc.seen_peri
    apex_max = jnp.where(is_apex, jnp.maximum(acc.apex_max, y[0]), acc.apex_max)
    n_apex = acc.n_apex + jnp.where(is_apex, 1, 0)
    # climbing means a periapsis has passed (entry is descending); robust even when the
    # periapsis event shared a step with an earlier-listed event
    seen_peri = acc.seen_peri | (running & (peri | (y[2] > 0)))
    return _Acc(load, heat, acc.pressure, rmin, apex_max, seen_peri, n_apex)


@eqx.filter_jit
def fly(
    problem: EntryProblem,
    limits: ResolvedLimits,
    opts: SolverOptions,
    stop_at_apex: Bool[ArrayLike, ""] = False,
    model: AbstractStateModel | None = None,
) -> Metrics:
    """The metrics flight: the package-internal core of ``metrics``, ``sweep``, ``corridor``.

    On the fast kernel (:mod:`._fast_flight`) when ``opts.use_fast_kernel`` (either state
    model), else on the diffrax path (:func:`fly_diffrax`); the arguments are those of
    :func:`fly_diffrax`.
    """
    model = Planar() if model is None else model
    if opts.use_fast_kernel:
        from ._fast_flight import fly_fast

        return fly_fast(problem, limits, opts, stop_at_apex, model)
    return fly_diffrax(problem, limits, opts, stop_at_apex, model)


def fly_diffrax(
    problem: EntryProblem,
    limits: ResolvedLimits,
    opts: SolverOptions,
    stop_at_apex: Bool[ArrayLike, ""] = False,
    model: AbstractStateModel | None = None,
) -> Metrics:
    """The metrics flight as a scan of event-terminated ``diffeqsolve`` segments.

    Arguments:
        problem: the planet, vehicle and entry state.
        limits: every limit, resolved (:meth:`jaxentry.Limits.resolve`).
        opts: the solver options (``max_events``, ``stop_at_apex`` are read).
        stop_at_apex: a traced bool allowed, or-ed with ``opts.stop_at_apex``: end the
            flight at the first apex after a periapsis, with ``Status.TIME_LIMIT``
            (corridor work needs no more).
        model: the state model (:mod:`._state_model`): planar (default) or 3-DOF.
    """
    model = Planar() if model is None else model
    ok = input_ok(problem, None, None, limits)
    if not model.fast_kernel:
        ok &= holds(finite_leaves("bank", model))
    problem = model.sanitise(problem, ok)
    y0 = model.initial_state(problem)
    t_max = jnp.where(ok, problem.t_of_time(limits.max_time), 0.0)
    r_interface = problem.r_of_altitude(limits.interface_altitude)
    args = _Args(
        problem,
        problem.r_of_altitude(limits.floor_altitude),
        exit_level(problem, problem.r_of_altitude(limits.exit_altitude)),
        problem.v_of_speed(limits.min_speed),
        jnp.full((len(_ARMED),), -jnp.inf),
        model,
        opts.equations,
    )
    # An entry at (or above) the exit altitude that is climbing leaves at once: a skip-out
    # at t = 0, as the fast kernel finds it (and, climbing, counted as one skip). The event
    # search could otherwise miss it, when the first step spans a short climb and the fall
    # back below the exit altitude (a sign change and its reversal inside one step).
    leaves = ok & (y0[0] >= args.r_exit) & (y0[2] > 0)
    rates0 = _aero_rates(0.0, y0, problem)
    acc0 = _Acc(
        load=jnp.stack([rates0[0], 0.0, y0[0], y0[1]]),
        heat=jnp.stack([rates0[1], 0.0, y0[0], y0[1]]),
        pressure=jnp.full((4,), jnp.nan),  # no pressure-peak event on this path
        rmin=jnp.stack([y0[0], y0[1]]),
        apex_max=jnp.asarray(-jnp.inf),
        seen_peri=leaves,
        n_apex=jnp.asarray(0),
    )
    status0 = jnp.where(ok, _RUNNING, Status.INVALID_INPUT)
    status0 = jnp.where(leaves, Status.SKIPPED_OUT, status0)
    n_seg = opts.max_events + 1

    def body(carry, k):
        t, y, st, acc, fired, stopped = carry
        running = st == _RUNNING
        last = k == n_seg - 1
        t_arm = jnp.where(fired, t + 1e-9, -jnp.inf)
        t_arm = jnp.where(last, jnp.inf, t_arm)
        a = eqx.tree_at(lambda x: x.t_arm, args, t_arm)
        t1 = jnp.where(running, t_max, t)
        sol, _, _, t_fin, y_fin = integrate(EVENTS, _ROOT_TOL, a, t, t1, y, opts)
        seg_status, mask = EVENTS.end_status(sol, y_fin), EVENTS.mask(sol)
        t_new = jnp.where(running, t_fin, t)
        y_new = jnp.where(running, y_fin, y)
        acc = _update(acc, t_new, y_new, problem, mask, running & (seg_status == _RUNNING))
        # terminal events and failures: record the end point too
        ended = running & (seg_status != _RUNNING)
        good_end = ended & jnp.isin(seg_status, jnp.asarray(NORMAL_END))
        acc = _update(acc, t_new, y_new, problem, None, good_end)
        st_new = jnp.where(ended, seg_status, st)
        stop = running & (seg_status == _RUNNING) & mask["apex"] & acc.seen_peri
        stop &= jnp.asarray(stop_at_apex) | opts.stop_at_apex
        st_new = jnp.where(stop, Status.TIME_LIMIT, st_new)
        fired = jnp.stack([mask[n] for n in _ARMED]) & running
        return (t_new, y_new, st_new, acc, fired, stopped | stop), ended & last

    no_event = jnp.zeros(len(_ARMED), bool)
    carry0 = (jnp.zeros(()), y0, status0, acc0, no_event, jnp.asarray(False))
    (t_end, y_end, status, acc, _, stopped), ended_last = jax.lax.scan(
        body, carry0, jnp.arange(n_seg)
    )
    # the last segment has no extremum events: it ran to the end of the flight
    complete = ~jnp.any(ended_last)
    return _assemble(problem, ok, t_end, y_end, status, acc, complete, r_interface, stopped, model)


def _assemble(
    problem,
    ok,
    t_end,
    y_end,
    status,
    acc: _Acc,
    complete,
    r_interface,
    stopped,
    model=None,
    pressure_peaks: bool = False,
) -> Metrics:
    """The flight's end and accumulators, in the user's units (``pressure_peaks``: the
    flight found the dynamic-pressure peak, which the fast kernel does)."""
    model = Planar() if model is None else model
    planet, vehicle = problem.planet, problem.vehicle
    normal = jnp.isin(status, jnp.asarray(NORMAL_END)) & ok
    nan = jnp.asarray(jnp.nan)

    def dim(x, conv):
        return jnp.where(normal, conv(x), nan)

    h = problem.altitude_of_r
    vs = problem.speed_of_v
    ts = problem.time_of_t
    g0 = planet.standard_gravity
    load = dim(acc.load[0], lambda a: problem.acceleration_scale * a / g0)
    # the dimensionless heating integrand -> the heat rate (NaN without heating)
    q_scale = problem.heat_rate_scale
    qpk = dim(acc.heat[0], lambda w: q_scale * w)
    # the dimensionless dynamic pressure rho v^2 / 2 -> [pressure]
    p_scale = problem.density_scale * problem.speed_scale**2
    p_dyn = dim(acc.pressure[0], lambda x: p_scale * x)
    heat_load = dim(y_end[model.heat_index], lambda w: q_scale * problem.time_scale * w)
    h_end, v_end, g_end = h(y_end[0]), vs(y_end[1]), y_end[2]
    # the exit orbit is inertial: over a rotating planet the planet's motion is added
    v_orbit, g_orbit = model.inertial_speed_angle(problem, y_end)
    peri_alt, apo_alt, energy = keplerian_apsides(planet, h_end, vs(v_orbit), g_orbit)
    exited = status == Status.SKIPPED_OUT
    bound = energy < 0
    # ended by the time limit while flying (not by the corridor's stop at an apex)
    timed_out = (status == Status.TIME_LIMIT) & ~stopped
    interface = h(r_interface)
    # the highest altitude after the first periapsis: the highest apex inside the solve,
    # and, for a flight that ended climbing (an exit, or the time limit while climbing),
    # the drag-free apoapsis of the final orbit (+inf if unbound)
    climbing_end = exited | (timed_out & (g_end > 0))
    end_highest = jnp.where(climbing_end, apo_alt, h_end)
    apo_after = jnp.maximum(h(acc.apex_max), end_highest)
    highest = jnp.where(acc.seen_peri | exited, apo_after, h_end)
    margin = dim(highest - interface, lambda x: x)
    n_skips = acc.n_apex + jnp.where(exited & acc.seen_peri, 1, 0)
    skipped = acc.apex_max > r_interface
    outcome = jnp.where(
        exited,
        jnp.where(bound, Outcome.SKIP_REENTRY, Outcome.ESCAPED),
        jnp.where(skipped, Outcome.SKIP_REENTRY, Outcome.CAPTURED),
    )
    undecided = jnp.where(bound, Outcome.IN_FLIGHT, Outcome.FLYBY)
    outcome = jnp.where(timed_out & ~skipped, undecided, outcome)
    outcome = jnp.where(normal, outcome, Outcome.FAILED)
    heating = normal & vehicle.has_heating
    lateral = model.end_lateral(problem, y_end)
    result = Metrics3D if len(lateral) > 1 else Metrics
    return result(
        status=jnp.asarray(status, jnp.int32),
        outcome=jnp.asarray(outcome, jnp.int32),
        complete=complete & normal,
        peak_load_factor=load,
        peak_load_altitude=dim(acc.load[2], h),
        peak_load_speed=dim(acc.load[3], vs),
        peak_load_time=dim(acc.load[1], ts),
        peak_heat_rate=qpk,
        peak_heat_rate_altitude=dim(acc.heat[2], h),
        peak_heat_rate_speed=dim(acc.heat[3], vs),
        peak_heat_rate_time=dim(acc.heat[1], ts),
        heat_load=heat_load,
        peak_dynamic_pressure=p_dyn,
        peak_dynamic_pressure_altitude=dim(acc.pressure[2], h),
        peak_dynamic_pressure_speed=dim(acc.pressure[3], vs),
        peak_dynamic_pressure_time=dim(acc.pressure[1], ts),
        # C_p,max of gamma = 1.4, stagnation_pressure's default
        peak_stagnation_pressure=_pitot_pressure_coefficient(1.4) * p_dyn,
        min_altitude=dim(acc.rmin[0], h),
        min_altitude_speed=dim(acc.rmin[1], vs),
        **{k: dim(x, lambda z: z) for k, x in lateral.items()},
        time_of_flight=dim(t_end, ts),
        final_altitude=dim(h_end, lambda x: x),
        final_speed=dim(v_end, lambda x: x),
        final_flight_path_angle=dim(g_end, lambda x: x),
        n_skips=jnp.asarray(n_skips, jnp.int32),
        capture_margin=margin,
        exit_apoapsis_altitude=dim(apo_alt, lambda x: x),
        exit_periapsis_altitude=dim(peri_alt, lambda x: x),
        exit_energy=dim(energy, lambda x: x),
        heating=jnp.broadcast_to(jnp.asarray(heating), jnp.shape(status)),
        pressure_peaks=jnp.broadcast_to(normal & pressure_peaks, jnp.shape(status)),
        exit_bound=normal & bound,
    )
