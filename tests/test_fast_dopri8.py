"""The fast kernel's 8th-order pair (``solver=diffrax.Dopri8()``) against references:

* the tableau itself: 8th-order convergence of a fixed-step integration of an ODE with a
  closed-form solution, its dense output against the same solution, the end of the
  dense output against the step's end, and Tsit5's table unchanged;
* ``solve_exact`` and ``metrics`` against the diffrax path running the same solver
  (``diffrax.Dopri8`` in a ``diffeqsolve`` per segment), to 1e-9 relative;
* ``solve_exact`` against the scipy DOP853 reference of ``tests/reference.py``;
* forward- and reverse-mode gradients within 1e-5 of central differences.
"""

from __future__ import annotations

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from central_differences import central
from reference import scipy_entry

import jaxentry as je
from jaxentry import aero
from jaxentry.solvers import _kernel as K

EARTH = je.planets.EARTH
FAST8 = je.SolverOptions(kernel="fast", solver=diffrax.Dopri8(), rtol=1e-11, atol=1e-13)
DIFFRAX8 = FAST8.replace(kernel="diffrax", max_events=32)


def _vehicle(ld, beta):
    return je.Vehicle.from_ballistic_coefficient(beta, aero.Constant(ld, 1.0), nose_radius=0.5)


def _oscillator(t, y):
    # y'' = -y with a slowly growing frequency: y' = (w y1, -w y0), w = 1 + t/4
    w = 1.0 + 0.25 * t
    return jnp.stack([w * y[1], -w * y[0]])


def _exact_oscillator(t):
    phase = t + 0.125 * t**2
    return np.stack([np.cos(phase), -np.sin(phase)])


def _fixed_steps(tab, n):
    h = 2.0 / n
    t, y = 0.0, jnp.array([1.0, 0.0])
    steps = []
    for _ in range(n):
        y1, _, _, ks = K.rk_step(_oscillator, t, y, _oscillator(t, y), h, tab)
        steps.append(K.Step(jnp.asarray(t), jnp.asarray(h), y, ks))
        t, y = t + h, y1
    return y, steps


def test_dopri8_converges_at_8th_order_and_its_dense_output_is_accurate():
    errors = []
    for n in (8, 16, 32):
        y, _ = _fixed_steps(K.DOPRI8, n)
        errors.append(np.max(np.abs(np.asarray(y) - _exact_oscillator(2.0))))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 7.5), orders  # Tsit5 would give ~5
    _, steps = _fixed_steps(K.TSIT5, 16)
    y5, _ = _fixed_steps(K.TSIT5, 32)
    y5_16, _ = _fixed_steps(K.TSIT5, 16)
    err5 = [np.max(np.abs(np.asarray(y) - _exact_oscillator(2.0))) for y in (y5_16, y5)]
    assert 4.5 < np.log2(err5[0] / err5[1]) < 6.0
    # the dense output inside each step, against the closed form
    _, steps = _fixed_steps(K.DOPRI8, 16)
    worst = 0.0
    for s in steps:
        assert K.tableau_of(s.k) is K.DOPRI8
        for theta in (0.2, 0.5, 0.9):
            y = np.asarray(K.interpolate(s, theta))
            worst = max(worst, np.max(np.abs(y - _exact_oscillator(float(s.t0 + theta * s.h)))))
        # the dense output ends at the step's end (diffrax's 20-digit coefficients)
        np.testing.assert_allclose(K.interpolate(s, 1.0), s.y1, atol=1e-12)
        np.testing.assert_array_equal(K.interpolate(s, 0.0), s.y0)
    assert worst < 1e-8, worst
    assert K.tableau_for(diffrax.Dopri8()) is K.DOPRI8
    assert K.tableau_for(diffrax.Tsit5()) is K.TSIT5
    with pytest.raises(ValueError, match="Tsit5 or Dopri8"):
        K.tableau_for(diffrax.Dopri5())


def test_the_options_accept_dopri8_on_the_fast_kernel():
    assert je.SolverOptions(kernel="auto", solver=diffrax.Dopri8()).use_fast_kernel
    assert not je.SolverOptions(kernel="auto", solver=diffrax.Dopri5()).use_fast_kernel
    with pytest.raises(ValueError, match="Tsit5 or Dopri8"):
        je.SolverOptions(kernel="fast", solver=diffrax.Heun())


