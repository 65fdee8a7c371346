"""The traced path keeps the concrete path's promises (one test per failure found).

Each test here failed before the fix it names: traced nose radii, a hyperbolic flyby
classified as captured, heat outputs NaN beside a normal status, metrics failing on plain
case-1 entries that solve_exact flies, perturbed time-scheduled programs failing the
load-peak root find, ``MetricsOptions(adjoint=None)``, and optimise_program's limits and
convergence test.
"""

import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx
import pytest

import jaxentry as je
from jaxentry.aero import ParabolicPolar
from jaxentry.programs import LiftProgram, PiecewiseLinear
from jaxentry.solvers._rootfind import Chandrupatla

EARTH = je.planets.EARTH
FLOAT_FIELDS = [
    k
    for k, v in je.Metrics.__dataclass_fields__.items()
    if k
    not in (
        "status",
        "outcome",
        "complete",
        "n_skips",
        "heating",
        "exit_bound",
        "pressure_peaks",
    )  # fmt: skip
]
HEAT = ("peak_heat_rate", "peak_heat_rate_altitude", "peak_heat_rate_speed")
HEAT += ("peak_heat_rate_time", "heat_load")


def _assert_promise(m):
    """A normal status means finite outputs, except the three flagged cases."""
    ok = np.asarray(m.ok)
    for k in FLOAT_FIELDS:
        v = np.asarray(getattr(m, k))
        allowed = ~ok
        if k in HEAT:
            allowed = allowed | ~np.asarray(m.heating)
        if k.startswith("peak_dynamic_pressure") or k == "peak_stagnation_pressure":
            allowed = allowed | ~np.asarray(m.pressure_peaks)
        if k in ("capture_margin", "exit_apoapsis_altitude"):
            allowed = allowed | (~np.asarray(m.exit_bound) & (v == np.inf))
        bad = ~np.isfinite(v) & ~allowed
        assert not bad.any(), (k, np.flatnonzero(bad)[:5], v[bad][:5])
    assert np.all(np.asarray(m.outcome)[~ok] == je.Outcome.FAILED)


@pytest.fixture(scope="module")
def case1_metrics():
    """metrics over case-1 entry angles, one compiled kernel (vmap over the angle)."""
    planet, vehicle, entry, _ = je.paper.case(1)

    @jax.jit
    @jax.vmap
    def run(gamma):
        return je.metrics(planet, vehicle, je.EntryState(entry.altitude, entry.speed, gamma))

    return run


@pytest.mark.slow
def test_metrics_flies_the_case1_entries_that_used_to_fail(case1_metrics):
    # -3.4050405 and -3.44954495 deg gave SOLVER_FAILED (an unbracketed Newton root find of
    # the periapsis / heat-peak event hit its step limit); a dense sweep around them too
    deg = np.concatenate([[-3.4050405, -3.44954495], np.linspace(-3.47, -3.39, 254)])
    m = case1_metrics(jnp.deg2rad(deg))
    assert np.all(np.asarray(m.status) == je.Status.HIT_FLOOR), np.asarray(m.status)
    _assert_promise(m)
    # the peak load is continuous in the entry angle (no stray peak picked up)
    order = np.argsort(deg[2:])
    peak = np.asarray(m.peak_load_factor)[2:][order]
    assert np.max(np.abs(np.diff(peak))) < 0.01 * np.max(peak)


@pytest.mark.slow
def test_metrics_near_the_skip_boundary(case1_metrics):
    """A dense sweep across the skip/capture boundary of case 1: every solve ends
    normally, and the capture margin changes sign exactly once."""
    deg = np.linspace(-3.2, -3.45, 256)
    m = case1_metrics(jnp.deg2rad(deg))
    st = np.asarray(m.status)
    assert np.all(m.ok), dict(zip(*np.unique(st, return_counts=True), strict=True))
    _assert_promise(m)
    margin = np.asarray(m.capture_margin)
    assert np.sum(np.diff(np.sign(margin)) != 0) == 1


@pytest.mark.slow
def test_perturbed_time_program_never_fails_a_solve():
    """A time-scheduled lift program moved by 1e-7 per parameter: the load-peak root find
    used to fail where the load factor has a local minimum next to a peak."""
    planet, _, entry, _ = je.paper.case(2)
    knots = jnp.linspace(0.0, 400.0, 6)
    base = jnp.array([0.6, 0.2, -0.3, 0.5, 0.1, 0.4])

    @jax.jit
    @jax.vmap
    def run(delta):
        prog = PiecewiseLinear(knots, base + delta, variable="time")
        vehicle = je.Vehicle(1.0, ParabolicPolar(LiftProgram(prog), 0.4, 0.6))
        return je.metrics(planet, vehicle, entry, floor_altitude=100e3, stop_at_apex=False)

    rng = np.random.default_rng(7)
    deltas = 1e-7 * rng.integers(-8, 9, size=(96, 6))
    m = run(jnp.asarray(deltas))
    assert np.all(m.ok), np.asarray(m.status)
    _assert_promise(m)
    # a 1e-7 change moves the metrics by O(1e-7), not by a jump
    spread = np.ptp(np.asarray(m.peak_load_factor)) / float(np.mean(m.peak_load_factor))
    assert spread < 1e-4


@pytest.mark.slow
def test_traced_nose_radius_is_checked_like_a_concrete_one():
    vehicle = je.Vehicle(0.01, je.aero.Constant(0.3, 1.0), nose_radius=1.0)
    entry = je.EntryState(120e3, 7500.0, -0.1)
    for bad in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(ValueError, match="nose_radius must be finite and > 0"):
            je.Vehicle(0.01, je.aero.Constant(0.3, 1.0), nose_radius=bad)

    @jax.jit
    @jax.vmap
    def run(rn):
        v = je.Vehicle(vehicle.area_over_mass, vehicle.aero, nose_radius=rn)
        return je.metrics(EARTH, v, entry)

    m = run(jnp.array([1.0, 0.0, -1.0, jnp.nan, jnp.inf, 1.0]))
    st = np.asarray(m.status)
    assert st[0] == je.Status.HIT_FLOOR and st[5] == je.Status.HIT_FLOOR
    assert np.all(st[1:5] == je.Status.INVALID_INPUT)
    assert np.all(np.asarray(m.outcome)[1:5] == je.Outcome.FAILED)
    assert np.all(np.asarray(m.heating) == [True, False, False, False, False, True])
    _assert_promise(m)
    # the valid elements are not affected by the invalid ones
    alone = je.metrics(EARTH, vehicle, entry)
    assert float(m.peak_heat_rate[0]) == pytest.approx(float(alone.peak_heat_rate), rel=1e-12)


@pytest.mark.slow
def test_heat_outputs_without_a_nose_radius_are_flagged():
    vehicle = je.Vehicle(0.01, je.aero.Constant(0.3, 1.0))
    m = je.metrics(EARTH, vehicle, je.EntryState(120e3, 7500.0, -0.1))
    assert m.ok and not bool(m.heating)
    assert np.isnan(float(m.heat_load)) and np.isnan(float(m.peak_heat_rate))
    assert np.isfinite(float(m.peak_load_factor))
    _assert_promise(m)


def test_hyperbolic_flyby_has_its_own_outcome():
    vehicle = je.Vehicle(0.01, je.aero.Constant(0.3, 1.0), nose_radius=1.0)
    m = je.metrics(EARTH, vehicle, je.EntryState(100e6, 5000.0, -0.5))
    assert int(m.status) == je.Status.TIME_LIMIT
    assert int(m.outcome) == je.Outcome.FLYBY  # was CAPTURED
    assert not bool(m.exit_bound) and float(m.capture_margin) == np.inf  # was -inf
    _assert_promise(m)
    assert "hyperbolic" in je.Outcome.FLYBY.message


def test_time_limit_on_a_bound_orbit_is_in_flight():
    """A vehicle stopped by the time limit on a bound orbit is undecided, not captured."""
    vehicle = je.Vehicle(0.01, je.aero.Constant(0.3, 1.0), nose_radius=1.0)
    m = je.metrics(EARTH, vehicle, je.EntryState(120e3, 7500.0, -0.1), max_time=50.0)
    assert int(m.status) == je.Status.TIME_LIMIT
    assert int(m.outcome) == je.Outcome.IN_FLIGHT
    assert bool(m.exit_bound)
    _assert_promise(m)


def test_metrics_options_adjoint_none_means_the_default():
    opts = je.MetricsOptions(adjoint=None)  # was AttributeError inside the solve
    assert opts.adjoint is not None
    vehicle = je.Vehicle(0.01, je.aero.Constant(0.3, 1.0), nose_radius=1.0)
    m = je.metrics(EARTH, vehicle, je.EntryState(120e3, 7500.0, -0.1), options=opts)
    assert m.ok


def test_concrete_limits_are_checked_with_their_names():
    vehicle = je.Vehicle(0.01, je.aero.Constant(0.3, 1.0), nose_radius=1.0)
    entry = je.EntryState(120e3, 7500.0, -0.1)
    for kw, name in [
        (dict(max_time=0.0), "max_time"),
        (dict(min_speed=-1.0), "min_speed"),
        (dict(floor_altitude=130e3), "floor_altitude must be below entry.altitude"),
        (dict(exit_altitude=np.nan), "exit_altitude"),
    ]:
        with pytest.raises(ValueError, match=name):
            je.metrics(EARTH, vehicle, entry, **kw)
    with pytest.raises(ValueError, match="sutton_graves"):
        je.Planet(EARTH.radius, EARTH.mu, EARTH.atmosphere, sutton_graves=-1.0)


@pytest.mark.parametrize(
    "f, lo, hi, root",
    [
        (lambda t: jnp.cos(t) - t, 0.0, 1.0, 0.7390851332151607),
        (lambda t: (t - 0.3) ** 3, 0.0, 1.0, 0.3),  # flat at the root
        (lambda t: jnp.tanh(200 * (t - 0.999)), 0.0, 1.0, 0.999),  # root at the end
        (lambda t: jnp.where(t < 0.7, -1.0, 1.0), 0.0, 1.0, 0.7),  # a jump
        (lambda t: jnp.sin(9 * jnp.pi * t), 0.05, 1.05, None),  # several roots
    ],
)
def test_event_root_finder_stays_in_the_bracket_and_converges(f, lo, hi, root):
    solver = Chandrupatla(rtol=1e-11, atol=1e-13)
    sol = optx.root_find(
        lambda t, _: [f(t), 0.0 * t], solver, hi, options=dict(lower=lo, upper=hi), throw=False
    )
    t = float(sol.value)
    assert sol.result == optx.RESULTS.successful
    assert lo <= t <= hi
    if root is None:  # any of the roots, to the tolerance
        assert abs(np.sin(9 * np.pi * t)) < 1e-9
    else:
        assert t == pytest.approx(root, abs=1e-9)
    assert int(sol.stats["num_steps"]) < 60
