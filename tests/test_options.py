"""One options object and one limits object for every time-domain solve.

A user-supplied step-size controller and event root finder must reach every solve: the
spies below count their ``init`` calls, made once per ``diffeqsolve`` when it is traced,
so a count of zero after a call means that call's solves ignored the user's component.
"""

from __future__ import annotations

import dataclasses

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxentry as je
from jaxentry import paper
from jaxentry.aero import Constant
from jaxentry.planets import EARTH
from jaxentry.solvers._rootfind import Chandrupatla

COUNT = {"controller": 0, "root_finder": 0}


class SpyController(diffrax.PIDController):
    def init(self, *args, **kwargs):
        COUNT["controller"] += 1
        return super().init(*args, **kwargs)


class SpyRootFinder(Chandrupatla):
    def init(self, *args, **kwargs):
        COUNT["root_finder"] += 1
        return super().init(*args, **kwargs)


def _spy_options(tag: float, **kw) -> je.SolverOptions:
    # a distinct rtol per test: new static options, so the call is traced afresh
    return je.SolverOptions(
        stepsize_controller=SpyController(rtol=1e-7 * (1 + tag), atol=1e-9),
        root_finder=SpyRootFinder(rtol=1e-11, atol=1e-12),
        **kw,
    )


@pytest.fixture
def counts():
    COUNT.update(controller=0, root_finder=0)
    yield COUNT


def _reached(counts):
    return counts["controller"] > 0 and counts["root_finder"] > 0


CASE1 = paper.case(1)
VEHICLE = je.Vehicle(0.004, Constant(0.3, 1.0), nose_radius=1.0)
ENTRY = je.EntryState(120e3, 7500.0, np.deg2rad(-3.0))


def test_components_reach_solve_exact_and_metrics(counts):
    planet, vehicle, entry, alts = CASE1
    je.solve_exact(planet, vehicle, entry, altitudes=alts[1:4], options=_spy_options(1))
    assert _reached(counts)
    counts.update(controller=0, root_finder=0)
    je.metrics(EARTH, VEHICLE, ENTRY, options=_spy_options(2))
    assert _reached(counts)


@pytest.mark.slow
def test_components_reach_sweep_and_monte_carlo(counts):
    entries = je.EntryState(120e3, jnp.full(4, 7500.0), jnp.deg2rad(jnp.linspace(-4, -2, 4)))
    r = je.sweep(EARTH, VEHICLE, entries, options=_spy_options(3), batch_size=4)
    assert _reached(counts) and np.all(r.outputs.ok)
    counts.update(controller=0, root_finder=0)
    je.monte_carlo(
        EARTH, VEHICLE, ENTRY, jax.random.key(0), parameters=["entry.speed"],
        outputs=["peak_load_factor"], n=4, std=[10.0], options=_spy_options(4), batch_size=4,
    )  # fmt: skip
    assert _reached(counts)


@pytest.mark.slow
def test_components_reach_corridor(counts):
    c = je.corridor(
        EARTH, VEHICLE, 120e3, 11000.0, limit_value=10.0, tol_deg=1e-2, scan_points=3,
        bracket_deg=(-12.0, -1.0), options=_spy_options(5),
    )  # fmt: skip
    assert _reached(counts)
    assert int(c.overshoot_status) == je.CorridorStatus.FOUND
    assert int(c.undershoot_status) == je.CorridorStatus.FOUND
    assert -12.0 < float(c.undershoot_deg) < float(c.overshoot_deg) < -1.0


@pytest.mark.slow
def test_components_reach_both_solves_of_sensitivities(counts):
    opts = _spy_options(6)
    je.sensitivities(
        EARTH, VEHICLE, ENTRY, parameters=["entry.speed"], outputs=["peak_load_factor"],
        options=opts,
    )  # fmt: skip
    assert _reached(counts)
    counts.update(controller=0, root_finder=0)
    # speed@H outputs: solve_exact's solves, same options
    je.sensitivities(
        EARTH, VEHICLE, ENTRY, parameters=["entry.speed"], outputs=["speed@60000"],
        options=opts,
    )  # fmt: skip
    assert _reached(counts)


