"""Closed forms (22), (24) and speed terms vs the general series; Loh (21); Wang-Ting (23);
Allen-Eggers vs an independent scipy integration of the ballistic equations."""

from __future__ import annotations

import jax
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import jaxentry
from jaxentry import EntryProblem, EntryState, Vehicle, paper
from jaxentry import approximations as ap
from jaxentry.aero import Constant

ALTS = np.array([300_000.0, 280_000.0, 250_000.0, 220_000.0, 190_000.0, 170_000.0])


def _cases():
    planet = paper.case(1)[0]
    yield paper.case(1)[:3]
    yield paper.case(2)[:3]
    yield planet, Vehicle(0.7, Constant(-0.2, 0.9)), EntryState.from_degrees(3.1e5, 3.3e4, -7.0)


@pytest.mark.parametrize("k", [0, 1, 2])
def test_closed_forms_equal_general_series(k):
    planet, vehicle, entry = list(_cases())[k]
    alts = ALTS[ALTS <= float(entry.altitude)]
    st = jaxentry.series_terms(planet, vehicle, entry, altitudes=alts, order=2)
    t = np.asarray(st.terms)
    cf = ap.constant_coefficient_terms(planet, vehicle, entry, alts)
    for got, want in [
        (cf.f1, t[1, :, 0]),
        (cf.h1, t[1, :, 1]),
        (cf.f2, t[2, :, 0]),
        (cf.h2, t[2, :, 1]),
    ]:
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.max(np.abs(want)))
    y1, y2 = np.asarray(st.partial_sum(1)), np.asarray(st.partial_sum(2))
    np.testing.assert_allclose(ap.cos_theta_22(planet, vehicle, entry, alts), y1[:, 1], rtol=1e-12)
    np.testing.assert_allclose(ap.cos_theta_24(planet, vehicle, entry, alts), y2[:, 1], rtol=1e-12)
    vc = float(planet.circular_speed)
    np.testing.assert_allclose(
        ap.speed_series(planet, vehicle, entry, alts), y2[:, 0] * vc, rtol=1e-12
    )
    np.testing.assert_allclose(
        ap.speed_series(planet, vehicle, entry, alts, order=1), y1[:, 0] * vc, rtol=1e-12
    )


def test_loh_agrees_with_22_to_first_order_in_s():
    """(21) - (22) = eps (1 - 1/v_e^2) cos(theta_e) [(1 - e^-s) - s] + O(eps^2) ~ -eps a c s^2/2."""
    planet, vehicle, entry = paper.case(2)[:3]
    p = EntryProblem(planet, vehicle, entry)
    eps, ve, ce = float(p.eps), float(p.v_entry), float(np.cos(entry.flight_path_angle))
    s = np.array([0.02, 0.05])
    alts = float(entry.altitude) - s * float(planet.atmosphere.scale_height)
    loh = np.asarray(ap.loh_cos_theta(planet, vehicle, entry, alts))
    c22 = np.asarray(ap.cos_theta_22(planet, vehicle, entry, alts))
    want = -eps * (1 - 1 / ve**2) * ce * s**2 / 2
    np.testing.assert_allclose(loh - c22, want, rtol=0.05)
    # the implicit equation (21) holds with the local cos(theta) it returns
    rho = np.asarray(p.rho(p.r_of_altitude(alts)))
    rho_e, cl = float(p.rho_entry), 0.1
    rhs = ce + eps * ((1 - 1 / ve**2) * loh * (rho - rho_e) / rho + 0.5 * cl * (rho - rho_e))
    np.testing.assert_allclose(loh, rhs, rtol=1e-14)
    # with a local speed given, the speed enters as (1 - 1/v^2)
    v_local = np.full(alts.shape, 27_000.0)
    loh_v = np.asarray(ap.loh_cos_theta(planet, vehicle, entry, alts, speed=v_local))
    assert np.all(loh_v != loh)


def test_wang_ting_is_22_plus_its_printed_second_order_term():
    planet, vehicle, entry = paper.case(2)[:3]
    p = EntryProblem(planet, vehicle, entry)
    eps, ve = float(p.eps), float(p.v_entry)
    ce, se = float(np.cos(entry.flight_path_angle)), float(-np.sin(entry.flight_path_angle))
    rho = np.asarray(p.rho(p.r_of_altitude(ALTS)))
    rho_e = float(p.rho_entry)
    s = np.log(rho / rho_e)
    cl, cd = 0.1, float(vehicle.aero.drag)
    term = -(eps**2) * ce / (ve**2 * se) * (cl / 2) * (cd * rho_e * s - (rho - rho_e))
    wt = np.asarray(ap.wang_ting_cos_theta(planet, vehicle, entry, ALTS))
    c22 = np.asarray(ap.cos_theta_22(planet, vehicle, entry, ALTS))
    np.testing.assert_allclose(wt - c22, term, rtol=1e-9, atol=1e-17)
    # (23) and (24) differ at O(eps^2) only: much less than their common O(eps) term
    c24 = np.asarray(ap.cos_theta_24(planet, vehicle, entry, ALTS))
    assert np.all(np.abs(wt - c24)[1:] < 0.1 * np.abs(c22 - ce)[1:])


def test_allen_eggers_solves_the_ballistic_equations():
    """V' = drag only, straight path: scipy in altitude, dimensional units, vs the closed form."""
    planet = paper.case(1)[0]
    vehicle = Vehicle(0.25, Constant(0.0, 1.0))
    entry = EntryState.from_degrees(300_000.0, 30_000.0, -45.0)
    atm = planet.atmosphere
    rho0, H = float(atm.rho0), float(atm.scale_height)
    sin_e = np.sin(np.deg2rad(45.0))

    def rhs(h, y):  # dV/dh = (dV/dt) / (dh/dt) = (-C_D A/m rho V^2 / 2) / (-V sin)
        return [1.0 * 0.25 * rho0 * np.exp(-h / H) * y[0] / (2 * sin_e)]

    alts = np.array([300_000.0, 200_000.0, 120_000.0, 80_000.0])
    sol = solve_ivp(rhs, (alts[0], alts[-1]), [30_000.0], method="DOP853", rtol=1e-12, t_eval=alts)
    got = np.asarray(ap.allen_eggers_speed(planet, vehicle, entry, alts))
    np.testing.assert_allclose(got, sol.y[0], rtol=1e-10)
    # and for this steep ballistic entry it is close to the exact solution (gravity small)
    ex = jaxentry.solve_exact(planet, vehicle, entry, altitudes=alts)
    np.testing.assert_allclose(got, np.asarray(ex.speed), rtol=1e-2)
    assert np.asarray(ex.speed)[-1] < 0.9 * 30_000.0  # and drag really acted


def test_closed_forms_jit_and_grad():
    planet, vehicle, entry = paper.case(2)[:3]

    def f(gamma):
        e = EntryState(entry.altitude, entry.speed, gamma)
        return ap.cos_theta_24(planet, vehicle, e, ALTS)[-1]

    g0 = float(entry.flight_path_angle)
    g = float(jax.jit(jax.grad(f))(g0))
    fd = (float(f(g0 + 1e-6)) - float(f(g0 - 1e-6))) / 2e-6
    assert abs(g - fd) < 1e-6 * abs(fd)


def test_bad_order():
    planet, vehicle, entry = paper.case(1)[:3]
    with pytest.raises(ValueError, match="order"):
        ap.speed_series(planet, vehicle, entry, ALTS, order=3)
