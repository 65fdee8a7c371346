"""The metrics' dynamic and stagnation pressure peaks (fast kernel): against the
load-factor peak they are proportional to (constant aerodynamics), against the formulas at
the peak's own altitude and speed, against a dense sampling where they part from the load
peak; their gradients against central differences; a corridor bounded by them; the
diffrax path's flagged NaN and the refusals. (Against Betts' equations in scipy:
``test_heating_models.py``.)"""

from __future__ import annotations

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxentry as je

EARTH = je.planets.EARTH
G0 = float(EARTH.standard_gravity)
CL, CD = 0.3, 1.0
VEHICLE = je.Vehicle.from_ballistic_coefficient(120.0, je.aero.Constant(CL, CD))
ENTRY = je.EntryState(120e3, 7_800.0, np.deg2rad(-4.0))


def _drag_rising_with_speed(c, params):
    """C_D grows with speed (a made-up law), so the load and pressure peaks part."""
    return 0.2 + 0.0 * c.speed, 0.8 + 0.5 * (c.speed / 7_800.0) ** 2


FAST = je.SolverOptions(kernel="fast")


def test_the_pressure_peaks_are_the_load_peak_scaled_for_constant_aerodynamics():
    m = je.metrics(EARTH, VEHICLE, ENTRY, options=FAST)
    assert int(m.status) == int(je.Status.HIT_FLOOR) and bool(m.pressure_peaks)
    # n = q (A/m) sqrt(C_L^2 + C_D^2) / g0: the same extremum, the same time
    q_of_n = float(m.peak_load_factor) * G0 / (float(VEHICLE.area_over_mass) * np.hypot(CL, CD))
    np.testing.assert_allclose(float(m.peak_dynamic_pressure), q_of_n, rtol=1e-10)
    np.testing.assert_allclose(float(m.peak_dynamic_pressure_time), float(m.peak_load_time),
                               rtol=1e-6)  # fmt: skip
    # the peak's value is the formula at its own altitude and speed
    rho = EARTH.atmosphere.density(m.peak_dynamic_pressure_altitude)
    v = m.peak_dynamic_pressure_speed
    np.testing.assert_allclose(float(m.peak_dynamic_pressure),
                               float(je.dynamic_pressure(rho, v)), rtol=1e-9)  # fmt: skip
    np.testing.assert_allclose(float(m.peak_stagnation_pressure),
                               float(je.stagnation_pressure(rho, v)), rtol=1e-9)  # fmt: skip


def test_the_pressure_peak_where_it_parts_from_the_load_peak_is_the_sampled_maximum():
    veh = je.Vehicle(VEHICLE.area_over_mass, je.aero.FromCallable(_drag_rising_with_speed))
    m = je.metrics(EARTH, veh, ENTRY, options=FAST)
    # C_D falls as the vehicle slows, so the load (q C_D, roughly) peaks before the dynamic
    # pressure
    assert float(m.peak_load_time) < float(m.peak_dynamic_pressure_time) - 0.5
    # a dense sampling of the trajectory (solve_exact at 4,001 times around the peak):
    # its largest dynamic pressure is at most the peak, and within 1e-9 of it
    t_pk = float(m.peak_dynamic_pressure_time)
    times = np.linspace(t_pk - 2.0, t_pk + 2.0, 4_001)
    tr = je.solve_exact(EARTH, veh, ENTRY, times=times, options=FAST)
    q = np.asarray(je.dynamic_pressure(EARTH.atmosphere.density(tr.altitude), tr.speed))
    assert q.max() <= float(m.peak_dynamic_pressure) * (1 + 1e-12)
    np.testing.assert_allclose(q.max(), float(m.peak_dynamic_pressure), rtol=1e-9)
    assert abs(times[np.argmax(q)] - t_pk) <= 2e-3
    c = je.max_dynamic_pressure(5e3)
    np.testing.assert_allclose(float(c.g(m)), (float(m.peak_dynamic_pressure) - 5e3) / 5e3)


def _twice_peak_q(m):
    return 2.0 * m.peak_dynamic_pressure


def test_the_diffrax_path_flags_its_missing_pressure_peaks_and_studies_refuse_them():
    m = je.metrics(EARTH, VEHICLE, ENTRY, kernel="diffrax")
    assert m.ok and not bool(m.pressure_peaks) and np.isnan(float(m.peak_dynamic_pressure))
    with pytest.raises(ValueError, match="limit 'dynamic_pressure' .* needs the fast kernel"):
        je.corridor(EARTH, VEHICLE, 120e3, 7_500.0, limit="dynamic_pressure",
                    limit_value=1e4, kernel="diffrax")  # fmt: skip
    # a user's limit on a pressure peak says so, and is refused the same way
    mine = je.CorridorLimit("q_times_two", _twice_peak_q, needs_fast_kernel=True)
    with pytest.raises(ValueError, match="limit 'q_times_two' .* needs the fast kernel"):
        je.corridor(EARTH, VEHICLE, 120e3, 7_500.0, limit=mine, limit_value=2e4,
                    kernel="diffrax")  # fmt: skip
    with pytest.raises(ValueError, match="outputs .* needs the fast kernel"):
        je.sensitivities(EARTH, VEHICLE, ENTRY, parameters=["entry.speed"],
                         outputs=["peak_stagnation_pressure"], kernel="diffrax")  # fmt: skip


@pytest.mark.slow
def test_pressure_peak_gradients_match_central_differences():
    def peak(gam, options=None):
        e = je.EntryState(120e3, 7_800.0, gam)
        return je.metrics(EARTH, VEHICLE, e, options=options or FAST).peak_dynamic_pressure

    g0 = jnp.asarray(np.deg2rad(-4.0))
    h = 1e-6
    central = (float(peak(g0 + h)) - float(peak(g0 - h))) / (2 * h)
    reverse = float(jax.grad(peak)(g0))
    fwd = je.SolverOptions(kernel="fast", adjoint=diffrax.ForwardMode())
    forward = float(jax.jvp(lambda g: peak(g, fwd), (g0,), (jnp.ones(()),))[1])
    np.testing.assert_allclose(reverse, central, rtol=1e-5)
    np.testing.assert_allclose(forward, central, rtol=1e-5)


@pytest.mark.slow
def test_a_corridor_bounded_by_the_dynamic_pressure():
    speeds = np.array([7_500.0, 9_000.0])
    limit = 1.5e4  # Pa
    c = je.corridor(EARTH, VEHICLE, 120e3, speeds, limit="dynamic_pressure", limit_value=limit,
                    tol_deg=1e-8, kernel="fast")  # fmt: skip
    steep = np.asarray(c.undershoot)
    assert np.all(np.isfinite(steep))
    for v, gam in zip(speeds, steep, strict=True):
        at = je.metrics(EARTH, VEHICLE, je.EntryState(120e3, v, gam), options=FAST)
        np.testing.assert_allclose(float(at.peak_dynamic_pressure), limit, rtol=1e-5)
        # 0.01 deg shallower it is within the limit, 0.01 deg steeper it is not
        d = np.deg2rad(0.01)
        shallower = je.metrics(EARTH, VEHICLE, je.EntryState(120e3, v, gam + d), options=FAST)
        steeper = je.metrics(EARTH, VEHICLE, je.EntryState(120e3, v, gam - d), options=FAST)
        assert float(shallower.peak_dynamic_pressure) < limit < float(steeper.peak_dynamic_pressure)
    # the stagnation-pressure limit is the same bound at C_p,max times the limit
    s = je.corridor(EARTH, VEHICLE, 120e3, speeds, limit="stagnation_pressure",
                    limit_value=limit * je.stagnation_pressure(1.0, np.sqrt(2.0)),
                    tol_deg=1e-8, kernel="fast")  # fmt: skip
    np.testing.assert_allclose(np.asarray(s.undershoot), steep, atol=1e-8)
    # a user's CorridorLimit on the pressure peak (needs_fast_kernel): the same bound, and
    # its implicit derivative taken on the fast kernel (the diffrax path has no peak: it
    # would give a zero derivative), equal to the built-in's and to a central difference
    mine = je.CorridorLimit("q_times_two", _twice_peak_q, needs_fast_kernel=True)

    def bound(lim, limit_name, scale):
        return je.corridor(EARTH, VEHICLE, 120e3, speeds[1], limit=limit_name,
                           limit_value=scale * lim, tol_deg=1e-8,
                           kernel="fast").undershoot  # fmt: skip

    np.testing.assert_allclose(float(bound(limit, mine, 2.0)), steep[1], atol=1e-9)
    d_builtin = float(jax.grad(lambda x: bound(x, "dynamic_pressure", 1.0))(limit))
    d_mine = float(jax.grad(lambda x: bound(x, mine, 2.0))(limit))
    h = 50.0  # Pa
    central = (float(bound(limit + h, mine, 2.0)) - float(bound(limit - h, mine, 2.0))) / (2 * h)
    assert d_builtin < 0  # a higher limit lets the vehicle enter steeper
    np.testing.assert_allclose(d_mine, d_builtin, rtol=1e-6)
    np.testing.assert_allclose(d_mine, central, rtol=1e-4)
