"""Closed-loop guided flight (``fly_guided``) and the reference-tracking law.

References: the adaptive 3-DOF solve (``solve_exact``) for an open-loop constant bank; an
independent scipy simulation of the whole sampled loop (``reference_guidance.py``, written
from a specification without reading the library: navigation, reversal logic, actuator,
tracking law, DOP853 per cycle, the end speed as an event); open-loop flight of the same
program under the same dispersions; central differences for the gradients.

The case: a capsule (C_D A/m = 1/300 m^2/kg, L/D = 0.35) entering Earth's atmosphere
(rotating, J2) at 120 km, 7.5 km/s, -1.5 deg, heading 60 deg, flown on a 60 deg bank
program to 600 m/s, one guidance cycle a second, 20 deg/s and 10 deg/s^2 bank limits,
reversals on a deadband of 2 km + 5 s x speed.
"""

import functools

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
import reference_guidance as refg

import jaxentry as je
from jaxentry.guidance import BankLimits, CrossrangeDeadband, OpenLoop

EARTH = je.planets.EARTH
VEHICLE = je.Vehicle(area_over_mass=1 / (300 * 1.45), aero=je.aero.Constant(0.35 * 1.45, 1.45))
ENTRY = je.EntryState3D.from_degrees(120e3, 7500.0, -1.5, 0.0, 0.0, 60.0)
BANK = float(np.deg2rad(60.0))
LATERAL = CrossrangeDeadband(2e3, 5.0, initial_sign=1)  # the target is dead ahead
LIMITS = BankLimits(np.deg2rad(20.0), np.deg2rad(10.0))
SETTINGS = dict(final_speed=600.0, cycle=1.0, substeps=1, max_time=700.0)

# the campaign's dispersions (1 sigma): density scale 10 % (rho0), L/D 5 % (C_L), entry
# flight-path angle 0.05 deg, entry speed 5 m/s; normal, independent
N_CASES = 64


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


def _state0(entry):
    return [
        float(entry.altitude),
        float(entry.longitude),
        float(entry.latitude),
        float(entry.speed),
        float(entry.flight_path_angle),
        float(entry.heading),
    ]


@functools.cache
def _reference():
    return je.tracking_reference(
        EARTH, VEHICLE, ENTRY, BANK, lateral=LATERAL, bank_limits=LIMITS, **SETTINGS
    )


def _dispersed(rho_scale, ld_scale, dgamma, dspeed):
    planet = eqx.tree_at(lambda p: p.atmosphere.rho0, EARTH, EARTH.atmosphere.rho0 * rho_scale)
    vehicle = eqx.tree_at(lambda v: v.aero.lift, VEHICLE, VEHICLE.aero.lift * ld_scale)
    entry = eqx.tree_at(
        lambda e: (e.flight_path_angle, e.speed),
        ENTRY,
        (ENTRY.flight_path_angle + dgamma, ENTRY.speed + dspeed),
    )
    return planet, vehicle, entry


def _draws(n, seed=0):
    k = jax.random.split(jax.random.PRNGKey(seed), 4)
    return (
        1.0 + 0.10 * jax.random.normal(k[0], (n,)),
        1.0 + 0.05 * jax.random.normal(k[1], (n,)),
        np.deg2rad(0.05) * jax.random.normal(k[2], (n,)),
        5.0 * jax.random.normal(k[3], (n,)),
    )


def _law_dict(law):
    return dict(
        energy=np.asarray(law.energy),
        u_ref=np.asarray(law.u_ref),
        drag_ref=np.asarray(law.drag_ref),
        hdot_ref=np.asarray(law.altitude_rate_ref),
        range_ref=np.asarray(law.range_ref),
        F1=np.asarray(law.f1),
        F2=np.asarray(law.f2),
        F3=np.asarray(law.f3),
        gain=float(law.gain),
        cutoff_speed=float(law.cutoff_speed),
    )


