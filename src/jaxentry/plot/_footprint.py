"""The landing footprint of a guided Monte Carlo campaign: where the flights ended
about the target."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..models._planet import Planet
from ..studies._monte_carlo import MonteCarloResult
from ._monte_carlo import _index, scatter_with_ellipses
from ._mpl import figure_of, subplots
from ._units import Units, units_of

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["footprint"]


def footprint(
    mc: MonteCarloResult,
    *,
    downrange: str = "range_error",
    crossrange: str = "crossrange_error",
    sigmas: Sequence[float] = (1.0, 2.0, 3.0),
    planet: Planet | None = None,
    units: str | Units | None = None,
    ax: Axes | None = None,
) -> Figure:
    """The end points of a guided campaign about the target, with covariance ellipses.

    Each flight that reached its end (``mc.ok``) is a point at (crossrange error, range
    error) from the target at the origin: up the page short of the target, right of the
    page where the target is to the flight's right. The dashed ellipses are the points'
    own covariance at Mahalanobis radii ``sigmas``; the title counts the flights and gives
    the 50th and 99th percentiles of the miss distance ``sqrt(range^2 + crossrange^2)``.

    Arguments:
        mc: a guided :class:`~jaxentry.MonteCarloResult` (``monte_carlo(...,
            guidance=...)``) whose outputs hold ``downrange`` and ``crossrange``.
        downrange, crossrange: the outputs on the axes [length]: by default the
            :class:`~jaxentry.GuidedFlight` errors ``range_error`` and ``crossrange_error``.
        sigmas: the ellipses' radii in standard deviations.
        planet: for the unit words (km for SI, nmi for ft-slug-s); None: SI unless
            ``units`` is given.
        units: ``"SI"`` or ``"ft-slug-s"``, overriding ``planet``.
        ax: axes to draw into; None: a new figure.

    Returns:
        The figure holding the footprint.
    """
    i = _index(mc.output_names, downrange, "downrange")
    j = _index(mc.output_names, crossrange, "crossrange")
    word, scale = units_of(planet, units).downrange
    ok = np.asarray(mc.ok, bool)
    pts = np.asarray(mc.values[ok][:, [j, i]], float) * scale
    if ax is None:
        fig, ax = subplots(figsize=(5.6, 5.0))
    else:
        fig = figure_of(ax)
    radii = ", ".join(f"{s:g}σ" for s in sigmas)
    scatter_with_ellipses(ax, pts, sigmas, f"end points (N = {len(pts)})",
                          f"sample covariance {radii}")  # fmt: skip
    ax.plot(0.0, 0.0, "r+", ms=14, mew=2, label="target")
    ax.set_xlabel(f"crossrange error [{word}]")
    ax.set_ylabel(f"range error, short of the target > 0 [{word}]")
    ax.set_aspect("equal", adjustable="datalim")
    failed = int((~ok).sum())
    title = f"{len(pts)} flights" + (f" ({failed} did not reach the end)" if failed else "")
    if len(pts):
        miss = np.hypot(pts[:, 0], pts[:, 1])
        p50, p99 = np.percentile(miss, [50, 99])
        title += f"; miss p50 {p50:.3g}, p99 {p99:.3g} {word}"
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig
