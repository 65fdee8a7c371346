"""The 3-DOF model over a rotating, oblate planet (``EntryState3D``).

References: the planar solve (the special case), an independent scipy integration in the
inertial Cartesian frame (``reference_three_dof.py``, written separately from the
library's spherical equations), the Jacobi integral, the closed forms of the hyperbolic
arrival, and central differences for the gradients.
"""

import functools

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import reference_three_dof as ref

import jaxentry as je
from jaxentry.programs import ConstantSchedule, PiecewiseLinear, Reversals

EARTH = je.planets.EARTH
STILL = eqx.tree_at(lambda p: (p.rotation_rate, p.j2), EARTH, (0.0, 0.0))
VEHICLE = je.Vehicle(aero=je.aero.Constant(0.35, 1.2), area_over_mass=0.008)
TIGHT = dict(rtol=1e-12, atol=1e-14)
PLANAR_FIELDS = ("altitude", "speed", "flight_path_angle", "time", "downrange", "heat_integral")


def _rel(a, b, floor=0.0):
    a, b = np.asarray(a), np.asarray(b)
    return np.max(np.abs(a - b) / np.maximum(np.abs(b), floor))


# --------------------------------------------------------------------------------------
# the planar special case
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("lift_down", [False, True], ids=["bank0", "bank180"])
def test_equals_planar_without_rotation(lift_down):
    """No rotation, no J2, equatorial eastward start: bank 0 is the planar solve and bank
    180 deg the planar lift-down solve (C_L negated), to 1e-10 relative."""
    planar_vehicle = (
        eqx.tree_at(lambda v: v.aero.lift, VEHICLE, -VEHICLE.aero.lift) if lift_down else VEHICLE
    )
    entry = je.EntryState3D.from_degrees(120e3, 7400.0, -2.5)
    kw = dict(altitudes=jnp.array([110e3, 90e3, 70e3, 50e3, 30e3]), **TIGHT)
    planar = je.solve_exact(STILL, planar_vehicle, entry.planar, **kw)
    three = je.solve_exact(STILL, VEHICLE, entry, bank=np.pi if lift_down else 0.0, **kw)
    assert isinstance(three, je.Trajectory3D)
    assert int(three.status) == int(planar.status) == je.Status.REACHED
    for name in PLANAR_FIELDS:
        assert _rel(getattr(three, name), getattr(planar, name)) < 1e-10, name
        final = "final_" + name
        if hasattr(planar, final):
            assert _rel(getattr(three, final), getattr(planar, final)) < 1e-10, final
    np.testing.assert_allclose(three.latitude, 0.0, atol=1e-14)
    np.testing.assert_allclose(three.heading, np.pi / 2, atol=1e-14)
    np.testing.assert_allclose(three.crossrange, 0.0, atol=1e-6)  # [m]
    # longitude is the planar downrange angle
    np.testing.assert_allclose(three.longitude * EARTH.radius, planar.downrange, rtol=1e-10)


# --------------------------------------------------------------------------------------
# against the independent Cartesian reference
# --------------------------------------------------------------------------------------
def _params(planet, vehicle):
    return dict(
        R=float(planet.radius),
        mu=float(planet.mu),
        omega=float(planet.rotation_rate),
        J2=float(planet.j2),
        rho0=float(planet.atmosphere.rho0),
        H=float(planet.atmosphere.scale_height),
        area_over_mass=float(vehicle.area_over_mass),
        CL=float(vehicle.aero.lift),
        CD=float(vehicle.aero.drag),
    )


@functools.cache
def _batched_times_solve(kernel: str = "diffrax"):
    """One compiled batch solve at output times (shared by the tests below)."""

    @eqx.filter_jit
    def solve(planet, vehicle, entry, sigma, times):
        def one(p, v, e, s):
            return je.solve_exact(p, v, e, bank=s, times=times, kernel=kernel, **TIGHT)

        return jax.vmap(one)(planet, vehicle, entry, sigma)

    return solve


def _stack(items):
    return jax.tree.map(lambda *x: jnp.stack(x), *items)


