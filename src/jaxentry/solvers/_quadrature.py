"""Spectral (Chebyshev) cumulative quadrature on an interval [0, L].

The series solution integrates, order by order, smooth functions of s = log(rho/rho_e)
(exponentials e^(k s) times polynomials in s for the paper's programs). They are sampled
at the n + 1 Chebyshev-Lobatto points of [0, L]; the degree-n interpolant is integrated
exactly in Chebyshev coefficient space (Clenshaw-Curtis style):

    p(x) = sum_k a_k T_k(x),   integral_{-1}^{x} p = sum_k b_k T_k(x),
    b_k = (c_{k-1} a_{k-1} - a_{k+1}) / (2 k)  (c_0 = 2, else 1),  b_0 from the value 0 at -1,

and evaluated with the three-term recurrence (a polynomial in x, so differentiable
everywhere, also at the nodes and the interval's ends, unlike barycentric formulas).

Error (stated, and tested in ``tests/test_series_quadrature.py``): for f analytic inside
the Bernstein ellipse E_r of the interval, the interpolant's error is at most
4 M r^(-n) / (r - 1) (Trefethen, *Approximation Theory and Approximation Practice*,
Thm 8.2), and the cumulative integral's error at most L/2 times that. For f = e^(a s) on
[0, L] the Chebyshev coefficients fall like I_k(a L / 2), i.e. faster than (a L / 4)^k / k!,
so n = 48 reaches round-off (relative 1e-14) for a L up to about 60; the tests check
closed-form integrals of e^(a s) s^m to 1e-13 relative and n against 2 n.
"""

from __future__ import annotations

import functools

import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

__all__ = ["chebyshev_nodes", "ChebyshevQuadrature"]


@functools.cache
def chebyshev_nodes(n: int) -> np.ndarray:
    """The n + 1 Chebyshev-Lobatto points of [-1, 1], ascending (x_0 = -1, x_n = 1)."""
    return -np.cos(np.pi * np.arange(n + 1) / n)


@functools.cache
def _values_to_coefficients(n: int) -> np.ndarray:
    """Matrix C with a = C f: Chebyshev coefficients of the interpolant through the nodes."""
    j = np.arange(n + 1)
    # nodes x_j = -cos(pi j / n) = cos(pi (n - j) / n), so T_k(x_j) = cos(pi k (n - j) / n)
    t = np.cos(np.pi * np.outer(j, n - j) / n)  # t[k, j] = T_k(x_j)
    w = np.ones(n + 1)
    w[0] = w[-1] = 0.5
    c = (2.0 / n) * t * w[None, :]
    c[0] *= 0.5
    c[-1] *= 0.5
    return c


@functools.cache
def _integration_operator(n: int) -> np.ndarray:
    """Matrix B ((n + 2) x (n + 1)): coefficients of integral_{-1}^x of a degree-n series."""
    b = np.zeros((n + 2, n + 1))
    for k in range(1, n + 2):
        if k - 1 <= n:
            b[k, k - 1] += (2.0 if k - 1 == 0 else 1.0) / (2.0 * k)
        if k + 1 <= n:
            b[k, k + 1] -= 1.0 / (2.0 * k)
    signs = (-1.0) ** np.arange(n + 2)
    b[0] = -(signs[1:, None] * b[1:]).sum(axis=0)  # value 0 at x = -1
    return b


def chebyshev_vandermonde(x: Float[Array, " m"], degree: int) -> Float[Array, "m d"]:
    """T_0(x) ... T_degree(x) by the three-term recurrence (stable on [-1, 1])."""
    x = jnp.asarray(x)
    cols = [jnp.ones_like(x), x]
    for _ in range(2, degree + 1):
        cols.append(2.0 * x * cols[-1] - cols[-2])
    return jnp.stack(cols[: degree + 1], axis=-1)


@functools.cache
def _node_cumulative_matrix(n: int) -> np.ndarray:
    """Cumulative integration on [-1, 1] from -1 to each node (numpy, float64)."""
    x = chebyshev_nodes(n)
    v = np.polynomial.chebyshev.chebvander(x, n + 1)
    q = v @ _integration_operator(n) @ _values_to_coefficients(n)
    q[0] = 0.0
    return q


class ChebyshevQuadrature:
    """Cumulative integrals from 0 on [0, length] with ``n`` + 1 Chebyshev-Lobatto nodes.

    Static (a plain Python object holding numpy matrices); ``length`` is passed to each
    method so it can be traced (vmapped, differentiated).

    Arguments:
        n: polynomial degree (number of nodes minus one), >= 2.
    """

    def __init__(self, n: int):
        if not isinstance(n, int) or n < 2:
            raise ValueError(f"nodes must be an int >= 2; got {n!r}")
        self.n = n
        self._x = chebyshev_nodes(n)
        self._q = _node_cumulative_matrix(n)
        self._int = _integration_operator(n) @ _values_to_coefficients(n)

    def nodes(self, length: Float[Array, ""]) -> Float[Array, " n1"]:
        """The nodes s_j = length (x_j + 1) / 2 of [0, length], ascending."""
        return 0.5 * length * (jnp.asarray(self._x) + 1.0)

    def cumulative(self, f: Float[Array, " n1 *rest"], length: Float[Array, ""]):
        """integral_0^{s_j} f ds at every node s_j, from f's values at the nodes."""
        return 0.5 * length * jnp.tensordot(jnp.asarray(self._q), f, axes=1)

    def cumulative_at(
        self, f: Float[Array, " n1 *rest"], length: Float[Array, ""], s: Float[Array, " m"]
    ):
        """integral_0^{s_k} f ds at points s_k in [0, length], from f's values at the nodes."""
        return jnp.tensordot(self.cumulative_matrix_at(length, s), f, axes=1)

    @staticmethod
    def _unit(length, s):
        """s in [0, length] -> x in [-1, 1]; clamped by `where` (gradient 1 at the ends)."""
        x = jnp.where(length > 0, 2.0 * s / jnp.where(length > 0, length, 1.0) - 1.0, -1.0)
        return jnp.where(x > 1.0, 1.0, jnp.where(x < -1.0, -1.0, x))

    def cumulative_matrix_at(self, length: Float[Array, ""], s: Float[Array, " m"]):
        """Matrix (m x (n + 1)) taking node values of f to integral_0^{s_k} f ds."""
        x = self._unit(length, s)
        v = chebyshev_vandermonde(x, self.n + 1)
        return 0.5 * length * (v @ jnp.asarray(self._int))

    def interpolate_at(
        self, f: Float[Array, " n1 *rest"], length: Float[Array, ""], s: Float[Array, " m"]
    ):
        """The degree-n interpolant of f's node values, evaluated at points s_k."""
        x = self._unit(length, s)
        v = chebyshev_vandermonde(x, self.n)
        return jnp.tensordot(v @ jnp.asarray(_values_to_coefficients(self.n)), f, axes=1)
