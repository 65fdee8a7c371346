"""``fly_guided``: a 3-DOF entry flown closed loop, one guidance cycle at a time.

Flight software samples its navigation and commands the bank once per guidance cycle;
this solver does the same. Each cycle of ``cycle`` time units:

1. the :class:`~jaxentry.guidance.Navigation` of the state at the cycle start;
2. the lateral law's bank sign, the longitudinal law's bank magnitude;
3. the actuator (:class:`~jaxentry.guidance.BankLimits`): the bank's ramp over the cycle;
4. ``substeps`` classical Runge-Kutta (RK4) steps of the 3-DOF equations
   (``equations/_dynamics.py``) with that ramp: the bank is smooth inside a cycle, so a
   fixed-step method aligned with the cycles keeps its fourth order.

The cycles are one ``lax.scan`` of fixed length (``max_time / cycle``), so the flight is
``jit``-compiled, ``vmap``-ped over dispersed inputs, and differentiable in forward and
reverse mode with respect to every leaf (gains, tables, vehicle, planet, entry). The
flight ends where the speed falls to ``final_speed``: the last cycle's partial step is
root-found (Newton on its length, with the implicit-function derivative), so final values
are smooth in the inputs. The bank sign's reversals are discrete: their derivatives are
zero, as in any sampled system.
"""

from __future__ import annotations

import math

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Bool, Float, Int, PyTree

from ..core._status import RUNNING, Status
from ..core._validate import Rule, as_float, concrete_array
from ..core._validity import check, holds
from ..equations._dynamics import three_dof_vector_field
from ..equations._formulas import keplerian_apsides
from ..equations._problem import EntryProblem
from ..models._guidance import (
    AbstractGuidance,
    BankLimits,
    CrossrangeDeadband,
    Navigation,
)
from ..models._planet import Planet
from ..models._programs import ConstantSchedule
from ..models._state_3d import EntryState3D, local_basis
from ..models._vehicle import Vehicle
from ._segments import problem_items
from ._state_model import ThreeDOF

__all__ = ["fly_guided", "GuidedFlight"]


class GuidedFlight(eqx.Module):
    """A guided flight: its cycles' histories and its end, in the user's units.

    Histories have one entry per guidance cycle (``max_time / cycle`` of them); cycles
    that did not start (after the end) are NaN and ``active`` is False there.

    Attributes:
        time: cycle start times [time].
        altitude: the navigated state at each cycle start: altitude [length], speed
            [length/time], flight_path_angle, longitude, latitude, heading [rad] (the
            fields of those names).
        drag: drag acceleration [length/time^2]; energy: specific energy
            [length^2/time^2]; range_to_go, crossrange: to the target [length].
        bank: the bank at the cycle start [rad]; bank_command: the command [rad];
            bank_rate: the actuator's rate over the cycle [rad/time].
        active: whether the cycle started before the end.
        status: a :class:`~jaxentry.Status` per flight: ``REACHED`` (the speed fell to
            ``final_speed``; for an aerocapture, the flight climbed out through the entry
            altitude), ``HIT_FLOOR``, ``SKIPPED_OUT``, ``TIME_LIMIT``,
            ``NONFINITE``, ``INVALID_INPUT``. A ``REACHED`` flight has finite final values.
        final_time: the end time [time].
        final_altitude: [length]; final_speed: [length/time]; final_flight_path_angle,
            final_longitude, final_latitude, final_heading: [rad]: the end state.
        range_error: the along-track distance still to fly to the target at the end
            [length]: positive short of it, negative past it.
        crossrange_error: the target's crossrange at the end [length], positive right.
        miss_distance: great-circle distance from the end point to the target [length].
        heat_load: the heat load at the end [energy/area], as in ``Metrics``
            (Sutton-Graves, or the vehicle's ``heating`` model): NaN where the vehicle
            has neither ``nose_radius`` nor ``heating``.
        reversals: the number of bank reversals.
        exit_periapsis_altitude, exit_apoapsis_altitude: the apsides [length] of the
            Keplerian (drag-free) orbit through the end state, with the planet's rotation
            added to the velocity: for an aerocapture (``final_speed=None``) the exit
            orbit, the input of :func:`jaxentry.capture_burns`. The apoapsis is ``+inf``
            where that orbit is unbound (no capture).
    """

    time: Float[Array, "*batch cycles"]
    altitude: Float[Array, "*batch cycles"]
    speed: Float[Array, "*batch cycles"]
    flight_path_angle: Float[Array, "*batch cycles"]
    longitude: Float[Array, "*batch cycles"]
    latitude: Float[Array, "*batch cycles"]
    heading: Float[Array, "*batch cycles"]
    drag: Float[Array, "*batch cycles"]
    energy: Float[Array, "*batch cycles"]
    range_to_go: Float[Array, "*batch cycles"]
    crossrange: Float[Array, "*batch cycles"]
    bank: Float[Array, "*batch cycles"]
    bank_command: Float[Array, "*batch cycles"]
    bank_rate: Float[Array, "*batch cycles"]
    active: Bool[Array, "*batch cycles"]
    status: Int[Array, "*batch"]
    final_time: Float[Array, "*batch"]
    final_altitude: Float[Array, "*batch"]
    final_speed: Float[Array, "*batch"]
    final_flight_path_angle: Float[Array, "*batch"]
    final_longitude: Float[Array, "*batch"]
    final_latitude: Float[Array, "*batch"]
    final_heading: Float[Array, "*batch"]
    range_error: Float[Array, "*batch"]
    crossrange_error: Float[Array, "*batch"]
    miss_distance: Float[Array, "*batch"]
    heat_load: Float[Array, "*batch"]
    reversals: Int[Array, "*batch"]
    exit_periapsis_altitude: Float[Array, "*batch"]
    exit_apoapsis_altitude: Float[Array, "*batch"]

    @property
    def ok(self) -> Bool[Array, "*batch"]:
        """Where the flight reached its end (``Status.REACHED``): ``final_speed``, or for
        an aerocapture the exit."""
        return self.status == Status.REACHED


