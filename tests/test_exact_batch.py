"""vmap over mixed cases equals single solves, each with the right status."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxentry as je

ALTS = jnp.array([280e3, 220e3, 160e3, 100e3])


def _problem(gamma_deg, lift):
    planet = je.planets.EARTH_1963
    vehicle = je.Vehicle(0.5, je.aero.Constant(lift, 0.5))
    entry = je.EntryState.from_degrees(300e3, 30e3, gamma_deg)
    return planet, vehicle, entry


@pytest.mark.slow
def test_vmap_of_1000_mixed_cases_equals_single_solves():
    rng = np.random.default_rng(0)
    n = 1000
    gam = -rng.uniform(0.5, 12.0, n)
    lift = rng.uniform(0.0, 0.6, n)  # shallow + lifting skips out; steep dives through
    planet = je.planets.EARTH_1963

    def one(g, cl):
        vehicle = je.Vehicle(0.5, je.aero.Constant(cl, 0.5))
        entry = je.EntryState.from_degrees(300e3, 30e3, g)
        return je.solve_exact(planet, vehicle, entry, altitudes=ALTS)

    batch = jax.jit(jax.vmap(one))(jnp.asarray(gam), jnp.asarray(lift))
    status = np.asarray(batch.status)
    counts = {je.Status(c).name: int((status == c).sum()) for c in np.unique(status)}
    assert counts.get("REACHED", 0) > 100 and counts.get("SKIPPED_OUT", 0) > 100, counts
    # skipped-out trajectories end at the skip altitude climbing, with the later outputs NaN
    sk = status == je.Status.SKIPPED_OUT
    assert np.all(~np.asarray(batch.reached)[sk].all(axis=1))
    np.testing.assert_allclose(np.asarray(batch.final_altitude)[sk], 300e3, rtol=1e-9)
    assert np.all(np.asarray(batch.final_flight_path_angle)[sk] > 0)
    assert np.array_equal(np.isnan(np.asarray(batch.speed)), ~np.asarray(batch.reached))
    # every single solve equals its batch element (same status, same numbers)
    single = jax.jit(one)
    for i in range(n):
        s = single(gam[i], lift[i])
        assert int(s.status) == status[i]
        np.testing.assert_allclose(np.asarray(s.speed), np.asarray(batch.speed[i]), rtol=1e-12)
        np.testing.assert_allclose(
            np.asarray(s.flight_path_angle), np.asarray(batch.flight_path_angle[i]), atol=1e-12
        )


@pytest.mark.slow
def test_nonfinite_and_invalid_elements_get_their_own_status():
    planet = je.planets.EARTH_1963
    gam = jnp.deg2rad(jnp.array([-5.0, jnp.nan, -5.0, -5.0, -5.0]))
    speed = jnp.array([30e3, 30e3, -1.0, 30e3, 30e3])
    alt0 = jnp.array([300e3, 300e3, 300e3, -5.0, 300e3])

    def one(g, v, h):
        vehicle = je.Vehicle(0.5, je.aero.Constant(0.1, 0.5))
        return je.solve_exact(planet, vehicle, je.EntryState(h, v, g), altitudes=ALTS[:2])

    batched = jax.jit(jax.vmap(one))
    out = batched(gam, speed, alt0)
    st = np.asarray(out.status)
    assert st[0] == je.Status.REACHED and st[4] == je.Status.REACHED
    assert np.all(st[1:4] == je.Status.INVALID_INPUT)
    assert np.all(np.isnan(np.asarray(out.speed[1:4])))
    assert "invalid input" in out.status_message()[1]
    # the clean elements are bit-identical to those of a batch without the bad ones
    clean = batched(jnp.full(5, gam[0]), jnp.full(5, 30e3), jnp.full(5, 300e3))
    for i in (0, 4):
        np.testing.assert_array_equal(np.asarray(out.speed[i]), np.asarray(clean.speed[i]))
    np.testing.assert_allclose(np.asarray(out.speed[0]), np.asarray(out.speed[4]), rtol=1e-12)


def test_nan_aero_mid_flight_is_flagged_nonfinite():
    planet = je.planets.EARTH_1963

    def bad_aero(cond, params):
        # NaN below 200,000 ft: a model failing mid-trajectory
        cd = jnp.where(cond.altitude < 200e3, jnp.nan, params)
        return 0.0, cd

    vehicle = je.Vehicle(0.5, je.aero.FromCallable(bad_aero, jnp.asarray(0.5)))
    entry = je.EntryState.from_degrees(300e3, 30e3, -5.0)
    tr = je.solve_exact(planet, vehicle, entry, altitudes=ALTS)
    assert int(tr.status) in (je.Status.NONFINITE, je.Status.SOLVER_FAILED)
    r = np.asarray(tr.reached)
    assert r[0] and not r[-1]
    assert "non-finite" in tr.status_message() or "failed" in tr.status_message()


@pytest.mark.slow
def test_times_and_dense_outputs():
    planet, vehicle, entry = _problem(-5.0, 0.0)
    by_alt = je.solve_exact(planet, vehicle, entry, altitudes=ALTS)
    t_k = by_alt.time
    by_time = je.solve_exact(planet, vehicle, entry, times=t_k)
    np.testing.assert_allclose(np.asarray(by_time.altitude), np.asarray(ALTS), rtol=1e-8)
    np.testing.assert_allclose(np.asarray(by_time.speed), np.asarray(by_alt.speed), rtol=1e-8)
    tr = je.solve_exact(planet, vehicle, entry, times=jnp.array([0.0, 10.0, 1e4]))
    assert list(np.asarray(tr.reached)) == [True, True, False]
    assert int(tr.status) == je.Status.HIT_FLOOR
    full = je.solve_exact(planet, vehicle, entry, dense=20)
    assert full.altitude.shape == (20,) and float(full.altitude[0]) == 300e3
    assert np.all(np.diff(np.asarray(full.time)) > 0)
    assert np.all(np.diff(np.asarray(full.altitude)) < 0)
    assert int(full.status) == je.Status.HIT_FLOOR
    assert abs(float(full.final_altitude)) < 1e-3


def test_reduced_equations_differ_slightly_from_full():
    # docs/paper-conventions.md: reduced minus full is ~0.03 deg / 10 ft/s at the bottom row
    planet, vehicle, entry, alts = je.paper.case(1)
    full = je.solve_exact(planet, vehicle, entry, altitudes=alts)
    red = je.solve_exact(planet, vehicle, entry, altitudes=alts, equations="reduced")
    d_theta = abs(float(full.theta_deg[-1] - red.theta_deg[-1]))
    d_v = abs(float(full.speed[-1] - red.speed[-1]))
    assert 0.005 < d_theta < 0.1 and 1 < d_v < 50


@pytest.mark.slow
def test_vmap_over_planet_and_vehicle_leaves_equals_single_solves():
    entry = je.EntryState.from_degrees(300e3, 30e3, -6.0)
    base = je.planets.EARTH_1963

    def one(scale_height, am, cd):
        atm = je.atmosphere.Exponential(base.atmosphere.rho0, scale_height)
        planet = je.Planet(base.radius, base.mu, atm, base.standard_gravity)
        vehicle = je.Vehicle(am, je.aero.Constant(0.05, cd))
        return je.solve_exact(planet, vehicle, entry, altitudes=ALTS[:3])

    H = jnp.array([22e3, 24e3, 26e3])
    am = jnp.array([0.3, 0.5, 0.8])
    cd = jnp.array([0.4, 0.5, 0.6])
    batch = jax.jit(jax.vmap(one))(H, am, cd)
    assert np.all(np.asarray(batch.status) == je.Status.REACHED)
    for i in range(3):
        s = one(H[i], am[i], cd[i])
        np.testing.assert_allclose(np.asarray(batch.speed[i]), np.asarray(s.speed), rtol=1e-12)
    # the three really differ (the leaves are seen by the solver)
    assert np.ptp(np.asarray(batch.speed[:, -1])) > 100
