"""Betts' Space Shuttle maximum-crossrange re-entry, posed with ``optimise_program``,
against the published optimum and against Betts' equations integrated by scipy."""

from __future__ import annotations

import numpy as np
import pytest
from reference_betts import betts_final_state, betts_peaks

import jaxentry as je
from jaxentry.problems import shuttle_aero, shuttle_heat_rate, shuttle_max_crossrange


def test_the_problem_flies_betts_model_and_checks_its_arguments():
    prob = shuttle_max_crossrange(8)
    m = je.metrics(prob.planet, prob.vehicle, prob.entry, bank=prob.bank, floor_altitude=8e4)
    knots = np.asarray(prob.bank.knots)
    lat, v, gam, tf = betts_final_state(
        np.asarray(prob.vehicle.aero.angle.values), np.asarray(prob.bank.values), knots
    )
    assert int(m.status) == int(je.Status.HIT_FLOOR)
    np.testing.assert_allclose(float(m.final_latitude), lat, rtol=1e-8)
    np.testing.assert_allclose(float(m.final_speed), v, rtol=1e-8)
    np.testing.assert_allclose(float(m.final_flight_path_angle), gam, rtol=1e-7)
    np.testing.assert_allclose(float(m.time_of_flight), tf, rtol=1e-8)
    # the vehicle carries Betts' heat rate: its peak and load against his equations
    ref = betts_peaks(
        np.asarray(prob.vehicle.aero.angle.values), np.asarray(prob.bank.values), knots
    )
    np.testing.assert_allclose(float(m.peak_heat_rate), ref["heat_rate"], rtol=1e-8)
    np.testing.assert_allclose(float(m.heat_load), ref["heat_load"], rtol=1e-8)
    cl, cd = shuttle_aero(np.deg2rad(17.4))
    assert abs(float(cl) - (-0.20704 + 0.029244 * 17.4)) < 1e-15 and float(cd) > 0
    # Betts' heat rate at 17.4 deg, 200,000 ft, 20,000 ft/s: the polynomial times q_r
    rho = 0.002378 * np.exp(-200_000 / 23_800)
    q_a = 1.0672181 - 0.19213774e-1 * 17.4 + 0.21286289e-3 * 17.4**2 - 0.10117249e-5 * 17.4**3
    np.testing.assert_allclose(
        float(shuttle_heat_rate(rho, 20_000.0, np.deg2rad(17.4))),
        q_a * 17_700 * np.sqrt(rho) * 2.0**3.07,
        rtol=1e-14,
    )
    with pytest.raises(ValueError, match="knots must be an int >= 2"):
        shuttle_max_crossrange(1)


@pytest.mark.slow
def test_betts_shuttle_maximum_crossrange_reaches_the_published_optimum():
    prob = shuttle_max_crossrange(20)
    opt = prob.solve()
    assert opt.feasible and opt.converged, opt.message
    # Betts' collocation optimum, 34.1412 deg: within 1e-3 relative (measured 7e-5)
    assert abs(opt.objective - prob.published) / prob.published < 1e-3
    assert opt.objective < prob.published * (1 + 1e-4)  # a parametrised control cannot beat it
    m = je.metrics(prob.planet, opt.vehicle, prob.entry, bank=opt.bank, floor_altitude=8e4)
    assert abs(float(m.final_speed) - 2_500.0) < 1e-2
    assert abs(np.rad2deg(float(m.final_flight_path_angle)) + 5.0) < 1e-4
    assert abs(float(m.time_of_flight) - prob.published_time) / prob.published_time < 1e-2
    # the optimum's controls flown through Betts' equations in scipy: the same end
    lat, v, gam, _ = betts_final_state(
        np.asarray(opt.vehicle.aero.angle.values),
        np.asarray(opt.bank.values),
        np.asarray(opt.bank.knots),
    )
    np.testing.assert_allclose(opt.objective, lat, rtol=1e-8)
    np.testing.assert_allclose(float(m.final_speed), v, rtol=1e-8)


def test_an_exit_altitude_reaches_the_optimiser(monkeypatch):
    """``exit_altitude`` (a climb above the entry altitude stays a flight) is passed on,
    and a caller's own keyword wins."""
    from jaxentry.studies import _optimal_entry_problems as module

    seen = []
    monkeypatch.setattr(module, "optimise_program", lambda *a, **kw: seen.append(kw))
    prob = shuttle_max_crossrange(4)._replace(exit_altitude=400_000.0)
    prob.solve()
    prob.solve(exit_altitude=300_000.0)
    shuttle_max_crossrange(4).solve()
    assert [kw["exit_altitude"] for kw in seen] == [400_000.0, 300_000.0, None]
    assert all(kw["floor_altitude"] == 80_000.0 for kw in seen)


