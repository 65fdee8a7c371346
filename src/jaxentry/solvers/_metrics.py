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

import dataclasses

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Bool, Float, Int

from ..core._status import Outcome, Status
from ..core._validate import as_float
from ..core._validity import (
    check,
    check_below,
    entry_items,
    limit_items,
    planet_items,
    vehicle_items,
)
from ..equations._dynamics import check_equations, time_vector_field
from ..equations._problem import EntryProblem
from ..models._planet import Planet
from ..models._state import EntryState
from ..models._vehicle import Vehicle
from ._exact import DEFAULT_ADJOINT
from ._rootfind import event_root_finder
from ._segments import (
    RUNNING,
    cond_floor,
    cond_speed,
    default_max_time,
    default_min_speed,
    end_status,
    initial_state,
    input_ok,
    integrate,
    sanitise,
)

__all__ = [
    "Metrics",
    "MetricsOptions",
    "Outcome",
    "metrics",
    "load_factor",
    "heat_rate",
    "keplerian_apsides",
]

_RUNNING = RUNNING
#: Statuses that are a normal end of a flight (every metric is defined).
NORMAL_END = (Status.HIT_FLOOR, Status.SKIPPED_OUT, Status.MIN_SPEED, Status.TIME_LIMIT)


@dataclasses.dataclass(frozen=True)
class MetricsOptions:
    """Static options of :func:`metrics` (hashable; changing them recompiles)."""

    equations: str = "full"
    solver: diffrax.AbstractSolver = dataclasses.field(default_factory=diffrax.Tsit5)
    rtol: float = 1e-10
    atol: float = 1e-12
    max_steps: int = 16384
    dtmax: float | None = None
    max_events: int = 8
    stop_at_apex: bool = False
    adjoint: diffrax.AbstractAdjoint | None = DEFAULT_ADJOINT  # None: the default

    def __post_init__(self):
        if self.adjoint is None:
            object.__setattr__(self, "adjoint", DEFAULT_ADJOINT)
        check_equations(self.equations)
        if not isinstance(self.max_events, int) or self.max_events < 1:
            raise ValueError(f"max_events must be an int >= 1; got {self.max_events!r}")
        if not isinstance(self.max_steps, int) or self.max_steps < 16:
            raise ValueError(f"max_steps must be an int >= 16; got {self.max_steps!r}")
        if not (self.rtol > 0 and self.atol > 0):
            raise ValueError(f"rtol and atol must be > 0; got {self.rtol}, {self.atol}")


