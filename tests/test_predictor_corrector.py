"""The numerical predictor-corrector (issue 12): aerocapture apoapsis targeting.

The case and its dispersions are ``tests/aerocapture_case.py``'s (Mars). The references:

* the aerocapture end of ``fly_guided`` (``final_speed=None``) against ``je.metrics``'
  adaptive 3-DOF solve at the same constant bank, its exit orbit included;
* the predictor against the flight it predicts: with the truth onboard and the flight's
  own step, the prediction is that flight;
* the campaign: the exit apoapsis within 10 km of the target in at least 99.5 % of the
  dispersed runs, and ten times closer than open-loop flight of the nominal bank;
* the command's implicit-function derivative, forward and reverse, against central
  differences of the converged corrector.
"""

from __future__ import annotations

import dataclasses

import aerocapture_case as case
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxentry as je
from jaxentry.guidance import ApoapsisTargeting, OpenLoop, RangeTargeting
from jaxentry.solvers._guided import navigation

BANK = float(np.deg2rad(100.0))


def test_bad_input_is_named_before_compiling():
    with pytest.raises(ValueError, match="target_apoapsis_altitude"):
        ApoapsisTargeting(case.MARS, case.VEHICLE, -1.0, exit_altitude=125e3)
    with pytest.raises(ValueError, match="exit_altitude"):
        ApoapsisTargeting(case.MARS, case.VEHICLE, 2e6, exit_altitude=np.nan)
    with pytest.raises(ValueError, match="min_bank and max_bank"):
        ApoapsisTargeting(case.MARS, case.VEHICLE, 2e6, exit_altitude=125e3,
                          min_bank=2.0, max_bank=1.0)  # fmt: skip
    statics = [({"iterations": 0}, "iterations"), ({"step": -1.0}, "step"),
               ({"profile_nodes": 1}, "profile_nodes"), ({"horizon": 0}, "horizon")]  # fmt: skip
    for kw, word in statics:
        with pytest.raises(ValueError, match=word):
            ApoapsisTargeting(case.MARS, case.VEHICLE, 2e6, exit_altitude=125e3, **kw)
    with pytest.raises(ValueError, match="final_speed"):
        RangeTargeting(case.MARS, case.VEHICLE, 0.0)
    with pytest.raises(ValueError, match="final_speed"):
        je.fly_guided(case.MARS, case.VEHICLE, case.ENTRY, OpenLoop(BANK), final_speed=-1.0)


@pytest.mark.slow
def test_aerocapture_end_is_the_adaptive_3dof_exit():
    flight = je.fly_guided(case.MARS, case.VEHICLE, case.ENTRY, OpenLoop(BANK), **case.SETTINGS)
    assert int(flight.status) == je.Status.REACHED
    m = je.metrics(case.MARS, case.VEHICLE, case.ENTRY, bank=BANK, rtol=1e-11, atol=1e-13)
    assert int(m.status) == je.Status.SKIPPED_OUT
    # the end is root-found on the entry altitude, at the adaptive solve's exit time
    assert abs(float(flight.final_altitude) - 125e3) < 1e-6
    assert abs(float(flight.final_time) - float(m.time_of_flight)) < 0.05
    assert abs(float(flight.final_speed) - float(m.final_speed)) < 0.05
    # the exit orbit (inertial, Keplerian) of the 2 s RK4 flight and of the adaptive solve,
    # and the heat load
    assert abs(float(flight.heat_load) / float(m.heat_load) - 1) < 1e-5
    for name in ("exit_apoapsis_altitude", "exit_periapsis_altitude"):
        got, want = float(getattr(flight, name)), float(getattr(m, name))
        assert abs(got - want) < 100.0, (name, got, want)  # m
    assert 500e3 < float(flight.exit_apoapsis_altitude) < 20_000e3