class _Ramp(eqx.Module):
    """The bank over a cycle: ``sigma0 + rate (time - t0)`` (dimensional time)."""

    sigma0: Float[Array, ""]
    rate: Float[Array, ""]
    t0: Float[Array, ""]

    def __call__(self, condition):
        return self.sigma0 + self.rate * (condition.time - self.t0)


def _target_geometry(lon, lat, heading, target_lon, target_lat):
    """Central angle d to the target and the along/cross components (rad)."""
    p, _, _ = local_basis(lon, lat)
    q, _, _ = local_basis(target_lon, target_lat)
    up, east, north = local_basis(lon, lat)
    d = jnp.arctan2(jnp.linalg.norm(jnp.cross(p, q)), p @ q)
    forward = jnp.sin(heading) * east + jnp.cos(heading) * north
    right = jnp.cross(forward, up)
    along = jnp.arctan2(q @ forward, q @ up)
    cross = jnp.arcsin(jnp.clip(q @ right, -1.0, 1.0))
    return d, along, cross


def navigation(problem: EntryProblem, y, t, target) -> Navigation:
    """The navigated state of dimensionless ``y`` at dimensionless time ``t``."""
    r, v, gamma, lon, lat, psi = (y[i] for i in range(6))
    R = problem.length_scale
    rho = problem.rho(r)
    cond = problem.condition(v, rho, r, t, gamma)
    cl, cd = problem.vehicle.aero(cond)
    speed = cond.speed
    d, _, cross = _target_geometry(lon, lat, psi, target[0], target[1])
    planet = problem.planet
    radius = R + cond.altitude
    p2 = 1.5 * jnp.sin(lat) ** 2 - 0.5
    potential = planet.mu / radius * (1.0 - planet.j2 * (R / radius) ** 2 * p2)
    spin = 0.5 * (planet.rotation_rate * radius * jnp.cos(lat)) ** 2
    return Navigation(
        time=cond.time,
        altitude=cond.altitude,
        speed=speed,
        flight_path_angle=gamma,
        longitude=lon,
        latitude=lat,
        heading=psi,
        altitude_rate=speed * jnp.sin(gamma),
        drag=0.5 * cond.density * speed**2 * cd * problem.vehicle.area_over_mass,
        lift=0.5 * cond.density * speed**2 * cl * problem.vehicle.area_over_mass,
        energy=0.5 * speed**2 - potential - spin,
        range_to_go=R * d,
        crossrange=R * cross,
        condition=cond,
    )


