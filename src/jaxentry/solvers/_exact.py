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

from ..core._status import RUNNING, Status
from ..core._validate import as_float, check_altitudes, check_increasing, concrete_array
from ..core._validity import (
    check,
    check_one_flight,
    entry_items,
    finite_leaves,
    holds,
    planet_items,
    vehicle_items,
)
from ..equations._problem import EntryProblem
from ..models._planet import Planet
from ..models._programs import AbstractSchedule
from ..models._state import EntryState
from ..models._state_3d import EntryState3D
from ..models._vehicle import Vehicle
from ._events import EXIT, FLOOR, MIN_SPEED, VERTICAL, EventSpec, EventTable, exit_level
from ._hints import forward_mode_hint
from ._limits import Limits, ResolvedLimits, resolve_limits
from ._options import DEFAULT_ADJOINT, SolverOptions, resolve_options
from ._program_store import compiled_call
from ._segments import input_ok, integrate, root_tolerance
from ._state_model import AbstractStateModel, state_model
from ._trajectory import Trajectory
from ._trajectory_3d import Trajectory3D

__all__ = ["solve_exact", "EVENTS", "DEFAULT_ADJOINT"]

_RUNNING = RUNNING


@forward_mode_hint
def solve_exact(
    planet: Planet,
    vehicle: Vehicle,
    entry: EntryState | EntryState3D,
    *,
    bank: AbstractSchedule | Float[ArrayLike, ""] | None = None,
    altitudes: Float[ArrayLike, " n"] | None = None,
    times: Float[ArrayLike, " m"] | None = None,
    dense: int | None = None,
    limits: Limits | None = None,
    options: SolverOptions | None = None,
    floor_altitude: Float[ArrayLike, ""] | None = None,
    skip_altitude: Float[ArrayLike, ""] | None = None,
    min_speed: Float[ArrayLike, ""] | None = None,
    max_time: Float[ArrayLike, ""] | None = None,
    equations: str | None = None,
    solver: diffrax.AbstractSolver | None = None,
    rtol: float | None = None,
    atol: float | None = None,
    max_steps: int | None = None,
    dtmax: float | None = None,
    adjoint: diffrax.AbstractAdjoint | None = None,
    **option_kwargs,
) -> Trajectory | Trajectory3D:
    """Integrate the full planar entry equations (2a), (2b), (3) from ``entry``, or the
    3-DOF equations over a rotating, oblate planet from an :class:`~jaxentry.EntryState3D`.

    Arguments:
        planet, vehicle, entry: the problem, in the user's consistent units. An
            :class:`~jaxentry.EntryState` gives the paper's planar model (the planet's
            rotation and J2 are not used); an :class:`~jaxentry.EntryState3D` gives the
            3-DOF model: planet-relative latitude, longitude and heading, Coriolis and
            centripetal terms from ``planet.rotation_rate``, J2 gravity from
            ``planet.j2``, and the vehicle's C_L as the magnitude of a lift vector
            banked by ``bank``.
        bank: the 3-DOF model's bank angle sigma [rad]: a number, or a schedule of the
            flight condition (:mod:`jaxentry.programs`, e.g. ``PiecewiseLinear`` in time
            or energy, ``Reversals`` for sign reversals). Positive banks turn right
            (heading grows). Default 0 (lift up). Only for an ``EntryState3D``.
        altitudes: output altitudes [length], strictly descending, at most the entry
            altitude and above the floor altitude. Each output is the state at the
            altitude's first crossing, found exactly (root-found event). The solve stops
            at the lowest one.
        times: output times since entry [time], strictly increasing, >= 0.
        dense: if given, also return this many points evenly spaced in time from entry to
            the end of the solve (for plots). Points are ordered: altitudes, times, dense.
        limits: a :class:`~jaxentry.Limits`: the floor altitude (default the ground), the
            exit (skip-out) altitude (default the entry altitude), the minimum speed
            (default 1e-3 of circular) and the time limit (default 20 T,
            T = sqrt(R^3/mu)). Or give them as the keywords ``floor_altitude``,
            ``skip_altitude`` (the exit altitude), ``min_speed``, ``max_time``.
        options: a :class:`~jaxentry.SolverOptions` (solver, step-size controller,
            adjoint, event root finder, tolerances, step budget per altitude segment,
            equations). Or give its fields as the keywords ``equations`` (``"full"``, with
            the 1 + r terms as the paper's exact columns, or ``"reduced"``), ``solver``
            (default ``diffrax.Tsit5()``), ``rtol`` (1e-10), ``atol`` (1e-12),
            ``max_steps`` (16384), ``dtmax``, ``adjoint`` (default
            ``diffrax.RecursiveCheckpointAdjoint(checkpoints=16)``, reverse mode; 16
            checkpoints per segment measured 1.2-2x cheaper than diffrax's unbounded
            default for these short segments; ``diffrax.ForwardMode()`` for
            ``jax.jacfwd`` / ``jax.jvp``); any other field (``stepsize_controller``,
            ``root_finder``, ``dt0``) as a keyword too.

    Returns:
        A :class:`~jaxentry.Trajectory` in the user's units (a
        :class:`~jaxentry.Trajectory3D` for a 3-DOF entry, with the lateral state).
        Outputs that were not reached are NaN with ``reached`` False, and ``status``
        says why.

    Raises:
        ValueError: for bad concrete input, naming the argument and its allowed range.
            Traced (batched) bad input gives ``Status.INVALID_INPUT`` instead.
    """
    opts = resolve_options(
        options,
        dict(equations=equations, solver=solver, rtol=rtol, atol=atol, max_steps=max_steps,
             dtmax=dtmax, adjoint=adjoint, **option_kwargs),
        "solve_exact",
    )  # fmt: skip
    lim = resolve_limits(
        limits,
        dict(floor_altitude=floor_altitude, exit_altitude=skip_altitude, min_speed=min_speed,
             max_time=max_time),
        "solve_exact",
    )  # fmt: skip
    if altitudes is None and times is None and dense is None:
        raise ValueError("give at least one of altitudes, times or dense")
    resolved = _check_inputs(planet, vehicle, entry, altitudes, times, lim)
    if dense is not None and (not isinstance(dense, int) or dense < 2):
        raise ValueError(f"dense must be an int >= 2; got {dense!r}")
    model = state_model(entry, bank, opts, planet.atmosphere, fast_3dof=True)
    problem = EntryProblem(planet, vehicle, entry)
    alts = None if altitudes is None else as_float(altitudes)
    ts = None if times is None else as_float(times)
    return compiled_call(_solve, problem, alts, ts, resolved, opts, dense, model)