@pytest.mark.slow
def test_the_prediction_is_the_flight_it_predicts():
    # the truth onboard, no estimate, the flight's own step (2 s): the same RK4 steps
    law = ApoapsisTargeting(case.MARS, case.VEHICLE, case.TARGET_APOAPSIS,
                            exit_altitude=125e3, step=2.0, estimate=False)  # fmt: skip
    problem = je.EntryProblem(case.MARS, case.VEHICLE, case.ENTRY)
    e = case.ENTRY
    y0 = jnp.stack([problem.r_entry, problem.v_entry, e.flight_path_angle, e.longitude,
                    e.latitude, e.heading, 0.0])  # fmt: skip
    nav = navigation(problem, y0, jnp.asarray(0.0), (0.0, 0.0))
    banks = jnp.deg2rad(jnp.array([95.0, 100.0, 105.0]))
    predicted = jax.jit(jax.vmap(lambda b: law.predict(nav, b)))(banks)
    for i, bank in enumerate(np.asarray(banks)):
        flight = je.fly_guided(case.MARS, case.VEHICLE, case.ENTRY, OpenLoop(bank),
                               **case.SETTINGS)  # fmt: skip
        # the law's miss from the flight's exit orbit: its energy error in apoapsis-
        # equivalent length, (E - E*) (r_p + r_a*)^2 / mu with E = -mu / (r_a + r_p)
        mu, radius = float(case.MARS.mu), float(case.MARS.radius)
        rp = radius + float(flight.exit_periapsis_altitude)
        ra = radius + float(flight.exit_apoapsis_altitude)
        span = rp + radius + case.TARGET_APOAPSIS
        want = (-mu / (ra + rp) + mu / span) * span**2 / mu
        got = float(predicted.miss[i])
        assert bool(predicted.ended[i])
        # the prediction stops on the step past the exit, the flight on the exit:
        # the drag between them moves the apoapsis by tens of metres (of thousands of km)
        assert abs(got - want) < 200.0, (bank, got, want)
    # the miss falls with the bank (less lift up, a deeper pass, more drag)
    assert np.all(np.diff(np.asarray(predicted.miss)) < 0)


@pytest.mark.extended
def test_guided_aerocapture_campaign_meets_the_target_apoapsis():
    n = 100
    draws = case.DISPERSIONS.draw(jax.random.PRNGKey(7), np.arange(n))
    # one bad element (a NaN entry speed) among them
    draws["entry.speed"] = draws["entry.speed"].at[3].set(jnp.nan)
    nominal = je.fly_guided(case.MARS, case.VEHICLE, case.ENTRY, case.LAW, **case.SETTINGS)
    assert abs(float(nominal.exit_apoapsis_altitude) - case.TARGET_APOAPSIS) < 1e3
    run = jax.jit(lambda g, d: jax.vmap(lambda x: case.outputs(x, g))(d))
    status, apo, _, heat, dv = (np.asarray(x) for x in run(case.LAW, draws))
    good = np.arange(n) != 3
    assert status[3] == je.Status.INVALID_INPUT
    assert np.all(status[good] == je.Status.REACHED)
    assert np.all(np.isfinite(dv[good])) and np.all(np.isfinite(heat[good]))
    err = np.abs(apo[good] - case.TARGET_APOAPSIS)
    assert np.mean(err <= 10e3) >= 0.995, np.sort(err)[-5:]
    # open loop at the nominal solution's bank, over the same draws
    bank = float(nominal.bank_command[0])
    _, apo_ol, *_ = (np.asarray(x) for x in run(OpenLoop(bank), draws))
    err_ol = np.abs(apo_ol[good] - case.TARGET_APOAPSIS)
    err_ol = np.where(np.isfinite(err_ol), err_ol, 1e9)
    assert np.median(err_ol) > 10 * np.median(err)
    assert np.percentile(err_ol, 90) > 10 * np.percentile(err, 90)
    # the delta-v to the target orbit is the periapsis raise from about 50 km to 250 km
    # at the 2,000 km apoapsis, 43 m/s by vis-viva, and little apoapsis correction
    assert np.all(dv[good] > 35.0) and np.all(dv[good] < 60.0)


@pytest.mark.slow
def test_command_derivative_against_central_differences():
    # the implicit-function derivative of one cycle's command, in the target apoapsis and
    # the navigated flight-path angle, against central differences of the converged
    # corrector (20 iterations)
    problem = je.EntryProblem(case.MARS, case.VEHICLE, case.ENTRY)
    law = dataclasses.replace(case.LAW, iterations=20)

    def command(target, gamma):
        e = case.ENTRY
        y0 = jnp.stack([problem.r_entry, problem.v_entry, e.flight_path_angle + gamma,
                        e.longitude, e.latitude, e.heading, 0.0])  # fmt: skip
        nav = navigation(problem, y0, jnp.asarray(0.0), (0.0, 0.0))
        g = dataclasses.replace(law, target_apoapsis_altitude=target)
        return g.command(nav, g.initial_memory(nav))[0]

    x = (jnp.asarray(case.TARGET_APOAPSIS), jnp.asarray(0.0))
    forward = jax.jit(jax.jacfwd(command, argnums=(0, 1)))(*x)
    reverse = jax.jit(jax.grad(command, argnums=(0, 1)))(*x)
    f = jax.jit(command)
    for i, h in ((0, 1e3), (1, 1e-5)):
        up = [x[0] + h * (i == 0), x[1] + h * (i == 1)]
        down = [x[0] - h * (i == 0), x[1] - h * (i == 1)]
        central = (float(f(*up)) - float(f(*down))) / (2 * h)
        assert abs(float(forward[i]) - central) < 1e-4 * abs(central), (i, forward[i], central)
        assert abs(float(reverse[i]) - float(forward[i])) < 1e-9 * abs(central)
    # a higher target asks for more lift up: a smaller bank
    assert float(forward[0]) < 0


