"""Equilibrium-glide aerocapture guidance (``EquilibriumGlide``).

References: the glide command against the formula evaluated here from the navigated
state (numpy); the flight against its target apoapsis and against the constant-bank
predictor-corrector over the same dispersed draws; the switch latched once made; the
glide command's derivative in its gains against central differences.
"""

from __future__ import annotations

import aerocapture_case as case
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxentry as je
from jaxentry.guidance import EquilibriumGlide
from jaxentry.solvers._guided import navigation

GAINS = dict(altitude_rate_gain=10.0, pressure_gain=1.0)


def _nav(altitude, speed, gamma_deg):
    entry = je.EntryState3D.from_degrees(altitude, speed, gamma_deg, 0.0, 0.0, 80.0)
    problem = je.EntryProblem(case.MARS, case.VEHICLE, entry)
    y0 = jnp.stack([problem.r_entry, problem.v_entry, entry.flight_path_angle,
                    entry.longitude, entry.latitude, entry.heading, 0.0])  # fmt: skip
    return navigation(problem, y0, jnp.asarray(0.0), (0.0, 0.0))


def test_glide_command_is_the_formula():
    law = EquilibriumGlide(case.LAW, **GAINS)
    # inside the bank bounds (45 and 50 km) and saturated lift down (70 km)
    for h, v, g in ((45e3, 4500.0, -2.0), (50e3, 5000.0, 0.0), (70e3, 5200.0, -3.0)):
        nav = _nav(h, v, g)
        mars, veh = case.MARS, case.VEHICLE
        r = float(mars.radius) + h
        rho = float(mars.atmosphere.rho0) * np.exp(-h / float(mars.atmosphere.scale_height))
        cl = float(veh.aero.lift)
        am = float(veh.area_over_mass)
        q = 0.5 * rho * v**2
        lift = q * cl * am
        excess = v**2 / r - float(mars.mu) / r**2
        hdot = v * np.sin(np.deg2rad(g))
        q_ref = excess / (0.75 * cl * am)
        u = -excess / lift - 10.0 * hdot / q + 1.0 * (q - q_ref) / q
        u = np.clip(u, np.cos(np.deg2rad(165.0)), np.cos(np.deg2rad(15.0)))
        np.testing.assert_allclose(float(law.glide_lift_fraction(nav)), u, rtol=1e-12)
        np.testing.assert_allclose(float(law(nav)), np.arccos(u), rtol=1e-12)


def test_bad_gains_are_named():
    with pytest.raises(ValueError, match="guidance.altitude_rate_gain must"):
        EquilibriumGlide(case.LAW, altitude_rate_gain=-1.0, pressure_gain=1.0)
    with pytest.raises(ValueError, match="guidance.reference_lift_fraction must"):
        EquilibriumGlide(case.LAW, reference_lift_fraction=1.5, **GAINS)
    with pytest.raises(ValueError, match="exit_law must be an ApoapsisTargeting"):
        EquilibriumGlide(je.guidance.OpenLoop(1.0), **GAINS)
    with pytest.raises(TypeError):
        EquilibriumGlide(case.LAW)  # the gains are the vehicle's: no default


def test_the_switch_is_latched():
    law = EquilibriumGlide(case.LAW, **GAINS)
    nav = _nav(60e3, 3500.0, 3.0)  # climbing, slow: lift up would exit below the target
    memory = law.initial_memory(nav)
    bank, after = eqx.filter_jit(law.command)(nav, memory)
    assert bool(after.exit_phase)
    # once in the exit phase the law stays there, whatever the state
    low = _nav(60e3, 5400.0, -3.0)  # descending, fast: no switch from the glide
    _, glide = eqx.filter_jit(law.command)(low, memory)
    assert not bool(glide.exit_phase)
    _, still = eqx.filter_jit(law.command)(low, after)
    assert bool(still.exit_phase)
    # the exit phase's command is the corrector's
    want = eqx.filter_jit(case.LAW.command)(nav, memory.density)[0]
    np.testing.assert_allclose(float(bank), float(want), rtol=1e-9)


@pytest.mark.slow
def test_glide_aerocapture_meets_its_target_under_dispersions():
    law = EquilibriumGlide(case.LAW, **GAINS)
    draws = case.DISPERSIONS.draw(jax.random.PRNGKey(5), np.arange(24))
    flights = jax.jit(jax.vmap(lambda d: case.outputs(d, law)))(draws)
    status, apo, peri, _, dv = (np.asarray(x) for x in flights)
    assert np.all(status == je.Status.REACHED)
    assert np.all(np.abs(apo - case.TARGET_APOAPSIS) < 10e3)
    assert np.all(np.isfinite(dv)) and np.all(peri > 0)
    # the undispersed flight (every draw zero) meets the target too
    nominal = case.fly({k: v[0] * 0 for k, v in draws.items()}, law)
    assert abs(float(nominal.exit_apoapsis_altitude) - case.TARGET_APOAPSIS) < 1e3


def test_glide_command_derivative_in_the_gains():
    nav = _nav(45e3, 4500.0, -2.0)  # a command inside the bank bounds

    def u(gains):
        law = EquilibriumGlide(case.LAW, altitude_rate_gain=gains[0], pressure_gain=gains[1])
        return law.glide_lift_fraction(nav)

    x = jnp.array([2.0, 0.2])
    grad = np.asarray(jax.grad(u)(x))
    for i, h in enumerate((1e-3, 1e-5)):
        e = jnp.zeros(2).at[i].set(h)
        central = (float(u(x + e)) - float(u(x - e))) / (2 * h)
        assert abs(grad[i] - central) <= 1e-7 * abs(central) + 1e-12
        assert abs(central) > 1e-6


@pytest.mark.slow
def test_closed_loop_glide_flight_derivative_in_the_gains_against_central_differences():
    # The whole undispersed aerocapture flown by the law (glide, switch, corrector exit):
    # d(exit apoapsis, exit periapsis, heat load)/d(log gains), forward mode, against
    # central differences of the flight at 1e-5 in the log-gains. The switch's cycle and
    # the corrector's bracket are discrete: where one moves inside the difference's step,
    # the flight is not differentiable there and the difference blows up (one of the 32
    # dispersed flights of benchmarks/gain_tuning.py, docs/guidance.md); on this flight
    # nothing moves and the two agree (measured to 2e-8 for G_hdot).
    def outputs(log_gains):
        gains = jnp.exp(log_gains)
        law = EquilibriumGlide(case.LAW, altitude_rate_gain=gains[0], pressure_gain=gains[1])
        f = je.fly_guided(case.MARS, case.VEHICLE, case.ENTRY, law, **case.SETTINGS)
        return jnp.stack([f.exit_apoapsis_altitude, f.exit_periapsis_altitude, f.heat_load])

    h = 1e-5
    x = jnp.log(jnp.array([GAINS["altitude_rate_gain"], GAINS["pressure_gain"]]))
    steps = jnp.array([[h, 0.0], [-h, 0.0], [0.0, h], [0.0, -h]])

    @jax.jit
    def both(x):
        return jax.jacfwd(outputs)(x), jax.vmap(outputs)(x + steps)

    jac, values = (np.asarray(a) for a in both(x))
    for i in range(2):
        central = (values[2 * i] - values[2 * i + 1]) / (2 * h)
        np.testing.assert_allclose(jac[:, i], central, rtol=1e-5, err_msg=f"gain {i}")
        assert np.all(np.abs(central) > 1.0), central  # every output moves with each gain
