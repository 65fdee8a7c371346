"""The metrics flight of the 3-DOF model (rotating, oblate Earth; a bank program) on the
fast kernel, against the diffrax path (a ``diffeqsolve`` per event segment) as the
reference: statuses and outcomes equal, every float of ``Metrics3D`` to 1e-8 relative, on
a batch with a lifting capture, a lift-up skip-out, a lift-down dive to vertical flight,
a ballistic floor hit, a banked capture with a reversal and a bad element; and
``sweep`` and ``corridor`` running 3-DOF entries with ``kernel="fast"``."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxentry as je

EARTH = je.planets.EARTH
VEHICLE = je.Vehicle(aero=je.aero.Constant(0.35, 1.2), area_over_mass=0.008, nose_radius=0.5)
TOL = dict(rtol=1e-11, atol=1e-13)
#: Metrics3D floats, with the absolute floor of their comparison (SI)
FIELDS = {
    "heat_load": 0.1,
    "min_altitude": 1e-2,
    "downrange": 1e-2,
    "crossrange": 1e-2,
    "time_of_flight": 1e-6,
    "final_altitude": 1e-2,
    "final_speed": 1e-5,
    "final_flight_path_angle": 1e-10,
    "final_longitude": 1e-10,
    "final_latitude": 1e-10,
    "final_heading": 1e-10,
}


@pytest.mark.slow
def test_three_dof_metrics_agree_with_the_diffrax_path():
    entries = je.EntryState3D.from_degrees(
        jnp.array([120e3, 120e3, 120e3, 120e3, 120e3, 120e3]),
        jnp.array([7800.0, 11000.0, 3000.0, 7500.0, 7800.0, -1.0]),
        jnp.array([-2.0, -3.0, -60.0, -10.0, -2.5, -2.0]),
        jnp.zeros(6),
        jnp.array([0.0, 30.0, 0.0, -20.0, 45.0, 0.0]),
        jnp.array([90.0, 45.0, 90.0, 180.0, 30.0, 90.0]),
    )
    banks = jnp.deg2rad(jnp.array([30.0, 0.0, 180.0, 60.0, 45.0, 0.0]))

    def run(kernel):
        def one(e, b):
            return je.metrics(EARTH, VEHICLE, e, bank=b, kernel=kernel, max_events=32, **TOL)

        return jax.vmap(one)(entries, banks)

    fast, ref = run("fast"), run("diffrax")
    np.testing.assert_array_equal(fast.status, ref.status)
    statuses = [int(s) for s in ref.status]
    assert je.Status.SKIPPED_OUT in statuses and je.Status.VERTICAL in statuses
    assert je.Status.HIT_FLOOR in statuses and statuses[-1] == je.Status.INVALID_INPUT
    np.testing.assert_array_equal(fast.outcome, ref.outcome)
    np.testing.assert_array_equal(fast.n_skips, ref.n_skips)
    for name, floor in FIELDS.items():
        a, b = np.asarray(getattr(fast, name)), np.asarray(getattr(ref, name))
        np.testing.assert_array_equal(np.isnan(a), np.isnan(b), err_msg=name)
        ok = ~np.isnan(b)
        np.testing.assert_allclose(a[ok], b[ok], rtol=1e-8, atol=floor, err_msg=name)
    # The peaks: the diffrax path keeps one extremum event per step (the first listed),
    # so a heat-rate peak in the step of a load peak is read at the load peak instead: the
    # fast kernel's peak is never lower, and equal elsewhere. Here the 11 km/s skip-out's
    # heat-rate peak, 0.1 s before its load peak, is missed by the diffrax path (3.9e-6
    # low) and found by the fast kernel at the maximum of a dense sampling of the solve.
    for name, floor in (("peak_load_factor", 1e-9), ("peak_heat_rate", 1e-3)):
        a, b = np.asarray(getattr(fast, name)), np.asarray(getattr(ref, name))
        ok = ~np.isnan(b)
        assert np.all(a[ok] >= b[ok] * (1 - 1e-9) - floor), name
        np.testing.assert_allclose(a[ok], b[ok], rtol=1e-5, err_msg=name)
        same = np.isclose(a, b, rtol=1e-8, atol=floor)
        assert same[ok].sum() >= ok.sum() - 1, name
    t_peak = float(fast.peak_heat_rate_time[1])
    ts = jnp.linspace(t_peak - 0.5, t_peak + 0.5, 2001)
    e1 = jax.tree.map(lambda x: x[1], entries)
    tr = je.solve_exact(EARTH, VEHICLE, e1, bank=banks[1], times=ts, **TOL)
    rho = EARTH.atmosphere.density(tr.altitude)
    q = EARTH.sutton_graves * jnp.sqrt(rho / VEHICLE.nose_radius) * tr.speed**3
    np.testing.assert_allclose(float(jnp.max(q)), float(fast.peak_heat_rate[1]), rtol=1e-8)
    assert float(jnp.max(q)) > float(ref.peak_heat_rate[1]) * (1 + 1e-6)


@pytest.mark.slow
def test_three_dof_sweep_and_corridor_run_on_the_fast_kernel():
    # a sweep over entry angles, and a corridor's overshoot bound, both kernels
    gammas = jnp.deg2rad(jnp.array([-1.5, -2.5, -4.0]))

    def sweep(kernel):
        def one(g):
            e = je.EntryState3D(jnp.asarray(120e3), jnp.asarray(7800.0), g)
            return je.metrics(EARTH, VEHICLE, e, bank=0.5, kernel=kernel, **TOL)

        return jax.vmap(one)(gammas)

    fast, ref = sweep("fast"), sweep("diffrax")
    np.testing.assert_array_equal(fast.status, ref.status)
    np.testing.assert_allclose(fast.crossrange, ref.crossrange, rtol=1e-8, atol=1e-2)
    np.testing.assert_allclose(fast.peak_load_factor, ref.peak_load_factor, rtol=1e-8)
    bounds = {}
    for kernel in ("fast", "diffrax"):
        c = je.corridor(
            EARTH, VEHICLE, 120e3, 11000.0, limit_value=8.0, tol_deg=1e-7, kernel=kernel,
            latitude=0.3, heading=1.0, **TOL,
        )  # fmt: skip
        bounds[kernel] = (float(c.overshoot_deg), float(c.undershoot_deg))
    np.testing.assert_allclose(bounds["fast"], bounds["diffrax"], atol=1e-6)