def _rk4(problem, t, y, h, bank):
    """One classical Runge-Kutta step of length ``h`` (dimensionless) from ``(t, y)``."""

    def f(t, y):
        return three_dof_vector_field(t, y, problem, bank)

    k1 = f(t, y)
    k2 = f(t + h / 2, y + h / 2 * k1)
    k3 = f(t + h / 2, y + h / 2 * k2)
    k4 = f(t + h, y + h * k3)
    return y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def _final_step(problem, t0, y0, y1, h, bank, index, value):
    """The fraction ``s`` of the last RK4 step (from ``y0`` at ``t0`` to ``y1``) where
    component ``index`` of the state (1: the speed, falling; 0: the radius, climbing)
    equals ``value``, and the state there, on the step's cubic Hermite interpolant
    (fourth order, like the step): Newton on ``s`` (values only), then one Newton step
    carrying the derivatives (the implicit-function theorem's)."""
    f0 = three_dof_vector_field(t0, y0, problem, bank) * h
    f1 = three_dof_vector_field(t0 + h, y1, problem, bank) * h
    sense = -1.0 if index == 1 else 1.0  # the speed falls through its end, the radius climbs

    def state(s):
        s2, s3 = s * s, s * s * s
        return (
            (2 * s3 - 3 * s2 + 1) * y0
            + (s3 - 2 * s2 + s) * f0
            + (-2 * s3 + 3 * s2) * y1
            + (s3 - s2) * f1
        )

    def slope(s):
        s2 = s * s
        return (
            (6 * s2 - 6 * s) * y0[index]
            + (3 * s2 - 4 * s + 1) * f0[index]
            + (-6 * s2 + 6 * s) * y1[index]
            + (3 * s2 - 2 * s) * f1[index]
        )

    def newton(s):
        d = slope(s)
        return s - (state(s)[index] - value) / jnp.where(sense * d > 0, d, sense)

    sg = jax.lax.stop_gradient
    change = sense * (y1[index] - y0[index])
    change = jnp.where(change > 0, change, 1.0)
    s = jnp.clip(sense * (value - y0[index]) / change, 0.0, 1.0)
    for _ in range(4):
        s = jnp.clip(newton(sg(s)), 0.0, 1.0)
    s = newton(sg(s))
    return s * h, state(s)


class _Cycle(eqx.Module):
    """What a guidance cycle decided: the bank's sign, its ramp, the command, and the
    law's memory after it."""

    sign: Float[Array, ""]
    ramp: _Ramp
    command: Float[Array, ""]
    memory: PyTree