# --------------------------------------------------------------------------------------
# the integrator and the loop against independent references
# --------------------------------------------------------------------------------------
@pytest.mark.slow
def test_open_loop_constant_bank_is_the_adaptive_3dof_solve():
    flight = je.fly_guided(EARTH, VEHICLE, ENTRY, OpenLoop(BANK), target=(0.3, 0.2), **SETTINGS)
    assert int(flight.status) == je.Status.REACHED
    t_end = float(flight.final_time)
    exact = je.solve_exact(
        EARTH, VEHICLE, ENTRY, bank=BANK, times=jnp.array([t_end]), rtol=1e-12, atol=1e-14
    )
    assert abs(float(exact.speed[0]) - 600.0) < 1e-3  # the end speed is root-found
    assert abs(float(flight.final_altitude) - float(exact.altitude[0])) < 0.05
    for name in ("longitude", "latitude", "heading", "flight_path_angle"):
        got, want = float(getattr(flight, "final_" + name)), float(getattr(exact, name)[0])
        assert abs(got - want) < 1e-8, name
    # the histories are the cycle starts
    active = np.asarray(flight.active)
    assert np.allclose(np.asarray(flight.time)[active], np.arange(active.sum()))
    assert np.all(np.isnan(np.asarray(flight.altitude)[~active]))


@pytest.mark.slow
def test_reversals_and_bank_limits_against_independent_reference():
    ref = _reference()
    flight = ref.flight  # the open-loop program with reversals and limits
    got = refg.fly_guided_reference(
        _params(EARTH, VEHICLE),
        _state0(ENTRY),
        BANK,
        cycle=1.0,
        final_speed=600.0,
        target=[float(x) for x in ref.target],
        deadband=(2e3, 5.0),
        initial_sign=1,
        bank_rate=float(LIMITS.rate),
        bank_acceleration=float(LIMITS.acceleration),
        max_time=700.0,
    )
    assert got["status"] == "ok"
    assert int(flight.reversals) == got["reversals"] >= 2
    n = len(got["history"]["times"])
    assert int(np.asarray(flight.active).sum()) == n
    bank = np.asarray(flight.bank)[:n]
    assert np.max(np.abs(bank - got["history"]["bank"])) < 1e-6
    assert np.max(np.abs(np.asarray(flight.bank_rate)[:n] - got["history"]["rate"])) < 1e-6
    assert abs(float(flight.final_time) - got["final_time"]) < 1e-3
    assert abs(float(flight.final_altitude) - got["altitude"]) < 0.5
    assert abs(float(flight.miss_distance) - got["range_to_go"]) < 0.5
    assert abs(float(flight.crossrange_error) - got["crossrange_to_go"]) < 0.5


@pytest.mark.slow
def test_bank_limits_are_respected():
    flight = _reference().flight
    active = np.asarray(flight.active)
    bank, rate = np.asarray(flight.bank)[active], np.asarray(flight.bank_rate)[active]
    assert np.max(np.abs(rate)) <= float(LIMITS.rate) * (1 + 1e-12)
    assert np.max(np.abs(np.diff(rate))) <= float(LIMITS.acceleration) * (1 + 1e-12)
    assert np.allclose(bank[1:], bank[:-1] + rate[:-1], atol=1e-12)  # the ramps join
    assert np.max(np.abs(rate)) > 0.9 * float(LIMITS.rate)  # a reversal reached the limit


@pytest.mark.slow
def test_tracking_law_against_independent_reference():
    ref = _reference()
    planet, vehicle, entry = _dispersed(1.15, 0.95, 0.0, 0.0)
    flight = ref.fly(planet, vehicle, entry)
    got = refg.fly_guided_reference(
        _params(planet, vehicle),
        _state0(entry),
        _law_dict(ref.guidance),
        cycle=1.0,
        final_speed=600.0,
        target=[float(x) for x in ref.target],
        deadband=(2e3, 5.0),
        initial_sign=1,
        bank_rate=float(LIMITS.rate),
        bank_acceleration=float(LIMITS.acceleration),
        max_time=700.0,
    )
    assert got["status"] == "ok" and int(flight.status) == je.Status.REACHED
    assert int(flight.reversals) == got["reversals"]
    n = len(got["history"]["times"])
    command = np.asarray(flight.bank_command)[:n]
    # the commands feed back the two integrators' differences (1e-9 relative) with gain
    assert np.max(np.abs(command - got["history"]["bank_command"])) < 1e-4
    assert abs(float(flight.miss_distance) - got["range_to_go"]) < 1.0
    assert abs(float(flight.final_time) - got["final_time"]) < 1e-3


