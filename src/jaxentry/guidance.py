"""Public namespace ``jaxentry.guidance``: re-exports :mod:`jaxentry.models._guidance`.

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

__all__ = [
    "Navigation",
    "AbstractGuidance",
    "OpenLoop",
    "ReferenceTracking",
    "CrossrangeDeadband",
    "BankLimits",
]
