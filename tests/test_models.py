"""Atmospheres, aero models, planets and vehicles against closed forms."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxentry as je
from jaxentry.aero import FlightCondition


def _cond(speed=7000.0, density=1e-4, altitude=60e3, ve=7500.0, rhoe=1e-6, time=0.0):
    f = jnp.asarray
    return FlightCondition(
        f(speed), f(density), f(altitude), f(ve), f(rhoe), f(time), f(-0.1), f(7900.0), f(6.4e6)
    )


def test_exponential_density_and_scale_height():
    atm = je.atmosphere.Exponential(1.225, 7200.0)
    h = jnp.array([0.0, 10e3, 80e3])
    np.testing.assert_allclose(atm.density(h), 1.225 * np.exp(-np.asarray(h) / 7200), rtol=1e-14)
    np.testing.assert_allclose(atm.local_scale_height(h), 7200.0, rtol=1e-12)


def test_tabulated_reproduces_an_exponential_and_is_smooth():
    exp = je.atmosphere.Exponential(1.225, 7200.0)
    grid = np.linspace(0, 150e3, 16)
    tab = je.atmosphere.Tabulated(grid, exp.density(grid))
    h = jnp.linspace(-5e3, 160e3, 301)  # inside and outside the table
    np.testing.assert_allclose(tab.density(h), exp.density(h), rtol=1e-10)
    np.testing.assert_allclose(tab.local_scale_height(h), 7200.0, rtol=1e-8)


def test_tabulated_spline_interpolates_nodes_and_has_continuous_slope():
    grid = np.array([0.0, 20e3, 45e3, 70e3, 100e3])
    rho = np.array([1.2, 0.09, 2e-3, 8e-5, 5e-7])
    tab = je.atmosphere.Tabulated(grid, rho)
    np.testing.assert_allclose(tab.density(grid), rho, rtol=1e-12)
    dlog = jax.vmap(jax.grad(lambda h: jnp.log(tab.density(h))))
    for node in grid[1:-1]:
        left, right = dlog(jnp.array([node - 1e-3, node + 1e-3]))
        assert abs(left - right) < 1e-6 * abs(left)


def test_polynomial_matches_the_explicit_formula():
    c = np.array([[0.1, 0.5, 0.25], [2.0, 0.0, 0.0], [-3.0, 1.0, 0.0]])
    poly = je.aero.Polynomial(c, drag=[0.3, 0.1], density_scale=1e-5, speed_scale=100.0)
    cond = _cond()
    x = (1e-4 - 1e-6) / 1e-5
    y = (7000.0 - 7500.0) / 100.0
    expect = sum(c[i, j] * x**i * y**j for i in range(3) for j in range(3))
    cl, cd = poly(cond)
    np.testing.assert_allclose(cl, expect, rtol=1e-13)
    np.testing.assert_allclose(cd, 0.3 + 0.1 * x, rtol=1e-13)


def test_parabolic_polar_and_constant():
    polar = je.aero.ParabolicPolar(je.aero.Constant(0.3, 9.0), 0.4, 0.6)
    cl, cd = polar(_cond())
    assert float(cl) == pytest.approx(0.3) and float(cd) == pytest.approx(0.4 + 0.6 * 0.09)
    assert float(polar.reference_drag()) == pytest.approx(0.4)


def test_tabulated_aero_and_callable():
    tab = je.aero.Tabulated([1000.0, 4000.0, 8000.0], [0.1, 0.3, 0.2], [1.0, 1.2, 1.1])
    cl, cd = tab(_cond(speed=4000.0))
    assert float(cl) == pytest.approx(0.3) and float(cd) == pytest.approx(1.2)
    cl, _ = tab(_cond(speed=20000.0))  # held beyond the table
    assert float(cl) == pytest.approx(0.2)
    g = jax.grad(lambda v: tab(_cond(speed=v))[0])
    assert abs(float(g(4000.0 - 1e-6)) - float(g(4000.0 + 1e-6))) < 1e-9  # C1

    def fn(cond, p):
        return p["a"] * cond.speed / cond.circular_speed, p["b"]

    model = je.aero.FromCallable(fn, {"a": jnp.asarray(0.2), "b": jnp.asarray(1.5)})
    cl, cd = model(_cond())
    assert float(cl) == pytest.approx(0.2 * 7000 / 7900) and float(cd) == 1.5
    grad = jax.grad(lambda m: m(_cond())[0])(model)
    assert float(grad.params["a"]) == pytest.approx(7000 / 7900)


def test_vehicle_ballistic_coefficient_round_trip():
    aero = je.aero.Constant(0.0, 1.5)
    v = je.Vehicle.from_ballistic_coefficient(100.0, aero, nose_radius=0.5)
    assert float(v.area_over_mass) == pytest.approx(1 / 150.0)
    assert float(v.ballistic_coefficient()) == pytest.approx(100.0)
    with pytest.raises(ValueError, match="drag_coefficient must be given"):
        je.Vehicle.from_ballistic_coefficient(100.0, je.aero.FromCallable(lambda c, p: (0.0, 1.0)))


@pytest.mark.parametrize("name", ["EARTH_1963", "EARTH", "MARS", "VENUS", "TITAN"])
def test_planet_presets_are_sane(name):
    p = getattr(je.planets, name)
    g0 = float(p.mu / p.radius**2)
    expected = {"EARTH_1963": 32.174, "EARTH": 9.82, "MARS": 3.73, "VENUS": 8.87, "TITAN": 1.35}
    assert g0 == pytest.approx(expected[name], rel=0.01)
    assert float(p.time_scale) == pytest.approx(float(p.radius / p.circular_speed))
    assert float(p.gravity(0.0)) == pytest.approx(g0)


def test_entry_state_degrees():
    e = je.EntryState.from_degrees(1.0, 2.0, -5.0)
    assert float(e.flight_path_angle) == pytest.approx(-np.deg2rad(5.0))
    assert float(e.flight_path_angle_deg) == pytest.approx(-5.0)


def test_status_messages_and_summary():
    assert je.status_message(0) == je.Status.REACHED.message
    assert je.status_message(np.array([1, 2])) == [
        je.Status.SKIPPED_OUT.message,
        je.Status.HIT_FLOOR.message,
    ]