# --------------------------------------------------------------------------------------
# the must-shows: tracking its reference
# --------------------------------------------------------------------------------------
@pytest.mark.slow
def test_guided_flight_without_dispersions_is_the_reference():
    ref = _reference()
    flight = ref.fly(EARTH, VEHICLE, ENTRY)
    assert int(flight.status) == je.Status.REACHED
    active = np.asarray(ref.flight.active)
    assert np.array_equal(np.asarray(flight.active), active)
    for name in ("altitude", "speed", "longitude", "latitude", "bank"):
        got, want = (
            np.asarray(getattr(flight, name))[active],
            np.asarray(getattr(ref.flight, name))[active],
        )
        assert np.max(np.abs(got - want)) <= 1e-6 * np.max(np.abs(want)), name
    assert abs(float(flight.miss_distance) - float(ref.flight.miss_distance)) < 1e-3
    assert int(flight.reversals) == int(ref.flight.reversals)


@pytest.mark.slow
def test_dispersed_range_error_falls_tenfold_against_open_loop():
    ref = _reference()
    draws = _draws(N_CASES)

    @jax.jit
    def campaign(law, *draws):
        return jax.vmap(lambda *d: ref.fly(*_dispersed(*d), guidance=law))(*draws)

    closed = campaign(ref.guidance, *draws)
    opened = campaign(ref.open_loop, *draws)
    assert np.all(np.asarray(closed.status) == je.Status.REACHED)
    assert np.all(np.asarray(opened.status) == je.Status.REACHED)
    rms = lambda x: float(np.sqrt(np.mean(np.asarray(x) ** 2)))  # noqa: E731
    assert rms(closed.range_error) <= rms(opened.range_error) / 10
    assert (
        np.max(np.abs(np.asarray(closed.range_error)))
        <= np.max(np.abs(np.asarray(opened.range_error))) / 10
    )
    # the open loop really is dispersed (not a trivially small spread)
    assert rms(opened.range_error) > 20e3


# --------------------------------------------------------------------------------------
# gradients, batches, bad input
# --------------------------------------------------------------------------------------
@pytest.mark.extended
def test_gradients_match_central_differences():
    ref = _reference()

    def miss(x):
        gain, rho_scale = x
        law = eqx.tree_at(lambda g: g.gain, ref.guidance, gain)
        flight = ref.fly(*_dispersed(rho_scale, 1.0, 0.0, 0.0), guidance=law)
        return flight.range_error, flight.reversals

    x0 = jnp.array([4.0, 1.1])
    value = lambda x: miss(x)[0]  # noqa: E731
    reverse = jax.jit(jax.grad(value))(x0)
    forward = jax.jit(jax.jacfwd(value))(x0)
    f = jax.jit(miss)
    for i, step in enumerate((1e-3, 1e-6)):
        e = jnp.zeros(2).at[i].set(step)
        (hi, n_hi), (lo, n_lo) = f(x0 + e), f(x0 - e)
        assert int(n_hi) == int(n_lo) == int(f(x0)[1])  # no reversal crossed by the step
        central = (float(hi) - float(lo)) / (2 * step)
        assert abs(float(reverse[i]) - central) <= 1e-4 * abs(central) + 1e-3, i
        assert abs(float(forward[i]) - float(reverse[i])) <= 1e-8 * abs(central) + 1e-6


@pytest.mark.slow
def test_campaign_gradient_matches_central_differences_of_the_campaign():
    """The mean squared range error of a dispersed campaign, differentiated in the gain
    through the whole batch, against central differences of the campaign with the same
    draws (common random numbers)."""
    ref = _reference()
    draws = _draws(16, seed=1)

    @jax.jit
    def statistic(gain):
        law = eqx.tree_at(lambda g: g.gain, ref.guidance, gain)
        flights = jax.vmap(lambda *d: ref.fly(*_dispersed(*d), guidance=law))(*draws)
        return jnp.mean(flights.range_error**2)

    @jax.jit
    def reversals(gain):
        law = eqx.tree_at(lambda g: g.gain, ref.guidance, gain)
        return jax.vmap(lambda *d: ref.fly(*_dispersed(*d), guidance=law).bank)(*draws)

    gain = jnp.asarray(4.0)
    grad = float(jax.jit(jax.grad(statistic))(gain))
    h = 1e-4

    # a derivative is compared only where no flight's reversal moves to another cycle
    # within the step (there the flight's end jumps: benchmarks/montecarlo.py counts them)
    def cycles(bank):  # each flight's reversal cycles
        return [tuple(np.flatnonzero(np.diff(np.sign(b[np.isfinite(b)])))) for b in bank]

    moved = [cycles(np.asarray(reversals(gain + d))) for d in (-h, 0.0, h)]
    assert moved[0] == moved[1] == moved[2]
    central = (float(statistic(gain + h)) - float(statistic(gain - h))) / (2 * h)
    assert abs(grad - central) <= 1e-3 * abs(central)
    assert abs(central) > 1.0  # the statistic does depend on the gain


