"""Public namespace ``jaxentry.approximations``.

Re-exports :mod:`jaxentry.equations._approximations`.
"""

from .equations import _approximations as _impl
from .equations._approximations import (
    ClosedFormTerms,
    allen_eggers_speed,
    constant_coefficient_terms,
    cos_theta_22,
    cos_theta_24,
    loh_cos_theta,
    speed_series,
    wang_ting_cos_theta,
)

__doc__ = _impl.__doc__

__all__ = [
    "ClosedFormTerms",
    "constant_coefficient_terms",
    "cos_theta_22",
    "cos_theta_24",
    "speed_series",
    "loh_cos_theta",
    "wang_ting_cos_theta",
    "allen_eggers_speed",
]