def _random_cases(n, seed):
    rng = np.random.default_rng(seed)
    planets, vehicles, entries, sigmas = [], [], [], []
    for _ in range(n):
        planets.append(
            eqx.tree_at(
                lambda p: (p.rotation_rate, p.j2),
                EARTH,
                (rng.uniform(-3, 3) * 7.292115e-5, rng.uniform(0, 3) * 1.08263e-3),
            )
        )
        vehicles.append(
            je.Vehicle(
                aero=je.aero.Constant(rng.uniform(0.0, 0.5), rng.uniform(0.8, 1.6)),
                area_over_mass=rng.uniform(0.004, 0.015),
            )
        )
        entries.append(
            je.EntryState3D.from_degrees(
                rng.uniform(100e3, 125e3),
                rng.uniform(6000, 7800),
                rng.uniform(-4.0, -1.0),
                rng.uniform(-180, 180),
                rng.uniform(-60, 60),
                rng.uniform(0, 360),
            )
        )
        sigmas.append(np.deg2rad(rng.uniform(-90, 90)))
    return planets, vehicles, entries, np.array(sigmas)


@pytest.mark.parametrize("kernel", ["diffrax", "fast"])
def test_against_inertial_cartesian_reference(kernel):
    """Random rotating, oblate, banked cases: every state to 1e-7 of the scipy reference
    integrated in the inertial Cartesian frame, on either integrator."""
    planets, vehicles, entries, sigmas = _random_cases(6, seed=11)
    times = jnp.array([20.0, 60.0, 120.0, 180.0])
    out = _batched_times_solve(kernel)(
        _stack(planets), _stack(vehicles), _stack(entries), jnp.asarray(sigmas), times
    )
    assert np.all(np.asarray(out.reached)), out.status
    for i in range(len(planets)):
        e = entries[i]
        state0 = [
            float(e.altitude),
            float(e.longitude),
            float(e.latitude),
            float(e.speed),
            float(e.flight_path_angle),
            float(e.heading),
        ]
        expect = ref.propagate(_params(planets[i], vehicles[i]), state0, np.asarray(times),
                               sigma=float(sigmas[i]))  # fmt: skip
        got = np.stack(
            [
                out.altitude[i],
                out.longitude[i],
                out.latitude[i],
                out.speed[i],
                out.flight_path_angle[i],
                _unwrap_like(out.heading[i], expect[:, 5]),
            ],
            axis=-1,
        )
        # altitude relative to itself (metres: 1e-7 of 50-120 km is 5-12 mm); angles
        # relative with a floor of 1e-3 rad (the latitude may pass through 0)
        assert _rel(got[:, 0], expect[:, 0]) < 1e-9
        assert _rel(got[:, 3], expect[:, 3]) < 1e-9
        for k in (1, 2, 4, 5):
            assert _rel(got[:, k], expect[:, k], floor=1e-3) < 1e-9, (i, k)


def _unwrap_like(angle, reference):
    """``angle`` shifted by whole turns to the branch of ``reference``."""
    angle = np.asarray(angle)
    return angle + 2 * np.pi * np.round((reference - angle) / (2 * np.pi))


def test_jacobi_integral_conserved_without_drag():
    """With C_D = 0 (lift only, banked) over a rotating, oblate planet the Jacobi
    integral of the rotating frame is conserved along the flight."""
    planets, vehicles, entries, sigmas = _random_cases(6, seed=5)
    vehicles = [eqx.tree_at(lambda v: v.aero.drag, v, jnp.zeros(())) for v in vehicles]
    times = jnp.array([20.0, 60.0, 120.0, 180.0])
    out = _batched_times_solve()(
        _stack(planets), _stack(vehicles), _stack(entries), jnp.asarray(sigmas), times
    )
    for i, (p, e) in enumerate(zip(planets, entries, strict=True)):
        pr = _params(p, vehicles[i])
        c0 = _jacobi(pr, e.altitude, e.latitude, e.speed)
        ok = np.asarray(out.reached[i])
        assert ok.sum() >= 2
        c = _jacobi(pr, out.altitude[i][ok], out.latitude[i][ok], out.speed[i][ok])
        assert _rel(c, c0 + 0 * c) < 1e-10
        # and the reference's own definition agrees with this one
        state = [float(e.altitude), float(e.longitude), float(e.latitude), float(e.speed),
                 float(e.flight_path_angle), float(e.heading)]  # fmt: skip
        np.testing.assert_allclose(ref.jacobi_constant(pr, state), c0, rtol=1e-13)


