"""Public namespace ``jaxentry.dispersions``: the declared dispersions of a Monte Carlo
campaign (:func:`jaxentry.monte_carlo` with ``dispersions=``) and its statistics.

Re-exports :mod:`jaxentry.studies._distributions` (the distributions),
:mod:`jaxentry.studies._dispersions` (one stream per input, one key per sample) and
:mod:`jaxentry.studies._bootstrap` (bootstrap intervals, the convergence rule) and
:mod:`jaxentry.studies._campaign_statistics` (differentiable statistics of a campaign
flown under ``jax.vmap``: mean, smooth quantile, tail expectation, smoothed probability).
"""

from .studies._bootstrap import Convergence, bootstrap_interval
from .studies._campaign_statistics import (
    campaign_mean,
    smooth_quantile,
    smoothed_probability,
    tail_expectation,
)
from .studies._dispersions import Dispersions, stream_id
from .studies._distributions import (
    AbstractDistribution,
    DensityProfile,
    Normal,
    TruncatedNormal,
    Uniform,
)

__all__ = [
    "AbstractDistribution",
    "Normal",
    "Uniform",
    "TruncatedNormal",
    "DensityProfile",
    "Dispersions",
    "stream_id",
    "bootstrap_interval",
    "Convergence",
    "campaign_mean",
    "smooth_quantile",
    "tail_expectation",
    "smoothed_probability",
]
