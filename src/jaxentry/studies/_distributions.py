"""Declared distributions of the dispersed inputs of a Monte Carlo campaign.

Each distribution describes the *perturbation* of one input about its nominal value:
added to it (default) or, with ``relative=True``, as a fraction of it (``x = x0 (1 + d)``).
Every distribution is an :class:`equinox.Module` whose :meth:`~AbstractDistribution.sample`
maps one ``jax.random`` key to one draw, so that :class:`jaxentry.dispersions.Dispersions`
can give each input its own stream and each sample its own key.

* :class:`Normal`, :class:`Uniform`, :class:`TruncatedNormal`: scalar perturbations;
* :class:`DensityProfile`: a correlated perturbation of the log-density at altitude nodes
  (squared-exponential correlation in altitude), applied to ``planet.atmosphere`` as a
  :class:`jaxentry.atmosphere.Perturbed`.
"""

from __future__ import annotations

import abc
import math
from collections.abc import Sequence

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, ArrayLike, Float, PRNGKeyArray

from ..core._validate import check_increasing
from ..models._atmosphere import AbstractAtmosphere
from ..models._atmosphere_perturbed import Perturbed

__all__ = [
    "AbstractDistribution",
    "Normal",
    "Uniform",
    "TruncatedNormal",
    "DensityProfile",
]


