"""The GRAM atmospheres of Mars, Venus and Titan (``jaxentry.atmosphere.mars_gram`` and
friends, the ``planets.*_GRAM`` presets) against published values and physics that the
tables must obey: hydrostatic balance under the preset planet's gravity (a check of the
interpolated density and of the planet the profile is placed on), GRAM's own speed of
sound (the constant gas constant's documented error), the VIRA and Huygens HASI surface
values, and the densities of the exponential presets that the docstrings quote.
"""

from __future__ import annotations

import numpy as np
import pytest

import jaxentry as je
from jaxentry.cli._common import planet as cli_planet
from jaxentry.models._gram import gas_properties, gram_table

PRESETS = {
    "mars": (je.atmosphere.mars_gram, je.planets.MARS_GRAM, je.planets.MARS),
    "venus": (je.atmosphere.venus_gram, je.planets.VENUS_GRAM, je.planets.VENUS),
    "titan": (je.atmosphere.titan_gram, je.planets.TITAN_GRAM, je.planets.TITAN),
}


@pytest.mark.parametrize("body", sorted(PRESETS))
def test_presets_are_the_base_planet_with_the_gram_atmosphere(body):
    build, gram_planet, base = PRESETS[body]
    assert build() is gram_planet.atmosphere  # built once, shared
    assert build().has_temperature
    for field in ("radius", "mu", "sutton_graves", "rotation_rate", "j2"):
        assert float(getattr(gram_planet, field)) == float(getattr(base, field)), field
    assert cli_planet(f"{body}_gram") is gram_planet
    t = gram_table(body)
    h = t["altitude"]
    # the nodes are reproduced (spline through log-density; temperature interpolant)
    np.testing.assert_allclose(np.asarray(build().density(h)), t["density"], rtol=1e-12)
    np.testing.assert_allclose(np.asarray(build().temperature(h)), t["temperature"], atol=1e-9)


# Hydrostatic balance, layer by layer: the gravity that GRAM's pressure column implies
# with the model's (interpolated) density at each layer's midpoint,
# g = -(d ln p / dh) p / rho (exact for an exponential layer), against the preset
# planet's mu / (R + h)^2. Titan's profile is hydrostatic under TITAN's gravity to 0.35 %
# in every layer and Venus's (VIRA) to 1.2 % below 100 km: a density spline off between the nodes, a
# wrong radius or mu, or a unit slip fail these. The Mars-GRAM mean profile is not
# hydrostatic layer by layer (the implied gravity scatters by up to 45 %: a mean over
# sites and seasons, each of its columns averaged separately), but its mean over 0 to
# 125 km is within 1 % of MARS's. (body, top [m], bound on the layers' worst |g/g0 - 1|,
# bound on the mean's).
HYDROSTATIC = [("titan", 1000e3, 4e-3, 1e-3), ("venus", 100e3, 1.5e-2, 5e-3)]
HYDROSTATIC += [("mars", 125e3, 0.5, 1.5e-2)]


@pytest.mark.parametrize("body, top, worst, mean", HYDROSTATIC)
def test_hydrostatic_balance_under_the_presets_gravity(body, top, worst, mean):
    _, gram_planet, _ = PRESETS[body]
    radius, mu = float(gram_planet.radius), float(gram_planet.mu)
    t = gram_table(body)
    keep = t["altitude"] <= top
    h, p = t["altitude"][keep], t["pressure"][keep]
    mid = 0.5 * (h[1:] + h[:-1])
    rho = np.asarray(gram_planet.atmosphere.density(mid))
    g = -np.diff(np.log(p)) / np.diff(h) * np.sqrt(p[1:] * p[:-1]) / rho
    ratio = g / (mu / (radius + mid) ** 2)
    assert np.abs(ratio - 1.0).max() < worst, (body, mid[np.abs(ratio - 1).argmax()])
    assert abs(ratio.mean() - 1.0) < mean, (body, ratio.mean())


