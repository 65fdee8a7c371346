"""The exact solver: equations (2a), (2b), (3) integrated in time with diffrax.

Outputs at requested altitudes are found as root-found terminating events, one segment
per altitude (a ``lax.scan`` of ``diffeqsolve`` calls), so each is the **first** crossing,
found on the solver's own interpolant to the root finder's tolerance. Terminating events
(skip-out, floor, minimum speed) end a trajectory with its own status; nothing else in a
batch is affected.
"""

from __future__ import annotations

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float

from ..core._status import Status
from ..core._validate import as_float, check_altitudes, concrete_array
from ..core._validity import (
    check,
    check_below,
    entry_items,
    limit_items,
    planet_items,
    vehicle_items,
)
from ..equations._dynamics import check_equations
from ..equations._problem import EntryProblem
from ..models._planet import Planet
from ..models._state import EntryState
from ..models._vehicle import Vehicle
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
    root_tolerance,
    sanitise,
)
from ._trajectory import Trajectory

__all__ = ["solve_exact", "ExactOptions"]

_RUNNING = RUNNING
#: Reverse-mode default: a fixed number of checkpoints per event segment.
DEFAULT_ADJOINT = diffrax.RecursiveCheckpointAdjoint(checkpoints=16)


class ExactOptions(eqx.Module):
    """Static solver options (hashable; changing them recompiles)."""

    solver: diffrax.AbstractSolver = eqx.field(static=True)
    rtol: float = eqx.field(static=True)
    atol: float = eqx.field(static=True)
    max_steps: int = eqx.field(static=True)
    adjoint: diffrax.AbstractAdjoint = eqx.field(static=True)
    equations: str = eqx.field(static=True)
    dtmax: float | None = eqx.field(static=True)
    n_dense: int | None = eqx.field(static=True)


def solve_exact(
    planet: Planet,
    vehicle: Vehicle,
    entry: EntryState,
    *,
    altitudes: Float[ArrayLike, " n"] | None = None,
    times: Float[ArrayLike, " m"] | None = None,
    dense: int | None = None,
    floor_altitude: Float[ArrayLike, ""] = 0.0,
    skip_altitude: Float[ArrayLike, ""] | None = None,
    min_speed: Float[ArrayLike, ""] | None = None,
    max_time: Float[ArrayLike, ""] | None = None,
    equations: str = "full",
    solver: diffrax.AbstractSolver | None = None,
    rtol: float = 1e-10,
    atol: float = 1e-12,
    max_steps: int = 16384,
    dtmax: float | None = None,
    adjoint: diffrax.AbstractAdjoint | None = None,
) -> Trajectory:
    """Integrate the full planar entry equations (2a), (2b), (3) from ``entry``.

    Arguments:
        planet, vehicle, entry: the problem, in the user's consistent units.
        altitudes: output altitudes [length], strictly descending, at most the entry
            altitude and above ``floor_altitude``. Each output is the state at the
            altitude's first crossing, found exactly (root-found event). The solve stops
            at the lowest one.
        times: output times since entry [time], strictly increasing, >= 0.
        dense: if given, also return this many points evenly spaced in time from entry to
            the end of the solve (for plots). Points are ordered: altitudes, times, dense.
        floor_altitude: terminate at this altitude [length] (default: the ground).
        skip_altitude: terminate when climbing through this altitude [length] (default:
            the entry altitude): a skip-out.
        min_speed: terminate below this speed [length/time] (default: 1e-3 of circular).
        max_time: time limit [time] (default: 20 T, T = sqrt(R^3/mu)).
        equations: ``"full"`` (with the 1 + r terms, as the paper's exact columns) or
            ``"reduced"`` (r dropped against 1: the time form of (5a), (5b)).
        solver: a diffrax solver (default ``diffrax.Tsit5()``).
        rtol, atol: tolerances of the PID step-size controller (dimensionless states).
        max_steps: step budget per altitude segment.
        dtmax: largest step (dimensionless time); bound it where trajectories graze,
            since events are checked at step ends.
        adjoint: ``diffrax.RecursiveCheckpointAdjoint(checkpoints=16)`` (default; reverse
            mode; 16 checkpoints per segment measured 1.2-2x cheaper than diffrax's
            unbounded default for these short segments) or
            ``diffrax.ForwardMode()`` (for ``jax.jacfwd`` / ``jax.jvp``).

    Returns:
        A :class:`~jaxentry.Trajectory` in the user's units. Outputs that were not
        reached are NaN with ``reached`` False, and ``status`` says why.

    Raises:
        ValueError: for bad concrete input, naming the argument and its allowed range.
        Traced (batched) bad input gives ``Status.INVALID_INPUT`` instead.
    """
    check_equations(equations)
    if altitudes is None and times is None and dense is None:
        raise ValueError("give at least one of altitudes, times or dense")
    limits = dict(skip_altitude=skip_altitude, min_speed=min_speed, max_time=max_time)
    _check_inputs(planet, vehicle, entry, altitudes, times, floor_altitude, limits)
    if dense is not None and (not isinstance(dense, int) or dense < 2):
        raise ValueError(f"dense must be an int >= 2; got {dense!r}")
    opts = ExactOptions(
        solver=diffrax.Tsit5() if solver is None else solver,
        rtol=float(rtol),
        atol=float(atol),
        max_steps=int(max_steps),
        adjoint=DEFAULT_ADJOINT if adjoint is None else adjoint,
        equations=equations,
        dtmax=None if dtmax is None else float(dtmax),
        n_dense=dense,
    )
    problem = EntryProblem(planet, vehicle, entry)
    alts = None if altitudes is None else as_float(altitudes)
    ts = None if times is None else as_float(times)
    skip = entry.altitude if skip_altitude is None else as_float(skip_altitude)
    vmin = default_min_speed(planet) if min_speed is None else as_float(min_speed)
    tmax = default_max_time(planet) if max_time is None else as_float(max_time)
    return _solve(problem, alts, ts, as_float(floor_altitude), skip, vmin, tmax, opts)