@pytest.mark.extended
def test_components_reach_fit_and_optimise(counts):
    from jaxentry.aero import ParabolicPolar, Polynomial

    planet, vehicle, entry, _ = paper.case(3)
    alts = np.linspace(300e3, 200e3, 4)
    target = je.FitTarget.from_trajectory(
        je.solve_exact(planet, vehicle, entry, altitudes=alts, rtol=1e-8)
    )
    lift = Polynomial([0.1, 0.0, 0.0], density_scale=1 / planet.radius)
    start = je.Vehicle(0.5, ParabolicPolar(lift, 0.4, 0.6))
    fit = je.fit_lift_program(
        planet, start, entry, target, max_iterations=2, options=_spy_options(7),
        limits=je.Limits(floor_altitude=1e3),
    )  # fmt: skip
    assert _reached(counts) and np.all(np.isfinite(np.asarray(fit.parameters)))
    counts.update(controller=0, root_finder=0)
    je.optimise_program(
        planet, start, entry, objective="peak_load_factor", max_outer=1, max_inner=2,
        limits=je.Limits(floor_altitude=100e3), options=_spy_options(8),
    )  # fmt: skip
    assert _reached(counts)
    with pytest.raises(ValueError, match="not both"):
        je.fit_lift_program(planet, start, entry, target, options=je.SolverOptions(),
                            solver_options={"rtol": 1e-8})  # fmt: skip


@pytest.mark.slow
def test_user_controller_changes_the_solution():
    """The controller is really used: a loose one moves the answer by about its tolerance."""
    planet, vehicle, entry, alts = CASE1
    ref = je.solve_exact(planet, vehicle, entry, altitudes=alts[1:])
    loose = je.solve_exact(
        planet, vehicle, entry, altitudes=alts[1:],
        options=je.SolverOptions(stepsize_controller=diffrax.PIDController(rtol=1e-4, atol=1e-6)),
    )  # fmt: skip
    err = np.max(np.abs(np.asarray(loose.speed) / np.asarray(ref.speed) - 1))
    assert 1e-9 < err < 1e-2
    fixed = je.solve_exact(
        planet, vehicle, entry, altitudes=alts[1:],
        options=je.SolverOptions(stepsize_controller=diffrax.ConstantStepSize(), dt0=1e-3),
    )  # fmt: skip
    assert int(fixed.status) == je.Status.REACHED
    np.testing.assert_allclose(fixed.speed, ref.speed, rtol=1e-6)


@pytest.mark.slow
def test_any_optimistix_root_finder_locates_the_events():
    """Scalar (Bisection) and unbracketed (Newton) root finders both work, to the default's
    answer, in solve_exact and metrics."""
    import optimistix as optx

    planet, vehicle, entry, alts = CASE1
    ref = je.solve_exact(planet, vehicle, entry, altitudes=alts[1:])
    ref_m = je.metrics(planet, vehicle, entry)
    for rf in (optx.Bisection(rtol=1e-13, atol=1e-13), optx.Newton(rtol=1e-12, atol=1e-12)):
        t = je.solve_exact(planet, vehicle, entry, altitudes=alts[1:], root_finder=rf)
        np.testing.assert_allclose(t.speed, ref.speed, rtol=1e-11)
    m = je.metrics(planet, vehicle, entry, root_finder=optx.Bisection(rtol=1e-12, atol=1e-12))
    np.testing.assert_allclose(m.peak_load_factor, ref_m.peak_load_factor, rtol=1e-9)
    np.testing.assert_allclose(m.peak_load_time, ref_m.peak_load_time, rtol=1e-7)


@pytest.mark.slow
def test_keywords_are_a_thin_layer_over_the_objects():
    planet, vehicle, entry, alts = CASE1
    a = je.solve_exact(planet, vehicle, entry, altitudes=alts[1:], rtol=1e-8, floor_altitude=1e3)
    b = je.solve_exact(
        planet, vehicle, entry, altitudes=alts[1:], options=je.SolverOptions(rtol=1e-8),
        limits=je.Limits(floor_altitude=1e3),
    )  # fmt: skip
    for f in dataclasses.fields(a):
        np.testing.assert_array_equal(getattr(a, f.name), getattr(b, f.name))
    m1 = je.metrics(EARTH, VEHICLE, ENTRY, max_time=900.0, max_events=4)
    m2 = je.metrics(
        EARTH, VEHICLE, ENTRY, limits=je.Limits(max_time=900.0),
        options=je.MetricsOptions(max_events=4),
    )  # fmt: skip
    for f in dataclasses.fields(m1):
        np.testing.assert_array_equal(getattr(m1, f.name), getattr(m2, f.name))
    assert je.MetricsOptions is je.SolverOptions


