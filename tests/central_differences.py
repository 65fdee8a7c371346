"""Central differences, the reference every gradient test compares with (tests only)."""

from __future__ import annotations

import jax.numpy as jnp


def central(f, p, steps):
    """The Jacobian of ``f`` at ``p`` (1-D) by central differences, one column per
    component of ``p`` with its step in ``steps``: ``(f(p + h e_i) - f(p - h e_i)) / 2h``."""
    cols = []
    for i, s in enumerate(steps):
        e = jnp.zeros_like(p).at[i].set(s)
        cols.append((f(p + e) - f(p - e)) / (2 * s))
    return jnp.stack(cols, axis=1)
