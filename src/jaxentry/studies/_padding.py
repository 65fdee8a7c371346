"""Batch lengths rounded up to a few compiled sizes, and the rows that pad them.

A compiled batched kernel is specialised to its batch length: a corridor of 50 speeds and
one of 60 would compile twice (25-30 s each on a 2-core CPU). Rounding the length up
to one of a few sizes lets nearby lengths share one program, at the price of the padded
rows' work:

* up to 512 rows, the next power of two (at most twice the work);
* above, the next ``m * 2**k`` with ``m`` in 4..8 (four sizes per doubling; at most 25 %
  more work).
"""

from __future__ import annotations

import jax.numpy as jnp
from jaxtyping import Array

__all__ = ["padded_length", "pad_rows"]

#: Up to this many rows the length is rounded up to a power of two.
POWER_OF_TWO_UP_TO = 512


def padded_length(n: int) -> int:
    """The compiled batch length for ``n >= 1`` rows (see the module docstring)."""
    if n < 1:
        raise ValueError(f"a batch length must be >= 1; got {n}")
    if n <= POWER_OF_TWO_UP_TO:
        return 1 << (n - 1).bit_length()
    shift = n.bit_length() - 3  # n >> shift is in 4..7
    return -(-n // (1 << shift)) << shift


def pad_rows(x: Array, size: int, axis: int = 0) -> Array:
    """``x`` with its last row along ``axis`` repeated up to ``size`` rows (traceable, so
    that a gradient through the real rows is unchanged: the padded rows are sliced off
    the result and get no cotangent)."""
    x = jnp.asarray(x)
    n = x.shape[axis]
    if n == size:
        return x
    last = jnp.take(x, jnp.asarray([n - 1]), axis=axis)
    reps = [1] * x.ndim
    reps[axis] = size - n
    return jnp.concatenate([x, jnp.tile(last, reps)], axis=axis)