def _jacobi(pr, alt, lat, speed):
    r = pr["R"] + np.asarray(alt)
    s = np.sin(np.asarray(lat))
    potential = pr["mu"] / r * (1 - pr["J2"] * (pr["R"] / r) ** 2 * (3 * s**2 - 1) / 2)
    return 0.5 * np.asarray(speed) ** 2 - potential - 0.5 * (pr["omega"] * r) ** 2 * (1 - s**2)


# --------------------------------------------------------------------------------------
# gradients
# --------------------------------------------------------------------------------------
@pytest.mark.parametrize("kernel", ["diffrax", pytest.param("fast", marks=pytest.mark.slow)])
def test_gradients_match_central_differences(kernel):
    """d(crossrange, latitude, downrange at 150 s) / d(bank magnitude, reversal time,
    rotation rate, a C_D value of an aero table) by reverse mode against central
    differences, on either integrator."""
    entry = je.EntryState3D.from_degrees(120e3, 7300.0, -2.0, 30.0, 20.0, 60.0)
    times = jnp.array([150.0])
    speeds = jnp.array([3000.0, 5000.0, 6500.0, 7500.0])

    def outputs(x):
        magnitude, switch, omega, cd = x
        planet = eqx.tree_at(lambda p: p.rotation_rate, EARTH, omega)
        aero = je.aero.Tabulated(
            speeds, jnp.array([0.30, 0.33, 0.35, 0.36]), jnp.stack([1.1, 1.15, cd, 1.25])
        )
        vehicle = je.Vehicle(aero=aero, area_over_mass=0.008)
        bank = Reversals(ConstantSchedule(magnitude), jnp.stack([switch]), width=5.0)
        t = je.solve_exact(planet, vehicle, entry, bank=bank, times=times, rtol=1e-11,
                           atol=1e-13, kernel=kernel)  # fmt: skip
        return jnp.stack([t.crossrange[0] / 1e3, t.latitude[0], t.downrange[0] / 1e3])

    x0 = jnp.array([np.deg2rad(60.0), 70.0, 7.292115e-5, 1.2])
    jac = np.asarray(jax.jit(jax.jacrev(outputs))(x0))
    f = jax.jit(outputs)
    steps = np.array([1e-4, 1e-2, 1e-7, 1e-4])
    for k, h in enumerate(steps):
        e = np.zeros(4)
        e[k] = h
        fd = (np.asarray(f(x0 + e)) - np.asarray(f(x0 - e))) / (2 * h)
        np.testing.assert_allclose(jac[:, k], fd, rtol=2e-5, atol=1e-6 * np.abs(fd).max())
    assert np.all(np.abs(jac) > 0)  # each parameter moves each output


# --------------------------------------------------------------------------------------
# frames and the hyperbolic arrival
# --------------------------------------------------------------------------------------
def test_inertial_conversions_against_reference():
    rng = np.random.default_rng(3)
    n = 20
    e = je.EntryState3D(
        rng.uniform(0, 200e3, n),
        rng.uniform(100, 11000, n),
        rng.uniform(-1.2, 1.2, n),
        rng.uniform(-np.pi, np.pi, n),
        rng.uniform(-1.4, 1.4, n),
        rng.uniform(-np.pi, np.pi, n),
    )
    for t in (0.0, 1234.5):
        pos, vel = e.to_inertial(EARTH, time=t)
        back = je.EntryState3D.from_inertial(EARTH, pos, vel, time=t)
        for name in ("altitude", "speed", "flight_path_angle", "longitude", "latitude"):
            np.testing.assert_allclose(getattr(back, name), getattr(e, name), rtol=1e-12,
                                       atol=1e-9)  # fmt: skip
        np.testing.assert_allclose(np.cos(back.heading - e.heading), 1.0, atol=1e-12)
        for i in range(n):
            state = [float(getattr(e, k)[i]) for k in ("altitude", "longitude", "latitude",
                                                         "speed", "flight_path_angle",
                                                         "heading")]  # fmt: skip
            p_ref, v_ref = ref.relative_to_inertial(
                float(EARTH.radius), float(EARTH.rotation_rate), state, t
            )
            np.testing.assert_allclose(pos[i], p_ref, rtol=1e-13, atol=1e-6)
            np.testing.assert_allclose(vel[i], v_ref, rtol=1e-13, atol=1e-9)