def test_a_continuation_interpolates_the_earlier_controls_onto_the_knots():
    from types import SimpleNamespace

    import equinox as eqx
    import jax.numpy as jnp

    coarse = shuttle_max_crossrange(3)  # knots at 2,400, 14,050 and 25,700 ft/s
    alpha, bank = np.deg2rad([10.0, 20.0, 40.0]), np.deg2rad([0.0, -30.0, -60.0])
    earlier = SimpleNamespace(
        vehicle=eqx.tree_at(lambda v: v.aero.angle.values, coarse.vehicle, jnp.asarray(alpha)),
        bank=eqx.tree_at(lambda b: b.values, coarse.bank, jnp.asarray(bank)),
    )
    fine = shuttle_max_crossrange(5, heat_limit=70.0).continued_from(earlier)
    # knots at 2,400, 8,225, 14,050, 19,875, 25,700: the midpoints of the coarse segments
    np.testing.assert_allclose(
        np.rad2deg(np.asarray(fine.vehicle.aero.angle.values)), [10, 15, 20, 30, 40]
    )
    np.testing.assert_allclose(np.rad2deg(np.asarray(fine.bank.values)), [0, -15, -30, -45, -60])
    assert fine.constraints[-1].quantity == "heat_rate" and fine.exit_altitude == 400_000.0
    flat = earlier.bank
    earlier.bank = je.programs.ConstantSchedule(0.1)
    with pytest.raises(TypeError, match="continued_from needs PiecewiseLinear controls"):
        fine.continued_from(earlier)
    earlier.bank = flat


def test_a_continuation_from_speed_knots_to_time_knots_reads_the_earlier_flight():
    """From speed to time: each time knot takes the earlier control at the speed that the
    earlier flight has at that time, here read from Betts' equations flown by scipy."""
    from types import SimpleNamespace

    from reference_betts import _fly

    earlier_prob = shuttle_max_crossrange(6)
    earlier = SimpleNamespace(vehicle=earlier_prob.vehicle, bank=earlier_prob.bank)
    timed = shuttle_max_crossrange(7, variable="time", time_span=2_400.0).continued_from(earlier)
    speed_knots = np.asarray(earlier_prob.bank.knots)
    alpha0, bank0 = (
        np.asarray(earlier_prob.vehicle.aero.angle.values),
        np.asarray(earlier_prob.bank.values),
    )
    sol = _fly(alpha0, bank0, speed_knots)
    tf = float(sol.t_events[0][0])
    t = np.asarray(timed.bank.knots)
    np.testing.assert_allclose(t, np.linspace(0.0, 2_400.0, 7))
    assert timed.bank.variable == "time" and timed.vehicle.aero.angle.variable == "time"
    v = np.array([sol.sol(min(ti, tf))[3] for ti in t])  # past the end: the final speed
    np.testing.assert_allclose(
        np.asarray(timed.bank.values), np.interp(v, speed_knots, bank0), atol=2e-5
    )
    np.testing.assert_allclose(
        np.asarray(timed.vehicle.aero.angle.values), np.interp(v, speed_knots, alpha0), atol=2e-5
    )
    # and back again: time to speed, the same controls at each speed knot
    back = shuttle_max_crossrange(6).continued_from(
        SimpleNamespace(vehicle=timed.vehicle, bank=timed.bank)
    )
    assert back.bank.variable == "speed"
    t_vals = np.asarray(timed.bank.values)
    sol = _fly(np.asarray(timed.vehicle.aero.angle.values), t_vals, t, "time")
    ts = np.linspace(0.0, float(sol.t_events[0][0]), 20_001)
    speeds = sol.sol(ts)[3]  # falling along the flight
    at = np.interp(speed_knots, speeds[::-1], ts[::-1])  # the time of each speed knot
    np.testing.assert_allclose(np.asarray(back.bank.values), np.interp(at, t, t_vals), atol=2e-5)
    with pytest.raises(ValueError, match="variable must be 'speed' or 'time'"):
        shuttle_max_crossrange(6, variable="energy")
    with pytest.raises(ValueError, match="time_span must be in"):
        shuttle_max_crossrange(6, variable="time", time_span=100.0)


@pytest.mark.slow
@pytest.mark.extended
def test_betts_heat_limited_shuttle_reaches_the_published_optimum():
    """Betts' heat-limited problem (<= 70 BTU/ft^2/s along the flight; 30.6255 deg): the
    limit at nodes every 20 s, SLSQP continued from the 20-knot unconstrained optimum
    with 60 knots per control in speed (measured 1.4e-3 below Betts), then again with 60
    knots in time (measured 3.2e-4 below: within the issue's 1e-3)."""
    free = shuttle_max_crossrange(20).solve()
    slsqp = {"method": "slsqp", "max_outer": 150, "max_inner": 1}
    in_speed = shuttle_max_crossrange(60, heat_limit=70.0).continued_from(free).solve(**slsqp)
    assert in_speed.feasible, in_speed.constraints
    prob = shuttle_max_crossrange(60, heat_limit=70.0, variable="time")
    assert abs(in_speed.objective - prob.published) / prob.published < 3e-3
    opt = prob.continued_from(in_speed).solve(**slsqp)
    assert opt.feasible, opt.constraints
    assert abs(opt.objective - prob.published) / prob.published < 1e-3
    assert opt.objective < prob.published * (1 + 1e-3)
    knots = np.asarray(opt.bank.knots)
    alpha, bank = np.asarray(opt.vehicle.aero.angle.values), np.asarray(opt.bank.values)
    # Betts' equations in scipy: the same end, and a peak that the nodes hold to 0.5 %
    lat, v, gam, tf = betts_final_state(alpha, bank, knots, "time")
    np.testing.assert_allclose(opt.objective, lat, rtol=1e-8)
    assert abs(v - 2_500.0) < 1e-2 and abs(np.rad2deg(gam) + 5.0) < 1e-4
    assert abs(tf - prob.published_time) / prob.published_time < 2e-3
    assert 70.0 <= betts_peaks(alpha, bank, knots, "time")["heat_rate"] < 70.0 * 1.005
