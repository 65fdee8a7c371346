"""Differentiable statistics of a campaign's outputs, for gradients of a whole campaign.

A campaign flown inside ``jax.vmap`` (the draws of :class:`jaxentry.dispersions.Dispersions`
held fixed: common random numbers) gives a batch of outputs; these statistics reduce it to a
number whose gradient with respect to the vehicle, the guidance gains or the nominal state
is defined and smooth:

* :func:`campaign_mean`: the mean over the successful runs;
* :func:`smooth_quantile`: the Harrell-Davis quantile, a Beta-weighted average of every order
  statistic (smooth in the values, unlike the sample percentile whose gradient reaches one
  run);
* :func:`tail_expectation`: the mean of the worst fraction of runs (CVaR), the fractional
  run at the boundary weighted by its share;
* :func:`smoothed_probability`: the fraction of runs above a limit with the indicator
  replaced by a logistic of a chosen width.

Each takes ``ok`` (a mask of the runs that count, e.g. ``flight.ok``): the others are left
out of the statistic and out of its gradient, so one failed run never poisons it.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from jax.scipy.special import betainc
from jaxtyping import Array, ArrayLike, Bool, Float

__all__ = ["campaign_mean", "smooth_quantile", "tail_expectation", "smoothed_probability"]


def _prepare(values, ok):
    v = jnp.asarray(values, float).ravel()
    mask = jnp.ones(v.shape, bool) if ok is None else jnp.asarray(ok, bool).ravel()
    mask = mask & jnp.isfinite(v)
    return v, mask


def campaign_mean(
    values: Float[ArrayLike, " n"], ok: Bool[ArrayLike, " n"] | None = None
) -> Float[Array, ""]:
    """Mean of ``values`` over the runs where ``ok`` (NaN where none is)."""
    v, mask = _prepare(values, ok)
    count = jnp.sum(mask)
    return jnp.where(count > 0, jnp.sum(jnp.where(mask, v, 0.0)) / jnp.maximum(count, 1), jnp.nan)


def _sorted_ok(v, mask):
    """The ok values sorted ascending at the front, the others (+inf stand-ins) after."""
    order = jnp.argsort(jnp.where(mask, v, jnp.inf))
    return jnp.where(mask, v, 0.0)[order], jnp.sum(mask)


def smooth_quantile(
    values: Float[ArrayLike, " n"], q: float, ok: Bool[ArrayLike, " n"] | None = None
) -> Float[Array, ""]:
    """Harrell-Davis estimate of the ``q`` quantile (0 < q < 1) of the ok ``values``.

    ``sum_i w_i x_(i)`` with ``w_i = I_{i/m}(a, b) - I_{(i-1)/m}(a, b)``, ``a = q (m + 1)``,
    ``b = (1 - q)(m + 1)`` (``I`` the regularised incomplete Beta function, ``m`` the number
    of ok runs): the expectation of the ``q`` quantile under the Beta posterior of the order
    statistics (Harrell & Davis, *Biometrika* 69(3):635-640, 1982; scipy's
    ``scipy.stats.mstats.hdquantiles``). Its gradient spreads over the runs near the
    quantile instead of resting on one, so gradient descent on it is well behaved.
    """
    if not 0.0 < float(q) < 1.0:
        raise ValueError(f"q must be in (0, 1); got {q}")
    v, mask = _prepare(values, ok)
    x, m = _sorted_ok(v, mask)
    mf = jnp.maximum(m, 1).astype(float)
    a, b = q * (mf + 1.0), (1.0 - q) * (mf + 1.0)
    i = jnp.arange(x.shape[0], dtype=float)
    hi = jnp.clip((i + 1.0) / mf, 0.0, 1.0)
    lo = jnp.clip(i / mf, 0.0, 1.0)
    w = betainc(a, b, hi) - betainc(a, b, lo)
    w = jnp.where(i < m, w, 0.0)
    return jnp.where(m > 0, jnp.sum(w * x), jnp.nan)


def tail_expectation(
    values: Float[ArrayLike, " n"], fraction: float, ok: Bool[ArrayLike, " n"] | None = None
) -> Float[Array, ""]:
    """Mean of the largest ``fraction`` (0 < fraction <= 1) of the ok ``values``: the
    conditional value at risk at level ``1 - fraction`` (0.01: the mean of the worst 1 %).

    With ``k = fraction * m`` not an integer, the run at the boundary counts with weight
    ``k - floor(k)``, so the statistic is continuous in the values and in ``fraction``.
    """
    if not 0.0 < float(fraction) <= 1.0:
        raise ValueError(f"fraction must be in (0, 1]; got {fraction}")
    v, mask = _prepare(values, ok)
    x, m = _sorted_ok(-jnp.where(mask, v, -jnp.inf), mask)  # descending: the worst first
    k = fraction * m.astype(float)
    i = jnp.arange(x.shape[0], dtype=float)
    w = jnp.clip(k - i, 0.0, 1.0)
    return jnp.where(m > 0, -jnp.sum(w * x) / jnp.maximum(k, 1e-300), jnp.nan)


def smoothed_probability(
    values: Float[ArrayLike, " n"],
    limit: Float[ArrayLike, ""],
    width: float,
    ok: Bool[ArrayLike, " n"] | None = None,
    *,
    failed_count: bool = True,
) -> Float[Array, ""]:
    """Smoothed fraction of runs with ``values > limit``: the mean of
    ``sigmoid((values - limit) / width)`` (``width`` > 0, in the values' unit; it tends to
    the plain fraction as ``width -> 0``).

    With ``failed_count=True`` (default) the runs that are not ``ok`` count as failures
    (probability 1, no gradient); with False they are left out.
    """
    if not float(width) > 0.0:
        raise ValueError(f"width must be > 0; got {width}")
    v, mask = _prepare(values, ok)
    p = jax.nn.sigmoid((jnp.where(mask, v, 0.0) - limit) / width)
    if failed_count:
        return jnp.mean(jnp.where(mask, p, 1.0))
    count = jnp.sum(mask)
    return jnp.where(count > 0, jnp.sum(jnp.where(mask, p, 0.0)) / jnp.maximum(count, 1), jnp.nan)