def _check_inputs(planet, vehicle, entry, altitudes, times, limits: Limits) -> ResolvedLimits:
    check_one_flight(entry, "solve_exact")
    check(entry_items(entry) + vehicle_items(vehicle) + planet_items(planet))
    resolved = limits.check(planet, entry)
    if altitudes is not None:
        check_altitudes(altitudes, entry.altitude, resolved.floor_altitude)
    if times is not None:
        t = concrete_array(times)
        if t is not None:
            if t.ndim != 1 or t.size == 0:
                raise ValueError(f"times must be a non-empty 1-D array; got shape {t.shape}")
            if not np.all(np.isfinite(t)) or np.any(t < 0):
                raise ValueError("times must be finite and >= 0")
            check_increasing("times", t)
    return resolved


class _EventArgs(eqx.Module):
    problem: EntryProblem
    r_target: Array
    r_floor: Array
    r_exit: Array
    v_min: Array
    model: AbstractStateModel


def _cond_target(t, y, args, **kwargs):
    return y[0] - args.r_target


#: The events of ``solve_exact``: the next output altitude (ends a segment), then the
#: terminal ones shared with ``metrics``.
EVENTS = EventTable(
    [EventSpec("target", _cond_target, False, _RUNNING), FLOOR, EXIT, MIN_SPEED, VERTICAL]
)


