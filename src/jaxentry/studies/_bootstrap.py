"""Bootstrap confidence intervals of campaign statistics, and the convergence rule of a
campaign run by batches.

* :func:`bootstrap_interval`: the interval of a statistic (the mean, a percentile ``"p99"``,
  the standard deviation, a failure fraction) of one sample by ``scipy.stats.bootstrap``
  (BCa by default: second-order accurate, right for skewed outputs such as heat loads);
* :class:`Convergence`: stop a :func:`jaxentry.monte_carlo` campaign when a statistic's
  interval is narrow enough, checked after every batch of samples.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Callable

import numpy as np
from jaxtyping import ArrayLike, Float

__all__ = ["bootstrap_interval", "Convergence", "statistic_function"]

_PERCENTILE = re.compile(r"^p(\d+(?:\.\d*)?)$")
_METHODS = ("BCa", "percentile", "basic")


def statistic_function(statistic: str) -> Callable:
    """``f(x, axis) -> statistic``, vectorised, for ``"mean"``, ``"std"``, ``"median"``
    or a percentile ``"pQ"`` (``"p99"``, ``"p99.9"``, 0 <= Q <= 100)."""
    if statistic == "mean":
        return lambda x, axis=-1: np.mean(x, axis=axis)
    if statistic == "std":
        return lambda x, axis=-1: np.std(x, axis=axis, ddof=1)
    if statistic == "median":
        statistic = "p50"
    m = _PERCENTILE.match(str(statistic))
    if m is None or not 0.0 <= float(m.group(1)) <= 100.0:
        raise ValueError(
            f"statistic must be 'mean', 'std', 'median' or a percentile 'pQ' with "
            f"0 <= Q <= 100 (e.g. 'p99'); got {statistic!r}"
        )
    q = float(m.group(1))
    return lambda x, axis=-1: np.percentile(x, q, axis=axis)


def bootstrap_interval(
    values: Float[ArrayLike, " n"],
    statistic: str = "mean",
    *,
    level: float = 0.95,
    resamples: int = 2000,
    method: str = "BCa",
    seed: int = 0,
) -> tuple[float, float, float]:
    """(estimate, low, high): a statistic of ``values`` and its bootstrap interval.

    Arguments:
        values: one sample (finite values; the campaign's successful runs), at least 2.
        statistic: ``"mean"``, ``"std"``, ``"median"`` or a percentile ``"p99"``.
        level: confidence level of the two-sided interval, in (0, 1).
        resamples: bootstrap resamples (>= 100).
        method: ``"BCa"`` (bias-corrected and accelerated, default), ``"percentile"`` or
            ``"basic"`` (``scipy.stats.bootstrap``). Percentiles of large samples use
            ``"percentile"`` whatever is asked: BCa's jackknife costs n evaluations.
        seed: the resampling's random seed (same seed, same interval).

    Units: those of ``values``.
    """
    from scipy.stats import bootstrap  # noqa: PLC0415 - scipy comes with jax; lazily

    x = np.asarray(values, float).ravel()
    if x.size < 2 or not np.all(np.isfinite(x)):
        raise ValueError(f"values must hold at least 2 finite numbers; got {x.size} values")
    if not 0.0 < float(level) < 1.0:
        raise ValueError(f"level must be in (0, 1); got {level}")
    if not isinstance(resamples, int) or resamples < 100:
        raise ValueError(f"resamples must be an int >= 100; got {resamples!r}")
    if method not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}; got {method!r}")
    fn = statistic_function(statistic)
    estimate = float(fn(x))
    if np.ptp(x) == 0.0:  # a constant sample: every resample gives the estimate
        return estimate, estimate, estimate
    if method == "BCa" and statistic != "mean" and x.size > 2000:
        method = "percentile"
    res = bootstrap(
        (x,), fn, vectorized=True, n_resamples=resamples, confidence_level=float(level),
        method=method, rng=np.random.default_rng(seed),
    )  # fmt: skip
    ci = res.confidence_interval
    return estimate, float(ci.low), float(ci.high)


@dataclasses.dataclass(frozen=True)
class Convergence:
    """Run a campaign by batches until a statistic's bootstrap interval is narrow enough.

    Attributes:
        output: the output whose statistic is watched (one of the campaign's outputs).
        statistic: ``"mean"``, ``"std"``, ``"median"`` or a percentile ``"p99"``.
        half_width: the target half-width of the interval, in the output's unit; with
            ``relative=True`` a fraction of the estimate's magnitude.
        relative: ``half_width`` is relative.
        batch: samples added per round (>= 2); the statistic is checked after each.
        min_samples: never stop before this many successful samples.
        level, resamples, method, seed: as for :func:`bootstrap_interval`.

    The campaign stops at the first round whose interval half-width ``(high - low) / 2``
    is at most the target, or at ``n`` samples (then ``converged`` is False).
    """

    output: str
    statistic: str = "mean"
    half_width: float = 0.01
    relative: bool = True
    batch: int = 256
    min_samples: int = 64
    level: float = 0.95
    resamples: int = 2000
    method: str = "BCa"
    seed: int = 0

    def __post_init__(self):
        statistic_function(self.statistic)
        hw = float(self.half_width)
        if not np.isfinite(hw) or hw <= 0:
            raise ValueError(f"Convergence half_width must be > 0; got {self.half_width}")
        if not isinstance(self.batch, int) or self.batch < 2:
            raise ValueError(f"Convergence batch must be an int >= 2; got {self.batch!r}")
        if not isinstance(self.min_samples, int) or self.min_samples < 2:
            raise ValueError(
                f"Convergence min_samples must be an int >= 2; got {self.min_samples!r}"
            )
        if not 0.0 < float(self.level) < 1.0:
            raise ValueError(f"Convergence level must be in (0, 1); got {self.level}")
        if self.method not in _METHODS:
            raise ValueError(f"Convergence method must be one of {_METHODS}; got {self.method!r}")

    def check(self, values: np.ndarray) -> tuple[float, float, float, bool]:
        """(estimate, low, high, met) for the successful samples ``values`` so far."""
        if values.size < 2:
            return np.nan, np.nan, np.nan, False
        est, lo, hi = bootstrap_interval(
            values, self.statistic, level=self.level, resamples=self.resamples,
            method=self.method, seed=self.seed,
        )  # fmt: skip
        target = self.half_width * (abs(est) if self.relative else 1.0)
        met = values.size >= self.min_samples and 0.5 * (hi - lo) <= target
        return est, lo, hi, bool(met)