class Metrics(eqx.Module):
    """Metrics of one flight (or a batch: every field gains the batch shape).

    Units are the user's (length, time, mass of the planet and vehicle); load factors are
    in standard Earth g (``planet.standard_gravity``); angles in radians.

    Attributes:
        status: :class:`~jaxentry.Status` that ended the solve: ``HIT_FLOOR``,
            ``SKIPPED_OUT`` (climbed through the exit altitude), ``MIN_SPEED`` or
            ``TIME_LIMIT`` are normal ends; anything else is a failure, and every float
            field is then NaN.
        outcome: :class:`~jaxentry.Outcome`: ``CAPTURED`` (floor or minimum speed without
            a skip), ``SKIP_REENTRY`` (climbed above the interface on a bound orbit),
            ``ESCAPED`` (left through the exit altitude unbound), ``IN_FLIGHT`` (time
            limit on a bound orbit: undecided), ``FLYBY`` (time limit on an unbound
            orbit), ``FAILED`` (a failed solve).
        complete: False if the trajectory had more extrema than ``max_events`` allows, so
            that peaks after the last detected one may be missed.
        peak_load_factor: largest aerodynamic load factor |a_aero| / g0 [g], and the
            ``peak_load_altitude`` [length], ``peak_load_speed`` [length/time] and
            ``peak_load_time`` [time] where it occurred.
        peak_heat_rate: largest Sutton-Graves stagnation heat rate
            ``k sqrt(rho / r_n) V^3`` [power/area in the user's units, W/m^2 in SI], with its
            altitude, speed and time. NaN if ``vehicle.nose_radius`` is None.
        heat_load: time integral of the heat rate over the flight [energy/area, J/m^2 in
            SI]. NaN if ``vehicle.nose_radius`` is None.
        min_altitude: lowest altitude of the flight [length], and ``min_altitude_speed``.
        downrange: surface arc length flown [length]; ``time_of_flight`` [time].
        final_altitude, final_speed, final_flight_path_angle: the state at the end.
        n_skips: number of climbs after a periapsis (altitude maxima inside the solve plus
            one for an exit after a periapsis).
        capture_margin: highest altitude reached after the first periapsis (the Keplerian
            apoapsis of the exit orbit if the vehicle left through the exit altitude,
            ``+inf`` if that orbit is unbound) minus the interface altitude [length]; the
            final altitude minus the interface altitude if there was no periapsis.
            Negative means captured; it varies continuously with the entry state across
            the capture boundary, which is what the corridor's root finder uses.
        exit_apoapsis_altitude, exit_periapsis_altitude: apsides of the Keplerian orbit of
            the final state [length] (``inf`` apoapsis for an unbound orbit); meaningful
            for an exit (aerocapture), NaN for a failed solve.
        exit_energy: specific orbital energy of the final state [length^2/time^2].
        heating: True where the heat outputs are defined (the vehicle has a nose radius
            and the solve ended normally). Without a nose radius the five heat outputs
            are NaN and ``heating`` is False: flagged, never a bare NaN.
        exit_bound: True where the final state's Keplerian orbit is bound (energy < 0).
            Where it is False and the status is normal, ``exit_apoapsis_altitude`` and
            ``capture_margin`` are ``+inf`` (no apoapsis): the only non-finite values
            a normal status carries, and flagged by this field.

    A normal status (``ok``) means every other float output is finite.
    """

    status: Int[Array, "*batch"]
    outcome: Int[Array, "*batch"]
    complete: Bool[Array, "*batch"]
    peak_load_factor: Float[Array, "*batch"]
    peak_load_altitude: Float[Array, "*batch"]
    peak_load_speed: Float[Array, "*batch"]
    peak_load_time: Float[Array, "*batch"]
    peak_heat_rate: Float[Array, "*batch"]
    peak_heat_rate_altitude: Float[Array, "*batch"]
    peak_heat_rate_speed: Float[Array, "*batch"]
    peak_heat_rate_time: Float[Array, "*batch"]
    heat_load: Float[Array, "*batch"]
    min_altitude: Float[Array, "*batch"]
    min_altitude_speed: Float[Array, "*batch"]
    downrange: Float[Array, "*batch"]
    time_of_flight: Float[Array, "*batch"]
    final_altitude: Float[Array, "*batch"]
    final_speed: Float[Array, "*batch"]
    final_flight_path_angle: Float[Array, "*batch"]
    n_skips: Int[Array, "*batch"]
    capture_margin: Float[Array, "*batch"]
    exit_apoapsis_altitude: Float[Array, "*batch"]
    exit_periapsis_altitude: Float[Array, "*batch"]
    exit_energy: Float[Array, "*batch"]
    heating: Bool[Array, "*batch"]
    exit_bound: Bool[Array, "*batch"]

    @property
    def ok(self) -> Bool[Array, "*batch"]:
        """True where the solve ended normally (floor, exit, minimum speed, time limit)."""
        st = jnp.asarray(self.status)
        return (
            (st == Status.HIT_FLOOR)
            | (st == Status.SKIPPED_OUT)
            | (st == Status.MIN_SPEED)
            | (st == Status.TIME_LIMIT)
        )

    @property
    def captured(self) -> Bool[Array, "*batch"]:
        """True where the vehicle stayed in the atmosphere (outcome ``CAPTURED``)."""
        return jnp.asarray(self.outcome) == Outcome.CAPTURED


# -- public helpers in the user's units ------------------------------------------------------


def load_factor(
    planet: Planet,
    vehicle: Vehicle,
    density: Float[ArrayLike, "*b"],
    speed: Float[ArrayLike, "*b"],
    lift_coefficient: Float[ArrayLike, "*b"],
    drag_coefficient: Float[ArrayLike, "*b"],
) -> Float[Array, "*b"]:
    """Aerodynamic load factor ``0.5 rho V^2 (A/m) sqrt(C_L^2 + C_D^2) / g0`` [Earth g]."""
    rho, v = as_float(density), as_float(speed)
    cl, cd = as_float(lift_coefficient), as_float(drag_coefficient)
    accel = 0.5 * rho * v**2 * vehicle.area_over_mass * jnp.sqrt(cl**2 + cd**2)
    return accel / planet.standard_gravity


def heat_rate(
    planet: Planet,
    vehicle: Vehicle,
    density: Float[ArrayLike, "*b"],
    speed: Float[ArrayLike, "*b"],
) -> Float[Array, "*b"]:
    """Sutton-Graves stagnation heat rate ``k sqrt(rho / r_n) V^3`` [W/m^2 in SI]."""
    if vehicle.nose_radius is None:
        raise ValueError("heat_rate needs vehicle.nose_radius (> 0, length)")
    rho, v = as_float(density), as_float(speed)
    return planet.sutton_graves * jnp.sqrt(rho / vehicle.nose_radius) * v**3