def _check_inputs(planet, vehicle, entry, altitudes, times, floor_altitude, limits):
    check(
        entry_items(entry)
        + vehicle_items(vehicle)
        + planet_items(planet)
        + limit_items(floor=floor_altitude, **limits)
    )
    check_below("floor_altitude", floor_altitude, "entry.altitude", entry.altitude)
    if altitudes is not None:
        check_altitudes(altitudes, entry.altitude, floor_altitude)
    if times is not None:
        t = concrete_array(times)
        if t is not None:
            if t.ndim != 1 or t.size == 0:
                raise ValueError(f"times must be a non-empty 1-D array; got shape {t.shape}")
            if not np.all(np.isfinite(t)) or np.any(t < 0):
                raise ValueError("times must be finite and >= 0")
            if t.size > 1 and not np.all(np.diff(t) > 0):
                raise ValueError("times must be strictly increasing")


class _EventArgs(eqx.Module):
    problem: EntryProblem
    r_target: Array
    r_floor: Array
    r_skip: Array
    v_min: Array


def _cond_target(t, y, args, **kwargs):
    return y[0] - args.r_target


def _cond_skip(t, y, args, **kwargs):
    return y[0] - args.r_skip


def _event() -> diffrax.Event:
    tol = root_tolerance()
    return diffrax.Event(
        [_cond_target, cond_floor, _cond_skip, cond_speed],
        root_finder=event_root_finder(tol),
        direction=[False, False, True, False],
    )


_EVENT_STATUS = (_RUNNING, Status.HIT_FLOOR, Status.SKIPPED_OUT, Status.MIN_SPEED)


def _integrate(args: _EventArgs, t0, t1, y0, opts: ExactOptions, ts=None):
    return integrate(_event(), args, t0, t1, y0, opts, ts)


def _end_status(sol, y):
    return end_status(sol, y, _EVENT_STATUS)


