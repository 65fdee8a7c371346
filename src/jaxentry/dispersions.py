"""Public namespace ``jaxentry.dispersions``: the declared dispersions of a Monte Carlo
campaign (:func:`jaxentry.monte_carlo` with ``dispersions=``) and its statistics.

Re-exports :mod:`jaxentry.studies._distributions` (the distributions),
:mod:`jaxentry.studies._dispersions` (one stream per input, one key per sample) and
:mod:`jaxentry.studies._bootstrap` (bootstrap intervals, the convergence rule).
"""

from .studies._bootstrap import Convergence, bootstrap_interval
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
]