@pytest.mark.slow
def test_traced_bad_input_and_other_endings_per_element():
    law = OpenLoop(BANK)
    final = jnp.array([600.0, -1.0, 600.0, 1.0])
    gamma = jnp.deg2rad(jnp.array([-1.5, -1.5, -0.2, -1.5]))
    offset = jnp.array([0.0, 0.0, 0.5, 0.0])  # + cos(60 deg): the third flies lift up

    @jax.jit
    @jax.vmap
    def run(v_final, gamma, offset):
        entry = eqx.tree_at(lambda e: e.flight_path_angle, ENTRY, gamma)
        return je.fly_guided(
            EARTH,
            VEHICLE,
            entry,
            eqx.tree_at(lambda g: g.offset, law, offset),
            target=(0.3, 0.2),
            final_speed=v_final,
            cycle=1.0,
            substeps=1,
            max_time=1500.0,
        )

    flights = run(final, gamma, offset)
    status = [je.Status(int(s)) for s in flights.status]
    assert status[0] == je.Status.REACHED
    assert status[1] == je.Status.INVALID_INPUT  # a negative end speed
    assert status[2] == je.Status.SKIPPED_OUT  # too shallow: out again
    assert status[3] == je.Status.HIT_FLOOR  # 1 m/s is never reached above ground
    one = je.fly_guided(EARTH, VEHICLE, ENTRY, law, target=(0.3, 0.2), **SETTINGS)
    assert float(flights.final_time[0]) == pytest.approx(float(one.final_time), rel=1e-12)
    assert np.isfinite(float(flights.miss_distance[0]))


def test_bad_input_is_named_before_compiling():
    law = OpenLoop(BANK)
    kw = dict(target=(0.3, 0.2), final_speed=600.0)
    with pytest.raises(ValueError, match="cycle"):
        je.fly_guided(EARTH, VEHICLE, ENTRY, law, cycle=0.0, **kw)
    with pytest.raises(ValueError, match="final_speed"):
        je.fly_guided(EARTH, VEHICLE, ENTRY, law, target=(0.3, 0.2), final_speed=-5.0)
    with pytest.raises(ValueError, match="lateral.intercept"):
        je.fly_guided(EARTH, VEHICLE, ENTRY, law, lateral=CrossrangeDeadband(-1.0), **kw)
    with pytest.raises(ValueError, match="bank_limits.rate"):
        je.fly_guided(EARTH, VEHICLE, ENTRY, law, bank_limits=BankLimits(-1.0), **kw)
    with pytest.raises(ValueError, match="needs a rate limit"):
        BankLimits(acceleration=1.0)
    with pytest.raises(ValueError, match="EntryState3D"):
        je.fly_guided(EARTH, VEHICLE, je.EntryState(120e3, 7500.0, -0.02), law, **kw)
    with pytest.raises(ValueError, match="guidance"):
        je.fly_guided(EARTH, VEHICLE, ENTRY, BANK, **kw)
    with pytest.raises(ValueError, match="substeps"):
        je.fly_guided(EARTH, VEHICLE, ENTRY, law, substeps=0, **kw)
    with pytest.raises(ValueError, match="initial_sign"):
        CrossrangeDeadband(1e3, initial_sign=2)
    with pytest.raises(ValueError, match="nodes"):
        je.tracking_reference(EARTH, VEHICLE, ENTRY, BANK, final_speed=600.0, nodes=2)
