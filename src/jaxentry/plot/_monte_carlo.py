"""Monte Carlo dispersions: histograms, a scatter with the covariance ellipses, and the
convergence of a campaign run by rounds."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from jaxtyping import ArrayLike

from ..models._planet import Planet
from ..studies._monte_carlo import MonteCarloResult
from ..studies._sensitivity import LinearCovariance
from ._mpl import figure_of, subplots
from ._units import Units, quantity, units_of

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["monte_carlo_hist", "monte_carlo_scatter", "monte_carlo_convergence", "ellipse"]


def _index(names: Sequence[str], which: str | int, what: str) -> int:
    if isinstance(which, (int, np.integer)):
        if not 0 <= int(which) < len(names):
            raise ValueError(f"{what}: output index {which} out of range for {list(names)}")
        return int(which)
    if which not in names:
        raise ValueError(f"{what}: {which!r} is not one of the outputs {list(names)}")
    return list(names).index(which)


def _linear_index(linear: LinearCovariance | None, name: str) -> int | None:
    if linear is None:
        return None
    if name not in linear.output_names:
        raise ValueError(f"linear: has no output {name!r} (it has {list(linear.output_names)})")
    return list(linear.output_names).index(name)


def ellipse(
    mean: ArrayLike, covariance: ArrayLike, radius: float = 1.0, points: int = 181
) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) of the ellipse ``(z - mean)^T covariance^-1 (z - mean) = radius^2``."""
    w, vec = np.linalg.eigh(np.asarray(covariance, float))
    a = np.linspace(0.0, 2.0 * np.pi, points)
    circle = np.stack([np.cos(a), np.sin(a)])
    z = vec @ (np.sqrt(np.maximum(w, 0.0))[:, None] * circle) * radius
    m = np.asarray(mean, float)
    return m[0] + z[0], m[1] + z[1]


def scatter_with_ellipses(
    ax: Axes, pts: np.ndarray, sigmas: Sequence[float], label: str, ellipse_label: str
) -> None:
    """The points (n, 2) and, with more than two, their own covariance's ellipses at the
    Mahalanobis radii ``sigmas`` (dashed)."""
    ax.scatter(pts[:, 0], pts[:, 1], s=6, alpha=0.5, color="tab:blue", label=label)
    if len(pts) > 2:
        cov = np.cov(pts.T)
        for k, r in enumerate(sigmas):
            ax.plot(*ellipse(pts.mean(0), cov, float(r)), "--", color="tab:blue", lw=1,
                    label=ellipse_label if k == 0 else None)  # fmt: skip


def monte_carlo_hist(
    mc: MonteCarloResult,
    *,
    outputs: Sequence[str | int] | None = None,
    linear: LinearCovariance | None = None,
    bins: int = 30,
    planet: Planet | None = None,
    units: str | Units | None = None,
    axes: Sequence[Axes] | None = None,
) -> Figure:
    """Histogram of each Monte Carlo output, with the linear-covariance normal density.

    One panel per output: the histogram (as a probability density) of the samples that
    ended normally (``mc.ok``), and, with ``linear``, the normal density N(y0, J Sigma J^T)
    of :func:`jaxentry.linear_covariance` on top. Values are shown in display units
    (km, km/s, W/cm², degrees for angles; 1000 ft and ft/s for ft-slug-s).

    Arguments:
        mc: a :class:`~jaxentry.MonteCarloResult` of :func:`jaxentry.monte_carlo`.
        outputs: output names or indices to show (default: all).
        linear: a :class:`~jaxentry.LinearCovariance` with the same output names.
        bins: histogram bins.
        planet: for the unit words (from its ``standard_gravity``); None: SI unless
            ``units`` is given.
        units: ``"SI"`` or ``"ft-slug-s"``, overriding ``planet``.
        axes: one axes per output to draw into; None: a new figure, one row.

    Returns:
        The figure holding the histograms.
    """
    u = units_of(planet, units)
    which = range(len(mc.output_names)) if outputs is None else outputs
    idx = [_index(mc.output_names, w, "outputs") for w in which]
    if axes is None:
        fig, axs = subplots(ncols=len(idx), figsize=(4.2 * len(idx), 3.6), squeeze=False)
        axs = list(axs[0])
    else:
        axs = list(np.atleast_1d(axes))
        if len(axs) != len(idx):
            raise ValueError(f"axes: {len(idx)} axes needed (one per output); got {len(axs)}")
        fig = figure_of(axs[0])
    ok = np.asarray(mc.ok, bool)
    for a, i in zip(axs, idx, strict=True):
        name = mc.output_names[i]
        label, scale = quantity(name, u)
        vals = np.asarray(mc.values[ok, i], float) * scale
        a.hist(vals, bins=bins, density=True, alpha=0.6, label=f"Monte Carlo (N = {vals.size})")
        j = _linear_index(linear, name)
        if j is not None and vals.size:
            m, s = linear.mean[j] * scale, linear.std[j] * scale
            lo, hi = min(vals.min(), m - 4 * s), max(vals.max(), m + 4 * s)
            x = np.linspace(lo, hi, 300)
            pdf = np.exp(-0.5 * ((x - m) / s) ** 2) / (s * np.sqrt(2 * np.pi)) if s > 0 else 0 * x
            a.plot(x, pdf, color="k", label="linear covariance")
        a.set_xlabel(label)
        unit = label.rsplit("[", 1)[-1].rstrip("]") if "[" in label else None
        a.set_ylabel("probability density" + (f" [per {unit}]" if unit else ""))
    axs[0].legend(fontsize=8)
    fig.tight_layout()
    return fig


