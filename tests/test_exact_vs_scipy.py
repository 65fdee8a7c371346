"""Property tests: solve_exact against scipy's DOP853 at rtol 1e-12, SI and ft-slug-s."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from reference import scipy_entry

import jaxentry as je

N_ALT = 3
SETTINGS = settings(
    max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)

UNITS = {
    # planet, a typical entry altitude, a typical speed, A/m range
    "SI": (je.planets.EARTH, 120e3, 7.5e3, (0.002, 0.02)),
    "ft": (je.planets.EARTH_1963, 300e3, 25e3, (0.1, 1.0)),
}


def _check(planet, vehicle, entry, altitudes, coeffs_np):
    tr = je.solve_exact(planet, vehicle, entry, altitudes=altitudes, rtol=1e-12, atol=1e-13)
    atm = planet.atmosphere
    rho0, H = float(atm.rho0), float(atm.scale_height)
    ref = scipy_entry(
        radius=float(planet.radius),
        mu=float(planet.mu),
        density=lambda h: rho0 * np.exp(-h / H),
        area_over_mass=float(vehicle.area_over_mass),
        coefficients=coeffs_np,
        altitude=float(entry.altitude),
        speed=float(entry.speed),
        gamma=float(entry.flight_path_angle),
        altitudes=list(altitudes),
        rtol=1e-12,
        atol=1e-14,
    )
    reached = np.asarray(tr.reached)
    assert np.array_equal(reached, np.isfinite(ref[:, 1]))
    if not reached.all():
        assert int(tr.status) != je.Status.REACHED
    ok = reached
    np.testing.assert_allclose(np.asarray(tr.speed)[ok], ref[ok, 1], rtol=1e-7, atol=0)
    np.testing.assert_allclose(np.asarray(tr.flight_path_angle)[ok], ref[ok, 2], rtol=0, atol=1e-7)
    np.testing.assert_allclose(np.asarray(tr.time)[ok], ref[ok, 3], rtol=1e-6, atol=1e-6)


def _entry_and_alts(data, units):
    planet, h_typ, v_typ, am_range = UNITS[units]
    h_e = data.draw(st.floats(0.8 * h_typ, 1.2 * h_typ))
    v_e = data.draw(st.floats(0.5 * v_typ, 1.3 * v_typ))
    gamma_deg = data.draw(st.floats(1.0, 60.0))
    fracs = sorted(data.draw(st.lists(st.floats(0.05, 0.6), min_size=N_ALT, max_size=N_ALT)))
    alts = h_e * (1 - np.array(fracs))
    if np.any(np.diff(alts) >= 0):
        alts = h_e * (1 - np.array([0.1, 0.3, 0.5]))
    am = data.draw(st.floats(*am_range))
    return planet, je.EntryState.from_degrees(h_e, v_e, -gamma_deg), alts, am


@SETTINGS
@given(data=st.data(), units=st.sampled_from(["SI", "ft"]))
def test_constant_coefficients(data, units):
    planet, entry, alts, am = _entry_and_alts(data, units)
    cl = data.draw(st.floats(-0.3, 0.5))
    cd = data.draw(st.floats(0.2, 1.5))
    vehicle = je.Vehicle(am, je.aero.Constant(cl, cd))
    _check(planet, vehicle, entry, alts, lambda v, rho, h, ve, rhoe: (cl, cd))


@pytest.mark.slow
@SETTINGS
@given(data=st.data(), units=st.sampled_from(["SI", "ft"]))
def test_polynomial_coefficients(data, units):
    planet, entry, alts, am = _entry_and_alts(data, units)
    rho_e = float(planet.atmosphere.density(entry.altitude))
    rho_s = 1e4 * rho_e  # density offsets of order the densities reached
    vs = float(planet.circular_speed)
    c = np.zeros((3, 2))
    c[0, 0] = data.draw(st.floats(0.0, 0.4))
    c[1, 0] = data.draw(st.floats(-0.5, 0.5))
    c[2, 0] = data.draw(st.floats(-0.5, 0.5))
    c[0, 1] = data.draw(st.floats(-1.0, 1.0))
    cd0, k = data.draw(st.floats(0.3, 1.0)), data.draw(st.floats(0.0, 1.0))
    poly = je.aero.Polynomial(c, density_scale=rho_s, speed_scale=vs)
    vehicle = je.Vehicle(am, je.aero.ParabolicPolar(poly, cd0, k))

    def coeffs(v, rho, h, ve, rhoe):
        x, y = (rho - rhoe) / rho_s, (v - ve) / vs
        cl = c[0, 0] + c[1, 0] * x + c[2, 0] * x**2 + c[0, 1] * y
        return cl, cd0 + k * cl**2

    _check(planet, vehicle, entry, alts, coeffs)