def _flight(problem, guidance, lateral, limits, target, v_final, cycle, n, n_cycles, floor):
    """The traced guided flight of one (sanitised) problem: a ``lax.scan`` over the
    guidance cycles, each the law's decision then ``n`` RK4 steps (an inner scan). ``v_final`` None:
    an aerocapture, which ends climbing through the entry altitude."""
    capture = v_final is None
    y0 = ThreeDOF(ConstantSchedule(0.0)).initial_state(problem)
    h = cycle / problem.time_scale / n
    t0 = jnp.zeros_like(y0[0])
    r_skip = problem.r_entry
    r_floor = problem.r_of_altitude(floor)
    nan = jnp.full_like(t0, jnp.nan)

    def decide(nav, sign, sigma, rate, memory):
        if lateral is not None:
            sign = lateral(nav, sign)
        magnitude, memory = guidance.command(nav, memory)
        command = sign * magnitude
        sigma_k, rate_k = limits.step(sigma, rate, command, cycle)
        return _Cycle(sign, _Ramp(sigma_k, rate_k, nav.time), command, memory)

    nav0 = navigation(problem, y0, t0, target)
    sign0 = lateral.first_sign(nav0) if lateral is not None else jnp.asarray(1.0)
    memory0 = guidance.initial_memory(nav0)
    first = decide(nav0, sign0, jnp.zeros_like(t0), jnp.zeros_like(t0), memory0)
    # the vehicle starts on its first command (the law's memory as before it)
    first = decide(nav0, first.sign, first.command, jnp.zeros_like(t0), memory0)

    def step(carry, _):
        """One RK4 step on the cycle's plan (the plan is in the carry, unchanged)."""
        t, y, plan, done, status, last = carry
        y_next = _rk4(problem, t, y, h, plan.ramp)
        exits = (y_next[0] > r_skip) & (y_next[2] > 0)
        reached = exits if capture else y_next[1] <= v_final
        end_status = jnp.where(
            ~jnp.all(jnp.isfinite(y_next)),
            Status.NONFINITE,
            jnp.where(
                reached,
                Status.REACHED,
                jnp.where(
                    y_next[0] < r_floor,
                    Status.HIT_FLOOR,
                    jnp.where(exits, Status.SKIPPED_OUT, RUNNING),
                ),
            ),
        )
        ends = ~done & (end_status != RUNNING)
        last = jax.tree.map(lambda a, b: jnp.where(done, b, a), (t, y, y_next, plan.ramp), last)
        carry = (
            jnp.where(done, t, t + h),
            jnp.where(done, y, y_next),
            plan,
            done | ends,
            jnp.where(ends, end_status, status),
            last,
        )
        return carry, None

    def cycle_body(carry, k):
        """One guidance cycle: the law's decision at its start (not on the first cycle,
        which flies ``first``), then ``n`` RK4 steps. The decision is computed on every
        cycle and selected, not branched on with ``lax.cond``: the forward-mode
        derivative of the predictor-corrector came out wrong inside a per-step
        ``lax.cond`` in this loop (d exit apoapsis / d target 1.18 against central
        differences' 1.005; without the branch they agree)."""
        t, y, plan, done, status, last, reversals = carry
        nav = navigation(problem, y, t, target)
        ramp = plan.ramp
        end_sigma = ramp.sigma0 + ramp.rate * cycle
        starts = k > 0
        new = decide(nav, plan.sign, end_sigma, ramp.rate, plan.memory)
        new = jax.tree.map(lambda a, b: jnp.where(starts, a, b), new, plan)
        reversals = reversals + jnp.where(done | (new.sign == plan.sign) | ~starts, 0, 1)
        record = (
            nav.time,
            nav.altitude,
            nav.speed,
            nav.flight_path_angle,
            nav.longitude,
            nav.latitude,
            nav.heading,
            nav.drag,
            nav.energy,
            nav.range_to_go,
            nav.crossrange,
            new.ramp.sigma0,
            new.command,
            new.ramp.rate,
        )
        record = tuple(jnp.where(done, nan, x) for x in record) + (~done,)
        inner = (t, y, new, done, status, last)
        (t, y, plan, done, status, last), _ = jax.lax.scan(step, inner, None, length=n)
        return (t, y, plan, done, status, last, reversals), record

    init = (
        t0,
        y0,
        first,
        jnp.asarray(False),
        jnp.asarray(Status.TIME_LIMIT, dtype=jnp.int32),
        (t0, y0, y0, first.ramp),
        jnp.asarray(0, dtype=jnp.int32),
    )
    carry, record = jax.lax.scan(cycle_body, init, jnp.arange(n_cycles))
    t, y, _, _, status, (t_last, y_last, y_next, ramp_last), reversals = carry
    reached = status == Status.REACHED
    # a flight that did not reach the end speed interpolates a benign step (its result
    # is discarded)
    t_safe = jnp.where(reached, t_last, t)
    y_safe = jnp.where(reached, y_last, y)
    y_next = jnp.where(reached, y_next, y)
    index = 0 if capture else 1
    end_value = jnp.where(reached, r_skip if capture else v_final, y[index])
    tau, y_end = _final_step(problem, t_safe, y_safe, y_next, h, ramp_last, index, end_value)
    y_end = jnp.where(reached, y_end, y)
    t_end = jnp.where(reached, t_safe + tau, t)
    status = jnp.where(reached & ~jnp.all(jnp.isfinite(y_end)), Status.NONFINITE, status)
    return record, status.astype(jnp.int32), y_end, t_end, reversals


def _heat_load(problem, w):
    """The heat load [energy/area] from the dimensionless heating integral ``w``
    (Sutton-Graves or the vehicle's heating model); NaN without heating (as in
    ``Metrics``)."""
    return problem.heat_rate_scale * problem.time_scale * w


