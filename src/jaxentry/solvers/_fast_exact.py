"""``solve_exact``'s outputs on the fast kernel: one integration per output kind.

The diffrax path (:mod:`._exact`) restarts a ``diffeqsolve`` at every output altitude.
Here one :func:`._kernel.integrate` runs to the lowest altitude (or the last time); the
hook only marks, for every output, the first step that reaches it (a comparison and the
step's :class:`~._kernel.Anchor` per output), and after the loop each output's step is
rebuilt and the output found on its dense output: the altitude's first crossing
root-found on the interpolated altitude (the diffrax path's rule: the first down-crossing,
which is the first crossing of every altitude below the entry), a time interpolated.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from jaxtyping import Array

from ..core._status import RUNNING, Status
from ..equations._dynamics import time_vector_field
from ..equations._problem import EntryProblem
from ._events import departs_exit_downwards
from ._fast_flight import terminal_events
from ._kernel import (
    Step,
    crossing,
    empty_anchor,
    event_crossing,
    integrate,
    interpolate,
    loop_kind,
    tableau_for,
)
from ._kernel import rebuild as _rebuild
from ._options import SolverOptions, working_eps

__all__ = ["fast_outputs"]

_TERMINAL = (Status.HIT_FLOOR, Status.SKIPPED_OUT, Status.MIN_SPEED, Status.VERTICAL)


def fast_outputs(
    problem: EntryProblem,
    y0: Array,
    targets: Array,
    by_time: bool,
    t_stop,
    status0,
    r_floor,
    r_exit,
    v_min,
    opts: SolverOptions,
    model=None,
):
    """States at ``targets`` (dimensionless radii, descending, or times, increasing).

    Integrates from (0, ``y0``) until the last target is reached, a terminal event, or
    ``t_stop``. Returns (ys (K, n_state), ts (K,), reached (K,), status, t_end, y_end);
    the status is ``REACHED`` after the last target, else why the flight ended (for
    ``by_time``, ``TIME_LIMIT`` at ``t_stop``). ``model`` (a state model of
    :mod:`._state_model`, default the planar equations) gives the vector field and the
    vertical-flight margin (the 3-DOF model's ``Status.VERTICAL``).
    """
    n = targets.shape[0]

    def vf(t, y):
        if model is None:
            return time_vector_field(t, y, problem, opts.equations)
        return model.vector_field(t, y, problem, opts.equations)

    def margin(y):  # > 0 while not vertical (the planar model: always 1)
        return jnp.ones(()) if model is None else model.vertical_margin(y)

    def crossed(t1, y1):
        return (t1 >= targets) if by_time else (y1[0] <= targets)

    # an altitude at (or above) the entry altitude is reached at entry
    reached0 = jnp.zeros(n, bool) if by_time else targets >= y0[0]
    reached0 = reached0 | (by_time & (targets <= 0.0))
    anchors0 = jax.tree.map(lambda x: jnp.broadcast_to(x, (n,) + x.shape), empty_anchor(y0))

    def hook(w, step: Step, y1, f1):
        reached, anchors = w
        new = crossed(step.t0 + step.h, y1) & ~reached
        anchors = jax.tree.map(
            lambda a, b: jnp.where(new.reshape((n,) + (1,) * (a.ndim - 1)), b, a),
            anchors,
            jax.tree.map(lambda x: jnp.broadcast_to(x, (n,) + x.shape), step.anchor),
        )
        reached = reached | new
        ya = step.y0
        event = jnp.where(reached[-1], Status.REACHED, RUNNING)
        event = jnp.where((margin(ya) > 0) & (margin(y1) <= 0), Status.VERTICAL, event)
        event = jnp.where(v_min >= y1[1], Status.MIN_SPEED, event)
        event = jnp.where((ya[0] <= r_exit) & (y1[0] > r_exit), Status.SKIPPED_OUT, event)
        event = jnp.where(r_floor >= y1[0], Status.HIT_FLOOR, event)
        return (reached, anchors), event

    kind, checkpoints = loop_kind(opts.adjoint, n + 1)
    tab = tableau_for(opts.solver)
    status0 = jnp.where(reached0[-1] & (status0 == RUNNING), Status.REACHED, status0)
    t_end, y_end, status, last_anchor, (reached, anchors), _ = integrate(
        vf,
        0.0,
        y0,
        t_stop,
        hook,
        (reached0, anchors0),
        status0,
        rtol=opts.rtol,
        atol=opts.atol,
        dtmin=max(1e-11, 100 * working_eps()),
        dtmax=opts.dtmax,
        dt0=opts.dt0,
        max_steps=opts.max_steps * (n + 1),
        kind=kind,
        checkpoints=checkpoints,
        tableau=tab,
    )
    # outputs, each on its own step's dense output
    steps = jax.vmap(lambda a: _rebuild(vf, a, tab))(anchors)

    def locate(step: Step, target):
        if by_time:
            theta = (target - step.t0) / jnp.where(step.h != 0, step.h, 1.0)
            theta = jnp.clip(theta, 0.0, 1.0)
        else:
            theta = crossing(
                lambda th, s: interpolate(s, th)[0] - target,
                step,
                jnp.zeros_like(step.h),
                jnp.ones_like(step.h),
            )
        return step.t0 + theta * step.h, interpolate(step, theta)

    t_out, y_out = jax.vmap(locate)(steps, targets)
    if by_time:
        t_out = targets
    t_out = jnp.where(reached0, 0.0, t_out)
    y_out = jnp.where(reached0[:, None], y0, y_out)

    # the end: the terminal event (or the last target) inside the last step
    last = _rebuild(vf, last_anchor, tab)
    terminal = jnp.isin(status, jnp.asarray(_TERMINAL + (Status.REACHED,)))
    down = departs_exit_downwards(problem, r_exit)
    events = terminal_events(last, r_floor, r_exit, v_min, down, margin)
    events = tuple((st, terminal & f, g) for st, f, g in events)
    theta_end, end_status = event_crossing(last, status, events)
    t_cut = last.t0 + theta_end * last.h
    # an output reached in the last step after the flight's end is not reached
    late = (anchors.t0 == last.t0) & (t_out > t_cut) & jnp.isin(end_status, jnp.asarray(_TERMINAL))
    reached = reached & ~late & (status != Status.INVALID_INPUT)
    status = jnp.where(terminal, end_status, status)
    ended = jnp.isin(status, jnp.asarray(_TERMINAL))
    t_end = jnp.where(ended, t_cut, t_end)
    y_end = jnp.where(ended, interpolate(last, theta_end), y_end)
    # after the last target the solve ends there (the diffrax path stops at it)
    done = status == Status.REACHED
    t_end = jnp.where(done & reached[-1], t_out[-1], t_end)
    y_end = jnp.where(done & reached[-1], y_out[-1], y_end)
    status = jnp.where(ok_finite(y_end) | (status == Status.MAX_STEPS), status, Status.NONFINITE)
    return y_out, t_out, reached, status, t_end, y_end


def ok_finite(y):
    return jnp.all(jnp.isfinite(y))
