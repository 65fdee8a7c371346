"""Convergence of the series solution with its order, against the exact solve."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from jaxtyping import ArrayLike, Float

from ..models._planet import Planet
from ..models._state import EntryState
from ..models._vehicle import Vehicle
from ..solvers._exact import solve_exact
from ..solvers._series import SeriesTerms, series_terms
from ..solvers._trajectory import Trajectory
from ._mpl import figure_of, subplots
from ._units import Units, units_of

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["series_convergence", "series_errors"]


def series_errors(
    planet: Planet,
    vehicle: Vehicle,
    entry: EntryState,
    altitudes: Float[ArrayLike, " n"],
    *,
    orders: Sequence[int] = (1, 2, 3, 4, 5, 6),
    equations: str = "reduced",
    terms: SeriesTerms | None = None,
    exact: Trajectory | None = None,
) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """``{order: (|speed error| [length/time], |angle error| [deg])}`` at ``altitudes``.

    The series of each order is a partial sum of one expansion to ``max(orders)``
    (:func:`jaxentry.series_terms`); the reference is :func:`jaxentry.solve_exact` of the
    same ``equations`` (``"reduced"``: the paper's (7a), (7b), so the error is the
    series' truncation alone). Pass ``terms`` and ``exact`` to reuse solves already made
    at these altitudes (``terms`` of order at least ``max(orders)``).
    """
    orders = sorted({int(k) for k in orders})
    if not orders or orders[0] < 1:
        raise ValueError(f"orders must be integers >= 1; got {orders}")
    alts = np.asarray(altitudes, float)
    if terms is None:
        terms = series_terms(planet, vehicle, entry, altitudes=alts, order=orders[-1],
                             equations=equations)  # fmt: skip
    if exact is None:
        exact = solve_exact(planet, vehicle, entry, altitudes=alts, equations=equations)
    vc = float(planet.circular_speed)
    v_ex = np.asarray(exact.speed, float)
    th_ex = np.asarray(exact.theta_deg, float)
    out = {}
    for k in orders:
        y = np.asarray(terms.partial_sum(k), float)
        th = np.degrees(np.arccos(np.clip(y[..., 1], -1.0, 1.0)))
        out[k] = (np.abs(y[..., 0] * vc - v_ex), np.abs(th - th_ex))
    return out


def series_convergence(
    planet: Planet,
    vehicle: Vehicle,
    entry: EntryState,
    altitudes: Float[ArrayLike, " n"],
    *,
    orders: Sequence[int] = (1, 2, 3, 4, 5, 6),
    equations: str = "reduced",
    terms: SeriesTerms | None = None,
    exact: Trajectory | None = None,
    units: str | Units | None = None,
    title: str | None = None,
    axes: Sequence[Axes] | None = None,
) -> Figure:
    """Error of the series solution against the exact solve, one curve per order.

    Two panels with altitude on the vertical axis: the speed error and the flight-path
    angle error (log scale) of the series of each order (:func:`series_errors`). The entry
    altitude, where both are the entry state, and errors of exactly 0 are left out.

    Arguments:
        planet, vehicle, entry: the problem (an exponential atmosphere, as the series
            requires); units from ``planet.standard_gravity``.
        altitudes: output altitudes [length], strictly descending.
        orders: the series orders to show (>= 1).
        equations: ``"reduced"`` (the paper's (7a), (7b), the default) or ``"full"``, for
            the series and the exact reference alike.
        terms, exact: a :class:`~jaxentry.SeriesTerms` (order >= ``max(orders)``) and a
            :class:`~jaxentry.Trajectory` of ``solve_exact`` at ``altitudes`` to reuse.
        units: ``"SI"`` or ``"ft-slug-s"``, overriding the planet's.
        title: title of the speed panel (the angle panel has none).
        axes: two axes (speed error, angle error) to draw into; None: a new figure.

    Returns:
        The figure holding the panels.
    """
    u = units_of(planet, units)
    errors = series_errors(planet, vehicle, entry, altitudes, orders=orders,
                           equations=equations, terms=terms, exact=exact)  # fmt: skip
    if axes is None:
        fig, axs = subplots(ncols=2, sharey=True, figsize=(10, 4.2))
    else:
        axs = list(axes)
        if len(axs) != 2:
            raise ValueError(f"axes: two axes needed (speed error, angle error); got {len(axs)}")
        fig = figure_of(axs[0])
    alts = np.asarray(altitudes, float)
    h = alts * u.altitude[1]
    # at the entry altitude both solutions are the entry state: no error to show on a log axis
    below = alts < float(np.max(np.asarray(entry.altitude)))
    for k, (dv, dth) in errors.items():
        dv = np.where(below & (dv > 0), dv * u.speed_error[1], np.nan)
        dth = np.where(below & (dth > 0), dth, np.nan)
        axs[0].semilogx(dv, h, label=f"order {k}")
        axs[1].semilogx(dth, h, label=f"order {k}")
    axs[0].set_xlabel(f"|speed error| [{u.speed_error[0]}]")
    axs[1].set_xlabel("|flight-path angle error| [deg]")
    for a in axs:
        a.set_ylabel(f"altitude [{u.altitude[0]}]")
        a.tick_params(labelbottom=True, labelleft=True)
    axs[0].legend(fontsize=8)
    if title is not None:
        axs[0].set_title(title)
    fig.tight_layout()
    return fig
