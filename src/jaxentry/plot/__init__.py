"""Figures of jaxentry's results (matplotlib, the optional ``plot`` extra).

Each function returns a :class:`matplotlib.figure.Figure` (a pyplot figure, so it shows
inline in Jupyter; the backend is never set here) and labels its axes in the words of the
planet's unit system: km, km/s, W/cm² for SI; 1000 ft, ft/s, BTU/(ft²·s) for the
ft-slug-s presets (:func:`units_of`). matplotlib is imported when a figure is drawn, so
``import jaxentry.plot`` works without it.

* :func:`sweep_map`: an altitude-speed map of a :func:`jaxentry.sweep`, by outcome;
* :func:`histories`: load factor and heat rate along a :func:`jaxentry.solve_exact`
  trajectory;
* :func:`corridor_plot`: a :func:`jaxentry.corridor` against entry speed;
* :func:`series_convergence`: the series' error against the exact solve, by order;
* :func:`monte_carlo_hist`, :func:`monte_carlo_scatter`: :func:`jaxentry.monte_carlo`
  outputs, with :func:`jaxentry.linear_covariance`; :func:`monte_carlo_convergence`: the
  statistic of a campaign run by rounds (``until=``) and its interval;
* :func:`footprint`: where a guided campaign's flights ended about the target.
"""

from ._corridor import corridor_plot
from ._footprint import footprint
from ._histories import histories, history_values
from ._monte_carlo import monte_carlo_convergence, monte_carlo_hist, monte_carlo_scatter
from ._series import series_convergence, series_errors
from ._sweep import OUTCOME_STYLE, sweep_map
from ._units import FT_SLUG_S, FT_SLUG_S_BTU, SI, Units, units_of

__all__ = [
    "sweep_map",
    "OUTCOME_STYLE",
    "histories",
    "history_values",
    "corridor_plot",
    "series_convergence",
    "series_errors",
    "monte_carlo_hist",
    "monte_carlo_scatter",
    "monte_carlo_convergence",
    "footprint",
    "Units",
    "SI",
    "FT_SLUG_S",
    "FT_SLUG_S_BTU",
    "units_of",
]
