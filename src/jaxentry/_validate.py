"""Argument checks shared by the public entry points.

Concrete (non-traced) values are checked eagerly and raise ``ValueError`` naming the
argument and its allowed range, before anything is compiled. Traced values cannot be
checked in Python; the solvers turn the same conditions into a per-trajectory status.
"""

from __future__ import annotations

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


def check_positive(name: str, value, *, unit: str = "") -> None:
    """Raise ``ValueError`` unless every element of a concrete ``value`` is finite and > 0."""
    arr = concrete_array(value)
    if arr is None:
        return
    if not np.all(np.isfinite(arr)) or np.any(arr <= 0):
        raise ValueError(
            f"{name} must be finite and > 0{(' ' + unit) if unit else ''}; got {_show(arr)}"
        )


def check_finite(name: str, value) -> None:
    """Raise ``ValueError`` unless every element of a concrete ``value`` is finite."""
    arr = concrete_array(value)
    if arr is None:
        return
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite; got {_show(arr)}")


def check_range(name: str, value, lo=-np.inf, hi=np.inf, *, lo_open=False, hi_open=False):
    """Raise ``ValueError`` unless a concrete ``value`` lies in the given interval."""
    arr = concrete_array(value)
    if arr is None:
        return
    ok = np.isfinite(arr)
    ok &= (arr > lo) if lo_open else (arr >= lo)
    ok &= (arr < hi) if hi_open else (arr <= hi)
    if not np.all(ok):
        lb = "(" if lo_open else "["
        rb = ")" if hi_open else "]"
        raise ValueError(f"{name} must lie in {lb}{lo}, {hi}{rb}; got {_show(arr)}")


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