def test_hyperbolic_arrival_closed_forms():
    """The interface state of a hyperbolic arrival has the hyperbola's energy and angular
    momentum (inertially), whatever the rotation."""
    mars = je.planets.MARS
    v_inf = np.array([2500.0, 4000.0, 6500.0])
    rp = np.array([20e3, 40e3, 60e3])
    e = je.EntryState3D.from_hyperbolic(
        mars, v_inf, rp, 125e3, longitude=0.3, latitude=np.array([-0.4, 0.1, 0.7]),
        heading=np.array([0.2, 1.5, 3.0]),
    )  # fmt: skip
    pos, vel = e.to_inertial(mars)
    r = np.linalg.norm(pos, axis=-1)
    v = np.linalg.norm(vel, axis=-1)
    mu = float(mars.mu)
    np.testing.assert_allclose(r, float(mars.radius) + 125e3, rtol=1e-14)
    np.testing.assert_allclose(0.5 * v**2 - mu / r, 0.5 * v_inf**2, rtol=1e-12)
    r_p = float(mars.radius) + rp
    h = np.linalg.norm(np.cross(pos, vel), axis=-1)
    np.testing.assert_allclose(h, r_p * np.sqrt(v_inf**2 + 2 * mu / r_p), rtol=1e-12)
    assert np.all(np.sum(pos * vel, axis=-1) < 0)  # inbound
    with pytest.raises(ValueError, match="periapsis_altitude"):
        je.EntryState3D.from_hyperbolic(mars, 3000.0, 130e3, 125e3)


# --------------------------------------------------------------------------------------
# input checks and the bank programs
# --------------------------------------------------------------------------------------
def test_bad_input_named():
    e = je.EntryState3D.from_degrees(120e3, 7000.0, -3.0, 0.0, 90.0, 0.0)
    with pytest.raises(ValueError, match="entry.latitude"):
        je.solve_exact(EARTH, VEHICLE, e, times=[10.0])
    ok = je.EntryState3D.from_degrees(120e3, 7000.0, -3.0)
    with pytest.raises(ValueError, match="bank applies to the 3-DOF"):
        je.solve_exact(EARTH, VEHICLE, ok.planar, times=[10.0], bank=0.5)
    with pytest.raises(ValueError, match="equations"):
        je.solve_exact(EARTH, VEHICLE, ok, times=[10.0], equations="reduced")
    with pytest.raises(ValueError, match="bank must be"):
        je.solve_exact(EARTH, VEHICLE, ok, times=[10.0], bank=np.nan)
    in_mach = PiecewiseLinear(jnp.array([1.0, 30.0]), jnp.array([0.1, 0.5]), variable="mach")
    with pytest.raises(ValueError, match="bank .* reads the Mach number"):
        je.solve_exact(EARTH, VEHICLE, ok, times=[10.0], bank=in_mach)
    with pytest.raises(ValueError, match="rotation_rate"):
        eqx.tree_at(lambda p: p.rotation_rate, EARTH, np.inf).__check_init__()


@pytest.mark.slow
def test_traced_bad_latitude_flags_only_its_element():
    lat = jnp.array([0.3, 2.0, -0.2])  # the middle one is past the pole
    entry = je.EntryState3D(jnp.full(3, 120e3), jnp.full(3, 7000.0), jnp.full(3, -0.05),
                            jnp.zeros(3), lat, jnp.full(3, 1.0))  # fmt: skip
    out = jax.vmap(lambda e: je.solve_exact(EARTH, VEHICLE, e, altitudes=jnp.array([60e3])))(entry)
    assert list(np.asarray(out.status)) == [je.Status.REACHED, je.Status.INVALID_INPUT,
                                            je.Status.REACHED]  # fmt: skip
    assert np.all(np.isfinite(np.asarray(out.altitude)[[0, 2]]))
    assert np.all(np.isnan(np.asarray(out.altitude)[1]))