def _scalar(name: str, value, *, positive: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as err:
        raise TypeError(f"{name} must be a real number; got {value!r}") from err
    if not np.isfinite(v) or (positive and v <= 0):
        rng = "a finite number > 0" if positive else "a finite number"
        raise ValueError(f"{name} must be {rng}; got {v}")
    return v


class AbstractDistribution(eqx.Module):
    """Base class: the distribution of one input's perturbation.

    Subclasses implement :meth:`sample` (one draw from one key) and :meth:`moments`
    (the perturbation's mean and standard deviation, for checks and reports).
    """

    relative: eqx.AbstractVar[bool]

    @abc.abstractmethod
    def sample(self, key: PRNGKeyArray) -> Float[Array, "..."]:
        """One draw of the perturbation (shape :attr:`shape`)."""

    @abc.abstractmethod
    def moments(self) -> tuple[float, float]:
        """(mean, standard deviation) of the perturbation (the input's unit, or fractions
        with ``relative``)."""

    @property
    def shape(self) -> tuple[int, ...]:
        """Shape of one draw (``()`` for a scalar input)."""
        return ()

    def apply(self, nominal, draw):
        """The dispersed input: ``nominal + draw``, or ``nominal * (1 + draw)`` when
        ``relative``."""
        return nominal * (1.0 + draw) if self.relative else nominal + draw


class Normal(AbstractDistribution):
    """Normal perturbation ``d ~ N(mean, std^2)``.

    Arguments:
        std: standard deviation (> 0; the input's unit, or a fraction with ``relative``).
        mean: mean of the perturbation (default 0: centred on the nominal).
        relative: the perturbation is a fraction of the nominal.
    """

    std: float = eqx.field(static=True)
    mean: float = eqx.field(static=True)
    relative: bool = eqx.field(static=True)

    def __init__(self, std: float, mean: float = 0.0, *, relative: bool = False):
        self.std = _scalar("Normal std", std, positive=True)
        self.mean = _scalar("Normal mean", mean)
        self.relative = bool(relative)

    def sample(self, key):
        return self.mean + self.std * jax.random.normal(key, (), float)

    def moments(self) -> tuple[float, float]:
        return self.mean, self.std


class Uniform(AbstractDistribution):
    """Uniform perturbation on ``[low, high)``.

    Arguments:
        low, high: the bounds (``low < high``; the input's unit, or fractions with
            ``relative``).
        relative: the perturbation is a fraction of the nominal.
    """

    low: float = eqx.field(static=True)
    high: float = eqx.field(static=True)
    relative: bool = eqx.field(static=True)

    def __init__(self, low: float, high: float, *, relative: bool = False):
        self.low = _scalar("Uniform low", low)
        self.high = _scalar("Uniform high", high)
        if not self.low < self.high:
            raise ValueError(f"Uniform needs low < high; got low={self.low}, high={self.high}")
        self.relative = bool(relative)

    def sample(self, key):
        return jax.random.uniform(key, (), float, self.low, self.high)

    def moments(self) -> tuple[float, float]:
        return 0.5 * (self.low + self.high), (self.high - self.low) / float(np.sqrt(12.0))


class TruncatedNormal(AbstractDistribution):
    """Normal perturbation ``N(mean, std^2)`` conditioned on ``low <= d <= high``.

    Arguments:
        std: standard deviation of the untruncated normal (> 0).
        low, high: the truncation bounds of the perturbation (``low < high``); e.g.
            ``TruncatedNormal(std, -3 * std, 3 * std)`` for a 3-sigma truncation.
        mean: mean of the untruncated normal (default 0).
        relative: the perturbation is a fraction of the nominal.
    """

    std: float = eqx.field(static=True)
    low: float = eqx.field(static=True)
    high: float = eqx.field(static=True)
    mean: float = eqx.field(static=True)
    relative: bool = eqx.field(static=True)

    def __init__(
        self, std: float, low: float, high: float, mean: float = 0.0, *, relative: bool = False
    ):
        self.std = _scalar("TruncatedNormal std", std, positive=True)
        self.low = _scalar("TruncatedNormal low", low)
        self.high = _scalar("TruncatedNormal high", high)
        self.mean = _scalar("TruncatedNormal mean", mean)
        if not self.low < self.high:
            raise ValueError(
                f"TruncatedNormal needs low < high; got low={self.low}, high={self.high}"
            )
        self.relative = bool(relative)

    def _bounds(self):
        return (self.low - self.mean) / self.std, (self.high - self.mean) / self.std

    def sample(self, key):
        a, b = self._bounds()
        return self.mean + self.std * jax.random.truncated_normal(key, a, b, (), float)

    def moments(self) -> tuple[float, float]:
        a, b = self._bounds()
        phi = lambda x: np.exp(-0.5 * x * x) / np.sqrt(2 * np.pi)  # noqa: E731
        z = 0.5 * (math.erf(b / math.sqrt(2.0)) - math.erf(a / math.sqrt(2.0)))
        m1 = (phi(a) - phi(b)) / z
        var = 1.0 + (a * phi(a) - b * phi(b)) / z - m1**2
        return self.mean + self.std * m1, self.std * float(np.sqrt(var))


class DensityProfile(AbstractDistribution):
    """Correlated perturbation of the log-density over altitude, for ``planet.atmosphere``.

    The draw is the log-factor ``f`` at the nodes ``altitudes``: a zero-mean Gaussian with
    ``cov(f_i, f_j) = std^2 exp(-(h_i - h_j)^2 / (2 L^2))`` (``L`` the
    ``correlation_length``). The dispersed atmosphere is
    :class:`jaxentry.atmosphere.Perturbed` (density times ``exp(f(h))``, ``f`` interpolated
    between the nodes and held beyond them).

    Arguments:
        std: standard deviation of the log-density (0.05: about 5 % in density), > 0.
        correlation_length: ``L`` [length], > 0; a few scale heights is typical.
        altitudes: the nodes [length], strictly increasing, at least 2 (e.g. every
            5 km from 0 to 130 km on Earth).
    """

    std: float = eqx.field(static=True)
    correlation_length: float = eqx.field(static=True)
    altitudes: Float[Array, " n"]
    cholesky: Float[Array, "n n"]
    relative: bool = eqx.field(static=True, default=False)

    def __init__(
        self,
        std: float,
        correlation_length: float,
        altitudes: Sequence[float] | Float[ArrayLike, " n"],
    ):
        self.std = _scalar("DensityProfile std", std, positive=True)
        self.correlation_length = _scalar(
            "DensityProfile correlation_length", correlation_length, positive=True
        )
        h = np.asarray(altitudes, float)
        if h.ndim != 1 or h.shape[0] < 2 or not np.all(np.isfinite(h)):
            raise ValueError(f"DensityProfile altitudes must be >= 2 finite values; got {h}")
        check_increasing("DensityProfile altitudes", h)
        d = (h[:, None] - h[None, :]) / self.correlation_length
        k = self.std**2 * np.exp(-0.5 * d * d)
        # jitter for the (numerically) semi-definite squared-exponential kernel
        chol = np.linalg.cholesky(k + 1e-10 * self.std**2 * np.eye(h.shape[0]))
        self.altitudes = jnp.asarray(h)
        self.cholesky = jnp.asarray(chol)
        self.relative = False

    @property
    def shape(self) -> tuple[int, ...]:
        return (self.altitudes.shape[0],)

    def sample(self, key):
        return self.cholesky @ jax.random.normal(key, self.shape, float)

    def moments(self) -> tuple[float, float]:
        return 0.0, self.std

    def apply(self, nominal, draw):
        if not isinstance(nominal, AbstractAtmosphere):
            raise ValueError(
                "a DensityProfile disperses 'planet.atmosphere' (an atmosphere model); got "
                f"{type(nominal).__name__}"
            )
        return Perturbed(nominal, self.altitudes, draw)
