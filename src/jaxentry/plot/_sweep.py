"""The altitude-speed map of a sweep, marked by outcome."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..core._status import Outcome
from ..models._planet import Planet
from ..studies._sweep import SweepResult
from ._mpl import figure_of, subplots
from ._units import Units, quantity, units_of

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["sweep_map", "OUTCOME_STYLE"]

#: Marker, colour and legend text of each :class:`~jaxentry.Outcome` of a normal end.
OUTCOME_STYLE = {
    Outcome.CAPTURED: ("o", "tab:blue", "captured"),
    Outcome.SKIP_REENTRY: ("^", "tab:orange", "skipped out (bound: re-enters)"),
    Outcome.ESCAPED: ("v", "tab:red", "skipped out (unbound: escaped)"),
    Outcome.IN_FLIGHT: ("s", "tab:purple", "undecided (time limit)"),
    Outcome.FLYBY: ("D", "tab:brown", "flyby (time limit, unbound)"),
}


def sweep_map(
    result: SweepResult,
    *,
    x: str = "peak_load_speed",
    y: str = "peak_load_altitude",
    color: str | None = None,
    planet: Planet | None = None,
    units: str | Units | None = None,
    title: str | None = None,
    ax: Axes | None = None,
) -> Figure:
    """Map of a sweep: each trajectory at (``x``, ``y``), marked by its outcome.

    By default each trajectory sits where its peak load occurred (speed at peak load
    against altitude at peak load). Captures, skip-outs (bound: the vehicle re-enters;
    unbound: it escapes), undecided and flyby flights get their own marker and colour
    (:data:`OUTCOME_STYLE`, by :class:`~jaxentry.Outcome`); failed solves, which have no
    metrics, are black crosses at their entry state (speed, altitude) where the sweep
    batched the entry state, and counted in the legend either way.

    Arguments:
        result: a :class:`~jaxentry.SweepResult` of :func:`jaxentry.sweep` with
            :class:`~jaxentry.Metrics` outputs (the default per-trajectory function).
        x, y: :class:`~jaxentry.Metrics` fields for the axes, e.g. ``"final_speed"``,
            ``"min_altitude"``. Lengths are shown in km (1000 ft), speeds in km/s (ft/s),
            angles in degrees.
        color: a :class:`~jaxentry.Metrics` field to colour the points by (with a
            colour bar), e.g. ``"peak_load_factor"`` [g]; the marker still says the
            outcome. None: coloured by outcome.
        planet: the sweep's planet, for the unit words (SI or ft-slug-s, from its
            ``standard_gravity``); None: SI, unless ``units`` says otherwise.
        units: ``"SI"`` or ``"ft-slug-s"``, overriding ``planet``.
        title: the axes title (default: the trajectory counts).
        ax: axes to draw into; None: a new figure.

    Returns:
        The figure holding the map.
    """
    u = units_of(planet, units)
    m = result.outputs
    if not hasattr(m, "outcome"):
        raise TypeError("sweep_map needs a sweep with Metrics outputs (the default fn)")
    outcome = np.asarray(m.outcome).ravel()
    xl, xs = quantity(x, u)
    yl, ys = quantity(y, u)
    xv = np.asarray(getattr(m, x), float).ravel() * xs
    yv = np.asarray(getattr(m, y), float).ravel() * ys
    if ax is None:
        fig, ax = subplots(figsize=(6.5, 4.8))
    else:
        fig = figure_of(ax)

    shown = np.isfinite(xv) & np.isfinite(yv)
    if color is not None:
        cl, cs = quantity(color, u)
        cv = np.asarray(getattr(m, color), float).ravel() * cs
        good = np.isfinite(cv) & shown
        lo, hi = (np.min(cv[good]), np.max(cv[good])) if good.any() else (0.0, 1.0)
    sc = None
    for code, (marker, col, _) in OUTCOME_STYLE.items():
        sel = (outcome == code) & shown
        if not sel.any():
            continue
        if color is None:
            ax.scatter(xv[sel], yv[sel], s=22, marker=marker, color=col)
        else:
            sc = ax.scatter(xv[sel], yv[sel], c=cv[sel], vmin=lo, vmax=hi, s=26,
                            marker=marker, cmap="viridis", edgecolors="0.2",
                            linewidths=0.3)  # fmt: skip
    if sc is not None:
        fig.colorbar(sc, ax=ax, label=cl)

    failed = outcome == Outcome.FAILED
    n_failed = int(failed.sum())
    placed = False
    if n_failed:
        entry = result.inputs[2] if isinstance(result.inputs, tuple) else None
        es = getattr(entry, "speed", None)
        ea = getattr(entry, "altitude", None)
        if x.endswith("speed") and y.endswith("altitude") and np.ndim(es) == 1 and np.ndim(ea) == 1:
            ax.scatter(np.asarray(es)[failed] * u.speed[1], np.asarray(ea)[failed] * u.altitude[1],
                       marker="x", color="k", s=30)  # fmt: skip
            placed = True

    _outcome_legend(ax, outcome, n_failed, placed, colored=color is None)
    ax.set_xlabel(xl)
    ax.set_ylabel(yl)
    if title is None:
        title = f"Sweep of {outcome.size} trajectories"
        if n_failed:
            title += f" ({n_failed} failed)"
    ax.set_title(title)
    fig.tight_layout()
    return fig


def _outcome_legend(ax, outcome, n_failed: int, placed: bool, colored: bool) -> None:
    from matplotlib.lines import Line2D

    handles = []
    for code, (marker, col, text) in OUTCOME_STYLE.items():
        n = int((outcome == code).sum())
        if n:
            c = col if colored else "0.5"
            handles.append(Line2D([], [], ls="", marker=marker, color=c, label=f"{text}: {n}"))
    if n_failed:
        where = "at their entry state" if placed else "not shown"
        handles.append(
            Line2D([], [], ls="", marker="x", color="k", label=f"failed: {n_failed} ({where})")
        )
    if handles:
        ax.legend(handles=handles, fontsize=8, loc="best")