def _assemble(problem, target, record, status, y_end, t_end, reversals) -> GuidedFlight:
    names = (
        "time",
        "altitude",
        "speed",
        "flight_path_angle",
        "longitude",
        "latitude",
        "heading",
        "drag",
        "energy",
        "range_to_go",
        "crossrange",
        "bank",
        "bank_command",
        "bank_rate",
        "active",
    )
    R = problem.length_scale
    d, along, cross = _target_geometry(y_end[3], y_end[4], y_end[5], target[0], target[1])
    # the Keplerian orbit through the end state: inertial, the planet's motion added
    v_orbit, g_orbit = ThreeDOF(ConstantSchedule(0.0)).inertial_speed_angle(problem, y_end)
    periapsis, apoapsis, _ = keplerian_apsides(
        problem.planet, y_end[0] * R, v_orbit * problem.speed_scale, g_orbit
    )
    return GuidedFlight(
        **dict(zip(names, record, strict=True)),
        status=status,
        final_time=t_end * problem.time_scale,
        final_altitude=y_end[0] * R,
        final_speed=y_end[1] * problem.speed_scale,
        final_flight_path_angle=y_end[2],
        final_longitude=y_end[3],
        final_latitude=y_end[4],
        final_heading=y_end[5],
        range_error=R * along,
        crossrange_error=R * cross,
        miss_distance=R * d,
        heat_load=_heat_load(problem, y_end[6]),
        reversals=reversals,
        exit_periapsis_altitude=periapsis,
        exit_apoapsis_altitude=apoapsis,
    )


_CYCLE = Rule("cycle", 0.0, np.inf, True, unit="time")
_FINAL_SPEED = Rule("final_speed", 0.0, np.inf, True, unit="length/time")
_MAX_TIME = Rule("max_time", 0.0, np.inf, True, unit="time")
_TARGET = Rule("target", unit="rad")


def _items(problem, guidance, lateral, limits, final_speed, target):
    items = problem_items(problem) + guidance.validity()
    if final_speed is not None:
        items += [(_FINAL_SPEED, final_speed)]
    items += [(_TARGET, target[0]), (_TARGET, target[1])]
    if lateral is not None:
        items += lateral.validity()
    return items + limits.validity()


def fly_guided(
    planet: Planet,
    vehicle: Vehicle,
    entry: EntryState3D,
    guidance: AbstractGuidance,
    *,
    target: tuple[ArrayLike, ArrayLike] | None = None,
    final_speed: ArrayLike | None,
    lateral: CrossrangeDeadband | None = None,
    bank_limits: BankLimits | None = None,
    cycle: float = 1.0,
    substeps: int = 2,
    max_time: float = 1000.0,
    floor_altitude: ArrayLike = 0.0,
) -> GuidedFlight:
    """Fly a 3-DOF entry closed loop, a guidance cycle at a time.

    Arguments:
        planet, vehicle: as for :func:`jaxentry.solve_exact` (a rotating, oblate planet
            is flown as such).
        entry: the 3-DOF entry state (:class:`~jaxentry.EntryState3D`).
        guidance: the longitudinal law (:mod:`jaxentry.guidance`): ``OpenLoop`` or
            ``ReferenceTracking``; it commands the bank magnitude [rad].
        target: ``(longitude, latitude)`` [rad] of the target point on the surface
            (``None``: the entry point, for an aerocapture, where no point is targeted).
        final_speed: the flight ends where the planet-relative speed falls to this
            [length/time], > 0 and below the entry speed (e.g. a parachute deploy
            speed). ``None``: an **aerocapture**, which ends where the vehicle climbs out
            through the entry altitude (status ``REACHED``; the exit orbit is in
            ``exit_apoapsis_altitude`` and ``exit_periapsis_altitude``).
        lateral: the bank-reversal logic (``CrossrangeDeadband``); ``None`` keeps the
            bank's sign at +1 (no reversals).
        bank_limits: the actuator (``BankLimits``); ``None`` holds each command for the
            cycle (sample-and-hold).
        cycle: the guidance cycle [time], > 0 (static: it shapes the program).
        substeps: RK4 steps per cycle, >= 1 (static).
        max_time: the longest flight [time] (static: ``ceil(max_time / cycle)`` cycles
            are compiled; a flight still running at the end is ``TIME_LIMIT``).
        floor_altitude: a flight below this [length] ends ``HIT_FLOOR``.

    Returns:
        A :class:`GuidedFlight`. Concrete bad input raises ``ValueError`` naming the
        argument before compiling; under ``jit``/``vmap`` a bad element gets
        ``Status.INVALID_INPUT`` and does not affect the others.

    Batch it with ``jax.vmap`` over any inputs (dispersed planets, vehicles, entry
    states, or gains); differentiate its final values with ``jax.grad``/``jax.jacfwd``.
    """
    return _fly(
        *guided_arguments(
            planet, vehicle, entry, guidance, target=target, final_speed=final_speed,
            lateral=lateral, bank_limits=bank_limits, cycle=cycle, substeps=substeps,
            max_time=max_time, floor_altitude=floor_altitude,
        )
    )  # fmt: skip