def test_reversals_schedule():
    def cond(**kw):
        base = dict(speed=7000.0, density=1e-5, altitude=80e3, entry_speed=7500.0,
                    entry_density=1e-6, time=0.0, flight_path_angle=-0.05,
                    circular_speed=7900.0, radius=6.371e6)  # fmt: skip
        base.update(kw)
        return je.aero.FlightCondition(**{k: jnp.asarray(v) for k, v in base.items()})

    by_time = Reversals(ConstantSchedule(1.0), jnp.array([50.0, 120.0]), width=0.5)
    values = [float(by_time(cond(time=t))) for t in (0.0, 80.0, 200.0)]
    np.testing.assert_allclose(values, [1.0, -1.0, 1.0], atol=1e-12)
    by_speed = Reversals(
        PiecewiseLinear(jnp.array([3000.0, 7000.0]), jnp.array([0.3, 1.2])),
        jnp.array([5000.0]),
        variable="speed",
        width=10.0,
        initial_sign=-1.0,
    )
    np.testing.assert_allclose(float(by_speed(cond(speed=7000.0))), -1.2, atol=1e-12)
    np.testing.assert_allclose(float(by_speed(cond(speed=3000.0))), 0.3, atol=1e-12)
    with pytest.raises(ValueError, match="width"):
        Reversals(ConstantSchedule(1.0), jnp.array([1.0]), width=0.0)


# --------------------------------------------------------------------------------------
# metrics and sweeps on the 3-DOF model
# --------------------------------------------------------------------------------------
HEATED = je.Vehicle(aero=je.aero.Constant(0.35, 1.2), area_over_mass=0.008, nose_radius=0.5)
FLOOR = je.Limits(floor_altitude=20e3)


@pytest.mark.slow
def test_metrics_equal_planar_without_rotation():
    """The metrics flight (peaks by root-found events, heat load, range, exit orbit) of
    the 3-DOF model equals the planar one in the planar special case."""
    entry = je.EntryState3D.from_degrees(120e3, 7400.0, -2.5)
    planar = je.metrics(STILL, HEATED, entry.planar, limits=FLOOR, **TIGHT)
    three = je.metrics(STILL, HEATED, entry, limits=FLOOR, **TIGHT)
    assert not isinstance(planar, je.Metrics3D) and isinstance(three, je.Metrics3D)
    assert int(three.status) == int(planar.status) == je.Status.HIT_FLOOR
    assert int(three.outcome) == int(planar.outcome)
    for name, value in vars(planar).items():
        if value is None or np.asarray(value).dtype.kind != "f":
            continue
        # altitudes at the floor are 20 km: relative; everything else relative too
        np.testing.assert_allclose(getattr(three, name), value, rtol=1e-9, err_msg=name)
    np.testing.assert_allclose(three.crossrange, 0.0, atol=1e-6)
    np.testing.assert_allclose(three.final_latitude, 0.0, atol=1e-14)


def test_metrics_against_reference_peak_and_end():
    """Over the rotating, oblate Earth, banked: the peak load factor and its time, and the
    end state at the floor, against the inertial Cartesian reference sampled densely."""
    entry = je.EntryState3D.from_degrees(120e3, 7400.0, -2.5, 40.0, 30.0, 110.0)
    sigma = np.deg2rad(35.0)
    m = je.metrics(EARTH, HEATED, entry, bank=sigma, limits=FLOOR, **TIGHT)
    assert int(m.status) == je.Status.HIT_FLOOR
    pr = _params(EARTH, HEATED)
    state0 = [float(entry.altitude), float(entry.longitude), float(entry.latitude),
              float(entry.speed), float(entry.flight_path_angle), float(entry.heading)]  # fmt: skip
    t_peak = float(m.peak_load_time)
    times = t_peak + np.linspace(-1.0, 1.0, 401)  # 5 ms apart around the peak
    states = ref.propagate(pr, state0, np.concatenate([times, [float(m.time_of_flight)]]),
                           sigma=sigma)  # fmt: skip
    h, v = states[:-1, 0], states[:-1, 3]
    q = 0.5 * pr["rho0"] * np.exp(-h / pr["H"]) * v**2
    load = q * pr["area_over_mass"] * np.hypot(pr["CL"], pr["CD"]) / 9.80665
    k = int(np.argmax(load))
    assert 0 < k < len(times) - 1  # the reference's maximum is inside the window
    np.testing.assert_allclose(m.peak_load_factor, load[k], rtol=1e-8)
    assert abs(times[k] - t_peak) <= 0.005
    end = states[-1]
    np.testing.assert_allclose(m.final_altitude, 20e3, rtol=1e-9)
    np.testing.assert_allclose(end[0], 20e3, rtol=1e-6)  # the floor crossing, in time
    for got, k in ((m.final_longitude, 1), (m.final_latitude, 2), (m.final_speed, 3),
                   (m.final_flight_path_angle, 4), (m.final_heading, 5)):  # fmt: skip
        np.testing.assert_allclose(got, end[k], rtol=1e-7)
    assert abs(float(m.crossrange)) > 10e3  # a 35 deg bank flies well off the great circle


