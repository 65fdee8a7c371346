"""Guided Monte Carlo campaigns in one call: ``monte_carlo(..., guidance=, flight=)``.

References: the same draws flown one by one with ``fly_guided`` on the problem that
``Dispersions.apply`` disperses (the hand-built campaign of the benchmarks), and
``capture_burns`` of each flown exit orbit. Bad arguments are named before compiling.
"""

import aerocapture_case as case
import jax
import numpy as np
import pytest

import jaxentry as je
from jaxentry.dispersions import Dispersions, Normal
from jaxentry.guidance import CrossrangeDeadband, OpenLoop

EARTH = je.planets.EARTH
CAPSULE = je.Vehicle(
    area_over_mass=1 / (300 * 1.45), aero=je.aero.Constant(0.35 * 1.45, 1.45), nose_radius=0.6
)
ENTRY = je.EntryState3D.from_degrees(120e3, 7500.0, -1.5, 0.0, 0.0, 60.0)
LAW = OpenLoop(np.deg2rad(60.0))
FLIGHT = dict(final_speed=600.0, cycle=2.0, substeps=1, max_time=700.0,
              lateral=CrossrangeDeadband(2e3, 5.0, initial_sign=1))  # fmt: skip
DISPERSIONS = Dispersions(
    {
        "planet.atmosphere.rho0": Normal(0.10, relative=True),
        "vehicle.aero.lift": Normal(0.05, relative=True),
        "entry.flight_path_angle": Normal(np.deg2rad(0.05)),
    }
)
OUTPUTS = ("range_error", "crossrange_error", "heat_load", "reversals", "final_time")
KEY = jax.random.PRNGKey(7)


def _campaign(**kw):
    args = dict(guidance=LAW, flight=FLIGHT, dispersions=DISPERSIONS, outputs=OUTPUTS, n=8)
    return je.monte_carlo(EARTH, CAPSULE, ENTRY, KEY, **(args | kw))


@pytest.mark.slow
def test_guided_campaign_is_the_draws_flown_one_by_one():
    mc = _campaign(n=12, batch_size=4)
    draws = DISPERSIONS.draw(KEY, np.arange(12))
    for i in (0, 5, 11):
        one = {k: v[i] for k, v in draws.items()}
        planet, vehicle, entry, _ = DISPERSIONS.apply((EARTH, CAPSULE, ENTRY, None), one)
        f = je.fly_guided(planet, vehicle, entry, LAW, **FLIGHT)
        assert int(f.status) == je.Status.REACHED
        want = np.array([float(getattr(f, n)) for n in OUTPUTS])
        np.testing.assert_allclose(mc.values[i], want, rtol=1e-9, atol=1e-6)
    assert mc.ok.all()
    # the campaign is really dispersed, and the statistics are of the samples
    assert np.std(mc.values[:, 0]) > 5e3
    np.testing.assert_allclose(mc.mean, mc.values.mean(axis=0), rtol=1e-12)
    # the sample table holds the flown inputs
    k = mc.parameter_names.index("planet.atmosphere.rho0")
    np.testing.assert_allclose(
        mc.samples[:, k], float(EARTH.atmosphere.rho0) * (1 + draws["planet.atmosphere.rho0"])
    )


@pytest.mark.slow
def test_aerocapture_campaign_burns_and_uncaptured_samples():
    """Open loop at a shallow bank: some samples skip out unbound (not ok, NaN values),
    the others' delta-v is capture_burns of their exit orbit."""
    law = OpenLoop(np.deg2rad(62.0))
    mc = je.monte_carlo(
        case.MARS, case.VEHICLE, case.ENTRY, KEY, guidance=law, flight=case.SETTINGS,
        dispersions=case.DISPERSIONS, n=32, batch_size=16,
        outputs=("exit_apoapsis_altitude", "exit_periapsis_altitude", "delta_v"),
        capture_orbit=(case.TARGET_PERIAPSIS, case.TARGET_APOAPSIS),
    )  # fmt: skip
    draws = case.DISPERSIONS.draw(KEY, np.arange(32))
    flights = jax.jit(jax.vmap(lambda d: case.fly(d, law)))(draws)
    apo = np.asarray(flights.exit_apoapsis_altitude)
    captured = np.isfinite(apo) & (np.asarray(flights.status) == je.Status.REACHED)
    assert 0 < captured.sum() < 32  # both kinds are in the campaign
    np.testing.assert_array_equal(mc.ok, captured)
    assert np.all(np.isnan(mc.values[~mc.ok]))
    burns = je.capture_burns(
        case.MARS, flights.exit_periapsis_altitude, flights.exit_apoapsis_altitude,
        target_periapsis_altitude=case.TARGET_PERIAPSIS,
        target_apoapsis_altitude=case.TARGET_APOAPSIS,
    )  # fmt: skip
    np.testing.assert_allclose(mc.values[mc.ok, 2], np.asarray(burns.total)[captured], rtol=1e-9)
    np.testing.assert_allclose(mc.values[mc.ok, 0], apo[captured], rtol=1e-9)


@pytest.mark.parametrize(
    "kw, words",
    [
        (dict(flight={"cycle": 1.0}), "final_speed"),
        (dict(flight=FLIGHT | {"cycles": 1.0}), "unknown keys ['cycles']"),
        (dict(flight=FLIGHT | {"cycle": -1.0}), "flight['cycle'] must"),
        (dict(flight=FLIGHT | {"final_speed": 9000.0}), "final_speed"),
        (dict(outputs=("peak_heat_rate",)), "output 'peak_heat_rate' of a guided campaign"),
        (dict(outputs=("delta_v",)), "capture_orbit"),
        (dict(outputs=("delta_v",), capture_orbit=(250e3, 2000e3)), "final_speed'] = None"),
        (dict(bank=0.5), "['bank'] do not apply"),
        (dict(rtol=1e-6), "['rtol'] do not apply"),
        (dict(guidance=None), "flight= and capture_orbit= belong to a guided campaign"),
        (dict(guidance="tracking"), "guidance must be a jaxentry.guidance law"),
    ],
)
def test_bad_guided_campaign_arguments_are_named_before_compiling(kw, words):
    with pytest.raises(ValueError) as err:
        _campaign(**kw)
    assert words in str(err.value)


def test_guided_campaign_needs_a_3dof_entry_and_a_nose_radius():
    with pytest.raises(ValueError, match="EntryState3D"):
        je.monte_carlo(
            EARTH, CAPSULE, je.EntryState.from_degrees(120e3, 7500.0, -1.5), KEY,
            guidance=LAW, flight=FLIGHT, dispersions=DISPERSIONS, outputs=OUTPUTS, n=8,
        )  # fmt: skip
    bare = je.Vehicle(area_over_mass=CAPSULE.area_over_mass, aero=CAPSULE.aero)
    with pytest.raises(ValueError, match="nose_radius"):
        je.monte_carlo(EARTH, bare, ENTRY, KEY, guidance=LAW, flight=FLIGHT,
                       dispersions=DISPERSIONS, outputs=OUTPUTS, n=8)  # fmt: skip
