"""matplotlib, imported when a figure is drawn (it is the optional ``plot`` extra).

The figures are pyplot figures (``plt.subplots``), so they show inline in Jupyter; the
backend is never chosen here (the command line picks Agg, a notebook its inline one).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["pyplot", "subplots", "figure_of"]

NEEDS_MATPLOTLIB = (
    'jaxentry.plot needs matplotlib, which is not installed: pip install "jaxentry[plot]"'
)


def pyplot() -> Any:
    """``matplotlib.pyplot``, or an ImportError saying how to install it."""
    try:
        import matplotlib.pyplot as plt
    except ImportError:
        raise ImportError(NEEDS_MATPLOTLIB) from None
    return plt


def subplots(**kwargs) -> tuple[Figure, Any]:
    """``plt.subplots(**kwargs)`` (a new pyplot figure)."""
    return pyplot().subplots(**kwargs)


def figure_of(ax: Axes) -> Figure:
    """The figure that holds ``ax`` (the top-level one for an axes in a subfigure)."""
    fig = ax.figure
    return fig.figure if hasattr(fig, "figure") and fig.figure is not None else fig
