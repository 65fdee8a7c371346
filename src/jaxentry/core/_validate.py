"""Argument checks shared by the public entry points.

Concrete (non-traced) values are checked eagerly and raise ``ValueError`` naming the
argument and its allowed range, before anything is compiled. Traced values cannot be
checked in Python; the solvers turn the same conditions into a per-trajectory status.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np


def is_concrete(x) -> bool:
    """True when every leaf of ``x`` is a concrete value (not a JAX tracer)."""
    return not any(isinstance(leaf, jax.core.Tracer) for leaf in jax.tree_util.tree_leaves(x))


def concrete_array(x):
    """``x`` as a numpy array when it is concrete, else ``None``."""
    if x is None or not is_concrete(x):
        return None
    return np.asarray(x)


class Rule(NamedTuple):
    """One validity condition on one input: finite and inside an interval.

    The same rule is used twice: :meth:`check` raises ``ValueError`` for a concrete value
    outside it (naming the argument and the allowed range), :meth:`holds` gives a traced
    bool for a traced value (the solvers turn ``False`` into ``Status.INVALID_INPUT`` for
    that element only).
    """

    name: str
    lo: float = -np.inf
    hi: float = np.inf
    lo_open: bool = False
    hi_open: bool = False
    unit: str = ""
    #: appended to the error message: what the user most likely meant
    hint: str = ""

    def describe(self) -> str:
        """The allowed range in words, e.g. ``be finite and > 0 (length)``."""
        unit = f" {self.unit}" if self.unit else ""
        if self.lo == -np.inf and self.hi == np.inf:
            return f"be finite{unit}"
        if self.hi == np.inf and self.lo_open:
            return f"be finite and > {self.lo:g}{unit}"
        lb = "(" if self.lo_open else "["
        rb = ")" if self.hi_open else "]"
        return f"lie in {lb}{_bound(self.lo)}, {_bound(self.hi)}{rb}{unit}"

    def holds(self, value):
        """Elementwise validity (numpy for numpy input, traced for traced input)."""
        xp = np if is_concrete(value) else jnp
        x = xp.asarray(value)
        ok = xp.isfinite(x)
        if self.lo > -np.inf:
            ok = ok & ((x > self.lo) if self.lo_open else (x >= self.lo))
        if self.hi < np.inf:
            ok = ok & ((x < self.hi) if self.hi_open else (x <= self.hi))
        return ok

    def check(self, value) -> None:
        """Raise ``ValueError`` if a concrete ``value`` breaks the rule (tracers pass)."""
        arr = concrete_array(value)
        if arr is None:
            return
        if not np.all(self.holds(arr)):
            hint = f". {self.hint}" if self.hint else ""
            raise ValueError(f"{self.name} must {self.describe()}; got {_show(arr)}{hint}")


def _bound(x: float) -> str:
    """A range end as written: short ones exactly, long ones (pi / 2) to 6 digits."""
    text = repr(float(x))
    return text if len(text) <= 8 else f"{x:.6g}"


def check_positive(name: str, value, *, unit: str = "") -> None:
    """Raise ``ValueError`` unless every element of a concrete ``value`` is finite and > 0."""
    Rule(name, 0.0, lo_open=True, unit=unit).check(value)


def check_finite(name: str, value) -> None:
    """Raise ``ValueError`` unless every element of a concrete ``value`` is finite."""
    Rule(name).check(value)


def check_range(name: str, value, lo=-np.inf, hi=np.inf, *, lo_open=False, hi_open=False):
    """Raise ``ValueError`` unless a concrete ``value`` lies in the given interval."""
    Rule(name, lo, hi, lo_open, hi_open).check(value)


def check_increasing(name: str, value) -> None:
    """Raise ``ValueError`` unless a concrete 1-D ``value`` is strictly increasing (a
    traced one is not checked); the message names ``name`` and shows the values."""
    x = concrete_array(value)
    if x is not None and x.ndim == 1 and not (x[1:] > x[:-1]).all():
        raise ValueError(f"{name} must be strictly increasing; got {_show(x)}")


def _show(arr: np.ndarray) -> str:
    if arr.size <= 6:
        return repr(arr.tolist())
    bad = arr.ravel()[:6].tolist()
    return f"array of shape {arr.shape} starting {bad}"


def as_float(x):
    """``x`` as a floating JAX array of the default float dtype."""
    return jnp.asarray(x, dtype=jnp.result_type(float))


def check_altitudes(altitudes, entry_altitude, floor_altitude=None) -> None:
    """Raise ``ValueError`` unless concrete output ``altitudes`` are a non-empty, finite,
    strictly descending 1-D array at most the entry altitude (and above the floor, if given).
    """
    a = concrete_array(altitudes)
    if a is None:
        return
    if a.ndim != 1 or a.size == 0:
        raise ValueError(f"altitudes must be a non-empty 1-D array; got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("altitudes must be finite")
    if a.size > 1 and not np.all(np.diff(a) < 0):
        raise ValueError("altitudes must be strictly descending (highest first)")
    h_e = concrete_array(entry_altitude)
    floor = concrete_array(floor_altitude)
    lo = -np.inf if floor is None else float(floor)
    if h_e is not None and h_e.ndim == 0 and a[0] > h_e:
        raise ValueError(
            f"altitudes must lie in (floor_altitude, entry.altitude] = ({lo}, {float(h_e)}], "
            f"i.e. at most the entry altitude; got a highest altitude of {a[0]}"
        )
    if floor is not None and a[-1] <= floor:
        raise ValueError(f"altitudes must lie above floor_altitude = {lo}; got {a[-1]}")