def keplerian_apsides(
    planet: Planet,
    altitude: Float[ArrayLike, "*b"],
    speed: Float[ArrayLike, "*b"],
    flight_path_angle: Float[ArrayLike, "*b"],
) -> tuple[Float[Array, "*b"], Float[Array, "*b"], Float[Array, "*b"]]:
    """Periapsis and apoapsis altitudes [length] and specific energy [length^2/time^2].

    Of the Keplerian (drag-free, point-mass gravity) orbit through the state. The apoapsis
    is ``+inf`` for an unbound orbit (energy >= 0).
    """
    r = planet.radius + as_float(altitude)
    v, g = as_float(speed), as_float(flight_path_angle)
    mu = planet.mu
    energy = 0.5 * v**2 - mu / r
    h = r * v * jnp.cos(g)
    p = h**2 / mu  # semi-latus rectum
    ecc = jnp.sqrt(jnp.maximum(1.0 + 2.0 * energy * h**2 / mu**2, 0.0))
    r_p = p / (1.0 + ecc)
    bound = energy < 0
    a = -mu / (2.0 * jnp.where(bound, energy, -1.0))  # semi-major axis of a bound orbit
    r_a = jnp.where(bound, a * (1.0 + ecc), jnp.inf)
    return r_p - planet.radius, r_a - planet.radius, energy


# -- the solve -------------------------------------------------------------------------------


class _Args(eqx.Module):
    problem: EntryProblem
    r_floor: Array
    r_exit: Array
    v_min: Array
    t_arm: Array


def _aero_rates(t, y, problem: EntryProblem):
    """Dimensionless (aerodynamic acceleration, sqrt(rho) v^3) at (t, y)."""
    r, v, gamma = y[0], y[1], y[2]
    rho = problem.rho(r)
    cl, cd = problem.coefficients(v, rho, r, t, gamma)
    accel = 0.5 * rho * v**2 * jnp.sqrt(cl**2 + cd**2)
    return jnp.stack([accel, jnp.sqrt(rho) * v**3])


def _make_event(equations: str) -> diffrax.Event:
    def rates_dot(t, y, args):
        f = time_vector_field(t, y, args.problem, equations)

        def g(tt, yy):
            return _aero_rates(tt, yy, args.problem)

        val, d = jax.jvp(g, (t, y), (jnp.ones_like(t), f))
        # d log(n) / dt per unit speed, times a typical H / R: O(1) near the peaks, so that
        # the root finder's tolerance on the condition means the same at every speed.
        return 1e-3 * d / (val * y[1])

    def armed(t, value, t_arm, after):
        # The event that ended the previous segment is disarmed until t_arm, just after
        # it: a constant of the sign its condition has after the crossing, so that it
        # cannot fire twice at the same root. The other events stay armed.
        return jnp.where(t >= t_arm, value, after)

    def exit_(t, y, args, **kwargs):
        return y[0] - args.r_exit

    def load_peak(t, y, args, **kwargs):
        return armed(t, rates_dot(t, y, args)[0], args.t_arm[0], -1.0)

    def heat_peak(t, y, args, **kwargs):
        return armed(t, rates_dot(t, y, args)[1], args.t_arm[1], -1.0)

    def periapsis(t, y, args, **kwargs):
        return armed(t, y[2], args.t_arm[2], 1.0)

    def apex(t, y, args, **kwargs):
        return armed(t, y[2], args.t_arm[3], -1.0)

    return diffrax.Event(
        [cond_floor, exit_, cond_speed, load_peak, heat_peak, periapsis, apex],
        root_finder=event_root_finder(1e-11),
        direction=[False, True, False, False, False, True, False],
    )


# event indices
_FLOOR, _EXIT, _SPEED, _LOAD, _HEAT, _PERI, _APEX = range(7)


_CODES = (Status.HIT_FLOOR, Status.SKIPPED_OUT, Status.MIN_SPEED) + (_RUNNING,) * 4


def _segment(args: _Args, t0, t1, y0, opts: MetricsOptions):
    sol, _, _, t_fin, y_fin = integrate(_make_event(opts.equations), args, t0, t1, y0, opts)
    return sol, t_fin, y_fin


