"""Planet presets, each with its source.

Every preset is a :class:`jaxentry.Planet` in the units stated; use ``eqx.tree_at`` to
change any field (for example a different atmosphere).
"""

from __future__ import annotations

from ._atmosphere import Exponential
from ._gram import mars_gram, titan_gram, venus_gram
from ._planet import Planet
from ._us76 import us76

__all__ = [
    "EARTH_1963",
    "EARTH",
    "EARTH_US76",
    "MARS",
    "MARS_GRAM",
    "VENUS",
    "VENUS_GRAM",
    "TITAN",
    "TITAN_GRAM",
    "SUTTON_GRAVES_FT_SLUG_PER_SI",
]

#: Factor taking a Sutton-Graves constant from SI (W/m^2 with kg/m^3, m, m/s) to
#: ft-slug-s (ft.lbf/(s ft^2) with slug/ft^3, ft, ft/s).
SUTTON_GRAVES_FT_SLUG_PER_SI = 1.3894813299329092e-05 / 1.7415e-4

#: The paper's Earth, ft-slug-s units: R = 2.0902e7 ft, rho0 = 2.377e-3 slug/ft^3,
#: 1/beta = 24,000 ft (all printed in the paper), mu = g0 R^2 with g0 = 32.174 ft/s^2
#: (not printed; docs/paper-conventions.md shows it reproduces Table 1 to every digit).
#: Non-rotating and spherical, as in the paper.
EARTH_1963 = Planet(
    radius=2.0902e7,
    mu=32.174 * 2.0902e7**2,
    atmosphere=Exponential(rho0=2.377e-3, scale_height=24_000.0),
    standard_gravity=32.174,
    sutton_graves=1.7415e-4 * SUTTON_GRAVES_FT_SLUG_PER_SI,
)

#: Earth in SI: mean radius 6371 km, GM = 3.986004e14 m^3/s^2 (WGS-84 value rounded),
#: exponential atmosphere 1.225 kg/m^3 (US Standard Atmosphere 1976 sea level) with a
#: 7200 m scale height; Sutton-Graves k = 1.7415e-4 kg^0.5/m (Sutton & Graves 1971);
#: rotation 7.292115e-5 rad/s and J2 = 1.08263e-3 (WGS-84, NIMA TR8350.2, 2000), used by
#: the 3-DOF model only.
EARTH = Planet(
    radius=6.371e6,
    mu=3.986004e14,
    atmosphere=Exponential(rho0=1.225, scale_height=7200.0),
    rotation_rate=7.292115e-5,
    j2=1.08263e-3,
)

#: Earth in SI with the U.S. Standard Atmosphere 1976 (0 to 1000 km, with temperature:
#: :func:`jaxentry.atmosphere.us76`, NOAA-S/T 76-1562, 1976) instead of the exponential;
#: radius, mu, rotation rate and J2 as :data:`EARTH`. The standard's altitudes are
#: geometric heights above its 6,356.766 km reference sphere; here they are read as
#: heights above this planet's 6,371 km radius, the profile placed on that sphere unchanged.
EARTH_US76 = Planet(
    radius=EARTH.radius,
    mu=EARTH.mu,
    atmosphere=us76(),
    rotation_rate=EARTH.rotation_rate,
    j2=EARTH.j2,
)

#: Mars in SI: volumetric mean radius 3389.5 km, GM = 4.282837e13 m^3/s^2, surface
#: density 0.020 kg/m^3 and scale height 11.1 km (NASA GSFC Mars Fact Sheet);
#: Sutton-Graves k = 1.9027e-4 kg^0.5/m for CO2-N2 (Sutton & Graves 1971); rotation
#: 7.088218e-5 rad/s (IAU WGCCRE 2015: 350.891982 deg/day) and J2 = 1.96045e-3 (NASA GSFC
#: Mars Fact Sheet).
MARS = Planet(
    radius=3.3895e6,
    mu=4.282837e13,
    atmosphere=Exponential(rho0=0.020, scale_height=11_100.0),
    sutton_graves=1.9027e-4,
    rotation_rate=7.088218e-5,
    j2=1.96045e-3,
)

#: Mars as :data:`MARS` but with the Mars-GRAM 2010 mean atmosphere (0 to 125 km, with
#: temperature: :func:`jaxentry.atmosphere.mars_gram`) instead of the exponential, which
#: is 5 times denser at 60 km and 32 times at 100 km.
MARS_GRAM = Planet(
    radius=MARS.radius,
    mu=MARS.mu,
    atmosphere=mars_gram(),
    sutton_graves=MARS.sutton_graves,
    rotation_rate=MARS.rotation_rate,
    j2=MARS.j2,
)

#: Venus in SI: mean radius 6051.8 km, GM = 3.24859e14 m^3/s^2, surface density
#: 65 kg/m^3 and scale height 15.9 km (NASA GSFC Venus Fact Sheet); Sutton-Graves
#: k = 1.8960e-4 kg^0.5/m for CO2-N2 (Sutton & Graves 1971). A single exponential is a
#: rough fit at entry altitudes: use :class:`~jaxentry.atmosphere.Tabulated` for design.
#: Rotation -2.99237e-7 rad/s (retrograde, sidereal day -5832.6 h) and J2 = 4.458e-6
#: (same fact sheet).
VENUS = Planet(
    radius=6.0518e6,
    mu=3.24859e14,
    atmosphere=Exponential(rho0=65.0, scale_height=15_900.0),
    sutton_graves=1.8960e-4,
    rotation_rate=-2.99237e-7,
    j2=4.458e-6,
)

#: Venus as :data:`VENUS` but with the Venus-GRAM 2005 mean atmosphere (VIRA below
#: 100 km; 0 to 250 km, with temperature: :func:`jaxentry.atmosphere.venus_gram`).
VENUS_GRAM = Planet(
    radius=VENUS.radius,
    mu=VENUS.mu,
    atmosphere=venus_gram(),
    sutton_graves=VENUS.sutton_graves,
    rotation_rate=VENUS.rotation_rate,
    j2=VENUS.j2,
)

#: Titan in SI: mean radius 2574.7 km, GM = 8.978e12 m^3/s^2 (NASA GSFC Saturnian
#: Satellite Fact Sheet), surface density 5.43 kg/m^3 (Huygens HASI, Fulchignoni et al.
#: 2005) with a 21 km scale height near the surface; Sutton-Graves k = 1.7407e-4
#: kg^0.5/m for N2-CH4 (as used by AMAT). The single exponential is crude above ~100 km.
#: Synchronous rotation 4.5608e-6 rad/s (orbital period 15.945 d, same fact sheet) and
#: J2 = 3.1808e-5 (Iess et al. 2010, Science 327, 1367).
TITAN = Planet(
    radius=2.5747e6,
    mu=8.978e12,
    atmosphere=Exponential(rho0=5.43, scale_height=21_000.0),
    sutton_graves=1.7407e-4,
    rotation_rate=4.5608e-6,
    j2=3.1808e-5,
)

#: Titan as :data:`TITAN` but with the Titan-GRAM mean atmosphere (0 to 2200 km, with
#: temperature: :func:`jaxentry.atmosphere.titan_gram`).
TITAN_GRAM = Planet(
    radius=TITAN.radius,
    mu=TITAN.mu,
    atmosphere=titan_gram(),
    sutton_graves=TITAN.sutton_graves,
    rotation_rate=TITAN.rotation_rate,
    j2=TITAN.j2,
)