@eqx.filter_jit
def _solve(problem, alts, ts, floor, skip, vmin, tmax, opts: ExactOptions) -> Trajectory:
    limits = limit_items(floor=floor, skip_altitude=skip, min_speed=vmin, max_time=tmax)
    ok = input_ok(problem, alts, ts, floor, limits)
    problem = sanitise(problem, ok)
    nd = problem
    y0 = initial_state(problem)
    t_max = jnp.where(ok, nd.t_of_time(tmax), 0.0)
    args = _EventArgs(
        problem,
        jnp.asarray(-jnp.inf),
        nd.r_of_altitude(floor),
        nd.r_of_altitude(skip),
        nd.v_of_speed(vmin),
    )
    status0 = jnp.where(ok, _RUNNING, Status.INVALID_INPUT)
    pieces_y, pieces_t, pieces_ok = [], [], []
    t_end, y_end, status = jnp.zeros(()), y0, status0

    if alts is not None:
        r_targets = nd.r_of_altitude(alts)

        def segment(carry, r_target):
            t, y, st = carry
            running = st == _RUNNING
            need = running & (r_target < y[0])
            t1 = jnp.where(need, t_max, t)
            a = eqx.tree_at(lambda x: x.r_target, args, r_target)
            sol, _, _, t_fin, y_fin = _integrate(a, t, t1, y, opts)
            seg_status = _end_status(sol, y_fin)
            hit = need & (seg_status == _RUNNING)
            already = running & ~need  # the target is the entry altitude itself
            reached = hit | already
            t_new = jnp.where(need, t_fin, t)
            y_new = jnp.where(need, y_fin, y)
            st_new = jnp.where(running & need & ~hit, seg_status, st)
            out = jnp.where(reached, y_new, jnp.nan)
            out_t = jnp.where(reached, t_new, jnp.nan)
            return (t_new, y_new, st_new), (out, out_t, reached)

        (t_end, y_end, status), (ys, tks, rk) = jax.lax.scan(
            segment, (jnp.zeros(()), y0, status0), r_targets
        )
        pieces_y.append(ys)
        pieces_t.append(tks)
        pieces_ok.append(rk)

    if ts is not None:
        tn = nd.t_of_time(ts)
        t1 = jnp.where(ok, jnp.minimum(tn[-1], t_max), 0.0)
        tn_c = jnp.minimum(tn, t1)
        sol, ts_s, ys_s, t_fin, y_fin = _integrate(args, 0.0, t1, y0, opts, ts=tn_c)
        st = _end_status(sol, y_fin)
        # outputs after a terminating event are left as inf by diffrax
        rk = ok & (tn <= t1) & jnp.isfinite(ts_s) & jnp.all(jnp.isfinite(ys_s), axis=-1)
        beyond = tn[-1] > t_max
        st = jnp.where((st == Status.TIME_LIMIT) & ~beyond, _RUNNING, st)
        pieces_y.append(jnp.where(rk[:, None], ys_s, jnp.nan))
        pieces_t.append(jnp.where(rk, tn, jnp.nan))
        pieces_ok.append(rk)
        status = jnp.where(status == _RUNNING, st, status)
        if alts is None:
            t_end, y_end = t_fin, y_fin

    if opts.n_dense is not None:
        if alts is None and ts is None:
            # run to the end (an event or the time limit) to learn where to stop
            sol, _, _, t_end, y_end = _integrate(args, 0.0, t_max, y0, opts)
            st = _end_status(sol, y_end)
            status = jnp.where(status == _RUNNING, st, status)
        t_end_safe = jnp.where(jnp.isfinite(t_end), t_end, 0.0)
        td = jnp.linspace(0.0, 1.0, opts.n_dense) * t_end_safe
        _, _, ys_d, _, _ = _integrate(args, 0.0, t_end_safe, y0, opts, ts=td)
        rk = ok & jnp.all(jnp.isfinite(ys_d), axis=-1)
        pieces_y.append(jnp.where(rk[:, None], ys_d, jnp.nan))
        pieces_t.append(jnp.where(rk, td, jnp.nan))
        pieces_ok.append(rk)

    status = jnp.where(status == _RUNNING, Status.REACHED, status)
    y = jnp.concatenate(pieces_y, axis=0)
    t = jnp.concatenate(pieces_t, axis=0)
    reached = jnp.concatenate(pieces_ok, axis=0)
    y_end = jnp.where(ok, y_end, jnp.nan)
    t_end = jnp.where(ok, t_end, jnp.nan)
    return _to_trajectory(problem, y, t, reached, status, y_end, t_end)


def _to_trajectory(problem: EntryProblem, y, t, reached, status, y_end, t_end) -> Trajectory:
    R, T, vc = problem.length_scale, problem.time_scale, problem.speed_scale
    w_scale = jnp.sqrt(problem.density_scale) * vc**3 * T
    return Trajectory(
        altitude=y[..., 0] * R,
        speed=y[..., 1] * vc,
        flight_path_angle=y[..., 2],
        time=t * T,
        downrange=y[..., 3] * R,
        heat_integral=y[..., 4] * w_scale,
        reached=reached,
        status=jnp.asarray(status, dtype=jnp.int32),
        final_altitude=y_end[0] * R,
        final_speed=y_end[1] * vc,
        final_flight_path_angle=y_end[2],
        final_time=t_end * T,
        final_downrange=y_end[3] * R,
    )
