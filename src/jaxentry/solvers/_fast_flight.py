"""The metrics flight on the fast kernel: one integration, extrema found after it.

The same flight as :mod:`._flight` (the diffrax path) and the same :class:`Metrics` (or
``Metrics3D``: either state model), but integrated by :func:`._kernel.integrate` in a
single loop. On each accepted step the
hook below checks the step's ends for:

* the terminal events of :data:`._flight.EVENTS` (floor, exit upwards, minimum speed)
  and, for corridor work, the first apex after a periapsis;
* the extrema (a load, heat-rate or dynamic-pressure peak: ``d/dt`` crosses 0
  downwards; a periapsis; an apex), with diffrax's sign-change rules.

It keeps only the **best candidate step** of each extremum (the largest peak, the lowest
periapsis, the highest apex after the first periapsis), ranked by the cubic Hermite
estimate of the extremum from the values and derivatives at the step's ends (error
O(h^4)); after the loop each is root-found once on that step's dense output, on the
same real-valued conditions as the diffrax path (``d n / d t = 0`` from the exact
Jacobian-vector product with the vector field). There is no segment restart and no
event count: every extremum is followed (``max_events`` is not read) and the step
budget is for the whole flight, ``max_steps * (max_events + 1)``, what the diffrax path
allows in all.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Bool

from ..core._status import NORMAL_END, RUNNING, Status
from ..core._validity import finite_leaves, holds
from ..equations._problem import EntryProblem
from ._events import departs_exit_downwards, exit_condition, exit_level
from ._flight import _Acc, _aero_rates, _assemble
from ._kernel import (
    Anchor,
    Step,
    crossing,
    empty_anchor,
    event_crossing,
    integrate,
    interpolate,
    loop_kind,
    rebuild,
    tableau_for,
)
from ._limits import ResolvedLimits
from ._metrics_result import Metrics
from ._options import SolverOptions, working_eps
from ._segments import input_ok
from ._state_model import AbstractStateModel, Planar

__all__ = ["fly_fast"]


def _rates_and_slopes(t, y, f, problem: EntryProblem):
    """(n, q, dynamic pressure) and their time derivatives along ``f`` (exact: a JVP)."""
    return jax.jvp(lambda tt, yy: _aero_rates(tt, yy, problem), (t, y), (jnp.ones_like(t), f))


def _hermite_extremum(p0, m0, p1, m1, h):
    """The largest value of the cubic Hermite interpolant of (p, p') on a step whose
    derivative goes from m0 > 0 to m1 <= 0 (a maximum inside)."""
    a, b, d = h * m0, h * m1, p1 - p0
    # p(s) = p0 + a s + c2 s^2 + c3 s^3; p'(s) = a + 2 c2 s + 3 c3 s^2
    c2, c3 = 3 * d - 2 * a - b, a + b - 2 * d
    qa, qb, qc = 3 * c3, 2 * c2, a
    disc = jnp.sqrt(jnp.maximum(qb**2 - 4 * qa * qc, 0.0))
    # the root of p' in [0, 1] (p'(0) > 0 >= p'(1)): the stable form of the quadratic root
    qq = -0.5 * (qb + jnp.where(qb >= 0, disc, -disc))
    r1 = jnp.where(qq != 0, qc / jnp.where(qq != 0, qq, 1.0), 0.0)
    r2 = jnp.where(qa != 0, qq / jnp.where(qa != 0, qa, 1.0), 0.0)
    in1 = (r1 >= 0) & (r1 <= 1)
    s = jnp.clip(jnp.where(in1, r1, r2), 0.0, 1.0)
    s = jnp.where(jnp.isfinite(s), s, 0.5)
    return jnp.maximum(p0 + a * s + c2 * s**2 + c3 * s**3, jnp.maximum(p0, p1))


class _Best(NamedTuple):
    """The best candidate step of one extremum so far (``score`` -inf: none)."""

    score: Array
    anchor: Anchor

    def offer(self, found, score, step: Step) -> _Best:
        # the score only ranks candidates: no derivative (its sqrt has none at 0)
        score = jax.lax.stop_gradient(score)
        take = found & (score > self.score)
        return _Best(
            jnp.where(take, score, self.score),
            jax.tree.map(lambda n, o: jnp.where(take, n, o), step.anchor, self.anchor),
        )


class _Watch(NamedTuple):
    rates: Array  # (n, q, dynamic pressure) at the current point
    slopes: Array  # their time derivatives
    load: _Best
    heat: _Best
    pressure: _Best
    peri: _Best  # score: -r (the lowest periapsis)
    apex: _Best  # the highest apex after the first periapsis
    seen_peri: Array
    n_apex: Array
    before: Array  # (seen_peri, n_apex) before the latest step, for a flight ending in it
    stop: Array  # the flight stopped at an apex (corridor work)


def _watch0(problem, y0, f0) -> _Watch:
    rates, slopes = _rates_and_slopes(jnp.zeros(()), y0, f0, problem)
    none = _Best(jnp.asarray(-jnp.inf), empty_anchor(y0))
    false = jnp.asarray(False)
    zero = jnp.asarray(0)
    return _Watch(rates, slopes, none, none, none, none, none, false, zero, (false, zero), false)


def fly_fast(
    problem: EntryProblem,
    limits: ResolvedLimits,
    opts: SolverOptions,
    stop_at_apex: Bool[ArrayLike, ""] = False,
    model: AbstractStateModel | None = None,
) -> Metrics:
    """The metrics flight on the fast kernel (same arguments and result as ``fly``), for
    either state model: the 3-DOF one brings its vector field, its bank program's leaves
    (checked finite) and its vertical-flight end (``Status.VERTICAL``)."""
    model = Planar() if model is None else model
    ok = input_ok(problem, None, None, limits)
    if not model.fast_kernel:
        ok &= holds(finite_leaves("bank", model))
    problem = model.sanitise(problem, ok)
    y0 = model.initial_state(problem)
    t_max = jnp.where(ok, problem.t_of_time(limits.max_time), 0.0)
    r_interface = problem.r_of_altitude(limits.interface_altitude)
    r_floor = problem.r_of_altitude(limits.floor_altitude)
    r_exit = exit_level(problem, problem.r_of_altitude(limits.exit_altitude))
    v_min = problem.v_of_speed(limits.min_speed)
    at_apex = jnp.asarray(stop_at_apex) | opts.stop_at_apex

    def vf(t, y):
        return model.vector_field(t, y, problem, opts.equations)

    def margin(y):  # > 0 while not vertical (the planar model: always 1)
        return model.vertical_margin(y)

    f0 = vf(jnp.zeros(()), y0)

    def hook(w: _Watch, step: Step, y1, f1):
        t1 = step.t0 + step.h
        ya = step.y0
        rates1, slopes1 = _rates_and_slopes(t1, y1, f1, problem)
        g0, g1 = ya[2], y1[2]
        # diffrax's sign-change rules (downwards: > 0 then <= 0; upwards: <= 0 then > 0)
        load_pk = (w.slopes[0] > 0) & (slopes1[0] <= 0)
        heat_pk = (w.slopes[1] > 0) & (slopes1[1] <= 0)
        pressure_pk = (w.slopes[2] > 0) & (slopes1[2] <= 0)
        peri = (g0 <= 0) & (g1 > 0)
        apex = (g0 > 0) & (g1 <= 0)
        h = step.h
        fa = step.k[0] / jnp.where(h != 0, h, 1.0)
        load = w.load.offer(
            load_pk,
            _hermite_extremum(w.rates[0], w.slopes[0], rates1[0], slopes1[0], h),
            step,
        )
        heat = w.heat.offer(
            heat_pk,
            _hermite_extremum(w.rates[1], w.slopes[1], rates1[1], slopes1[1], h),
            step,
        )
        pressure = w.pressure.offer(
            pressure_pk,
            _hermite_extremum(w.rates[2], w.slopes[2], rates1[2], slopes1[2], h),
            step,
        )
        peri_b = w.peri.offer(peri, _hermite_extremum(-ya[0], -fa[0], -y1[0], -f1[0], h), step)
        counted = apex & w.seen_peri
        apex_b = w.apex.offer(counted, _hermite_extremum(ya[0], fa[0], y1[0], f1[0], h), step)
        seen = w.seen_peri | peri | (g1 > 0)
        stop = counted & at_apex
        event = jnp.asarray(RUNNING)
        event = jnp.where(stop, Status.TIME_LIMIT, event)
        event = jnp.where((margin(ya) > 0) & (margin(y1) <= 0), Status.VERTICAL, event)
        event = jnp.where(v_min >= y1[1], Status.MIN_SPEED, event)
        event = jnp.where((ya[0] <= r_exit) & (y1[0] > r_exit), Status.SKIPPED_OUT, event)
        event = jnp.where(r_floor >= y1[0], Status.HIT_FLOOR, event)
        watch = _Watch(
            rates1,
            slopes1,
            load,
            heat,
            pressure,
            peri_b,
            apex_b,
            seen,
            w.n_apex + jnp.where(counted, 1, 0),
            (w.seen_peri, w.n_apex),
            w.stop | stop,
        )
        return watch, event

    status0 = jnp.where(ok, RUNNING, Status.INVALID_INPUT)
    # an entry at (or above) the exit altitude that is climbing leaves at once (a skip-out
    # at t = 0, nothing integrated), as on the diffrax path: the first step's end alone
    # would decide it otherwise (above the exit altitude or, for a tiny climb, back below)
    leaves = ok & (y0[0] >= r_exit) & (y0[2] > 0)
    status0 = jnp.where(leaves, Status.SKIPPED_OUT, status0)
    kind, checkpoints = loop_kind(opts.adjoint, opts.max_events + 1)
    tab = tableau_for(opts.solver)
    t_end, y_end, status, last_anchor, w, _ = integrate(
        vf,
        0.0,
        y0,
        t_max,
        hook,
        _watch0(problem, y0, f0),
        status0,
        rtol=opts.rtol,
        atol=opts.atol,
        dtmin=max(1e-11, 100 * working_eps()),
        dtmax=opts.dtmax,
        dt0=opts.dt0,
        max_steps=opts.max_steps * (opts.max_events + 1),
        kind=kind,
        checkpoints=checkpoints,
        tableau=tab,
    )
    # -- the end: the terminal crossing inside the last step --------------------------------
    last = rebuild(vf, last_anchor, tab)
    theta_end, status = _end_crossing(
        last,
        status,
        w.stop,
        r_floor,
        r_exit,
        v_min,
        departs_exit_downwards(problem, r_exit),
        margin,
    )
    ended = jnp.isin(status, jnp.asarray(_ENDS))
    ended |= w.stop
    y_cut = interpolate(last, theta_end)
    t_cut = last.t0 + theta_end * last.h
    y_end = jnp.where(ended, y_cut, y_end)
    t_end = jnp.where(ended, t_cut, t_end)
    y_end = jnp.where(leaves, y0, y_end)
    t_end = jnp.where(leaves, 0.0, t_end)
    status = jnp.where(leaves, Status.SKIPPED_OUT, status)
    status = jnp.where(ok & ~jnp.all(jnp.isfinite(y_end)), Status.NONFINITE, status)
    good = jnp.isin(status, jnp.asarray(NORMAL_END)) & ok

    # -- the extrema, each root-found once on its best step --------------------------------
    def cut(best: _Best):
        # in the last step an extremum counts only before the flight's end
        same = ended & (best.anchor.t0 == last.t0)
        return jnp.where(same, theta_end, 1.0)

    def rate_root(best: _Best, i):
        def g(theta, step):
            y = interpolate(step, theta)
            t = step.t0 + theta * step.h
            rates, slopes = _rates_and_slopes(t, y, vf(t, y), problem)
            return 1e-3 * slopes[i] / (rates[i] * y[1])

        return _extremum(vf, tab, best, g, cut(best), lambda t, y: _aero_rates(t, y, problem)[i])

    def gamma_root(best: _Best):
        def g(theta, step):
            return interpolate(step, theta)[2]

        return _extremum(vf, tab, best, g, cut(best), lambda t, y: y[0])

    rates0 = _aero_rates(jnp.zeros(()), y0, problem)
    rates_end = _aero_rates(t_end, y_end, problem)

    def peak(i):
        has, val, t, y = rate_root((w.load, w.heat, w.pressure)[i], i)
        cands = [(rates0[i], 0.0, y0, True), (val, t, y, has), (rates_end[i], t_end, y_end, good)]
        best = jnp.stack([rates0[i], 0.0, y0[0], y0[1]])
        for v, tt, yy, use in cands[1:]:
            better = use & (v > best[0])
            best = jnp.where(better, jnp.stack([v, tt, yy[0], yy[1]]), best)
        return best

    has_p, _, _, y_p = gamma_root(w.peri)
    rmin = jnp.stack([y0[0], y0[1]])
    for use, yy in ((has_p, y_p), (good, y_end)):
        rmin = jnp.where(use & (yy[0] < rmin[0]), jnp.stack([yy[0], yy[1]]), rmin)
    has_a, r_a, _, _ = gamma_root(w.apex)
    # the apex that stopped the flight is the end point itself
    apex_max = jnp.maximum(jnp.where(has_a, r_a, -jnp.inf), jnp.where(w.stop, y_end[0], -jnp.inf))
    # a flight that ended inside its last step saw only that step's part before the end
    seen0, n0 = w.before
    cut_short = ended & ~w.stop
    seen_peri = jnp.where(cut_short, seen0 | (y_end[2] > 0), w.seen_peri)
    apex_in_last = seen0 & (last.y0[2] > 0) & (y_end[2] <= 0)
    n_apex = jnp.where(cut_short, n0 + jnp.where(apex_in_last, 1, 0), w.n_apex)
    acc = _Acc(
        load=peak(0),
        heat=peak(1),
        pressure=peak(2),
        rmin=rmin,
        apex_max=apex_max,
        seen_peri=seen_peri,
        n_apex=n_apex,
    )
    return _assemble(
        problem,
        ok,
        t_end,
        y_end,
        status,
        acc,
        jnp.asarray(True),
        r_interface,
        w.stop,
        model,
        pressure_peaks=True,
    )


def _extremum(vf, tab, best: _Best, g, hi, value_fn):
    """(found, value, t, y) of the extremum on ``best``'s step, root-found on ``g``."""
    found = best.score > -jnp.inf
    step = rebuild(vf, best.anchor, tab)
    theta = crossing(g, step, jnp.zeros_like(hi), hi)
    # a root at the cut means the extremum lies after the flight's end
    found &= (theta < hi) | (hi >= 1.0)
    y = interpolate(step, theta)
    t = step.t0 + theta * step.h
    return found, jnp.where(found, value_fn(t, y), -jnp.inf), t, y


def terminal_events(last: Step, r_floor, r_exit, v_min, departs_downwards, margin):
    """The shared terminal events of a last step, for :func:`._kernel.event_crossing`:
    (status, fired at the step's end, condition) for the floor, the exit (upwards), the
    minimum speed and vertical flight (``margin``: the state model's margin to it, > 0
    while not vertical), in that priority. ``departs_downwards``: the flight started exactly
    at the exit radius, descending (:func:`._events.departs_exit_downwards`); in its first
    step the exit is the climb back, not the start (:func:`._events.exit_condition`)."""
    y1 = last.y1
    from_level = jnp.asarray(departs_downwards) & (last.t0 == 0)

    def exit_g(th, s):
        # dr/dtheta at theta = 0 is the first stage's increment
        return exit_condition(interpolate(s, th)[0] - r_exit, s.k[0, 0], th, from_level)

    return (
        (Status.HIT_FLOOR, y1[0] <= r_floor, lambda th, s: interpolate(s, th)[0] - r_floor),
        (Status.SKIPPED_OUT, (last.y0[0] <= r_exit) & (y1[0] > r_exit), exit_g),
        (Status.MIN_SPEED, y1[1] <= v_min, lambda th, s: interpolate(s, th)[1] - v_min),
        (
            Status.VERTICAL,
            (margin(last.y0) > 0) & (margin(y1) <= 0),
            lambda th, s: margin(interpolate(s, th)),
        ),
    )


#: The statuses that end the flight inside its last step (an event root-found there).
_ENDS = (Status.HIT_FLOOR, Status.SKIPPED_OUT, Status.MIN_SPEED, Status.VERTICAL)


def _end_crossing(last: Step, status, stopped, r_floor, r_exit, v_min, departs_downwards, margin):
    """theta of the terminal crossing in the last step (first listed wins), and its status.
    ``margin``: the state model's margin to vertical flight (> 0 while not vertical)."""
    running_end = jnp.isin(status, jnp.asarray(_ENDS))
    running_end |= stopped
    events = terminal_events(last, r_floor, r_exit, v_min, departs_downwards, margin) + (
        (Status.TIME_LIMIT, stopped, lambda th, s: interpolate(s, th)[2]),
    )
    events = tuple((st, running_end & f, g) for st, f, g in events)
    return event_crossing(last, status, events)