# GRAM's speed of sound against sqrt(gamma R T) with the constant R: the bounds the
# docstrings state (body, top [m], bound).
SOUND = [
    ("mars", 60e3, 2e-3),
    ("mars", 125e3, 3.3e-2),
    ("venus", 100e3, 9e-3),
    ("titan", 800e3, 1.9e-2),
    ("titan", 1000e3, 2.3e-2),
]


@pytest.mark.parametrize("body, top, bound", SOUND)
def test_speed_of_sound_against_grams_own(body, top, bound):
    build = PRESETS[body][0]
    t = gram_table(body)
    keep = t["altitude"] <= top
    a = np.asarray(build().speed_of_sound(t["altitude"][keep]))
    err = np.abs(a / t["speed_of_sound"][keep] - 1.0)
    assert err.max() < bound, (body, err.max())
    # Mach follows from it
    m = np.asarray(build().mach(t["altitude"][keep], 5000.0))
    np.testing.assert_allclose(m, 5000.0 / a, rtol=1e-12)


def test_gas_properties():
    gas, gamma = gas_properties("mars")
    assert gas == pytest.approx(8314.462618 / 44.0095, rel=1e-3)  # CO2
    assert gamma == pytest.approx(1.30, abs=1e-3)
    assert gas_properties("titan")[1] == pytest.approx(1.40, abs=1e-3)
    assert gas_properties("venus")[1] == pytest.approx(1.289, abs=1e-3)
    with pytest.raises(ValueError, match="body must be"):
        gram_table("jupiter")


def test_venus_against_vira():
    """The Venus International Reference Atmosphere (Seiff et al. 1985, Adv. Space Res.
    5(11), 3-58; the mean low-latitude profile): 735.3 K, 92.10 bar, 64.79 kg/m^3 at the
    surface and 350.5 K, 1.066 bar, 1.594 kg/m^3 at 50 km."""
    atm = je.atmosphere.venus_gram()
    t = gram_table("venus")
    for h, temp, bar, rho in [(0.0, 735.3, 92.10, 64.79), (50e3, 350.5, 1.066, 1.594)]:
        assert float(atm.temperature(h)) == pytest.approx(temp, abs=0.05)
        assert float(atm.density(h)) == pytest.approx(rho, rel=1e-3)
        # the shipped pressure column (the model itself carries no pressure)
        assert np.interp(h, t["altitude"], t["pressure"]) / 1e5 == pytest.approx(bar, rel=1e-3)


def test_titan_against_huygens():
    """Huygens HASI at the landing site (Fulchignoni et al. 2005, Nature 438, 785):
    93.65 +- 0.25 K and 1467 +- 1 hPa at the surface; GRAM's mean profile is within
    0.4 K and 0.2 %."""
    atm = je.atmosphere.titan_gram()
    gas, _ = gas_properties("titan")
    temp = float(atm.temperature(0.0))
    assert temp == pytest.approx(93.65, abs=0.5)
    p = float(atm.density(0.0)) * gas * temp
    assert p == pytest.approx(1467e2, rel=3e-3)


def test_mars_exponential_preset_against_gram():
    """The factors ``mars_gram``'s docstring quotes: ``planets.MARS``'s exponential is
    1.5, 5 and 32 times the Mars-GRAM density at 0, 60 and 100 km."""
    gram = je.atmosphere.mars_gram()
    expo = je.planets.MARS.atmosphere
    for h, factor in [(0.0, 1.5), (60e3, 5.1), (100e3, 32.0)]:
        ratio = float(expo.density(h)) / float(gram.density(h))
        assert ratio == pytest.approx(factor, rel=0.03), h


def test_outside_the_table():
    """Density continues exponentially, temperature is held, beyond the table's ends."""
    atm = je.atmosphere.mars_gram()
    t = gram_table("mars")
    top = t["altitude"][-1]
    r1, r2 = (float(atm.density(top + d)) for d in (5e3, 10e3))
    r0 = float(atm.density(top))
    assert r2 / r1 == pytest.approx(r1 / r0, rel=1e-9)  # exponential
    assert 0.3 < r1 / r0 < 0.9
    assert float(atm.temperature(top + 50e3)) == pytest.approx(t["temperature"][-1])
    assert np.isfinite(float(atm.density(-2e3)))
