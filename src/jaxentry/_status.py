"""Per-trajectory status codes, with readable messages."""

from __future__ import annotations

import enum

import numpy as np

__all__ = ["Status", "status_message"]


class Status(enum.IntEnum):
    """Why a trajectory ended. Stored as an int array in :class:`~jaxentry.Trajectory`."""

    REACHED = 0
    SKIPPED_OUT = 1
    HIT_FLOOR = 2
    MIN_SPEED = 3
    TIME_LIMIT = 4
    MAX_STEPS = 5
    NONFINITE = 6
    INVALID_INPUT = 7
    SOLVER_FAILED = 8
    SERIES_INVALID = 9

    @property
    def message(self) -> str:
        return _MESSAGES[self]


_MESSAGES = {
    Status.REACHED: "reached every requested output",
    Status.SKIPPED_OUT: "skipped out: climbed back above the skip-out altitude",
    Status.HIT_FLOOR: "hit the floor altitude (the ground by default) before every output",
    Status.MIN_SPEED: "speed fell below the minimum speed",
    Status.TIME_LIMIT: "ran to the time limit without reaching every output",
    Status.MAX_STEPS: "stopped at max_steps without reaching every output",
    Status.NONFINITE: "the state became non-finite (NaN or inf) during the solve",
    Status.INVALID_INPUT: "invalid input (non-positive or non-finite speed, area over mass, "
    "negative altitude, or requested altitudes above the entry altitude)",
    Status.SOLVER_FAILED: "the ODE solver failed (step size underflow or root find failure)",
    Status.SERIES_INVALID: "series not valid here: sin(theta) reached 0 (a skip) or "
    "cos(theta) left [-1, 1]",
}


def status_message(status) -> str | list:
    """Readable message(s) for a status code or an array of them (nested lists for batches)."""
    arr = np.asarray(status)
    if arr.ndim == 0:
        return Status(int(arr)).message
    return [status_message(a) for a in arr]
