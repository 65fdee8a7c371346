"""The bracket narrowing behind corridor bounds (studies/_bracket.py), on closed forms:
both methods keep a sign-changing bracket as narrow as bisection's, ITP in far fewer
evaluations on a smooth residual and never more than one beyond bisection's count on a
jump or a failed (+inf) evaluation; batched lanes are independent."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxentry.studies._bracket import bisect_cell, itp_cell

N_ITER = 30  # halvings: a unit bracket to ~1e-9


def _narrow(method, fun, a, c):
    f_a, f_c = fun(jnp.asarray(a)), fun(jnp.asarray(c))
    return method(fun, (jnp.asarray(a), jnp.asarray(c), f_a, f_c), f_c > 0, N_ITER)


SMOOTH = [
    # (residual, bracket, root)
    (lambda x: x**3 - 2 * x - 5, (2.0, 3.0), 2.0945514815423265),  # Newton's cubic
    (lambda x: jnp.cos(x) - x, (0.0, 1.0), 0.7390851332151607),  # the Dottie number
    (lambda x: jnp.exp(-x) - 0.5, (0.0, 2.0), math.log(2.0)),  # decreasing
    (lambda x: (x - 0.3) ** 3, (0.0, 1.0), 0.3),  # a triple root: flat, slow for falsi
]


@pytest.mark.parametrize("fun, bracket, root", SMOOTH)
def test_itp_brackets_the_root_as_tightly_as_bisection_in_fewer_evaluations(fun, bracket, root):
    (a, c, f_a, f_c), n = _narrow(itp_cell, fun, *bracket)
    (ba, bc, _, _), nb = _narrow(bisect_cell, fun, *bracket)
    width = (bracket[1] - bracket[0]) / 2.0**N_ITER
    for lo, hi in ((a, c), (ba, bc)):
        lo, hi = sorted((float(lo), float(hi)))
        assert lo - 1e-15 <= root <= hi + 1e-15
        assert hi - lo <= width * (1 + 1e-12)
    assert (f_a > 0) != (f_c > 0)  # the ends stay on opposite sides
    assert int(nb) == N_ITER
    assert int(n) <= N_ITER + 1
    if bracket != (0.0, 1.0) or root != 0.3:
        assert int(n) <= 10  # superlinear: 30 halvings' width in at most 10 solves


def test_itp_on_a_jump_or_failures_costs_at_most_one_more_than_bisection():
    def jump(x):  # a step at 0.3, like the capture margin across a capture boundary
        return jnp.where(x < 0.3, -700.0, 86000.0)

    def fails(x):  # +inf (a failed solve: infeasible) beyond 0.6, a root at 0.5 inside it
        return jnp.where(x > 0.6, jnp.inf, x - 0.5)

    for fun, root in ((jump, 0.3), (fails, 0.5)):
        (a, c, f_a, f_c), n = _narrow(itp_cell, fun, 0.0, 1.0)
        assert float(a) <= root <= float(c)
        assert float(c - a) <= 2.0**-N_ITER * (1 + 1e-12)
        assert int(n) <= N_ITER + 1
        assert np.isfinite(float(f_a))  # the feasible (f <= 0) end has a finite residual


def test_itp_lanes_are_independent_under_vmap():
    roots = jnp.array([0.1, 0.45, 0.9])

    def one(r, jumpy):
        def fun(x):
            return jnp.where(jumpy, jnp.where(x < r, -1.0, 1.0), jnp.tanh(5 * (x - r)))

        return _narrow(itp_cell, fun, 0.0, 1.0)

    (a, c, _, _), n = jax.vmap(one)(roots, jnp.array([False, True, False]))
    alone = [int(one(roots[i], i == 1)[1]) for i in range(3)]
    np.testing.assert_array_equal(np.asarray(n), alone)  # a slow lane does not change others
    assert np.all((np.asarray(a) <= roots) & (roots <= np.asarray(c)))
    assert alone[1] > 2 * max(alone[0], alone[2])