def _integrate(args: _EventArgs, t0, t1, y0, opts: SolverOptions, ts=None):
    return integrate(EVENTS, root_tolerance(), args, t0, t1, y0, opts, ts)


def _end_status(sol, y):
    return EVENTS.end_status(sol, y)


def _altitude_scan(args, r_targets, y0, status0, t_max, opts):
    """The diffrax path's altitude outputs: one event-terminated segment per altitude."""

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

    return jax.lax.scan(segment, (jnp.zeros(()), y0, status0), r_targets)


@eqx.filter_jit
def _solve(
    problem,
    alts,
    ts,
    limits: ResolvedLimits,
    opts: SolverOptions,
    n_dense: int | None,
    model: AbstractStateModel,
) -> Trajectory | Trajectory3D:
    ok = input_ok(problem, alts, ts, limits)
    if not model.fast_kernel:
        ok &= holds(finite_leaves("bank", model))
    problem = model.sanitise(problem, ok)
    nd = problem
    y0 = model.initial_state(problem)
    t_max = jnp.where(ok, nd.t_of_time(limits.max_time), 0.0)
    args = _EventArgs(
        problem,
        jnp.asarray(-jnp.inf),
        nd.r_of_altitude(limits.floor_altitude),
        exit_level(nd, nd.r_of_altitude(limits.exit_altitude)),
        nd.v_of_speed(limits.min_speed),
        model,
    )
    status0 = jnp.where(ok, _RUNNING, Status.INVALID_INPUT)
    pieces_y, pieces_t, pieces_ok = [], [], []
    t_end, y_end, status = jnp.zeros(()), y0, status0

    # solve_exact's outputs run on the fast kernel for either state model
    fast = opts.use_fast_kernel
    if fast:
        from ._fast_exact import fast_outputs

        def fast_piece(targets, by_time, t_stop):
            ys, tks, rk, st, t_fin, y_fin = fast_outputs(
                problem, y0, targets, by_time, t_stop, status0, args.r_floor, args.r_exit,
                args.v_min, opts, None if model.fast_kernel else model,
            )  # fmt: skip
            ys = jnp.where(rk[:, None], ys, jnp.nan)
            tks = jnp.where(rk, tks, jnp.nan)
            return ys, tks, rk, jnp.where(st == Status.REACHED, _RUNNING, st), t_fin, y_fin

    if alts is not None:
        r_targets = nd.r_of_altitude(alts)
        if fast:
            ys, tks, rk, status, t_end, y_end = fast_piece(r_targets, False, t_max)
        else:
            (t_end, y_end, status), (ys, tks, rk) = _altitude_scan(
                args, r_targets, y0, status0, t_max, opts
            )
        pieces_y.append(ys)
        pieces_t.append(tks)
        pieces_ok.append(rk)

    if ts is not None:
        tn = nd.t_of_time(ts)
        t1 = jnp.where(ok, jnp.minimum(tn[-1], t_max), 0.0)
        if fast:
            ys_s, tks_s, rk, st, t_fin, y_fin = fast_piece(tn, True, t1)
            beyond = tn[-1] > t_max
            st = jnp.where((st == Status.TIME_LIMIT) & ~beyond, _RUNNING, st)
            pieces_y.append(ys_s)
            pieces_t.append(tks_s)
        else:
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

    if n_dense is not None:
        if alts is None and ts is None:
            # run to the end (an event or the time limit) to learn where to stop
            if fast:
                no_target = jnp.full((1,), -jnp.inf)
                *_, st, t_end, y_end = fast_piece(no_target, False, t_max)
            else:
                sol, _, _, t_end, y_end = _integrate(args, 0.0, t_max, y0, opts)
                st = _end_status(sol, y_end)
            status = jnp.where(status == _RUNNING, st, status)
        t_end_safe = jnp.where(jnp.isfinite(t_end), t_end, 0.0)
        td = jnp.linspace(0.0, 1.0, n_dense) * t_end_safe
        if fast:
            ys_d, _, rk, *_ = fast_piece(td, True, t_end_safe)
        else:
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
    return model.trajectory(problem, y, t, reached, status, y_end, t_end)