@pytest.mark.slow
def test_solve_exact_with_dopri8_agrees_with_the_diffrax_path_and_scipy():
    planet, vehicle, entry, alts = je.paper.case(2)
    fast = je.solve_exact(planet, vehicle, entry, altitudes=alts, options=FAST8)
    ref = je.solve_exact(planet, vehicle, entry, altitudes=alts, options=DIFFRAX8)
    np.testing.assert_array_equal(fast.reached, ref.reached)
    assert int(fast.status) == int(ref.status)
    for name in ("speed", "flight_path_angle", "time", "downrange", "heat_integral"):
        np.testing.assert_allclose(getattr(fast, name), getattr(ref, name), rtol=1e-9)
    # and an Earth entry with lift, against scipy's DOP853 at 1e-12
    h0, v0, g0 = 120e3, 7800.0, np.deg2rad(-3.0)
    veh = _vehicle(0.3, 150.0)
    out = np.array([100e3, 80e3, 60e3, 40e3])
    tr = je.solve_exact(EARTH, veh, je.EntryState(h0, v0, g0), altitudes=out, options=FAST8)
    rho0, scale = float(EARTH.atmosphere.rho0), float(EARTH.atmosphere.scale_height)
    sc = scipy_entry(
        radius=float(EARTH.radius),
        mu=float(EARTH.mu),
        density=lambda h: rho0 * np.exp(-h / scale),
        area_over_mass=float(veh.area_over_mass),
        coefficients=lambda *a: (0.3, 1.0),
        altitude=h0,
        speed=v0,
        gamma=g0,
        altitudes=out,
    )
    assert np.all(np.asarray(tr.reached))
    np.testing.assert_allclose(tr.speed, sc[:, 1], rtol=1e-8)
    np.testing.assert_allclose(tr.time, sc[:, 3], rtol=1e-8)


@pytest.mark.slow
def test_metrics_with_dopri8_agree_with_the_diffrax_path():
    # a floor hit, a lifting capture, a lifting skip-out
    h = jnp.array([120e3, 120e3, 120e3])
    v = jnp.array([7800.0, 7800.0, 11000.0])
    g = jnp.deg2rad(jnp.array([-8.0, -1.5, -4.0]))
    ld = jnp.array([0.0, 0.3, 0.4])
    beta = jnp.array([300.0, 100.0, 100.0])

    def run(opts):
        def one(h, v, g, ld, beta):
            return je.metrics(EARTH, _vehicle(ld, beta), je.EntryState(h, v, g), options=opts)

        return jax.vmap(one)(h, v, g, ld, beta)

    fast, ref = run(FAST8), run(DIFFRAX8)
    np.testing.assert_array_equal(fast.status, ref.status)
    assert {int(s) for s in ref.status} >= {je.Status.HIT_FLOOR, je.Status.SKIPPED_OUT}
    for name in ("peak_load_factor", "heat_load", "downrange", "time_of_flight", "final_speed"):
        np.testing.assert_allclose(getattr(fast, name), getattr(ref, name), rtol=1e-9)


def _loss(p, adjoint):
    gamma, ld = p
    e = je.EntryState(jnp.asarray(120e3), jnp.asarray(7800.0), gamma)
    opts = FAST8.replace(adjoint=adjoint, rtol=1e-12, atol=1e-14)
    tr = je.solve_exact(
        EARTH, _vehicle(ld, 100.0), e, altitudes=jnp.array([80e3, 60e3, 40e3]), options=opts
    )
    return jnp.concatenate([tr.speed / 7800.0, tr.flight_path_angle, tr.time / 100.0])


@pytest.mark.slow
def test_dopri8_gradients_match_central_differences():
    p = jnp.array([np.deg2rad(-4.0), 0.3])
    fd = central(lambda q: _loss(q, None), p, [1e-6, 1e-6])
    rev = jax.jacrev(lambda q: _loss(q, None))(p)
    fwd = jax.jacfwd(lambda q: _loss(q, diffrax.ForwardMode()))(p)
    scale = np.abs(np.asarray(fd)).max(axis=1, keepdims=True)
    np.testing.assert_allclose(rev / scale, fd / scale, atol=1e-5)
    np.testing.assert_allclose(fwd / scale, fd / scale, atol=1e-5)
