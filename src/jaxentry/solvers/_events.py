"""Named events: one table per solver, each event a name, a condition, a direction and the
status it ends the flight with.

An :class:`EventSpec` is one event. An :class:`EventTable` is the ordered set a solver
watches: it builds the ``diffrax.Event`` (one root finder for all), reads diffrax's event
mask back **by name**, and maps a segment's end to a :class:`~jaxentry.Status`. Order
matters only when several events fire in the same step: the earlier-listed one's status
wins. Adding an event is one ``EventSpec`` in one table (see ``docs/extending.md``).

The conditions every solver shares are here; each reads its thresholds from the
solve's ``args`` (``args.r_floor``, ``args.r_exit``, ``args.v_min``, dimensionless):

* ``floor``: altitude above the floor; ends ``HIT_FLOOR``;
* ``exit``: altitude below the exit altitude, crossed upwards; ends ``SKIPPED_OUT``. An
  entry at the exit altitude and descending starts below it: its exit is the climb back
  (:func:`exit_condition`), not the entry itself;
* ``min_speed``: speed above the minimum; ends ``MIN_SPEED``;
* ``vertical``: the state model's margin to vertical flight (``args.model``; the planar
  model has none, a constant 1); ends ``VERTICAL`` where the 3-DOF heading would become
  undefined.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import NamedTuple

import diffrax
import jax.numpy as jnp
import optimistix as optx
from jaxtyping import Array, Bool

from ..core._status import RUNNING, Status

__all__ = [
    "EventSpec",
    "EventTable",
    "FLOOR",
    "EXIT",
    "MIN_SPEED",
    "VERTICAL",
    "exit_level",
    "departs_exit_downwards",
    "exit_condition",
]

#: An entry this close to the exit altitude (dimensionless radius: 6 mm at Earth) is at it.
EXIT_START_TOL = 1e-12


class EventSpec(NamedTuple):
    """One event.

    Attributes:
        name: how solvers and metrics refer to it.
        condition: ``condition(t, y, args, **kwargs) -> scalar``, real-valued; the event
            is a zero crossing (diffrax's convention).
        direction: ``None`` (either way), ``True`` (upwards: - to +) or ``False``
            (downwards).
        status: the :class:`~jaxentry.Status` a terminal event ends the flight with, or
            ``RUNNING`` for an event that only ends a segment (a peak, an apsis, an
            output altitude).
    """

    name: str
    condition: Callable
    direction: bool | None
    status: int


def _cond_floor(t, y, args, **kwargs):
    return y[0] - args.r_floor


def exit_level(problem, r_exit) -> Array:
    """The exit radius; an entry within :data:`EXIT_START_TOL` of it sets it exactly."""
    r0 = problem.r_entry
    return jnp.where(jnp.abs(r0 - r_exit) <= EXIT_START_TOL, r0, r_exit)


def departs_exit_downwards(problem, r_exit) -> Bool[Array, ""]:
    """Whether the flight starts exactly at the exit radius, descending (below it, then)."""
    return (problem.r_entry == r_exit) & (problem.entry.flight_path_angle < 0)


def exit_condition(value, dr_dt, elapsed, from_level) -> Array:
    """The exit condition ``r - r_exit`` (``value``), ``elapsed`` after a start at which,
    when ``from_level``, the flight was exactly at the exit radius and descending.

    There the condition is zero at the start and would make a root finder return it
    (an exit at t = 0) whenever one step spans the dip and the climb back. Divided by the
    time elapsed it keeps its sign and its other roots, and its value at the start is its
    limit, ``dr/dt < 0``: the only root left is the climb back.
    """
    later = elapsed > 0
    scaled = jnp.where(later, value / jnp.where(later, elapsed, 1.0), dr_dt)
    return jnp.where(from_level, scaled, value)


def _cond_exit(t, y, args, **kwargs):
    t0 = kwargs.get("t0", 0.0)
    p = args.problem
    from_level = (t0 == 0) & departs_exit_downwards(p, args.r_exit)
    dr_dt = y[1] * jnp.sin(y[2])
    return exit_condition(y[0] - args.r_exit, dr_dt, t - t0, from_level)


def _cond_speed(t, y, args, **kwargs):
    return y[1] - args.v_min


def _cond_vertical(t, y, args, **kwargs):
    return args.model.vertical_margin(y)


FLOOR = EventSpec("floor", _cond_floor, None, Status.HIT_FLOOR)
EXIT = EventSpec("exit", _cond_exit, True, Status.SKIPPED_OUT)
MIN_SPEED = EventSpec("min_speed", _cond_speed, None, Status.MIN_SPEED)
VERTICAL = EventSpec("vertical", _cond_vertical, False, Status.VERTICAL)


class EventTable:
    """An ordered, named set of :class:`EventSpec` (hashable by its names)."""

    def __init__(self, specs: Sequence[EventSpec]):
        self.specs = tuple(specs)
        self.names = tuple(s.name for s in self.specs)
        if len(set(self.names)) != len(self.names):
            raise ValueError(f"event names must be unique; got {self.names}")

    def __len__(self) -> int:
        return len(self.specs)

    def event(self, root_finder: optx.AbstractRootFinder) -> diffrax.Event:
        """The ``diffrax.Event`` watching every event of the table."""
        return diffrax.Event(
            [s.condition for s in self.specs],
            root_finder=root_finder,
            direction=[s.direction for s in self.specs],
        )

    def mask(self, sol: diffrax.Solution) -> dict[str, Bool[Array, ""]]:
        """Which events fired, by name (all False unless the solve ended normally)."""
        res = sol.result
        ok = (res == diffrax.RESULTS.successful) | (res == diffrax.RESULTS.event_occurred)
        return {n: jnp.asarray(m) & ok for n, m in zip(self.names, sol.event_mask, strict=True)}

    def end_status(self, sol: diffrax.Solution, y) -> Array:
        """Status of a segment's end.

        The status of the earliest-listed event that fired (``RUNNING`` for a
        non-terminal one); no event means the time limit; solver failures and a
        non-finite end state override the event.
        """
        status = jnp.asarray(RUNNING)
        mask = list(sol.event_mask)
        for m, spec in zip(mask[::-1], self.specs[::-1], strict=True):
            status = jnp.where(m, spec.status, status)
        any_event = jnp.any(jnp.stack([jnp.asarray(m) for m in mask]))
        res = sol.result
        ok = (res == diffrax.RESULTS.successful) | (res == diffrax.RESULTS.event_occurred)
        status = jnp.where(any_event, status, Status.TIME_LIMIT)
        status = jnp.where(res == diffrax.RESULTS.max_steps_reached, Status.MAX_STEPS, status)
        other = ~ok & (res != diffrax.RESULTS.max_steps_reached)
        status = jnp.where(other, Status.SOLVER_FAILED, status)
        # a solve stopped by its step budget is MAX_STEPS even if its last state is not
        # finite (under vmap that state can depend on the other lanes' events)
        stopped = res == diffrax.RESULTS.max_steps_reached
        return jnp.where(jnp.all(jnp.isfinite(y)) | stopped, status, Status.NONFINITE)