def _segment_status(sol, y):
    """(status code or _RUNNING, event mask of a successful solve)."""
    mask = jnp.stack([jnp.asarray(m) for m in sol.event_mask])
    res = sol.result
    ok = (res == diffrax.RESULTS.successful) | (res == diffrax.RESULTS.event_occurred)
    return end_status(sol, y, _CODES), mask & ok


class _Acc(eqx.Module):
    """What the segment scan carries besides the state."""

    load: Array  # (value, t, r, v)
    heat: Array
    rmin: Array  # (r, v)
    apex_max: Array  # highest apex after the first periapsis (-inf if none)
    seen_peri: Array
    n_apex: Array


def _update(acc: _Acc, t, y, problem, mask, running):
    rates = _aero_rates(t, y, problem)
    new_load = running & (rates[0] > acc.load[0])
    load = jnp.where(new_load, jnp.stack([rates[0], t, y[0], y[1]]), acc.load)
    new_heat = running & (rates[1] > acc.heat[0])
    heat = jnp.where(new_heat, jnp.stack([rates[1], t, y[0], y[1]]), acc.heat)
    new_min = running & (y[0] < acc.rmin[0])
    rmin = jnp.where(new_min, jnp.stack([y[0], y[1]]), acc.rmin)
    is_apex = running & mask[_APEX] & acc.seen_peri
    apex_max = jnp.where(is_apex, jnp.maximum(acc.apex_max, y[0]), acc.apex_max)
    n_apex = acc.n_apex + jnp.where(is_apex, 1, 0)
    # climbing means a periapsis has passed (entry is descending); robust even when the
    # periapsis event shared a step with an earlier-listed event
    seen_peri = acc.seen_peri | (running & (mask[_PERI] | (y[2] > 0)))
    return _Acc(load, heat, rmin, apex_max, seen_peri, n_apex)


@eqx.filter_jit
def _metrics_core(
    problem: EntryProblem, floor, exit_alt, interface, vmin, tmax, opts, stop_at_apex=False
):
    """The metrics solve. ``stop_at_apex`` (a traced bool allowed) ends the flight at the
    first apex after a periapsis, with ``Status.TIME_LIMIT`` (corridor work needs no more)."""
    limits = limit_items(
        floor=floor, exit_altitude=exit_alt, interface=interface, min_speed=vmin, max_time=tmax
    )
    ok = input_ok(problem, None, None, floor, limits)
    problem = sanitise(problem, ok)
    y0 = initial_state(problem)
    t_max = jnp.where(ok, problem.t_of_time(tmax), 0.0)
    r_interface = problem.r_of_altitude(interface)
    args = _Args(
        problem,
        problem.r_of_altitude(floor),
        problem.r_of_altitude(exit_alt),
        problem.v_of_speed(vmin),
        jnp.full((4,), -jnp.inf),
    )
    rates0 = _aero_rates(0.0, y0, problem)
    acc0 = _Acc(
        load=jnp.stack([rates0[0], 0.0, y0[0], y0[1]]),
        heat=jnp.stack([rates0[1], 0.0, y0[0], y0[1]]),
        rmin=jnp.stack([y0[0], y0[1]]),
        apex_max=jnp.asarray(-jnp.inf),
        seen_peri=jnp.asarray(False),
        n_apex=jnp.asarray(0),
    )
    status0 = jnp.where(ok, _RUNNING, Status.INVALID_INPUT)
    n_seg = opts.max_events + 1

    def body(carry, k):
        t, y, st, acc, fired, stopped = carry
        running = st == _RUNNING
        last = k == n_seg - 1
        t_arm = jnp.where(fired, t + 1e-9, -jnp.inf)
        t_arm = jnp.where(last, jnp.inf, t_arm)
        a = eqx.tree_at(lambda x: x.t_arm, args, t_arm)
        t1 = jnp.where(running, t_max, t)
        sol, t_fin, y_fin = _segment(a, t, t1, y, opts)
        seg_status, mask = _segment_status(sol, y_fin)
        t_new = jnp.where(running, t_fin, t)
        y_new = jnp.where(running, y_fin, y)
        acc = _update(acc, t_new, y_new, problem, mask, running & (seg_status == _RUNNING))
        # terminal events and failures: record the end point too
        ended = running & (seg_status != _RUNNING)
        good_end = ended & jnp.isin(seg_status, jnp.asarray(NORMAL_END))
        acc = _update(acc, t_new, y_new, problem, jnp.zeros(7, bool), good_end)
        st_new = jnp.where(ended, seg_status, st)
        stop = running & (seg_status == _RUNNING) & mask[_APEX] & acc.seen_peri
        stop &= jnp.asarray(stop_at_apex) | opts.stop_at_apex
        st_new = jnp.where(stop, Status.TIME_LIMIT, st_new)
        fired = mask[_LOAD:] & running
        return (t_new, y_new, st_new, acc, fired, stopped | stop), ended & last

    no_event = jnp.zeros(4, bool)
    carry0 = (jnp.zeros(()), y0, status0, acc0, no_event, jnp.asarray(False))
    (t_end, y_end, status, acc, _, stopped), ended_last = jax.lax.scan(
        body, carry0, jnp.arange(n_seg)
    )
    # the last segment has no extremum events: it ran to the end of the flight
    complete = ~jnp.any(ended_last)
    return _assemble(problem, ok, t_end, y_end, status, acc, complete, r_interface, stopped)


