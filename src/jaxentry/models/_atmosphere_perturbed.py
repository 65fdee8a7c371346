"""An atmosphere whose density is another's times a smooth altitude profile.

:class:`Perturbed` multiplies a base atmosphere's density by ``exp(f(h))``, where ``f`` is
the C1 cubic Hermite (Catmull-Rom) through log-factors given at altitude nodes and is
held at its end values outside them. Temperature and speed of sound are the base's. It is
how a Monte Carlo campaign disperses the density profile
(:class:`jaxentry.dispersions.DensityProfile`), as GRAM-style perturbations do: a density
several percent off the model, correlated over a few scale heights.
"""

from __future__ import annotations

import jax.numpy as jnp
from jaxtyping import Array, ArrayLike, Float

from ..core._validate import as_float, check_increasing
from ..core._validity import finite_leaves
from ._atmosphere import AbstractAtmosphere
from ._interpolation import hermite

__all__ = ["Perturbed"]


class Perturbed(AbstractAtmosphere):
    """``base`` with its density multiplied by ``exp(f(h))``.

    Arguments:
        base: the unperturbed atmosphere (any :class:`AbstractAtmosphere`).
        altitudes: the nodes of the perturbation [length], strictly increasing, at least 2.
        log_factors: ``f`` at the nodes (dimensionless; 0.05 is a density 5.1 % high),
            the same shape as ``altitudes``.

    ``f`` is the C1 Catmull-Rom cubic through the nodes (exact at them), constant beyond
    the end nodes. ``log_factors`` is a leaf, so a batch of perturbed atmospheres is one
    ``jax.vmap`` and gradients reach the perturbation.
    """

    base: AbstractAtmosphere
    altitudes: Float[Array, " n"]
    log_factors: Float[Array, " n"]

    def __init__(
        self,
        base: AbstractAtmosphere,
        altitudes: Float[ArrayLike, " n"],
        log_factors: Float[ArrayLike, " n"],
    ):
        if not isinstance(base, AbstractAtmosphere):
            raise TypeError(f"base must be an AbstractAtmosphere; got {type(base).__name__}")
        h = as_float(altitudes)
        f = as_float(log_factors)
        if h.ndim != 1 or h.shape[0] < 2 or f.shape[-1:] != h.shape:
            raise ValueError(
                "altitudes must be 1-D with at least 2 nodes and log_factors end in the same "
                f"length; got shapes {h.shape} and {f.shape}"
            )
        check_increasing("altitudes", h)
        self.base, self.altitudes, self.log_factors = base, h, f

    def validity(self) -> list:
        return self.base.validity() + finite_leaves("log_factors", self.log_factors)

    @property
    def has_temperature(self) -> bool:
        return self.base.has_temperature

    def factor(self, altitude: Float[ArrayLike, "..."]) -> Float[Array, "..."]:
        """The density multiplier ``exp(f(h))`` at ``altitude`` [length]."""
        x = self.altitudes
        h = jnp.clip(as_float(altitude), x[0], x[-1])
        f = jnp.vectorize(lambda t: hermite(x, self.log_factors, t))(h)
        return jnp.exp(f)

    def density(self, altitude):
        return self.base.density(altitude) * self.factor(altitude)

    def temperature(self, altitude):
        return self.base.temperature(altitude)

    def speed_of_sound(self, altitude):
        return self.base.speed_of_sound(altitude)