def test_limits_defaults_are_resolved_once():
    r = je.Limits().resolve(EARTH, ENTRY)
    assert float(r.floor_altitude) == 0.0
    assert float(r.interface_altitude) == float(ENTRY.altitude)
    assert float(r.exit_altitude) == float(ENTRY.altitude)
    np.testing.assert_allclose(r.min_speed, 1e-3 * np.sqrt(EARTH.mu / EARTH.radius))
    np.testing.assert_allclose(r.max_time, 20 * np.sqrt(EARTH.radius**3 / EARTH.mu))
    # the exit defaults to the interface, not the entry, when the interface is given
    r = je.Limits(interface_altitude=100e3).resolve(EARTH, ENTRY)
    assert float(r.exit_altitude) == 100e3


def test_mixing_objects_and_keywords_is_an_error():
    planet, vehicle, entry, alts = CASE1
    with pytest.raises(ValueError, match="either options or option keywords"):
        je.solve_exact(planet, vehicle, entry, altitudes=alts, options=je.SolverOptions(), rtol=1)
    with pytest.raises(ValueError, match="either limits or limit keywords"):
        je.metrics(EARTH, VEHICLE, ENTRY, limits=je.Limits(), min_speed=10.0)
    with pytest.raises(TypeError, match="unexpected option keyword"):
        je.metrics(EARTH, VEHICLE, ENTRY, rtoll=1e-8)
    with pytest.raises(ValueError, match="exit_altitude and limits.interface_altitude"):
        je.corridor(EARTH, VEHICLE, 120e3, 7500.0, limit_value=8.0,
                    limits=je.Limits(exit_altitude=150e3))  # fmt: skip
    with pytest.raises(ValueError, match="fn itself"):
        je.sweep(EARTH, VEHICLE, ENTRY, fn=lambda p, v, e: e.speed, rtol=1e-6)


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(stepsize_controller="pid"), "stepsize_controller must be a diffrax controller"),
        (dict(root_finder=1e-9), "root_finder must be an optimistix root finder"),
        (dict(solver=None, adjoint=1), "adjoint must be a diffrax adjoint"),
        (dict(dt0=-1.0), "dt0 must be > 0"),
        (dict(max_events=0), "max_events must be an int >= 1"),
    ],
)
def test_bad_options_name_the_field(kw, match):
    kw = {k: v for k, v in kw.items() if v is not None}
    with pytest.raises(ValueError, match=match):
        je.SolverOptions(**kw)


def test_bad_limits_name_the_limit():
    with pytest.raises(ValueError, match="min_speed"):
        je.metrics(EARTH, VEHICLE, ENTRY, limits=je.Limits(min_speed=-1.0))
    with pytest.raises(ValueError, match="floor_altitude"):
        je.Limits(floor_altitude=200e3).check(EARTH, ENTRY)


def test_event_tables_are_named():
    from jaxentry.solvers import _exact, _flight

    assert _exact.EVENTS.names == ("target", "floor", "exit", "min_speed", "vertical")
    assert _flight.EVENTS.names == (
        "floor", "exit", "min_speed", "vertical", "load_peak", "heat_peak", "periapsis", "apex",
    )  # fmt: skip
    statuses = {s.name: s.status for s in _flight.EVENTS.specs}
    assert statuses["floor"] == je.Status.HIT_FLOOR
    assert statuses["exit"] == je.Status.SKIPPED_OUT
    assert statuses["min_speed"] == je.Status.MIN_SPEED
    assert statuses["vertical"] == je.Status.VERTICAL
    with pytest.raises(ValueError, match="unique"):
        from jaxentry.solvers._events import FLOOR, EventTable

        EventTable([FLOOR, FLOOR])
