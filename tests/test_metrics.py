"""Trajectory metrics against independent references.

* an independent scipy ``solve_ivp`` (DOP853, rtol 1e-12) of the dimensional planar
  equations, written here from scratch, with peaks refined by Brent's method on its dense
  output (peaks, their altitudes and times, heat load, downrange, time of flight);
* the Allen-Eggers closed forms for a steep ballistic entry;
* Keplerian apsides against the vis-viva equation;
* skip-out, skip-and-re-entry and capture classification.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import jaxentry as je
from jaxentry import aero

EARTH = je.planets.EARTH
G0 = 9.80665


def _lifting(lift=0.3, beta=100.0):
    return je.Vehicle.from_ballistic_coefficient(beta, aero.Constant(lift, 1.0), nose_radius=0.5)


def _reference(planet, am, cl, cd, rn, h0, v0, g0_deg, t_end=3000.0):
    """Independent dimensional solve: returns the dense solution and helper functions."""
    R, mu = float(planet.radius), float(planet.mu)
    rho0, H = float(planet.atmosphere.rho0), float(planet.atmosphere.scale_height)
    k = float(planet.sutton_graves)

    def rho(h):
        return rho0 * np.exp(-h / H)

    def rhs(t, s):
        h, v, g, x, q = s
        r = R + h
        d = rho(h)
        grav = mu / r**2
        dh = v * np.sin(g)
        dv = -0.5 * d * v**2 * am * cd - grav * np.sin(g)
        dg = (0.5 * d * v**2 * am * cl - grav * np.cos(g) + v**2 * np.cos(g) / r) / v
        dx = v * np.cos(g) * R / r
        dq = k * np.sqrt(d / rn) * v**3
        return [dh, dv, dg, dx, dq]

    def ground(t, s):
        return s[0]

    ground.terminal, ground.direction = True, -1
    sol = solve_ivp(
        rhs,
        (0.0, t_end),
        [h0, v0, math.radians(g0_deg), 0.0, 0.0],
        method="DOP853",
        rtol=1e-12,
        atol=1e-9,
        dense_output=True,
        events=ground,
    )

    def load(t):
        h, v = sol.sol(t)[:2]
        return 0.5 * rho(h) * v**2 * am * math.hypot(cl, cd) / G0

    def qdot(t):
        h, v = sol.sol(t)[:2]
        return k * np.sqrt(rho(h) / rn) * v**3

    def peak(f):
        ts = np.linspace(0.0, sol.t[-1], 20001)
        i = int(np.argmax([f(t) for t in ts]))
        dt = ts[1] - ts[0]

        def df(t):
            return (f(t + 1e-4) - f(t - 1e-4)) / 2e-4

        t_pk = brentq(df, ts[i - 1] - dt, ts[i + 1] + dt, xtol=1e-12)
        return t_pk, f(t_pk)

    return sol, load, qdot, peak


@pytest.fixture(scope="module")
def lifting_case():
    v = _lifting()
    e = je.EntryState.from_degrees(120e3, 7500.0, -8.0)
    return v, e, je.metrics(EARTH, v, e)


def test_metrics_match_independent_scipy_solve(lifting_case):
    v, e, m = lifting_case
    am = float(v.area_over_mass)
    sol, load, qdot, peak = _reference(EARTH, am, 0.3, 1.0, 0.5, 120e3, 7500.0, -8.0)
    assert int(m.status) == je.Status.HIT_FLOOR and bool(m.complete)
    t_n, n_pk = peak(load)
    t_q, q_pk = peak(qdot)
    np.testing.assert_allclose(float(m.peak_load_factor), n_pk, rtol=1e-8)
    np.testing.assert_allclose(float(m.peak_load_time), t_n, rtol=1e-6)
    np.testing.assert_allclose(float(m.peak_load_altitude), sol.sol(t_n)[0], rtol=1e-6)
    np.testing.assert_allclose(float(m.peak_load_speed), sol.sol(t_n)[1], rtol=1e-7)
    np.testing.assert_allclose(float(m.peak_heat_rate), q_pk, rtol=1e-8)
    np.testing.assert_allclose(float(m.peak_heat_rate_time), t_q, rtol=1e-6)
    # heat load, downrange and time of flight at the ground
    np.testing.assert_allclose(float(m.heat_load), sol.y[4, -1], rtol=1e-7)
    np.testing.assert_allclose(float(m.downrange), sol.y[3, -1], rtol=1e-7)
    np.testing.assert_allclose(float(m.time_of_flight), sol.t[-1], rtol=1e-7)
    assert abs(float(m.min_altitude)) < 1e-3
    assert int(m.outcome) == je.Outcome.CAPTURED


def test_peak_is_a_stationary_point_not_a_grid_value(lifting_case):
    """The reported peak is the true maximum: load just before/after it is lower."""
    v, e, m = lifting_case
    am = float(v.area_over_mass)
    sol, load, _, _ = _reference(EARTH, am, 0.3, 1.0, 0.5, 120e3, 7500.0, -8.0)
    t = float(m.peak_load_time)
    for dt in (1e-2, 1e-1, 1.0):
        assert load(t - dt) < float(m.peak_load_factor)
        assert load(t + dt) < float(m.peak_load_factor)


@pytest.fixture(scope="module")
def ballistic_batch():
    """One vmapped solve: a steep ballistic entry (no nose radius) and a NaN entry speed."""
    veh = je.Vehicle.from_ballistic_coefficient(300.0, aero.Constant(0.0, 1.0))
    e = je.EntryState(
        jnp.array([150e3, 150e3]), jnp.array([11000.0, jnp.nan]), jnp.deg2rad(-60.0) * jnp.ones(2)
    )
    return jax.vmap(lambda ee: je.metrics(EARTH, veh, ee))(e)


@pytest.mark.slow
def test_allen_eggers_steep_ballistic_entry(ballistic_batch):
    """n_max = V_e^2 sin|gamma_e| / (2 e H g0) at V = V_e e^(-1/2), gravity neglected."""
    v_e, gam, H = 11000.0, 60.0, 7200.0
    m = jax.tree.map(lambda x: x[0], ballistic_batch)
    assert int(m.status) == je.Status.HIT_FLOOR
    n_ae = v_e**2 * math.sin(math.radians(gam)) / (2 * math.e * H * G0)
    v_ae = v_e * math.exp(-0.5)
    # gravity adds about (g sin(gamma) / deceleration) ~ 1 % at these numbers
    np.testing.assert_allclose(float(m.peak_load_factor), n_ae, rtol=0.02)
    np.testing.assert_allclose(float(m.peak_load_speed), v_ae, rtol=0.01)
    # Allen-Eggers' altitude of peak deceleration: rho = beta sin|gamma| / H
    beta = 300.0
    rho_pk = beta * math.sin(math.radians(gam)) / H
    h_ae = H * math.log(float(EARTH.atmosphere.rho0) / rho_pk)
    assert abs(float(m.peak_load_altitude) - h_ae) < 0.02 * H
    # no nose radius: heating is NaN (documented), the rest is finite
    assert np.isnan(float(m.peak_heat_rate)) and np.isnan(float(m.heat_load))
    assert np.isfinite(float(m.downrange))


def test_keplerian_apsides_vis_viva():
    h, v, g = 120e3, 7800.0, math.radians(2.0)
    hp, ha, en = je.keplerian_apsides(EARTH, h, v, g)
    R, mu = float(EARTH.radius), float(EARTH.mu)
    ra, rp = float(ha) + R, float(hp) + R
    a = (ra + rp) / 2
    r = R + h
    np.testing.assert_allclose(v**2, mu * (2 / r - 1 / a), rtol=1e-12)
    np.testing.assert_allclose(float(en), -mu / (2 * a), rtol=1e-12)
    # angular momentum at apoapsis equals that at the state
    va = math.sqrt(mu * (2 / ra - 1 / a))
    np.testing.assert_allclose(ra * va, r * v * math.cos(g), rtol=1e-10)
    _, ha_hyp, en_hyp = je.keplerian_apsides(EARTH, h, 12000.0, g)
    assert float(en_hyp) > 0 and np.isinf(float(ha_hyp))


def test_skip_outcomes():
    """Escape, skip and re-entry, and capture are told apart."""
    veh = _lifting(lift=0.4)
    # hyperbolic and shallow: leaves on an unbound orbit
    m = je.metrics(EARTH, veh, je.EntryState.from_degrees(120e3, 11500.0, -3.0))
    assert int(m.outcome) == je.Outcome.ESCAPED and int(m.status) == je.Status.SKIPPED_OUT
    assert int(m.n_skips) == 1 and np.isinf(float(m.exit_apoapsis_altitude))
    # super-circular but bound, shallow, lift up: climbs out on an elliptic orbit
    e = je.EntryState.from_degrees(120e3, 8500.0, -2.5)
    m = je.metrics(EARTH, veh, e)
    assert int(m.outcome) == je.Outcome.SKIP_REENTRY and int(m.status) == je.Status.SKIPPED_OUT
    assert float(m.capture_margin) > 0 and float(m.exit_apoapsis_altitude) > 120e3
    assert float(m.exit_energy) < 0
    # the same flight followed above the interface: it peaks there, falls back, re-enters
    m2 = je.metrics(EARTH, veh, e, exit_altitude=2000e3)
    assert int(m2.outcome) == je.Outcome.SKIP_REENTRY and int(m2.status) == je.Status.HIT_FLOOR
    assert int(m2.n_skips) >= 1
    # its apex is the exit orbit's Keplerian apoapsis, up to the lift and drag above 120 km
    # (about 0.2 m/s of speed change while climbing out, a few km of apoapsis)
    np.testing.assert_allclose(float(m2.capture_margin), float(m.capture_margin), rtol=1e-2)
    # steeper: captured, never climbs above the interface
    m3 = je.metrics(EARTH, veh, je.EntryState.from_degrees(120e3, 8500.0, -4.5))
    assert int(m3.outcome) == je.Outcome.CAPTURED and float(m3.capture_margin) < 0


@pytest.mark.slow
def test_invalid_and_nonfinite_inputs_get_a_status(ballistic_batch):
    m = ballistic_batch
    assert int(m.status[1]) == je.Status.INVALID_INPUT
    assert int(m.outcome[1]) == je.Outcome.FAILED and np.isnan(float(m.peak_load_factor[1]))
    assert int(m.status[0]) == je.Status.HIT_FLOOR and np.isfinite(float(m.peak_load_factor[0]))
    veh = _lifting()
    with pytest.raises(ValueError, match="entry.speed"):
        je.metrics(EARTH, veh, je.EntryState(120e3, -1.0, -0.1))
    with pytest.raises(ValueError, match="max_events"):
        je.metrics(EARTH, veh, je.EntryState(120e3, 7000.0, -0.1), max_events=0)


def test_load_factor_and_heat_rate_helpers():
    veh = _lifting()
    n = je.load_factor(EARTH, veh, 1e-4, 7000.0, 0.3, 1.0)
    ref = 0.5 * 1e-4 * 7000.0**2 * float(veh.area_over_mass) * math.hypot(0.3, 1.0) / G0
    np.testing.assert_allclose(float(n), ref, rtol=1e-14)
    q = je.heat_rate(EARTH, veh, 1e-4, 7000.0)
    np.testing.assert_allclose(float(q), 1.7415e-4 * math.sqrt(1e-4 / 0.5) * 7000.0**3, rtol=1e-14)
    with pytest.raises(ValueError, match="nose_radius"):
        je.heat_rate(EARTH, je.Vehicle(0.01, aero.Constant(0.0, 1.0)), 1e-4, 7000.0)


@pytest.mark.slow
def test_peak_load_gradient_matches_finite_differences():
    """d(peak load)/d(entry angle), reverse mode through the event-terminated solve."""

    def peak(gam_deg):
        e = je.EntryState.from_degrees(120e3, 7500.0, gam_deg)
        return je.metrics(EARTH, _lifting(), e).peak_load_factor

    g = float(jax.grad(peak)(-8.0))
    h = 1e-4
    fd = (float(peak(-8.0 + h)) - float(peak(-8.0 - h))) / (2 * h)
    np.testing.assert_allclose(g, fd, rtol=1e-5)
