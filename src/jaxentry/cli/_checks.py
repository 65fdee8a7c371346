"""Argument checks of the command line, before any computation.

Each raises ``ValueError`` naming the flag, the allowed range and the unit, which the
``jaxentry`` entry point prints without a traceback and turns into exit code 2.
"""

from __future__ import annotations

import math

import numpy as np


def _finite(flag: str, value) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{flag} must be a number; got {value!r}") from None
    if not math.isfinite(x):
        raise ValueError(f"{flag} must be finite; got {value!r}")
    return x


def positive(flag: str, value, unit: str = "") -> float:
    """A finite number > 0."""
    x = _finite(flag, value)
    if not x > 0:
        raise ValueError(f"{flag} must be > 0{_unit(unit)}; got {value!r}")
    return x


def at_least(flag: str, value, lo: float, unit: str = "") -> float:
    """A finite number >= ``lo``."""
    x = _finite(flag, value)
    if not x >= lo:
        raise ValueError(f"{flag} must be >= {lo:g}{_unit(unit)}; got {value!r}")
    return x


def within(flag: str, value, lo: float, hi: float, unit: str = "", open_lo: bool = False):
    """A finite number in [lo, hi] (or (lo, hi])."""
    x = _finite(flag, value)
    ok = (x > lo if open_lo else x >= lo) and x <= hi
    if not ok:
        lb = "(" if open_lo else "["
        raise ValueError(f"{flag} must lie in {lb}{lo:g}, {hi:g}]{_unit(unit)}; got {value!r}")
    return x


def count(flag: str, value, lo: int = 1) -> int:
    """An integer >= ``lo`` (given as an int or an integral float)."""
    x = _finite(flag, value)
    if x != int(x) or x < lo:
        raise ValueError(f"{flag} must be an integer >= {lo}; got {value!r}")
    return int(x)


def grid(flag: str, values, lo: float, hi: float, unit: str = "", open_lo: bool = False):
    """``MIN MAX N``: N >= 1 points from MIN to MAX (MIN <= MAX, both in [lo, hi])."""
    a, b, n = values
    a = within(f"{flag} MIN", a, lo, hi, unit, open_lo)
    b = within(f"{flag} MAX", b, lo, hi, unit, open_lo)
    n = count(f"{flag} N", n)
    if b < a:
        raise ValueError(f"{flag}: MIN must be <= MAX; got {a:g} > {b:g} (an empty range)")
    if n == 1 and a != b:
        raise ValueError(f"{flag}: N = 1 needs MIN = MAX; got {a:g}, {b:g}")
    return np.linspace(a, b, n)


def _unit(unit: str) -> str:
    return f" ({unit})" if unit else ""
