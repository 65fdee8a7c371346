"""The entry (or aerocapture) corridor against entry speed."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from jaxtyping import ArrayLike

from ..models._aero import Constant, ParabolicPolar
from ..models._planet import Planet
from ..models._vehicle import Vehicle
from ..studies._corridor import Corridor, CorridorLimit
from ._mpl import figure_of, subplots
from ._units import Units, length_words, planet_name, units_of

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = ["corridor_plot", "limit_words", "vehicle_words"]


def _values(x) -> list[float]:
    """The distinct finite values of ``x`` (a scalar or an array), sorted."""
    a = np.asarray(x, float).ravel()
    return sorted({float(v) for v in a[np.isfinite(a)]})


def _several(values: list[float], fmt) -> str:
    if not values:
        return "?"
    if len(values) <= 3:
        return ", ".join(fmt(v) for v in values)
    return f"{fmt(values[0])} to {fmt(values[-1])}"


def limit_words(
    limit: str | CorridorLimit,
    limit_value: ArrayLike | None,
    units: Units,
    *,
    kind: str = "entry",
    target_apoapsis: ArrayLike | None = None,
) -> str:
    """The corridor's limit in words, e.g. "peak load factor ≤ 10 g", "apoapsis 2,000 km"."""
    if kind == "aerocapture":
        if target_apoapsis is None:
            return "target apoapsis"
        vals = _values(target_apoapsis)
        return "target apoapsis " + _several(vals, lambda v: length_words(v, units))
    name = limit if isinstance(limit, str) else limit.name
    words = {
        "load_factor": ("peak load factor", "g", 1.0),
        "heat_rate": ("peak heat rate", *units.heat_rate),
        "heat_load": ("heat load", *units.heat_load),
    }
    text, word, scale = words.get(name, (name.replace("_", " "), "", 1.0))
    if limit_value is None:
        return f"{text} limit"
    vals = [v * scale for v in _values(limit_value)]
    return f"{text} ≤ " + _several(vals, lambda v: f"{v:g}" + (f" {word}" if word else ""))


def vehicle_words(vehicle: Vehicle, units: Units) -> str:
    """A vehicle in words: ballistic coefficient m/(C_D A), L/D and nose radius."""
    parts = []
    cd = vehicle.aero.reference_drag()
    aom = _values(vehicle.area_over_mass)
    if cd is not None and aom:
        beta = _values(1.0 / (np.asarray(vehicle.area_over_mass) * np.asarray(cd)))
        word, scale = units.ballistic
        parts.append("B = " + _several([b * scale for b in beta], lambda b: f"{b:.4g} {word}"))
    aero = vehicle.aero
    if isinstance(aero, Constant):
        ld = _values(np.asarray(aero.lift) / np.asarray(aero.drag))
        parts.append("L/D " + _several(ld, lambda x: f"{x:g}"))
    elif isinstance(aero, ParabolicPolar):
        parts.append("parabolic polar")
    else:
        parts.append(type(aero).__name__)
    if vehicle.nose_radius is not None:
        rn = _values(vehicle.nose_radius)
        parts.append("nose " + _several(rn, lambda r: f"{r:g} {units.length}"))
    return ", ".join(parts)


def corridor_plot(
    speeds: ArrayLike,
    corridor: Corridor,
    *,
    limit: str | CorridorLimit = "load_factor",
    limit_value: ArrayLike | None = None,
    vehicle: Vehicle | str | None = None,
    planet: Planet | str | None = None,
    kind: str = "entry",
    target_apoapsis: ArrayLike | None = None,
    units: str | Units | None = None,
    label: str | None = None,
    title: str | None = None,
    ax: Axes | None = None,
) -> Figure:
    """Overshoot and undershoot bounds [deg] against entry speed, the corridor shaded.

    The overshoot (shallow bound, lift down) is a solid line, the undershoot (the limit's
    bound, lift up) a dashed one of the same colour, and the corridor between them is
    shaded where both bounds were found; a bound not found (NaN, e.g. no overshoot below
    circular speed, where every shallow entry is captured) is left out.

    Arguments:
        speeds: the entry speeds [length/time] of ``corridor``, shape (N,); shown in km/s
            (ft/s for a ft-slug-s planet).
        corridor: a :class:`~jaxentry.Corridor` of :func:`jaxentry.corridor` with batch
            shape (N,).
        limit, limit_value: the corridor's limit (``"load_factor"`` [g], ``"heat_rate"``,
            ``"heat_load"`` in the user's units, or a :class:`~jaxentry.CorridorLimit`)
            and its value, for the title.
        vehicle: the vehicle (described by its ballistic coefficient, L/D and nose
            radius) or a description, for the title.
        planet: the planet (named if a preset; its ``standard_gravity`` gives the units)
            or a name, for the title.
        kind, target_apoapsis: ``"aerocapture"`` and the target apoapsis [length] for an
            aerocapture corridor.
        units: ``"SI"`` or ``"ft-slug-s"``, overriding the planet's (SI if neither).
        label: prefix of the legend entries (e.g. ``"L/D 0.3"``, for several corridors on
            one axes).
        title: the title (default: kind, limit, vehicle and planet).
        ax: axes to draw into; None: a new figure.

    Returns:
        The figure holding the plot.
    """
    if kind not in ("entry", "aerocapture"):
        raise ValueError(f"kind must be 'entry' or 'aerocapture'; got {kind!r}")
    u = units_of(planet if isinstance(planet, Planet) else None, units)
    v = np.asarray(speeds, float).ravel() * u.speed[1]
    over = np.asarray(corridor.overshoot_deg, float).ravel()
    under = np.asarray(corridor.undershoot_deg, float).ravel()
    if not (v.size == over.size == under.size):
        raise ValueError(
            f"speeds ({v.size}) and the corridor's bounds ({over.size}) must have one length"
        )
    if ax is None:
        fig, ax = subplots(figsize=(6.5, 4.5))
    else:
        fig = figure_of(ax)
    pre = f"{label}: " if label else ""
    lower = "lift up" if kind == "aerocapture" else "lift up, limit"
    (line,) = ax.plot(v, over, "-o", ms=4, label=f"{pre}overshoot (lift down)")
    ax.plot(v, under, "--s", ms=4, color=line.get_color(), label=f"{pre}undershoot ({lower})")
    both = np.isfinite(over) & np.isfinite(under)
    if both.any():
        ax.fill_between(v, under, over, where=both, color=line.get_color(), alpha=0.15,
                        interpolate=True)  # fmt: skip
    ax.set_xlabel(f"entry speed [{u.speed[0]}]")
    ax.set_ylabel("entry flight-path angle [deg]")
    if title is None:
        what = limit_words(limit, limit_value, u, kind=kind, target_apoapsis=target_apoapsis)
        title = f"{'Aerocapture' if kind == 'aerocapture' else 'Entry'} corridor, {what}"
        who = []
        if vehicle is not None:
            who.append(vehicle if isinstance(vehicle, str) else vehicle_words(vehicle, u))
        if planet is not None:
            who.append(planet if isinstance(planet, str) else planet_name(planet, u))
        if who:
            title += "\n" + " at ".join(who)
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig
