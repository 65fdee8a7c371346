"""The fast kernel (one Tsit5 integration per flight, events found after it) against the
diffrax path (a ``diffeqsolve`` per event segment), which stays as the reference:

* ``metrics`` on random entry states (hypothesis), skip-outs and floor hits included:
  same statuses and outcomes, every float to 1e-9 relative (altitudes near 0 to 1 mm);
* ``solve_exact`` outputs on the paper's cases and on random states, to 1e-9 relative;
* forward- and reverse-mode gradients of both within 1e-5 of central differences;
* corridor bounds unchanged to 1e-7 deg;
* the options: which kernel runs, and a clear error where the fast one cannot.
"""

from __future__ import annotations

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx
import pytest
from central_differences import central
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import jaxentry as je
from jaxentry import aero

EARTH = je.planets.EARTH
FAST, DIFFRAX = je.SolverOptions(kernel="fast"), je.SolverOptions(kernel="diffrax")
#: Metrics floats compared, with the absolute floor of their comparison (SI), far below
#: anything physical but above what atol = 1e-12 on a dimensionless state allows (a heat
#: load that small is dominated by atol: 1e-12 of w is ~1e-4 J/m^2).
FIELDS = {
    "peak_load_factor": 1e-10,
    "peak_load_altitude": 1e-2,
    "peak_load_speed": 1e-5,
    "peak_load_time": 1e-6,
    "peak_heat_rate": 1e-3,
    "peak_heat_rate_altitude": 1e-2,
    "peak_heat_rate_speed": 1e-5,
    "peak_heat_rate_time": 1e-6,
    "heat_load": 0.1,
    "min_altitude": 1e-2,
    "downrange": 1e-2,
    "time_of_flight": 1e-6,
    "final_altitude": 1e-2,
    "final_speed": 1e-5,
    "final_flight_path_angle": 1e-10,
    "capture_margin": 1e-2,
}
#: Fields of the extrema, which the diffrax path follows only up to max_events (the
#: fast kernel follows all): compared where the diffrax path was complete.
EXTREMA = (
    "n_skips",
    "outcome",
    "peak_load_factor",
    "peak_heat_rate",
    "min_altitude",
    "capture_margin",
)
# both at rtol 1e-11 so that each is well inside the 1e-9 they are compared at
FAST_M = FAST.replace(rtol=1e-11, atol=1e-13)
DIFFRAX_M = DIFFRAX.replace(rtol=1e-11, atol=1e-13, max_events=32)
# The diffrax path misses a peak when two extremum events fall in the same step: diffrax
# keeps only the first-listed event that fired, so a heat-rate peak just before a load
# peak in that step is never found, and the heat rate is read at the load peak instead
# (low by up to ~3e-4 here). The fast kernel finds both; its peaks match an independent
# scipy solve to 1e-8 (test_peaks_the_diffrax_path_misses, and tests/test_metrics.py).
# So the peaks are compared one-sided: the fast kernel's global peak is at least the
# diffrax path's (a value on the same trajectory), and within 1e-3 of it.
PEAK_VALUES = ("peak_load_factor", "peak_heat_rate")
PEAK_PLACES = (
    "peak_load_altitude",
    "peak_load_speed",
    "peak_load_time",
    "peak_heat_rate_altitude",
    "peak_heat_rate_speed",
    "peak_heat_rate_time",
)


def _vehicle(ld, beta):
    return je.Vehicle.from_ballistic_coefficient(beta, aero.Constant(ld, 1.0), nose_radius=0.5)


@jax.jit
def _both(h, v, g, ld, beta):
    def one(h, v, g, ld, beta, opts):
        return je.metrics(EARTH, _vehicle(ld, beta), je.EntryState(h, v, g), options=opts)

    fast = jax.vmap(lambda *a: one(*a, FAST_M))(h, v, g, ld, beta)
    ref = jax.vmap(lambda *a: one(*a, DIFFRAX_M))(h, v, g, ld, beta)
    return fast, ref


def _assert_metrics_agree(fast, ref, rtol=1e-9, place_rtol=1e-9):
    np.testing.assert_array_equal(fast.status, ref.status)
    done = np.asarray(ref.complete) | ~np.asarray(ref.ok)
    assert np.all(np.asarray(fast.complete) == np.asarray(ref.ok))
    np.testing.assert_array_equal(np.asarray(fast.outcome)[done], np.asarray(ref.outcome)[done])
    np.testing.assert_array_equal(np.asarray(fast.n_skips)[done], np.asarray(ref.n_skips)[done])
    # where the diffrax path missed a peak, its place is elsewhere: compare the rest
    exact = done.copy()
    for name in PEAK_VALUES:
        a, b = np.asarray(getattr(fast, name)), np.asarray(getattr(ref, name))
        ok = ~np.isnan(b) & done
        assert np.all(a[ok] >= b[ok] * (1 - rtol) - FIELDS[name]), name
        np.testing.assert_allclose(a[ok], b[ok], rtol=1e-3, err_msg=name)
        exact &= ~ok | np.isclose(a, b, rtol=rtol, atol=FIELDS[name])
    for name, floor in FIELDS.items():
        a, b = np.asarray(getattr(fast, name)), np.asarray(getattr(ref, name))
        np.testing.assert_array_equal(np.isnan(a), np.isnan(b), err_msg=name)
        ok = ~np.isnan(b) & (exact if name in PEAK_PLACES + PEAK_VALUES else True)
        ok &= done if name in EXTREMA else True
        tol = place_rtol if name in PEAK_PLACES else rtol
        np.testing.assert_allclose(a[ok], b[ok], rtol=tol, atol=floor, err_msg=name)


_BATCH = 8
_entries = st.tuples(
    st.lists(st.floats(60e3, 200e3), min_size=_BATCH, max_size=_BATCH),
    st.lists(st.floats(2e3, 12e3), min_size=_BATCH, max_size=_BATCH),
    st.lists(st.floats(-15.0, 2.0), min_size=_BATCH, max_size=_BATCH),
    st.lists(st.floats(-1.0, 1.0), min_size=_BATCH, max_size=_BATCH),
    st.lists(st.floats(30.0, 1000.0), min_size=_BATCH, max_size=_BATCH),
)


@pytest.mark.slow
# Skipped (issue 8) until two things were diagnosed: the peaks' places (below), and an
# entry climbing at the exit altitude, which the kernels ended differently (the fast one
# by its first step's end, the diffrax path by an event search that could miss a short
# climb and fall within one step); both now end it at t = 0 as a skip-out.
@settings(
    max_examples=6,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
@given(_entries)
def test_metrics_agree_with_the_diffrax_path_on_random_entries(batch):
    h, v, g, ld, beta = (jnp.asarray(x) for x in batch)
    fast, ref = _both(h, v, jnp.deg2rad(g), ld, beta)
    # The peaks' values at 1e-9, their places at 1e-3: at a maximum the value is flat, so
    # the place is ill-conditioned (a value known to eps places it to O(sqrt(eps))). On
    # shallow near-circular passes the heat-rate peak sits at a high periapsis where the
    # altitude, and so the heat rate, barely changes for seconds: there the two kernels'
    # peak values agreed within 1e-9 while their places differed by up to 1.0e-7 in speed
    # and 1.1e-4 in time (0.034 s of 304 s), each root-found to 1e-11 on a condition of
    # small slope.
    _assert_metrics_agree(fast, ref, place_rtol=1e-3)


@pytest.mark.slow
def test_metrics_agree_on_captures_skip_outs_and_floor_hits():
    # steep ballistic (floor), lifting captures, a shallow lifting skip-out, a climb at
    # entry, a lift-down dive
    h = jnp.array([120e3, 120e3, 120e3, 120e3, 120e3, 100e3])
    v = jnp.array([7800.0, 7800.0, 7800.0, 11000.0, 7800.0, 7000.0])
    g = jnp.deg2rad(jnp.array([-8.0, -1.5, -3.0, -4.0, 1.0, -2.0]))
    ld = jnp.array([0.0, 0.3, 0.3, 0.4, 0.3, -0.5])
    beta = jnp.array([300.0, 100.0, 100.0, 100.0, 100.0, 200.0])
    fast, ref = _both(h, v, g, ld, beta)
    statuses = set(np.asarray(ref.status).tolist())
    assert je.Status.HIT_FLOOR in statuses and je.Status.SKIPPED_OUT in statuses
    _assert_metrics_agree(fast, ref)


@pytest.mark.parametrize(
    "h, v, g, ld, beta",
    [
        (120e3, 11000.0, -4.0, 0.4, 100.0),  # a lifting skip-out
        (199989.0, 7825.0, -1.0, 0.0, 30.0),  # a long ballistic skip-out
    ],
)
def test_peaks_the_diffrax_path_misses(h, v, g, ld, beta):
    from test_metrics import _reference

    veh = _vehicle(ld, beta)
    e = je.EntryState.from_degrees(h, v, g)
    fast = je.metrics(EARTH, veh, e, options=FAST)
    old = je.metrics(EARTH, veh, e, options=DIFFRAX)
    assert int(fast.status) == int(old.status) == je.Status.SKIPPED_OUT
    am = float(veh.area_over_mass)
    _, load, qdot, peak = _reference(
        EARTH, am, ld, 1.0, 0.5, h, v, g, t_end=float(fast.time_of_flight)
    )
    t_q, q_pk = peak(qdot)
    t_n, n_pk = peak(load)
    np.testing.assert_allclose(float(fast.peak_heat_rate), q_pk, rtol=1e-8)
    np.testing.assert_allclose(float(fast.peak_heat_rate_time), t_q, rtol=1e-7)
    np.testing.assert_allclose(float(fast.peak_load_factor), n_pk, rtol=1e-8)
    np.testing.assert_allclose(float(fast.peak_load_time), t_n, rtol=1e-7)
    # the diffrax path missed the heat-rate peak: it read the heat rate at the load peak
    assert float(old.peak_heat_rate) < q_pk * (1 - 1e-7)
    np.testing.assert_allclose(float(old.peak_heat_rate_time), t_n, rtol=1e-7)


@pytest.mark.slow
def test_bad_element_in_a_batch_is_isolated():
    h = jnp.array([120e3, -5.0, 120e3])  # the second is below the floor: invalid
    v = jnp.array([7800.0, 7800.0, 7800.0])
    g = jnp.deg2rad(jnp.array([-3.0, -3.0, -5.0]))
    ld = jnp.array([0.3, 0.3, 0.0])
    beta = jnp.array([100.0, 100.0, 300.0])
    fast, ref = _both(h, v, g, ld, beta)
    assert int(fast.status[1]) == je.Status.INVALID_INPUT
    assert np.isnan(float(fast.peak_load_factor[1]))
    _assert_metrics_agree(fast, ref)
    one = je.metrics(
        EARTH, _vehicle(0.3, 100.0), je.EntryState.from_degrees(120e3, 7800.0, -3),
        options=FAST_M,
    )  # fmt: skip
    np.testing.assert_allclose(fast.peak_load_factor[0], one.peak_load_factor, rtol=1e-13)


# -- solve_exact ---------------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.parametrize("case", [1, 2, 3, 4])
def test_solve_exact_agrees_with_the_diffrax_path_on_the_paper_cases(case):
    planet, vehicle, entry, alts = je.paper.case(case)
    fast = je.solve_exact(planet, vehicle, entry, altitudes=alts, options=FAST)
    ref = je.solve_exact(planet, vehicle, entry, altitudes=alts, options=DIFFRAX)
    np.testing.assert_array_equal(fast.reached, ref.reached)
    assert int(fast.status) == int(ref.status)
    for name in ("speed", "flight_path_angle", "time", "downrange", "heat_integral"):
        np.testing.assert_allclose(getattr(fast, name), getattr(ref, name), rtol=1e-9)
    np.testing.assert_allclose(fast.altitude, alts, rtol=1e-12)
    times = np.linspace(0.0, float(ref.final_time), 9)
    fast = je.solve_exact(planet, vehicle, entry, times=times, dense=6, options=FAST)
    ref = je.solve_exact(planet, vehicle, entry, times=times, dense=6, options=DIFFRAX)
    np.testing.assert_array_equal(fast.reached, ref.reached)
    for name in ("altitude", "speed", "flight_path_angle", "downrange"):
        np.testing.assert_allclose(getattr(fast, name), getattr(ref, name), rtol=1e-9)


@jax.jit
def _exact_both(g, ld, v):
    alts = jnp.array([100e3, 80e3, 60e3, 40e3, 30e3])

    def one(g, ld, v, opts):
        e = je.EntryState(jnp.asarray(120e3), v, g)
        return je.solve_exact(EARTH, _vehicle(ld, 150.0), e, altitudes=alts, options=opts)

    return (
        jax.vmap(lambda *a: one(*a, FAST))(g, ld, v),
        jax.vmap(lambda *a: one(*a, DIFFRAX))(g, ld, v),
    )


@pytest.mark.slow
def test_solve_exact_agrees_on_random_states_with_skip_outs():
    rng = np.random.default_rng(7)
    g = jnp.deg2rad(jnp.asarray(rng.uniform(-8.0, -0.5, 32)))
    ld = jnp.asarray(rng.uniform(-0.5, 0.8, 32))
    v = jnp.asarray(rng.uniform(6000.0, 11000.0, 32))
    # and three that skip out
    g = g.at[:3].set(jnp.deg2rad(jnp.array([-0.5, -1.0, -0.8])))
    ld = ld.at[:3].set(jnp.array([1.0, 1.0, 0.9]))
    v = v.at[:3].set(11000.0)
    fast, ref = _exact_both(g, ld, v)
    np.testing.assert_array_equal(fast.status, ref.status)
    np.testing.assert_array_equal(fast.reached, ref.reached)
    assert je.Status.SKIPPED_OUT in set(np.asarray(ref.status).tolist())
    for name in ("speed", "flight_path_angle", "time", "downrange", "final_time"):
        a, b = np.asarray(getattr(fast, name)), np.asarray(getattr(ref, name))
        np.testing.assert_array_equal(np.isnan(a), np.isnan(b))
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-12, equal_nan=True)


