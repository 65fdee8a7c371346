"""Atmosphere models: density as a function of altitude.

Every model is an :class:`equinox.Module` whose parameters are array leaves, so that
``jax.grad`` and ``jax.vmap`` see them. Units are the user's own consistent units
(SI or ft-slug-s): altitude in length units, density in mass per length cubed.
"""

from __future__ import annotations

import abc

import equinox as eqx
import jax
import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ..core._validate import Rule, as_float, check_positive, concrete_array
from ..core._validity import check, finite_leaves

__all__ = ["AbstractAtmosphere", "Exponential", "Tabulated"]


class AbstractAtmosphere(eqx.Module):
    """Base class: subclasses implement :meth:`density`."""

    @abc.abstractmethod
    def density(self, altitude: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        """Density [mass/length^3] at ``altitude`` [length] above the surface."""

    def validity(self) -> list:
        """``(Rule, value)`` items the parameters must satisfy (default: all finite).

        The solvers check them concretely (``ValueError``) and traced
        (``Status.INVALID_INPUT``); override to add ranges.
        """
        return finite_leaves("parameters", self)

    def local_scale_height(self, altitude: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        """Local density scale height ``-rho / (d rho / d h)`` [length] (by autodiff)."""

        def log_rho(h):
            return jnp.log(self.density(h))

        h = as_float(altitude)
        slope = jnp.vectorize(jax.grad(log_rho))(h)
        return -1.0 / slope


class Exponential(AbstractAtmosphere):
    """Isothermal exponential atmosphere ``rho = rho0 * exp(-h / scale_height)``.

    Arguments:
        rho0: density at the surface, h = 0 [mass/length^3].
        scale_height: density scale height H = 1/beta [length].
    """

    rho0: Float[Array, ""] = eqx.field(converter=as_float)
    scale_height: Float[Array, ""] = eqx.field(converter=as_float)

    def validity(self) -> list:
        return [
            (Rule("rho0", 0.0, lo_open=True, unit="(mass/length^3)"), self.rho0),
            (Rule("scale_height", 0.0, lo_open=True, unit="(length)"), self.scale_height),
        ]

    def __check_init__(self):
        check(self.validity())

    def density(self, altitude):
        return self.rho0 * jnp.exp(-as_float(altitude) / self.scale_height)


class Tabulated(AbstractAtmosphere):
    """Tabulated density, interpolated as a natural cubic spline in log-density.

    The spline is C2 (continuous second derivative), so trajectories and their
    gradients through it are smooth. Outside the table, log-density is extended
    linearly with the end slopes (an exponential atmosphere with the local scale height).

    Arguments:
        altitudes: strictly increasing altitudes [length], at least 3.
        densities: positive densities [mass/length^3] at those altitudes.
    """

    altitudes: Float[Array, " n"]
    log_density: Float[Array, " n"]
    second_derivative: Float[Array, " n"]

    def __init__(self, altitudes: Float[ArrayLike, " n"], densities: Float[ArrayLike, " n"]):
        h = as_float(altitudes)
        rho = as_float(densities)
        if h.ndim != 1 or h.shape != rho.shape or h.shape[0] < 3:
            raise ValueError(
                "altitudes and densities must be 1-D arrays of the same length >= 3; "
                f"got shapes {h.shape} and {rho.shape}"
            )
        hc = concrete_array(h)
        if hc is not None and not (hc[1:] > hc[:-1]).all():
            raise ValueError("altitudes must be strictly increasing")
        check_positive("densities", rho, unit="(mass/length^3)")
        y = jnp.log(rho)
        self.altitudes = h
        self.log_density = y
        self.second_derivative = _natural_spline_second_derivatives(h, y)

    def density(self, altitude):
        h = as_float(altitude)
        x, y, m = self.altitudes, self.log_density, self.second_derivative
        i = jnp.clip(jnp.searchsorted(x, h, side="right") - 1, 0, x.shape[0] - 2)
        x0, x1 = x[i], x[i + 1]
        y0, y1 = y[i], y[i + 1]
        m0, m1 = m[i], m[i + 1]
        d = x1 - x0
        a = (x1 - h) / d
        b = (h - x0) / d
        inside = a * y0 + b * y1 + ((a**3 - a) * m0 + (b**3 - b) * m1) * d**2 / 6.0
        slope_lo = (y[1] - y[0]) / (x[1] - x[0]) - (x[1] - x[0]) * (2 * m[0] + m[1]) / 6.0
        slope_hi = (y[-1] - y[-2]) / (x[-1] - x[-2]) + (x[-1] - x[-2]) * (m[-2] + 2 * m[-1]) / 6.0
        below = y[0] + slope_lo * (h - x[0])
        above = y[-1] + slope_hi * (h - x[-1])
        logr = jnp.where(h < x[0], below, jnp.where(h > x[-1], above, inside))
        return jnp.exp(logr)


def _natural_spline_second_derivatives(x, y):
    """Second derivatives of the natural cubic spline through (x, y) (dense solve)."""
    n = x.shape[0]
    d = jnp.diff(x)
    rhs = 6.0 * (jnp.diff(y[1:]) / d[1:] - jnp.diff(y[:-1]) / d[:-1])
    main = 2.0 * (d[:-1] + d[1:])
    mat = jnp.diag(main) + jnp.diag(d[1:-1], 1) + jnp.diag(d[1:-1], -1)
    inner = jnp.linalg.solve(mat, rhs) if n > 2 else jnp.zeros(0)
    return jnp.concatenate([jnp.zeros(1), inner, jnp.zeros(1)])