def guided_arguments(
    planet, vehicle, entry, guidance, *, target, final_speed, lateral, bank_limits, cycle,
    substeps, max_time, floor_altitude,
) -> tuple:  # fmt: skip
    """:func:`fly_guided`'s arguments checked (``ValueError`` naming the argument, before
    compiling; tracers pass) and resolved: the arguments of the compiled flight."""
    if not isinstance(entry, EntryState3D):
        raise ValueError(
            f"entry must be an EntryState3D (guided flight is 3-DOF); got {type(entry).__name__}"
        )
    if not isinstance(guidance, AbstractGuidance):
        raise ValueError(
            "guidance must be a jaxentry.guidance law (OpenLoop, ReferenceTracking, or a "
            f"subclass of AbstractGuidance); got {type(guidance).__name__}"
        )
    if lateral is not None and not isinstance(lateral, CrossrangeDeadband):
        raise ValueError(f"lateral must be a CrossrangeDeadband or None; got {lateral!r}")
    limits = BankLimits() if bank_limits is None else bank_limits
    if not isinstance(limits, BankLimits):
        raise ValueError(f"bank_limits must be a BankLimits or None; got {bank_limits!r}")
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ValueError(f"substeps must be an int >= 1; got {substeps!r}")
    for rule, value in ((_CYCLE, cycle), (_MAX_TIME, max_time)):
        rule.check(value)
        if not isinstance(value, int | float):
            raise ValueError(f"{rule.name} must be a Python number (it is static); got {value!r}")
    n_cycles = int(math.ceil(max_time / cycle))
    if target is None:
        target = (entry.longitude, entry.latitude)
    target = (as_float(target[0]), as_float(target[1]))
    final_speed = None if final_speed is None else as_float(final_speed)
    problem = EntryProblem(planet, vehicle, entry)
    items = _items(problem, guidance, lateral, limits, final_speed, target)
    check(items)
    v_end, v_entry = concrete_array(final_speed), concrete_array(entry.speed)
    if v_end is not None and v_entry is not None and np.any(v_end >= v_entry):
        raise ValueError(
            f"final_speed must be below the entry speed ({float(np.max(v_entry)):g} "
            f"length/time); got {float(np.max(v_end)):g}"
        )
    if jnp.ndim(entry.altitude) != 0:
        raise ValueError(
            "fly_guided flies one entry; batch it with jax.vmap (the inputs have shape "
            f"{jnp.shape(entry.altitude)})"
        )
    return (
        problem,
        guidance,
        lateral,
        limits,
        target,
        final_speed,
        float(cycle),
        substeps,
        n_cycles,
        as_float(floor_altitude),
    )


@eqx.filter_jit
def _fly(problem, guidance, lateral, limits, target, final_speed, cycle, n, n_cycles, floor):
    items = _items(problem, guidance, lateral, limits, final_speed, target)
    ok = holds(items) & (problem.entry.altitude > floor)
    if final_speed is not None:
        ok = ok & (final_speed < problem.entry.speed)
    safe_problem = ThreeDOF(ConstantSchedule(0.0)).sanitise(problem, ok)
    v_final = None
    if final_speed is not None:
        v_final = jnp.where(ok, problem.v_of_speed(final_speed), 0.5)
    target = tuple(jnp.where(ok, x, 0.0) for x in target)
    record, status, y_end, t_end, reversals = _flight(
        safe_problem, guidance, lateral, limits, target, v_final, cycle, n, n_cycles, floor
    )
    status = jnp.where(ok, status, Status.INVALID_INPUT).astype(jnp.int32)
    out = _assemble(problem, target, record, status, y_end, t_end, reversals)
    return out
