"""The Chebyshev cumulative quadrature of the series: closed forms, nodes n vs 2n, smoothness."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxentry
from jaxentry import paper
from jaxentry.solvers._quadrature import ChebyshevQuadrature
from jaxentry.solvers._series import default_nodes


def _exact(a, m, s):
    """integral_0^s x^m e^(a x) dx by the recursion I_m = (s^m e^(a s) - m I_(m-1)) / a."""
    s = np.asarray(s, dtype=float)
    val = (np.exp(a * s) - 1.0) / a
    for k in range(1, m + 1):
        val = (s**k * np.exp(a * s) - k * val) / a
    return val


@pytest.mark.parametrize("a", [1.0, 3.0, 8.0])
@pytest.mark.parametrize("m", [0, 1, 3])
def test_closed_form_integrals(a, m):
    """Errors relative to the largest value on the interval (the scale of the series terms)."""
    q = ChebyshevQuadrature(48)
    length = 6.5  # the paper's deepest row is s = 6.49
    s_nodes = q.nodes(length)
    f = jnp.exp(a * s_nodes) * s_nodes**m
    pts = jnp.array([0.0, 0.1, 1.3, 4.4, 6.5])
    want_n, want_p = _exact(a, m, s_nodes), _exact(a, m, pts)
    scale = np.max(np.abs(want_n))
    np.testing.assert_allclose(q.cumulative(f, length), want_n, rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(q.cumulative_at(f, length, pts), want_p, rtol=0, atol=1e-13 * scale)
    fmax = np.exp(a * length) * length**m
    np.testing.assert_allclose(
        q.interpolate_at(f, length, pts), np.exp(a * pts) * pts**m, rtol=0, atol=1e-13 * fmax
    )


def test_too_few_nodes_is_visibly_inaccurate():
    """The stated error bound is not vacuous: n = 16 is far from round-off for e^(8 s)."""
    q = ChebyshevQuadrature(16)
    s = q.nodes(6.5)
    err = np.max(np.abs(q.cumulative(jnp.exp(8.0 * s), 6.5) - _exact(8.0, 0, s)))
    assert err > 1e-6 * _exact(8.0, 0, 6.5)


def test_derivative_of_cumulative_integral_is_the_integrand():
    """Differentiable everywhere in the output point, also at the interval's ends."""
    q = ChebyshevQuadrature(48)
    length = 3.0
    f = jnp.exp(q.nodes(length))
    for s0 in (0.0, 1.7, 3.0):
        d = jax.grad(lambda s: q.cumulative_at(f, length, jnp.array([s]))[0])(s0)
        np.testing.assert_allclose(d, np.exp(s0), rtol=1e-11)


@pytest.mark.slow
@pytest.mark.parametrize("case, order", [(4, 2), (1, 2), (4, 6), (1, 8)])
def test_default_nodes_are_converged_for_the_paper_cases(case, order):
    """The terms with the default degree (12 + 6 order) equal those with twice it."""
    planet, vehicle, entry, alts = paper.case(case)
    n = default_nodes(order)
    a = jaxentry.series_terms(planet, vehicle, entry, altitudes=alts, order=order)
    b = jaxentry.series_terms(planet, vehicle, entry, altitudes=alts, order=order, nodes=2 * n)
    ta, tb = np.asarray(a.terms), np.asarray(b.terms)
    for k in range(1, order + 1):
        np.testing.assert_allclose(ta[k], tb[k], rtol=0, atol=1e-11 * np.max(np.abs(tb[k])))


def test_bad_nodes():
    with pytest.raises(ValueError, match="nodes"):
        ChebyshevQuadrature(1)
    planet, vehicle, entry, alts = paper.case(1)
    with pytest.raises(ValueError, match="nodes"):
        jaxentry.solve_series(planet, vehicle, entry, altitudes=alts, nodes=2)
