"""The paper's four numerical examples and its printed Tables 1-4.

``case(n)`` returns ``(planet, vehicle, entry, altitudes)`` in ft-slug-s units. Entry for
every case: 300,000 ft, 30,000 ft/s, theta_e = 5 deg below the horizontal.

Conventions (docs/paper-conventions.md has the evidence for each):

* ``variant="reproduced"`` (default) uses the definitions that reproduce the printed
  exact columns: Table 2 with C_D = 0.406 (= 0.4 + 0.6 * 0.1^2, the polar of cases 3-4),
  and in Tables 3-4 the C_L polynomial's density is R * rho_bar with A/m = 1 ft^2/slug,
  i.e. x = R (rho_bar - rho_bar_e) [slug/ft^2].
* ``variant="printed"`` takes the text literally: Table 2 with C_D = 0.41, and x the
  dimensionless density of the A/m = 0.5 vehicle, x = 0.5 R (rho_bar - rho_bar_e).

In case 4 the speed terms (v - v_e) are in the dimensionless speed (units of circular
speed) in both variants.
"""

from __future__ import annotations

import csv
import importlib.resources
from typing import NamedTuple

import numpy as np

from ._aero import Constant, ParabolicPolar, Polynomial
from ._planet import Planet
from ._planets import EARTH_1963
from ._state import EntryState
from ._vehicle import Vehicle

__all__ = ["case", "table", "CASES", "VARIANTS", "ENTRY", "PaperTable", "describe"]

CASES = (1, 2, 3, 4)
VARIANTS = ("reproduced", "printed")

#: The entry state of every example: 300,000 ft, 30,000 ft/s, 5 deg below the horizontal.
ENTRY = EntryState.from_degrees(300_000.0, 30_000.0, -5.0)

_LIFT_DENSITY = (0.1, 1.29653e-3, -8.4049e-7)


class PaperTable(NamedTuple):
    """One printed table (numpy arrays, ft, deg, ft/s)."""

    altitude: np.ndarray
    exact_theta_deg: np.ndarray
    exact_speed: np.ndarray
    series_theta_deg: np.ndarray
    series_speed: np.ndarray


def _check_case(n: int, variant: str) -> None:
    if n not in CASES:
        raise ValueError(f"n must be one of {CASES}; got {n!r}")
    if variant not in VARIANTS:
        raise ValueError(f"variant must be one of {VARIANTS}; got {variant!r}")


def table(n: int) -> PaperTable:
    """The paper's Table ``n`` (1-4) as printed, altitudes descending."""
    _check_case(n, "reproduced")
    src = importlib.resources.files("jaxentry").joinpath("data/paper_tables.csv")
    with src.open() as fh:
        rows = [r for r in csv.DictReader(fh) if int(r["table"]) == n]
    col = {k: np.array([float(r[k]) for r in rows]) for k in rows[0] if k != "table"}
    return PaperTable(
        col["altitude_ft"],
        col["exact_theta_deg"],
        col["exact_v_fps"],
        col["series_theta_deg"],
        col["series_v_fps"],
    )


def case(n: int, *, variant: str = "reproduced") -> tuple[Planet, Vehicle, EntryState, np.ndarray]:
    """The paper's example ``n`` (1-4): ``(planet, vehicle, entry, altitudes)``.

    ``altitudes`` are the printed table's altitudes [ft], descending, the first being the
    entry altitude. See the module docstring for ``variant``.
    """
    _check_case(n, variant)
    planet = EARTH_1963
    radius = float(planet.radius)
    if n == 1:
        vehicle = Vehicle(0.25, Constant(0.0, 0.1))
    elif n == 2:
        vehicle = Vehicle(1.0, Constant(0.1, 0.406 if variant == "reproduced" else 0.41))
    else:
        am = 0.5
        density_scale = 1.0 / radius if variant == "reproduced" else 1.0 / (am * radius)
        lift = np.zeros((3, 3))
        lift[:, 0] = _LIFT_DENSITY
        if n == 4:
            lift[0, 1] = 1.0
            lift[0, 2] = 1.0
        speed_scale = float(planet.circular_speed)
        poly = Polynomial(lift, density_scale=density_scale, speed_scale=speed_scale)
        vehicle = Vehicle(am, ParabolicPolar(poly, 0.4, 0.6))
    return planet, vehicle, ENTRY, table(n).altitude


def describe(n: int, variant: str = "reproduced") -> str:
    """One line saying how case ``n`` is defined in ``variant``."""
    _check_case(n, variant)
    text = {
        1: "nonlifting, C_D = 0.1, A/m = 0.25 ft^2/slug",
        2: "C_L = 0.1, C_D = "
        + (
            "0.406 (= 0.4 + 0.6 C_L^2, reproduces the exact column)"
            if variant == "reproduced"
            else "0.41 (as printed)"
        )
        + ", A/m = 1 ft^2/slug",
        3: "C_L = 0.1 + 1.29653e-3 x - 8.4049e-7 x^2, C_D = 0.4 + 0.6 C_L^2, A/m = 0.5",
        4: "C_L = 0.1 + 1.29653e-3 x - 8.4049e-7 x^2 + (v-v_e) + (v-v_e)^2 (v in circular "
        "speeds), C_D = 0.4 + 0.6 C_L^2, A/m = 0.5",
    }[n]
    if n >= 3:
        text += (
            "; x = R (rho - rho_e) with A/m = 1 ft^2/slug (reproduces the exact column)"
            if variant == "reproduced"
            else "; x = (A/m) R (rho - rho_e), the vehicle's dimensionless density (as printed)"
        )
    return f"Case {n}: {text}"