def test_exit_orbit_is_inertial():
    """A skip-out over the rotating planet: the exit energy is that of the inertial
    velocity (planet-relative speed plus omega x r), not of the relative one."""
    entry = je.EntryState3D.from_degrees(120e3, 7800.0, -1.0, 0.0, 10.0, 80.0)
    m = je.metrics(EARTH, HEATED, entry, limits=FLOOR, **TIGHT)
    assert int(m.status) == je.Status.SKIPPED_OUT
    end = je.EntryState3D(m.final_altitude, m.final_speed, m.final_flight_path_angle,
                          m.final_longitude, m.final_latitude, m.final_heading)  # fmt: skip
    pos, vel = end.to_inertial(EARTH)
    r, v = np.linalg.norm(pos), np.linalg.norm(vel)
    np.testing.assert_allclose(m.exit_energy, 0.5 * v**2 - float(EARTH.mu) / r, rtol=1e-12)
    relative = 0.5 * float(m.final_speed) ** 2 - float(EARTH.mu) / r
    assert abs(float(m.exit_energy) - relative) > 1e5  # eastward: rotation adds energy


@pytest.mark.slow
def test_sweep_of_3dof_entries_is_the_batch_of_metrics():
    n = 6
    rng = np.random.default_rng(2)
    entry = je.EntryState3D.from_degrees(
        np.full(n, 120e3), rng.uniform(7000, 7600, n), rng.uniform(-3, -1.5, n),
        np.zeros(n), rng.uniform(-50, 50, n), rng.uniform(0, 360, n),
    )  # fmt: skip
    result = je.sweep(EARTH, HEATED, entry, bank=0.4, limits=FLOOR, batch_size=3, **TIGHT)
    cols = result.columns()
    for i in range(n):
        one = jax.tree.map(lambda x, i=i: x[i], entry)
        m = je.metrics(EARTH, HEATED, one, bank=0.4, limits=FLOOR, **TIGHT)
        for name in ("crossrange", "final_latitude", "peak_heat_rate", "downrange"):
            np.testing.assert_allclose(cols[name][i], getattr(m, name), rtol=1e-12)
    with pytest.raises(ValueError, match="bank applies to the 3-DOF"):
        je.sweep(EARTH, HEATED, entry.planar, bank=0.4)
    with pytest.raises(ValueError, match="bank, limits and options"):
        je.sweep(EARTH, HEATED, entry, bank=0.4, fn=lambda p, v, e: e.speed)


# --------------------------------------------------------------------------------------
# sensitivities and Monte Carlo on the 3-DOF model
# --------------------------------------------------------------------------------------
@pytest.mark.slow
def test_sensitivities_of_a_banked_entry_match_central_differences():
    entry = je.EntryState3D.from_degrees(120e3, 7300.0, -2.0, 10.0, 25.0, 70.0)
    params = ["entry.latitude", "bank.value", "planet.rotation_rate"]
    outs = ["crossrange", "final_latitude", "peak_load_factor"]
    sens = je.sensitivities(EARTH, HEATED, entry, parameters=params, outputs=outs, bank=0.6,
                            limits=FLOOR, mode="forward")  # fmt: skip

    @jax.jit
    def f(x):
        lat, sigma, omega = x
        planet = eqx.tree_at(lambda p: p.rotation_rate, EARTH, omega)
        e = eqx.tree_at(lambda s: s.latitude, entry, lat)
        m = je.metrics(planet, HEATED, e, bank=sigma, limits=FLOOR)
        return jnp.stack([m.crossrange, m.final_latitude, m.peak_load_factor])

    x0 = np.array([float(entry.latitude), 0.6, 7.292115e-5])
    np.testing.assert_allclose(sens.outputs, f(x0), rtol=1e-12)
    for k, h in enumerate([1e-5, 1e-5, 1e-7]):
        e = np.zeros(3)
        e[k] = h
        fd = (np.asarray(f(x0 + e)) - np.asarray(f(x0 - e))) / (2 * h)
        np.testing.assert_allclose(sens.jacobian[:, k], fd, rtol=1e-5, atol=1e-7 * abs(fd).max())
    with pytest.raises(ValueError, match="3-DOF entry"):
        je.sensitivities(EARTH, HEATED, entry.planar, parameters=["entry.speed"],
                         outputs=["crossrange"])  # fmt: skip
    with pytest.raises(ValueError, match="no bank"):
        je.sensitivities(EARTH, HEATED, entry.planar, parameters=["bank.value"],
                         outputs=["downrange"])  # fmt: skip


@pytest.mark.slow
def test_monte_carlo_of_bank_and_heading_dispersions():
    entry = je.EntryState3D.from_degrees(120e3, 7300.0, -2.0, 10.0, 25.0, 70.0)
    bank = Reversals(ConstantSchedule(np.deg2rad(50.0)), jnp.array([120.0]), width=3.0)
    mc = je.monte_carlo(
        EARTH, HEATED, entry, jax.random.key(0), bank=bank, limits=FLOOR,
        parameters=["bank.magnitude.value", "bank.switches[0]", "entry.heading"],
        outputs=["crossrange", "downrange"], std=[0.05, 10.0, 0.01], n=8, batch_size=4,
    )  # fmt: skip
    assert mc.ok.all()
    assert np.std(mc.values[:, 0]) > 1e3  # the dispersions move the crossrange [m]
    for i in (0, 5):
        magnitude, switch, heading = mc.samples[i]
        b = Reversals(ConstantSchedule(magnitude), jnp.array([switch]), width=3.0)
        e = eqx.tree_at(lambda s: s.heading, entry, jnp.asarray(heading))
        m = je.metrics(EARTH, HEATED, e, bank=b, limits=FLOOR)
        np.testing.assert_allclose(mc.values[i], [m.crossrange, m.downrange], rtol=1e-10)


@pytest.mark.slow
def test_mach_number_over_an_atmosphere_with_temperature():
    """Over the US76 atmosphere the trajectory carries the Mach number: the
    planet-relative speed over sqrt(gamma R T(h)) of the atmosphere's temperature."""
    entry = je.EntryState3D.from_degrees(120e3, 7400.0, -3.0, 0.0, 30.0, 45.0)
    t = je.solve_exact(je.planets.EARTH_US76, VEHICLE, entry, bank=0.5,
                       altitudes=jnp.array([100e3, 70e3, 40e3]))  # fmt: skip
    atm = je.planets.EARTH_US76.atmosphere
    temperature = np.asarray(atm.temperature(t.altitude))
    expect = np.asarray(t.speed) / np.sqrt(1.4 * 287.05287 * temperature)
    np.testing.assert_allclose(t.mach, expect, rtol=1e-12)
    assert 1 < float(t.mach[-1]) < float(t.mach[0])  # hypersonic, slowing
    assert je.solve_exact(EARTH, VEHICLE, entry, times=[10.0]).mach is None


# --------------------------------------------------------------------------------------
# corridors on the 3-DOF model
# --------------------------------------------------------------------------------------
CORRIDOR = dict(limit_value=10.0, tol_deg=1e-6, scan_points=9, bracket_deg=(-12.0, -2.0))


@pytest.mark.slow
def test_corridor_on_the_3dof_model():
    """Over a still, spherical planet, an equatorial eastward 3-DOF corridor is the planar
    one; over the rotating Earth each bound meets its definition, checked by metrics on
    both sides of it, and entering westward (against the rotation) changes the corridor."""
    planar = je.corridor(STILL, VEHICLE, 120e3, 11000.0, **CORRIDOR)
    three = je.corridor(STILL, VEHICLE, 120e3, 11000.0, heading=np.pi / 2, **CORRIDOR)
    tol = np.deg2rad(CORRIDOR["tol_deg"])
    for name in ("overshoot", "undershoot"):
        assert abs(float(getattr(three, name)) - float(getattr(planar, name))) <= 2 * tol
    # a batch of entry points (one heading per element; the latitude broadcast): eastward
    # and westward at once
    both = je.corridor(EARTH, VEHICLE, 120e3, 11000.0, latitude=0.3,
                       heading=jnp.array([1.2, -1.9]), **CORRIDOR)  # fmt: skip
    east, west = (jax.tree_util.tree_map(lambda x, k=k: x[k], both) for k in range(2))
    assert int(east.overshoot_status) == int(east.undershoot_status) == je.CorridorStatus.FOUND
    # against the rotation the planet-relative speed is the same but the inertial one is
    # lower: the skip boundary moves
    assert abs(float(east.overshoot) - float(west.overshoot)) > 100 * tol
    # the overshoot: captured with full lift down at the bound, skipped just shallower
    down = eqx.tree_at(lambda v: v.aero.lift, VEHICLE, -VEHICLE.aero.lift)
    for gamma, captured in ((float(east.overshoot), True), (float(east.overshoot) + 3 * tol,
                                                             False)):  # fmt: skip
        e = je.EntryState3D(120e3, 11000.0, gamma, 0.0, 0.3, 1.2)
        m = je.metrics(EARTH, down, e, interface_altitude=120e3, exit_altitude=120e3)
        assert bool(m.captured) == captured, gamma
    with pytest.raises(ValueError, match="latitude"):
        je.corridor(EARTH, VEHICLE, 120e3, 11000.0, latitude=2.0, **CORRIDOR)
    with pytest.raises(ValueError, match="share one length"):
        je.corridor(EARTH, VEHICLE, 120e3, 11000.0, latitude=jnp.zeros(2),
                    heading=jnp.zeros(3), **CORRIDOR)  # fmt: skip
    with pytest.raises(ValueError, match="leading axis length"):  # 2 speeds, 3 headings
        je.corridor(EARTH, VEHICLE, 120e3, jnp.array([1.1e4, 1.2e4]), heading=jnp.zeros(3),
                    **CORRIDOR)  # fmt: skip