# -- gradients -----------------------------------------------------------------------------


def _metric_loss(p, adjoint):
    gamma, ld = p
    e = je.EntryState(jnp.asarray(120e3), jnp.asarray(7800.0), gamma)
    opts = je.SolverOptions(kernel="fast", adjoint=adjoint, rtol=1e-12, atol=1e-14)
    m = je.metrics(EARTH, _vehicle(ld, 100.0), e, options=opts)
    return jnp.stack(
        [m.peak_load_factor, m.heat_load / 1e8, m.downrange / 1e6, m.peak_heat_rate / 1e6]
    )


@pytest.mark.extended
def test_metrics_gradients_of_the_fast_path_match_central_differences():
    p = jnp.array([np.deg2rad(-4.0), 0.3])
    fd = central(lambda q: _metric_loss(q, None), p, [1e-6, 1e-6])
    # reverse mode only: the fast kernel's forward mode is checked on solve_exact below
    # (the same loop and crossing derivatives), which saves a minute of compilation
    rev = jax.jacrev(lambda q: _metric_loss(q, None))(p)
    scale = np.abs(np.asarray(fd)).max(axis=1, keepdims=True)
    np.testing.assert_allclose(rev / scale, fd / scale, atol=1e-5)


def _exact_loss(p, adjoint):
    gamma, ld = p
    e = je.EntryState(jnp.asarray(120e3), jnp.asarray(7800.0), gamma)
    opts = je.SolverOptions(kernel="fast", adjoint=adjoint, rtol=1e-12, atol=1e-14)
    tr = je.solve_exact(
        EARTH, _vehicle(ld, 100.0), e, altitudes=jnp.array([80e3, 60e3, 40e3]), options=opts
    )
    return jnp.concatenate([tr.speed / 7800.0, tr.flight_path_angle, tr.time / 100.0])


@pytest.mark.slow
def test_solve_exact_gradients_of_the_fast_path_match_central_differences():
    p = jnp.array([np.deg2rad(-4.0), 0.3])
    fd = central(lambda q: _exact_loss(q, None), p, [1e-6, 1e-6])
    rev = jax.jacrev(lambda q: _exact_loss(q, None))(p)
    fwd = jax.jacfwd(lambda q: _exact_loss(q, diffrax.ForwardMode()))(p)
    scale = np.abs(np.asarray(fd)).max(axis=1, keepdims=True)
    np.testing.assert_allclose(rev / scale, fd / scale, atol=1e-5)
    np.testing.assert_allclose(fwd / scale, fd / scale, atol=1e-5)


# -- corridors -----------------------------------------------------------------------------


@pytest.mark.extended
def test_corridor_bounds_are_unchanged_to_1e_7_deg():
    speeds = jnp.array([7800.0, 9000.0, 11000.0])
    veh = _vehicle(jnp.array([0.3, 0.2, 0.4]), jnp.array([100.0, 300.0, 150.0]))

    def bounds(opts):
        c = je.corridor(
            EARTH, veh, 120e3, speeds, limit_value=8.0, tol_deg=1e-8,
            in_axes=(None, 0, None, 0), options=opts,
        )  # fmt: skip
        return c

    fast, ref = bounds(FAST), bounds(DIFFRAX)
    for name in ("overshoot_status", "undershoot_status"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(ref, name))
    for name in ("overshoot", "undershoot"):
        a = np.rad2deg(np.asarray(getattr(fast, name)))
        b = np.rad2deg(np.asarray(getattr(ref, name)))
        np.testing.assert_allclose(a, b, atol=1e-7, equal_nan=True)


# -- options -------------------------------------------------------------------------------


def test_kernel_choice_and_errors():
    assert not je.SolverOptions().use_fast_kernel  # opt-in in this release
    assert je.SolverOptions(kernel="auto").use_fast_kernel
    assert je.SolverOptions(kernel="auto", adjoint=diffrax.ForwardMode()).use_fast_kernel
    assert not je.SolverOptions(kernel="diffrax").use_fast_kernel
    assert not je.SolverOptions(kernel="auto", solver=diffrax.Dopri5()).use_fast_kernel
    rf = optx.Bisection(rtol=1e-9, atol=1e-9)
    assert not je.SolverOptions(kernel="auto", root_finder=rf).use_fast_kernel
    with pytest.raises(ValueError, match="kernel='fast'.*solver=Dopri5"):
        je.SolverOptions(kernel="fast", solver=diffrax.Dopri5())
    with pytest.raises(ValueError, match="kernel must be one of"):
        je.SolverOptions(kernel="numba")
    # the keyword form reaches the options
    m = je.metrics(
        EARTH, _vehicle(0.0, 300.0), je.EntryState.from_degrees(120e3, 7800.0, -8.0),
        kernel="diffrax",
    )  # fmt: skip
    assert int(m.status) == je.Status.HIT_FLOOR


@pytest.mark.parametrize("options", [FAST, DIFFRAX], ids=["fast", "diffrax"])
def test_an_entry_climbing_at_the_exit_altitude_skips_out_at_once(options):
    # by the definition of the exit altitude (the flight ends climbing through it; by
    # default it is the entry altitude): a short suborbital climb that falls back within
    # seconds (which the diffrax path's event search used to miss), a tiny climb (which
    # the fast kernel used to miss), a plain climb-out; level and descending entries fly
    h = jnp.array([161518.0, 60e3, 120e3, 120e3, 120e3])
    v = jnp.array([3170.3, 2000.0, 7800.0, 7800.0, 7800.0])
    g = jnp.deg2rad(jnp.array([0.327, 1e-9, 1.0, 0.0, -1.0]))
    veh = _vehicle(0.3, 100.0)

    @jax.jit
    def run(h, v, g):
        return jax.vmap(lambda *a: je.metrics(EARTH, veh, je.EntryState(*a), options=options))(
            h, v, g
        )

    m = run(h, v, g)
    status = np.asarray(m.status)
    np.testing.assert_array_equal(status[:3], je.Status.SKIPPED_OUT)
    np.testing.assert_array_equal(np.asarray(m.time_of_flight)[:3], 0.0)
    np.testing.assert_array_equal(np.asarray(m.final_altitude)[:3], np.asarray(h)[:3])
    np.testing.assert_array_equal(np.asarray(m.n_skips)[:3], 1)
    assert np.all(np.asarray(m.ok))
    assert np.all(status[3:] == je.Status.HIT_FLOOR)
    assert np.all(np.asarray(m.time_of_flight)[3:] > 100.0)


def _kepler_return_time(planet, h, v, gamma):
    """Seconds from radius r0 (descending) through periapsis back to r0 on the Kepler orbit."""
    mu, r0 = float(planet.mu), float(planet.radius) + h
    energy = v**2 / 2 - mu / r0
    a = -mu / (2 * energy)
    p = (r0 * v * np.cos(gamma)) ** 2 / mu
    e = np.sqrt(1 - p / a)
    nu = -np.arccos(np.clip((p / r0 - 1) / e, -1, 1))
    ecc = 2 * np.arctan(np.sqrt((1 - e) / (1 + e)) * np.tan(nu / 2))
    return 2 * abs(ecc - e * np.sin(ecc)) / np.sqrt(mu / a**3)


@pytest.mark.slow
def test_an_entry_descending_from_the_exit_altitude_exits_when_it_climbs_back():
    # found by the hypothesis test above (160.102 km, 8,267 m/s, -0.03125 deg, ballistic,
    # beta 30 kg/m^2; the exit altitude defaults to the entry's): the flight dips and
    # climbs back through its entry altitude 8 s later. The diffrax path used to report
    # the exit at t = 0: its first step spanned the dip and the climb, and the root find
    # returned the start, where the exit condition is zero. At 160 km drag barely acts:
    # the exit time is the Kepler orbit's return to the entry radius.
    h, v, g = 160102.0, 8267.0, np.deg2rad(-0.03125)
    kepler = _kepler_return_time(EARTH, h, v, g)
    assert 7.0 < kepler < 9.0
    arr = (jnp.array([h]), jnp.array([v]), jnp.array([g]))
    fast, ref = _both(*arr, jnp.array([0.0]), jnp.array([30.0]))
    assert int(fast.status[0]) == int(ref.status[0]) == je.Status.SKIPPED_OUT
    assert int(fast.n_skips[0]) == int(ref.n_skips[0]) == 1
    np.testing.assert_allclose(float(fast.time_of_flight[0]), kepler, rtol=1e-4)
    np.testing.assert_allclose(
        float(ref.time_of_flight[0]), float(fast.time_of_flight[0]), rtol=1e-8
    )
    # solve_exact on both kernels, with a first step (dt0, ~16 s) long enough to span the
    # dip and the climb: the exit is still the climb back, on both
    vehicle, entry = _vehicle(0.0, 30.0), je.EntryState(h, v, g)
    times = []
    for opts in (FAST_M, DIFFRAX_M):
        tr = je.solve_exact(
            EARTH, vehicle, entry, altitudes=jnp.array([100e3]), options=opts.replace(dt0=0.02)
        )
        assert int(tr.status) == je.Status.SKIPPED_OUT
        assert not bool(tr.reached[0])
        times.append(float(tr.final_time))
    np.testing.assert_allclose(times, float(fast.time_of_flight[0]), rtol=1e-8)
    # an entry just above the exit altitude (1e-13 of the radius, 0.6 mm) is at it
    up = EARTH.radius * 1e-13
    m = je.metrics(EARTH, vehicle, je.EntryState(h, v, g), exit_altitude=h - up, options=FAST_M)
    assert int(m.status) == je.Status.SKIPPED_OUT
    np.testing.assert_allclose(float(m.time_of_flight), float(fast.time_of_flight[0]), rtol=1e-8)
