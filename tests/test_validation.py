"""Bad input raises a ValueError naming the argument and its range, before compilation."""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxentry as je

PLANET = je.planets.EARTH_1963
VEHICLE = je.Vehicle(0.5, je.aero.Constant(0.0, 0.5))
ALTS = np.array([250e3, 200e3])


def _solve(entry=None, vehicle=VEHICLE, **kw):
    entry = je.EntryState.from_degrees(300e3, 30e3, -5.0) if entry is None else entry
    kw.setdefault("altitudes", ALTS)
    return je.solve_exact(PLANET, vehicle, entry, **kw)


@pytest.mark.parametrize("speed", [0.0, -10.0, np.nan])
def test_bad_speed(speed):
    with pytest.raises(ValueError, match=r"entry.speed must be finite and > 0"):
        _solve(je.EntryState.from_degrees(300e3, speed, -5.0))


def test_negative_altitude():
    with pytest.raises(ValueError, match=r"entry.altitude must lie in \[0.0, inf\]"):
        _solve(je.EntryState.from_degrees(-1.0, 30e3, -5.0))


@pytest.mark.parametrize("am", [0.0, -1.0, np.nan])
def test_bad_area_over_mass(am):
    with pytest.raises(ValueError, match=r"area_over_mass must be finite and > 0"):
        je.Vehicle(am, je.aero.Constant(0.0, 0.5))


@pytest.mark.parametrize(
    "alts, msg",
    [
        (np.array([]), "non-empty"),
        (np.array([200e3, 250e3]), "strictly descending"),
        (np.array([200e3, 200e3]), "strictly descending"),
        (np.array([310e3, 200e3]), r"altitudes must lie in \(floor_altitude, entry.altitude\]"),
        (np.array([200e3, -1.0]), "above floor_altitude"),
        (np.array([200e3, np.nan]), "finite"),
    ],
)
def test_bad_altitudes(alts, msg):
    with pytest.raises(ValueError, match=msg):
        _solve(altitudes=alts)


def test_bad_options():
    with pytest.raises(ValueError, match="equations must be one of"):
        _solve(equations="simplified")
    with pytest.raises(ValueError, match="at least one of altitudes, times or dense"):
        _solve(altitudes=None)
    with pytest.raises(ValueError, match="times must be strictly increasing"):
        _solve(altitudes=None, times=np.array([10.0, 5.0]))
    with pytest.raises(ValueError, match="dense must be an int >= 2"):
        _solve(dense=1)
    with pytest.raises(ValueError, match="flight_path_angle must lie in"):
        _solve(je.EntryState(300e3, 30e3, 2.0))


def test_model_parameter_checks():
    with pytest.raises(ValueError, match="scale_height must be finite and > 0"):
        je.atmosphere.Exponential(1.0, 0.0)
    with pytest.raises(ValueError, match="radius must be finite and > 0"):
        je.Planet(-1.0, 1.0, je.atmosphere.Exponential(1.0, 1.0))
    with pytest.raises(ValueError, match="nose_radius must be finite and > 0"):
        je.Vehicle(0.5, je.aero.Constant(0.0, 0.5), nose_radius=0.0)
    with pytest.raises(ValueError, match=r"altitudes must be strictly increasing; got \[0.0, 2.0"):
        je.atmosphere.Tabulated([0.0, 2.0, 1.0], [1.0, 0.5, 0.2])
    # every table axis is checked by the same rule, naming the argument and showing it
    with pytest.raises(ValueError, match=r"speeds must be strictly increasing; got \[1.0, 3.0"):
        je.aero.Tabulated([1.0, 3.0, 2.0], [0.1, 0.2, 0.3], [1.0, 1.1, 1.2])
    with pytest.raises(ValueError, match="knots must be strictly increasing"):
        je.programs.PiecewiseLinear([0.0, 5.0, 5.0], [0.1, 0.2, 0.3], variable="time")
    with pytest.raises(ValueError, match="mach must be strictly increasing"):
        je.aero.MachTable([2.0, 1.0], [0.1, 0.2], [1.0, 1.1])


def test_traced_bad_input_gives_a_status_not_an_exception():
    def one(v):
        return _solve(je.EntryState(300e3, v, np.deg2rad(-5.0))).status

    st = jax.jit(jax.vmap(one))(jnp.array([30e3, 0.0, jnp.nan]))
    expected = [je.Status.REACHED, je.Status.INVALID_INPUT, je.Status.INVALID_INPUT]
    assert list(np.asarray(st)) == expected


def test_a_batched_entry_outside_vmap_says_how_to_batch():
    """solve_exact and metrics fly one trajectory: an entry with a batch axis is refused
    before tracing (it used to fail deep inside the solver, naming nothing), while the same
    call under jax.vmap still runs."""
    angles = np.deg2rad([-5.0, -6.0])
    entry = je.EntryState(300e3, 30e3, angles)
    calls = {"solve_exact": _solve, "metrics": lambda e: je.metrics(PLANET, VEHICLE, e)}
    for name, call in calls.items():
        message = rf"{name} flies one trajectory: entry.flight_path_angle must be a scalar"
        with pytest.raises(ValueError, match=message + r"; got shape \(2,\).*jaxentry.sweep"):
            call(entry)
    st = jax.vmap(lambda g: _solve(je.EntryState(300e3, 30e3, g)).status)(angles)
    assert list(np.asarray(st)) == [je.Status.REACHED] * 2


VEH = je.Vehicle(area_over_mass=0.01, aero=je.aero.Constant(0.3, 1.2))


def test_an_angle_in_degrees_given_as_radians_suggests_from_degrees():
    entry = je.EntryState(120e3, 7500.0, -6.0)  # -6 "degrees" read as radians
    with pytest.raises(ValueError, match=r"\[-1.5708, 1.5708\] rad; got -6.0.*from_degrees"):
        je.metrics(je.planets.EARTH, VEH, entry)


def test_forward_mode_of_the_default_adjoint_says_which_adjoint_to_pass():
    def speed(g):
        entry = je.EntryState(120e3, 7.5e3, g)
        return je.solve_exact(je.planets.EARTH, VEH, entry, altitudes=jnp.array([60e3])).speed

    with pytest.raises(TypeError, match=r"adjoint=diffrax.ForwardMode\(\)"):
        jax.jacfwd(speed)(-0.1)


def test_load_factor_in_the_planets_own_gravity():
    fields = {f.name: np.array(0.0) for f in dataclasses.fields(je.Metrics)}
    m = je.Metrics(**{**fields, "peak_load_factor": np.array(4.0)})
    for planet, ratio in ((je.planets.MARS, 2.63), (je.planets.EARTH, 0.9986)):
        g_local = float(planet.mu) / float(planet.radius) ** 2
        expected = 4.0 * float(planet.standard_gravity) / g_local
        assert float(m.peak_load_factor_in(planet)) == pytest.approx(expected, rel=1e-14)
        assert expected / 4.0 == pytest.approx(ratio, rel=2e-3)