@pytest.mark.slow
def test_the_fast_kernel_solves_the_3dof_model_as_the_diffrax_path_does():
    # altitude, time and dense outputs, a reversal program over the rotating, oblate
    # Earth; a steep dive ending vertical, a skip-out and a bad element in one batch
    entry = je.EntryState3D.from_degrees(120e3, 7400.0, -2.5, 30.0, 20.0, 60.0)
    bank = Reversals(ConstantSchedule(np.deg2rad(50.0)), jnp.array([80.0, 160.0]), width=5.0)
    alts = jnp.array([100e3, 70e3, 50e3, 30e3])
    times = jnp.array([50.0, 150.0, 250.0])
    out = {}
    for kernel in ("diffrax", "fast"):
        out[kernel] = je.solve_exact(
            EARTH, VEHICLE, entry, bank=bank, altitudes=alts, times=times, dense=16,
            rtol=1e-10, atol=1e-12, kernel=kernel,
        )  # fmt: skip
    a, b = out["diffrax"], out["fast"]
    assert bool(a.reached.all()) and bool(b.reached.all())
    for name in ("altitude", "speed", "flight_path_angle", "longitude", "latitude", "heading",
                 "time", "crossrange", "downrange"):  # fmt: skip
        x, y = np.asarray(getattr(a, name)), np.asarray(getattr(b, name))
        assert _rel(y, x, floor=1e-3) < 1e-8, name
    # one batch: a lift-down dive steepening to vertical, a lift-up skip-out, a negative
    # speed (a bad element: its own status, the others unharmed)
    batch = je.EntryState3D.from_degrees(
        jnp.array([120e3, 120e3, 120e3]), jnp.array([3000.0, 10500.0, -1.0]),
        jnp.array([-60.0, -1.0, -2.0]), jnp.zeros(3), jnp.zeros(3), jnp.full(3, 90.0),
    )  # fmt: skip
    banks = jnp.array([np.pi, 0.0, 0.0])
    ends = {}
    for kernel in ("diffrax", "fast"):
        tr = jax.vmap(
            lambda e, s, kernel=kernel: je.solve_exact(
                EARTH, VEHICLE, e, bank=s, times=jnp.array([3000.0]), kernel=kernel
            )
        )(batch, banks)
        ends[kernel] = ([int(x) for x in tr.status], np.asarray(tr.final_time))
    assert ends["fast"][0] == ends["diffrax"][0]
    assert ends["fast"][0] == [je.Status.VERTICAL, je.Status.SKIPPED_OUT, je.Status.INVALID_INPUT]
    np.testing.assert_allclose(ends["fast"][1][:2], ends["diffrax"][1][:2], rtol=1e-7)
    # metrics runs the 3-DOF model on the fast kernel too
    # (tests/test_fast_three_dof_metrics.py compares it with the diffrax path)
    m = je.metrics(EARTH, VEHICLE, entry, bank=bank, kernel="fast")
    assert int(m.status) in (je.Status.HIT_FLOOR, je.Status.SKIPPED_OUT, je.Status.VERTICAL)