def monte_carlo_scatter(
    mc: MonteCarloResult,
    x: str | int,
    y: str | int,
    *,
    linear: LinearCovariance | None = None,
    sigmas: Sequence[float] = (1.0, 2.0, 3.0),
    planet: Planet | None = None,
    units: str | Units | None = None,
    ax: Axes | None = None,
) -> Figure:
    """Scatter of two Monte Carlo outputs, with covariance ellipses.

    The samples that ended normally, the ellipses of the samples' own covariance (dashed)
    and, with ``linear``, of the linear covariance J Sigma J^T about the nominal (solid),
    at Mahalanobis radii ``sigmas`` (1, 2, 3: the 39 %, 86 %, 99 % regions of a 2-D
    normal).

    Arguments:
        mc: a :class:`~jaxentry.MonteCarloResult` of :func:`jaxentry.monte_carlo`.
        x, y: the output names (or indices) on the axes.
        linear: a :class:`~jaxentry.LinearCovariance` with those outputs.
        sigmas: the ellipses' radii in standard deviations.
        planet: for the unit words; None: SI unless ``units`` is given.
        units: ``"SI"`` or ``"ft-slug-s"``, overriding ``planet``.
        ax: axes to draw into; None: a new figure.

    Returns:
        The figure holding the scatter.
    """
    u = units_of(planet, units)
    i, j = _index(mc.output_names, x, "x"), _index(mc.output_names, y, "y")
    nx, ny = mc.output_names[i], mc.output_names[j]
    (xl, xs), (yl, ys) = quantity(nx, u), quantity(ny, u)
    scale = np.array([xs, ys])
    ok = np.asarray(mc.ok, bool)
    pts = np.asarray(mc.values[ok][:, [i, j]], float) * scale
    if ax is None:
        fig, ax = subplots(figsize=(5.5, 4.5))
    else:
        fig = figure_of(ax)
    scatter_with_ellipses(ax, pts, sigmas, f"Monte Carlo (N = {len(pts)})", "sample covariance")
    li, lj = _linear_index(linear, nx), _linear_index(linear, ny)
    if linear is not None:
        mean = np.array([linear.mean[li], linear.mean[lj]]) * scale
        cov = np.asarray(linear.covariance)[np.ix_([li, lj], [li, lj])] * np.outer(scale, scale)
        for k, r in enumerate(sigmas):
            ax.plot(*ellipse(mean, cov, float(r)), "-", color="k", lw=1.2,
                    label="linear covariance" if k == 0 else None)  # fmt: skip
        ax.plot(*mean, "k+", ms=10)
    ax.set_xlabel(xl)
    ax.set_ylabel(yl)
    ax.set_title("ellipses at " + ", ".join(f"{r:g}σ" for r in sigmas), fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def monte_carlo_convergence(
    mc: MonteCarloResult,
    *,
    statistic: str | None = None,
    output: str | None = None,
    planet: Planet | None = None,
    units: str | Units | None = None,
    ax: Axes | None = None,
) -> Figure:
    """The watched statistic of a campaign run by rounds, with its bootstrap interval,
    against the number of samples.

    Arguments:
        mc: a :class:`~jaxentry.MonteCarloResult` of ``monte_carlo(..., until=...)``
            (its ``convergence`` rows: samples, estimate, low, high).
        statistic, output: the words for the label (e.g. ``"p99"``, ``"heat_load"``; the
            output's display unit comes from its name).
        planet, units: for the unit words, as for :func:`monte_carlo_hist`.
        ax: axes to draw into; None: a new figure.

    Returns:
        The figure: the estimate per round (points) inside its interval (band).
    """
    if mc.convergence is None:
        raise ValueError("mc: a campaign run with until= (it has no convergence rows)")
    rows = np.asarray(mc.convergence, float)
    u = units_of(planet, units)
    label, scale = quantity(output, u) if output is not None else ("statistic", 1.0)
    if ax is None:
        fig, ax = subplots(figsize=(5.6, 3.6))
    else:
        fig = figure_of(ax)
    n, est, lo, hi = rows.T
    ax.fill_between(n, lo * scale, hi * scale, alpha=0.3, label="95 % bootstrap interval")
    ax.plot(n, est * scale, "o-", label=f"{statistic or 'estimate'}")
    ax.set_xlabel("samples")
    ax.set_ylabel(f"{statistic} of {label}" if statistic else label)
    done = "converged" if mc.converged else "not converged"
    ax.set_title(f"{done} after {int(n[-1])} samples", fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig
