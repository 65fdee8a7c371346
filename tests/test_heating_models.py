"""Heating models (``Vehicle(heating=...)``, ``jaxentry.heating``): a model written as
Sutton-Graves reproduces the nose-radius path on both kernels; Betts' angle-of-attack
heat rate against his equations in scipy; its gradients against central differences;
bad input."""

from __future__ import annotations

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from reference_betts import betts_peaks

import jaxentry as je
from jaxentry.heating import AngleOfAttackHeating, HeatRateFunction
from jaxentry.problems import shuttle_heat_rate, shuttle_max_crossrange

EARTH = je.planets.EARTH
NOSE = 0.5  # m
K = float(EARTH.sutton_graves) / np.sqrt(NOSE)  # the Sutton-Graves k / sqrt(r_n), SI
ENTRY = je.EntryState(120e3, 7_500.0, np.deg2rad(-5.0))


def _sutton_graves(c):
    return K * jnp.sqrt(c.density) * c.speed**3


def _vehicles():
    with_nose = je.Vehicle.from_ballistic_coefficient(
        100.0, je.aero.Constant(0.3, 1.0), nose_radius=NOSE
    )
    with_model = je.Vehicle(
        with_nose.area_over_mass, with_nose.aero, heating=HeatRateFunction(_sutton_graves)
    )
    return with_nose, with_model


@pytest.mark.parametrize("kernel", ["fast", "diffrax"])
def test_a_sutton_graves_heating_model_reproduces_the_nose_radius_path(kernel):
    with_nose, with_model = _vehicles()
    a = je.metrics(EARTH, with_nose, ENTRY, kernel=kernel)
    b = je.metrics(EARTH, with_model, ENTRY, kernel=kernel)
    assert int(a.status) == int(b.status) == int(je.Status.HIT_FLOOR)
    assert bool(a.heating) and bool(b.heating)
    for name in ("peak_heat_rate", "heat_load", "peak_load_factor", "time_of_flight"):
        np.testing.assert_allclose(float(getattr(b, name)), float(getattr(a, name)), rtol=1e-8)
    # the peak's time: the heat rate is flat there, so its time is good to ~sqrt(tol)
    np.testing.assert_allclose(float(b.peak_heat_rate_time), float(a.peak_heat_rate_time),
                               rtol=1e-5)  # fmt: skip
    # solve_exact's heat integral: sqrt(rho) v^3 dt with the nose radius, the model's
    # heat load with the model
    alts = np.array([100e3, 60e3, 30e3])
    ta = je.solve_exact(EARTH, with_nose, ENTRY, altitudes=alts, kernel=kernel)
    tb = je.solve_exact(EARTH, with_model, ENTRY, altitudes=alts, kernel=kernel)
    np.testing.assert_allclose(np.asarray(tb.heat_integral), K * np.asarray(ta.heat_integral),
                               rtol=1e-8)  # fmt: skip


def test_heating_arguments_are_checked():
    with_nose, _ = _vehicles()
    with pytest.raises(ValueError, match="nose_radius .* or heating .*not both"):
        je.Vehicle(0.01, je.aero.Constant(0.3, 1.0), nose_radius=NOSE,
                   heating=HeatRateFunction(_sutton_graves))  # fmt: skip
    with pytest.raises(TypeError, match="heating must be a jaxentry.heating.AbstractHeating"):
        je.Vehicle(0.01, je.aero.Constant(0.3, 1.0), heating=_sutton_graves)
    with pytest.raises(ValueError, match="heating=AngleOfAttackHeating needs vehicle.aero"):
        je.Vehicle(0.01, je.aero.Constant(0.3, 1.0), heating=AngleOfAttackHeating(
            shuttle_heat_rate))  # fmt: skip
    with pytest.raises(ValueError, match="heat_limit must be > 0"):
        shuttle_max_crossrange(4, heat_limit=-1.0)
    with pytest.raises(ValueError, match=r"heat_node_spacing must be in \(0, 1000\] s"):
        shuttle_max_crossrange(4, heat_limit=70.0, heat_node_spacing=0.0)
    # the heat-limited problem: the limit at nodes every 20 s, room to climb above entry
    limited = shuttle_max_crossrange(4, heat_limit=70.0)
    path = limited.constraints[-1]
    assert isinstance(path, je.PathConstraint) and path.quantity == "heat_rate"
    assert path.limit == 70.0 and path.times[:2] == (0.0, 20.0) and path.times[-1] == 2_580.0
    assert limited.exit_altitude == 400_000.0
    assert shuttle_max_crossrange(4).exit_altitude is None
    # a vehicle without heating: NaN heat outputs, heating False
    bare = je.Vehicle(with_nose.area_over_mass, with_nose.aero)
    assert not bare.has_heating and with_nose.has_heating


@pytest.mark.slow
def test_betts_heat_rate_against_his_equations_in_scipy():
    prob = shuttle_max_crossrange(6)
    alpha = np.asarray(prob.vehicle.aero.angle.values)
    # a varied angle-of-attack program, so that q_a(alpha) changes along the flight
    alpha = alpha + np.deg2rad(np.array([3.0, -2.0, 4.0, 1.0, -3.0, 2.0]))
    veh = eqx.tree_at(lambda v: v.aero.angle.values, prob.vehicle, jnp.asarray(alpha))
    ref = betts_peaks(alpha, np.asarray(prob.bank.values), np.asarray(prob.bank.knots))
    for kernel in ("fast", "diffrax"):
        m = je.metrics(prob.planet, veh, prob.entry, bank=prob.bank,
                       floor_altitude=prob.floor_altitude, kernel=kernel)  # fmt: skip
        assert int(m.status) == int(je.Status.HIT_FLOOR)
        np.testing.assert_allclose(float(m.peak_heat_rate), ref["heat_rate"], rtol=1e-8)
        np.testing.assert_allclose(float(m.peak_heat_rate_time), ref["heat_rate_time"],
                                   rtol=1e-4)  # fmt: skip
        np.testing.assert_allclose(float(m.heat_load), ref["heat_load"], rtol=1e-8)
        if kernel == "fast":  # the dynamic pressure's peak (lbf/ft^2), a fast-kernel field
            assert bool(m.pressure_peaks)
            np.testing.assert_allclose(float(m.peak_dynamic_pressure), ref["dynamic_pressure"],
                                       rtol=1e-8)  # fmt: skip
            np.testing.assert_allclose(float(m.peak_dynamic_pressure_time),
                                       ref["dynamic_pressure_time"], rtol=1e-4)  # fmt: skip
        else:
            assert not bool(m.pressure_peaks) and np.isnan(float(m.peak_dynamic_pressure))


@pytest.mark.slow
def test_heat_rate_gradients_match_central_differences():
    prob = shuttle_max_crossrange(4)
    x0 = jnp.asarray(prob.vehicle.aero.angle.values)

    def peak(x, options=None):
        veh = eqx.tree_at(lambda v: v.aero.angle.values, prob.vehicle, x)
        m = je.metrics(prob.planet, veh, prob.entry, bank=prob.bank,
                       floor_altitude=prob.floor_altitude, options=options)  # fmt: skip
        return m.peak_heat_rate

    forward_mode = je.SolverOptions(adjoint=diffrax.ForwardMode())
    value = float(peak(x0))
    reverse = np.asarray(jax.grad(peak)(x0))
    h = 1e-5
    for i in range(x0.size):
        e = jnp.zeros_like(x0).at[i].set(h)
        central = (float(peak(x0 + e)) - float(peak(x0 - e))) / (2 * h)
        forward = float(jax.jvp(lambda x: peak(x, forward_mode), (x0,), (e / h,))[1])
        scale = max(abs(central), 1e-3 * value)
        assert abs(reverse[i] - central) <= 1e-5 * scale + 1e-6 * value, (i, reverse[i], central)
        assert abs(forward - central) <= 1e-5 * scale + 1e-6 * value, (i, forward, central)


@pytest.mark.slow
def test_a_corridor_heat_limit_reads_the_heating_model():
    with_nose, with_model = _vehicles()
    speeds = np.array([7_500.0, 9_000.0])
    kw = dict(limit="heat_rate", limit_value=1.5e6, tol_deg=1e-8)
    a = je.corridor(EARTH, with_nose, 120e3, speeds, **kw)
    b = je.corridor(EARTH, with_model, 120e3, speeds, **kw)
    np.testing.assert_array_equal(np.asarray(b.undershoot_status), np.asarray(a.undershoot_status))
    steep_a, steep_b = np.asarray(a.undershoot), np.asarray(b.undershoot)
    ok = np.isfinite(steep_a)
    assert ok.any()
    np.testing.assert_allclose(steep_b[ok], steep_a[ok], atol=1e-9)  # rad
    # and the bound is where the model's peak heat rate meets the limit (lift up)
    i = int(np.flatnonzero(ok)[0])
    m = je.metrics(EARTH, with_model, je.EntryState(120e3, speeds[i], steep_b[i]))
    np.testing.assert_allclose(float(m.peak_heat_rate), 1.5e6, rtol=1e-5)
    bare = je.Vehicle(with_nose.area_over_mass, with_nose.aero)
    with pytest.raises(ValueError, match="needs vehicle.nose_radius .* or a vehicle.heating"):
        je.corridor(EARTH, bare, 120e3, speeds, **kw)
