"""EntryState3D.from_b_plane: the interface state of an arrival given by its excess-velocity
vector and B-plane aim point, checked by inverting it with the textbook relations (the
Laplace-Runge-Lenz vector, Vallado's B-plane algorithm), against from_hyperbolic, and by a
scipy two-body integration through periapsis."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import jaxentry as je

MARS = je.planets.MARS


def _b_plane_of(mu, r, v):
    """(v_infinity vector, B.T, B.R) of the hyperbola through (r, v): Vallado, Fundamentals
    of Astrodynamics, the B-plane algorithm (written from it, not from jaxentry's code)."""
    h = np.cross(r, v)
    e_vec = np.cross(v, h) / mu - r / np.linalg.norm(r)
    e = np.linalg.norm(e_vec)
    v_inf = np.sqrt(v @ v - 2 * mu / np.linalg.norm(r))
    p_hat, h_hat = e_vec / e, h / np.linalg.norm(h)
    s_hat = p_hat / e + np.sqrt(1 - 1 / e**2) * np.cross(h_hat, p_hat)
    b = mu / v_inf**2 * np.sqrt(e**2 - 1)
    b_vec = b * np.cross(s_hat, h_hat)
    t_hat = np.cross(s_hat, [0.0, 0.0, 1.0])
    t_hat /= np.linalg.norm(t_hat)
    r_hat = np.cross(s_hat, t_hat)
    return v_inf * s_hat, b_vec @ t_hat, b_vec @ r_hat


CASES = [  # v_infinity [m/s] (inertial, equatorial frame), B.T, B.R [m], time [s]
    (np.array([-2500.0, 1200.0, -400.0]), 4200e3, -1500e3, 0.0),
    (np.array([1800.0, 2900.0, 1500.0]), -3000e3, 2500e3, 5000.0),
    (np.array([-500.0, -3500.0, 900.0]), 1000e3, 4000e3, 123.0),
]


@pytest.mark.parametrize("v_inf, bt, br, t", CASES)
def test_the_interface_state_has_the_aim_point_it_was_given(v_inf, bt, br, t):
    e = je.EntryState3D.from_b_plane(MARS, v_inf, bt, br, 125e3, time=t)
    assert float(e.altitude) == pytest.approx(125e3, rel=1e-12)
    assert float(e.flight_path_angle) < 0  # inbound
    r, v = (np.asarray(x) for x in e.to_inertial(MARS, t))
    v_back, bt_back, br_back = _b_plane_of(float(MARS.mu), r, v)
    np.testing.assert_allclose(v_back, v_inf, rtol=1e-10, atol=1e-7)
    assert bt_back == pytest.approx(bt, rel=1e-10)
    assert br_back == pytest.approx(br, rel=1e-10)


def test_it_agrees_with_from_hyperbolic_in_speed_and_angle_on_a_still_planet():
    """Same excess speed and periapsis (from |B|): the inertial speed and flight-path angle
    at the interface are those of from_hyperbolic (a non-rotating Mars: planet-relative is
    inertial)."""
    import equinox as eqx

    still = eqx.tree_at(lambda p: p.rotation_rate, MARS, 0.0)
    mu = float(MARS.mu)
    for v_inf, bt, br, _ in CASES:
        s = np.linalg.norm(v_inf)
        a = mu / s**2
        rp = a * (np.sqrt(1 + (np.hypot(bt, br) / a) ** 2) - 1)
        e1 = je.EntryState3D.from_b_plane(still, v_inf, bt, br, 125e3)
        e2 = je.EntryState3D.from_hyperbolic(still, s, rp - float(MARS.radius), 125e3)
        assert float(e1.speed) == pytest.approx(float(e2.speed), rel=1e-12)
        assert float(e1.flight_path_angle) == pytest.approx(float(e2.flight_path_angle), rel=1e-10)


def test_two_body_flight_from_the_interface_reaches_the_predicted_periapsis():
    v_inf, bt, br, t = CASES[0]
    mu = float(MARS.mu)
    e = je.EntryState3D.from_b_plane(MARS, v_inf, bt, br, 125e3, time=t)
    r0, v0 = (np.asarray(x) for x in e.to_inertial(MARS, t))

    def f(_, y):
        r = y[:3]
        return np.concatenate([y[3:], -mu * r / np.linalg.norm(r) ** 3])

    sol = solve_ivp(f, (0.0, 1200.0), np.concatenate([r0, v0]), method="DOP853",
                    rtol=1e-12, atol=1e-6, dense_output=True)  # fmt: skip
    ts = np.linspace(0.0, 1200.0, 24001)
    radius = np.linalg.norm(sol.sol(ts)[:3], axis=0)
    s = np.linalg.norm(v_inf)
    a = mu / s**2
    rp = a * (np.sqrt(1 + (np.hypot(bt, br) / a) ** 2) - 1)
    assert radius.min() == pytest.approx(rp, rel=1e-7)
    assert radius.argmin() not in (0, ts.size - 1)  # periapsis passed inside the window


def test_bad_b_plane_arguments_are_refused_naming_them():
    v = np.array([-2500.0, 1200.0, -400.0])
    with pytest.raises(ValueError, match="last axis of 3"):
        je.EntryState3D.from_b_plane(MARS, v[:2], 4e6, 0.0, 125e3)
    with pytest.raises(ValueError, match="spin axis"):
        je.EntryState3D.from_b_plane(MARS, np.array([0.0, 0.0, -3000.0]), 4e6, 0.0, 125e3)
    with pytest.raises(ValueError, match="non-zero"):
        je.EntryState3D.from_b_plane(MARS, np.zeros(3), 4e6, 0.0, 125e3)
    with pytest.raises(ValueError, match="must be > 0"):
        je.EntryState3D.from_b_plane(MARS, v, 0.0, 0.0, 125e3)
    with pytest.raises(ValueError, match="never enters"):
        je.EntryState3D.from_b_plane(MARS, v, 40e6, 0.0, 125e3)


def test_flown_backwards_the_arrival_comes_from_its_asymptote_through_its_aim_point():
    """Two-body flight backwards from the interface to 3,000 Mars radii: the velocity
    turns into v_infinity and the position's offset from the asymptote through the
    planet's centre is the B vector (T, R axes of the B-plane), to O(a / r)."""
    v_inf, bt, br, t = CASES[1]
    mu, radius = float(MARS.mu), float(MARS.radius)
    e = je.EntryState3D.from_b_plane(MARS, v_inf, bt, br, 125e3, time=t)
    r0, v0 = (np.asarray(x) for x in e.to_inertial(MARS, t))

    def f(_, y):
        r = y[:3]
        return np.concatenate([y[3:], -mu * r / np.linalg.norm(r) ** 3])

    def far(_, y):
        return np.linalg.norm(y[:3]) - 3000 * radius

    far.terminal = True
    sol = solve_ivp(f, (0.0, -1e9), np.concatenate([r0, v0]), method="DOP853", rtol=1e-12,
                    atol=1e-3, events=far)  # fmt: skip
    r, v = sol.y[:3, -1], sol.y[3:, -1]
    s_hat = v_inf / np.linalg.norm(v_inf)
    t_hat = np.cross(s_hat, [0.0, 0.0, 1.0])
    t_hat /= np.linalg.norm(t_hat)
    r_hat = np.cross(s_hat, t_hat)
    a = mu / (v_inf @ v_inf)
    scale = a / np.linalg.norm(r)  # the size of the hyperbola's departure from its asymptote
    np.testing.assert_allclose(v, v_inf, rtol=0, atol=1.5 * scale * np.linalg.norm(v_inf))
    offset = r - (r @ s_hat) * s_hat
    np.testing.assert_allclose([offset @ t_hat, offset @ r_hat], [bt, br],
                               atol=1.5 * scale * np.hypot(bt, br))  # fmt: skip
