"""Public namespace ``jaxentry.guidance``: re-exports :mod:`jaxentry.models._guidance`
the predictor-corrector laws of :mod:`jaxentry.solvers._predictor_corrector` and the
equilibrium-glide aerocapture law of :mod:`jaxentry.solvers._equilibrium_glide`.

The guided flight itself is :func:`jaxentry.fly_guided`; the reference and its tracking
law are built by :func:`jaxentry.tracking_reference`.
"""

from .models._guidance import (
    AbstractGuidance,
    BankLimits,
    CrossrangeDeadband,
    Navigation,
    OpenLoop,
    ReferenceTracking,
)
from .solvers._equilibrium_glide import EquilibriumGlide, GlideMemory
from .solvers._predictor_corrector import (
    AbstractPredictorCorrector,
    ApoapsisTargeting,
    DensityMemory,
    Prediction,
    RangeTargeting,
)

__all__ = [
    "Navigation",
    "AbstractGuidance",
    "OpenLoop",
    "ReferenceTracking",
    "CrossrangeDeadband",
    "BankLimits",
    "AbstractPredictorCorrector",
    "ApoapsisTargeting",
    "RangeTargeting",
    "Prediction",
    "DensityMemory",
    "EquilibriumGlide",
    "GlideMemory",
]