def _closed_loop_apoapsis(target):
    law = dataclasses.replace(case.LAW, target_apoapsis_altitude=target)
    flight = je.fly_guided(case.MARS, case.VEHICLE, case.ENTRY, law, **case.SETTINGS)
    return flight.exit_apoapsis_altitude


def _closed_loop_central_difference(x, h=1e3):
    f = jax.jit(_closed_loop_apoapsis)
    return (float(f(x + h)) - float(f(x - h))) / (2 * h)


@pytest.mark.slow
def test_closed_loop_flight_derivative_against_central_differences():
    # d(exit apoapsis)/d(target apoapsis) of the whole guided aerocapture (the corrector
    # at its 6 iterations, every cycle's command differentiated by the implicit-function
    # theorem through the flight), forward mode against a central difference of the
    # flight. With the guidance behind a per-step lax.cond, forward mode gave 1.18 where
    # the difference gives 1.005.
    x = jnp.asarray(case.TARGET_APOAPSIS)
    _, forward = jax.jit(lambda t: jax.jvp(_closed_loop_apoapsis, (t,), (jnp.ones_like(t),)))(x)
    central = _closed_loop_central_difference(x)
    assert 0.9 < central < 1.1  # the guidance tracks its target
    assert abs(float(forward) - central) < 1e-4 * central, (float(forward), central)


@pytest.mark.extended
def test_closed_loop_flight_reverse_derivative_against_central_differences():
    # the same derivative in reverse mode (another ~90 s compile on 2 cores, hence extended)
    x = jnp.asarray(case.TARGET_APOAPSIS)
    reverse = jax.jit(jax.grad(_closed_loop_apoapsis))(x)
    central = _closed_loop_central_difference(x)
    assert abs(float(reverse) - central) < 1e-4 * central, (float(reverse), central)


@pytest.mark.slow
def test_range_targeting_reaches_the_target_under_dispersions():
    # test_guidance.py's Earth capsule: the target is where the nominal 60 deg program
    # ends; dispersed flights, guided by the range predictor-corrector (the nominal model
    # onboard) and open loop on the program
    earth = je.planets.EARTH
    capsule = je.Vehicle(area_over_mass=1 / (300 * 1.45), aero=je.aero.Constant(0.35 * 1.45, 1.45))
    entry = je.EntryState3D.from_degrees(120e3, 7500.0, -1.5, 0.0, 0.0, 60.0)
    settings = dict(final_speed=600.0, cycle=2.0, substeps=2, max_time=700.0,
                    lateral=je.guidance.CrossrangeDeadband(2e3, 5.0, initial_sign=1))  # fmt: skip
    program = OpenLoop(np.deg2rad(60.0))
    nominal = je.fly_guided(earth, capsule, entry, program, target=(0.0, 0.0), **settings)
    target = (nominal.final_longitude, nominal.final_latitude)
    law = RangeTargeting(earth, capsule, 600.0, cutoff_speed=1500.0, step=4.0)
    scales = jnp.array([1.0, 1.15, 0.85, 1.0])  # the density
    lifts = jnp.array([1.0, 1.0, 1.0, 0.92])  # C_L

    @jax.jit
    def fly(guidance):
        def one(rho, cl):
            planet = eqx.tree_at(lambda p: p.atmosphere.rho0, earth, earth.atmosphere.rho0 * rho)
            vehicle = eqx.tree_at(lambda v: v.aero.lift, capsule, capsule.aero.lift * cl)
            return je.fly_guided(planet, vehicle, entry, guidance, target=target, **settings)

        return jax.vmap(one)(scales, lifts)

    guided, opened = fly(law), fly(program)
    assert np.all(np.asarray(guided.status) == je.Status.REACHED)
    miss, miss_ol = np.asarray(guided.miss_distance), np.asarray(opened.miss_distance)
    assert miss[0] < 5e3  # undispersed: within the deadband's reach of the target
    # density 15 % off: the miss falls twentyfold (measured 2.6 and 3.7 km against 54 and
    # 70 km); C_L 8 % low: fourfold (21 against 84 km), the final phase below the cutoff
    # flying the fixed final bank on the lower L/D
    assert np.all(miss[1:3] < miss_ol[1:3] / 10), (miss, miss_ol)
    assert miss[3] < miss_ol[3] / 3, (miss, miss_ol)
