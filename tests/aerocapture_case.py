"""The Mars aerocapture case shared by ``tests/test_predictor_corrector.py`` and
``benchmarks/aerocapture.py``.

A lifting aeroshell (ballistic coefficient m / (C_D A) = 130 kg/m^2, L/D 0.25, C_D 1.5)
enters the rotating, oblate Mars (exponential atmosphere, 0.020 kg/m^3, 11.1 km) at
125 km, 5.6 km/s planet-relative, -9.4 deg, heading 80 deg (a hyperbolic approach of
about 2.6 km/s at infinity), and is guided by the predictor-corrector to an exit orbit of
2,000 km apoapsis; the target orbit's periapsis is 250 km.

Dispersions (1 sigma, independent, each from its own stream):

* entry flight-path angle: normal, 0.067 deg (0.2 deg 3-sigma, an approach navigation
  delivery error of the size Mars aerocapture studies carry);
* entry speed: normal, 3 m/s;
* lift coefficient: normal, 3.3 % relative (10 % 3-sigma); drag coefficient: normal,
  1.7 % relative (5 % 3-sigma);
* atmospheric density: a Gaussian log-density profile, 10 % 1-sigma, correlated over
  10 km of altitude (a squared-exponential kernel on 27 nodes from 0 to 130 km), on the
  exponential model.

The onboard model of the guidance is the nominal (undispersed) one.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

import jaxentry as je
from jaxentry.dispersions import DensityProfile, Dispersions, Normal
from jaxentry.guidance import ApoapsisTargeting

MARS = je.planets.MARS
VEHICLE = je.Vehicle.from_ballistic_coefficient(
    130.0, je.aero.Constant(0.25 * 1.5, 1.5), nose_radius=1.0
)
ENTRY = je.EntryState3D.from_degrees(125e3, 5600.0, -9.4, 0.0, 0.0, 80.0)
TARGET_APOAPSIS = 2000e3  # m
TARGET_PERIAPSIS = 250e3  # m, of the final orbit (the periapsis raise)
DISPERSIONS = Dispersions(
    {
        "entry.flight_path_angle": Normal(np.deg2rad(0.067)),
        "entry.speed": Normal(3.0),
        "vehicle.aero.lift": Normal(0.033, relative=True),
        "vehicle.aero.drag": Normal(0.017, relative=True),
        "planet.atmosphere": DensityProfile(0.10, 10e3, np.linspace(0.0, 130e3, 27)),
    }
)
#: the guidance: the nominal model onboard; a 6 s predictor step and 6 secant iterations
LAW = ApoapsisTargeting(MARS, VEHICLE, TARGET_APOAPSIS, exit_altitude=125e3, step=6.0, iterations=6)
SETTINGS = dict(final_speed=None, cycle=2.0, substeps=1, max_time=700.0)


def fly(draws, guidance=LAW):
    """One dispersed aerocapture (``draws``: one sample of ``DISPERSIONS``)."""
    planet, vehicle, entry, _ = DISPERSIONS.apply((MARS, VEHICLE, ENTRY, None), draws)
    return je.fly_guided(planet, vehicle, entry, guidance, **SETTINGS)


def outputs(draws, guidance=LAW):
    """(status, exit apoapsis and periapsis altitudes [m], heat load [J/m^2], total
    delta-v to the target orbit [m/s]) of one dispersed aerocapture."""
    f = fly(draws, guidance)
    burns = je.capture_burns(
        MARS,
        f.exit_periapsis_altitude,
        f.exit_apoapsis_altitude,
        target_periapsis_altitude=TARGET_PERIAPSIS,
        target_apoapsis_altitude=TARGET_APOAPSIS,
    )
    return (
        f.status,
        f.exit_apoapsis_altitude,
        f.exit_periapsis_altitude,
        f.heat_load,
        jnp.where(burns.captured, burns.total, jnp.inf),
    )
