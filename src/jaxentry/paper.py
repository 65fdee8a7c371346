"""Public namespace ``jaxentry.paper``: re-exports :mod:`jaxentry.models._paper`."""

from .models import _paper as _impl
from .models._paper import (
    CASES,
    ENTRY,
    VARIANTS,
    PaperTable,
    case,
    describe,
    table,
)

__doc__ = _impl.__doc__

__all__ = [
    "case",
    "table",
    "CASES",
    "VARIANTS",
    "ENTRY",
    "PaperTable",
    "describe",
]