def _assemble(problem, ok, t_end, y_end, status, acc: _Acc, complete, r_interface, stopped):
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
    if vehicle.nose_radius is None:
        q_scale = nan
    else:
        # sqrt(rho) v^3 in dimensionless units -> k sqrt(rho / r_n) V^3
        q_scale = (
            planet.sutton_graves
            * jnp.sqrt(problem.density_scale / vehicle.nose_radius)
            * problem.speed_scale**3
        )
    qpk = dim(acc.heat[0], lambda w: q_scale * w)
    heat_load = dim(y_end[4], lambda w: q_scale * problem.time_scale * w)
    h_end, v_end, g_end = h(y_end[0]), vs(y_end[1]), y_end[2]
    peri_alt, apo_alt, energy = keplerian_apsides(planet, h_end, v_end, g_end)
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
    heating = normal & (vehicle.nose_radius is not None)
    return Metrics(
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
        min_altitude=dim(acc.rmin[0], h),
        min_altitude_speed=dim(acc.rmin[1], vs),
        downrange=dim(y_end[3], h),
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
        exit_bound=normal & bound,
    )


def metrics(
    planet: Planet,
    vehicle: Vehicle,
    entry: EntryState,
    *,
    floor_altitude: Float[ArrayLike, ""] = 0.0,
    exit_altitude: Float[ArrayLike, ""] | None = None,
    interface_altitude: Float[ArrayLike, ""] | None = None,
    min_speed: Float[ArrayLike, ""] | None = None,
    max_time: Float[ArrayLike, ""] | None = None,
    options: MetricsOptions | None = None,
    **option_kwargs,
) -> Metrics:
    """Loads, heating, range and capture of one flight (jit-, vmap- and grad-able).

    Arguments:
        planet, vehicle, entry: the problem, in the user's consistent units. Heating
            metrics need ``vehicle.nose_radius``.
        floor_altitude: the flight ends here [length] (default: the ground).
        exit_altitude: the flight ends climbing through this altitude [length] (default:
            the interface altitude). Set it above the interface to follow a skip further.
        interface_altitude: the top of the atmosphere for capture [length] (default: the
            entry altitude). Climbing back above it is a skip (not captured).
        min_speed: the flight ends below this speed [length/time] (default 1e-3 of the
            circular speed).
        max_time: time limit [time] (default 20 T, T = sqrt(R^3 / mu)).
        options: a :class:`MetricsOptions`; or give its fields as keywords (``rtol``,
            ``atol``, ``max_steps``, ``dtmax``, ``max_events``, ``equations``, ``solver``,
            ``adjoint``, ``stop_at_apex``).

    Returns:
        :class:`Metrics`. A failed solve or bad traced input gives a non-normal ``status``
        (for example ``Status.INVALID_INPUT``) and NaN floats, never a silent NaN.

    Raises:
        ValueError: for bad concrete input, naming the argument and its allowed range.
    """
    if options is None:
        options = MetricsOptions(**option_kwargs)
    elif option_kwargs:
        raise ValueError("give either options or option keywords, not both")
    interface = entry.altitude if interface_altitude is None else as_float(interface_altitude)
    exit_alt = interface if exit_altitude is None else as_float(exit_altitude)
    vmin = default_min_speed(planet) if min_speed is None else as_float(min_speed)
    tmax = default_max_time(planet) if max_time is None else as_float(max_time)
    check(
        entry_items(entry)
        + vehicle_items(vehicle)
        + planet_items(planet)
        + limit_items(floor_altitude, exit_alt, interface, vmin, tmax)
    )
    check_below("floor_altitude", floor_altitude, "entry.altitude", entry.altitude)
    problem = EntryProblem(planet, vehicle, entry)
    return _metrics_core(
        problem, as_float(floor_altitude), exit_alt, interface, vmin, tmax, options
    )
