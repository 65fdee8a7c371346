"""Narrowing a bracket of a scalar residual to a tolerance, batched (``vmap``-able).

Both methods take a bracket ``(a, c, f(a), f(c))`` whose ends lie on opposite sides
(f > 0 against f <= 0) and keep that property, so that the caller can report whichever
end it needs (a corridor reports the feasible, f <= 0, one). A residual of +inf (a
failed solve, counted as infeasible) is allowed at any point.

* :func:`bisect_cell`: ``n_iter`` halvings (a fixed count: every lane of a ``vmap`` does
  the same work).
* :func:`itp_cell`: the ITP method, superlinear on a smooth residual, never more than one
  evaluation beyond bisection's count; each lane stops when its bracket is as narrow as
  bisection's would be (a ``while_loop``: a batch runs until its slowest lane is done).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

__all__ = ["bisect_cell", "itp_cell"]


def _split(state, x, f_x, c_positive):
    """The bracket (a, c, f(a), f(c)) cut at ``x``: the half whose ends differ in sign
    (f > 0 against f <= 0; ``c_positive``: f(c) > 0)."""
    a, c, f_a, f_c = state
    towards_c = (f_x > 0) == c_positive  # x has c's sign: the root is in [a, x]
    return (
        jnp.where(towards_c, a, x),
        jnp.where(towards_c, x, c),
        jnp.where(towards_c, f_a, f_x),
        jnp.where(towards_c, f_x, f_c),
    )


def bisect_cell(fun, state, c_positive, n_iter: int):
    """``n_iter`` halvings of the bracket ``state = (a, c, f(a), f(c))`` of ``fun``."""

    def body(_, s):
        x = 0.5 * (s[0] + s[1])
        return _split(s, x, fun(x), c_positive)

    return jax.lax.fori_loop(0, n_iter, body, state), jnp.asarray(n_iter)


def itp_cell(fun, state, c_positive, n_iter: int):
    """The ITP method (Oliveira and Takahashi 2020, ACM TOMS 47(1) 5) on a bracket.

    ``state = (a, c, f(a), f(c))`` with f(a), f(c) on opposite sides (f > 0 against
    f <= 0; ``c_positive``: f(c) > 0); ``fun(x)`` is the residual (+inf for a failed
    solve). Each step is regula falsi nudged towards the midpoint by
    ``kappa1 * width**2``, at least half the final width (so that both ends close in, and
    a falsi point on the root itself is not repeated: superlinear, order ~1.6, on a
    smooth residual) and kept within a ball around the midpoint that shrinks like
    bisection's bracket, so that it never takes more than ``n_iter + 1`` evaluations
    (``n0 = 1``) where bisection takes ``n_iter``: a residual that jumps (a capture
    boundary) or fails (+inf) costs at most one solve more than bisection. Stops, per
    lane, when the bracket is at most ``|c - a| / 2**n_iter`` wide (bisection's final
    width). Returns the final bracket and the number of evaluations.
    """
    width0 = jnp.abs(state[1] - state[0])
    n_max = n_iter + 1
    tol = width0 / 2.0**n_iter  # 2 * epsilon of the paper
    kappa1 = 0.2 / jnp.where(width0 > 0, width0, 1.0)

    def cond(carry):
        j, (a, c, _, _) = carry
        return (j < n_max) & (jnp.abs(c - a) > tol)

    def body(carry):
        j, s = carry
        a, c, f_a, f_c = s
        width = c - a
        mid = 0.5 * (a + c)
        falsi = (c * f_a - a * f_c) / (f_a - f_c)
        falsi = jnp.where(jnp.isfinite(falsi), falsi, mid)  # an infinite end: the midpoint
        sigma = jnp.sign(mid - falsi)
        # at least half the final width: regula falsi that lands on the root (an end)
        # would otherwise repeat it, its nudge kappa1 * width**2 lost to rounding
        delta = jnp.maximum(kappa1 * width**2, 0.5 * tol)
        trial = jnp.where(delta <= jnp.abs(mid - falsi), falsi + sigma * delta, mid)
        radius = 0.5 * tol * 2.0 ** (n_max - j) - 0.5 * jnp.abs(width)
        x = jnp.where(jnp.abs(trial - mid) <= radius, trial, mid - sigma * radius)
        return j + 1, _split(s, x, fun(x), c_positive)

    j, out = jax.lax.while_loop(cond, body, (jnp.asarray(0), state))
    return out, j
