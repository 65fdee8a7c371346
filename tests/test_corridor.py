"""Corridor bounds: their definitions to 1e-6 deg, skip-and-re-entry, gradients vs FD."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxentry as je
from jaxentry import aero

EARTH = je.planets.EARTH
H_E, V_E, N_MAX = 120e3, 11000.0, 10.0
TOL = 1e-7  # bisection tolerance [deg], ten times inside the 1e-6 deg the test checks


def _vehicle(ld=0.3, beta=100.0):
    return je.Vehicle.from_ballistic_coefficient(beta, aero.Constant(ld, 1.0), nose_radius=0.5)


SPEEDS = jnp.array([7700.0, V_E])  # sub-circular (no overshoot bound) and lunar return


def _corridor(ld, **kw):
    kw.setdefault("limit_value", N_MAX)
    return je.corridor(EARTH, _vehicle(ld), H_E, SPEEDS, tol_deg=TOL, **kw)


def _width(ld):
    return _corridor(ld).width_deg[1]


@pytest.fixture(scope="module")
def bounds():
    c = _corridor(0.3)
    return float(c.overshoot_deg[1]), float(c.undershoot_deg[1]), c


def _flights(sign, gammas_deg):
    """Independent check: metrics of the flights at the given angles (one vmapped solve)."""
    veh = je.Vehicle(
        _vehicle().area_over_mass, je.LiftSign(_vehicle().aero, sign), _vehicle().nose_radius
    )
    g = jnp.deg2rad(jnp.asarray(gammas_deg))
    return jax.vmap(lambda gg: je.metrics(EARTH, veh, je.EntryState(H_E, V_E, gg)))(g)


def test_bounds_satisfy_their_definitions_to_1e_6_deg(bounds):
    over, under, c = bounds
    assert int(c.overshoot_status[1]) == je.CorridorStatus.FOUND
    assert int(c.undershoot_status[1]) == je.CorridorStatus.FOUND
    assert under < over < 0
    d = 1e-6
    # overshoot, lift down: captured at the bound and 1e-6 deg steeper, not 1e-6 shallower
    m = _flights(-1.0, [over - d, over, over + d])
    out = np.asarray(m.outcome)
    assert out[0] == je.Outcome.CAPTURED and out[1] == je.Outcome.CAPTURED
    assert out[2] != je.Outcome.CAPTURED
    # the flight just outside is a skip that re-enters (bound orbit), not counted captured
    assert out[2] == je.Outcome.SKIP_REENTRY and float(m.exit_energy[2]) < 0
    # undershoot, lift up: the peak load is within the limit at the bound, over it beyond
    m = _flights(1.0, [under - d, under, under + d])
    n = np.asarray(m.peak_load_factor)
    assert n[0] > N_MAX >= n[1] and n[2] < N_MAX
    np.testing.assert_allclose(n[1], N_MAX, rtol=1e-7)


def test_width_gradient_matches_finite_differences(bounds):
    g = float(jax.grad(_width)(0.3))
    h = 2e-3
    fd = (float(_width(0.3 + h)) - float(_width(0.3 - h))) / (2 * h)
    np.testing.assert_allclose(g, fd, rtol=2e-3)
    assert g > 0  # more lift widens the corridor


def test_batched_corridor_map_and_statuses(bounds):
    """Sub-circular entries have no overshoot bound (every shallow entry is captured); a
    batch over vehicles as well as speeds equals the batch over speeds alone."""
    _, _, c = bounds
    assert c.overshoot.shape == (2,)
    assert int(c.overshoot_status[0]) == je.CorridorStatus.NO_SIGN_CHANGE
    assert np.isnan(float(c.overshoot[0])) and np.isnan(float(c.width[0]))
    assert int(c.undershoot_status[0]) == je.CorridorStatus.FOUND
    veh = je.Vehicle.from_ballistic_coefficient(
        100.0, aero.Constant(jnp.array([0.3, 0.3]), 1.0), nose_radius=0.5
    )
    c2 = je.corridor(
        EARTH, veh, H_E, SPEEDS, limit_value=N_MAX, tol_deg=TOL, in_axes=(None, 0, 0, 0)
    )
    np.testing.assert_array_equal(np.asarray(c2.undershoot), np.asarray(c.undershoot))
    np.testing.assert_array_equal(np.asarray(c2.overshoot), np.asarray(c.overshoot))


def test_aerocapture_bounds_reach_the_target_apoapsis(bounds):
    target = 2000e3
    c = _corridor(0.3, kind="aerocapture", target_apoapsis=target)
    over, under = float(c.overshoot_deg[1]), float(c.undershoot_deg[1])
    assert int(c.overshoot_status[1]) == int(c.undershoot_status[1]) == je.CorridorStatus.FOUND
    assert under < over
    d = 1e-6
    for sign, gam in ((-1.0, over), (1.0, under)):
        m = _flights(sign, [gam - d, gam, gam + d])
        apo = np.asarray(m.exit_apoapsis_altitude)
        exited = np.asarray(m.status) == je.Status.SKIPPED_OUT
        # steeper: apoapsis below the target (or no exit); shallower: above it
        assert (not exited[0]) or apo[0] < target
        assert exited[2] and apo[2] > target
    # a higher target apoapsis needs a shallower entry than the entry corridor's overshoot
    # (whose "target" is the interface itself)
    assert over > bounds[0]


def test_bad_arguments_raise():
    with pytest.raises(ValueError, match="kind"):
        je.corridor(EARTH, _vehicle(), H_E, V_E, kind="orbit", limit_value=1.0)
    with pytest.raises(ValueError, match="limit_value"):
        je.corridor(EARTH, _vehicle(), H_E, V_E)
    with pytest.raises(ValueError, match="target_apoapsis"):
        je.corridor(EARTH, _vehicle(), H_E, V_E, kind="aerocapture")
    with pytest.raises(ValueError, match="bracket_deg"):
        je.corridor(EARTH, _vehicle(), H_E, V_E, limit_value=1.0, bracket_deg=(-1.0, -5.0))
    with pytest.raises(ValueError, match="entry_speed"):
        je.corridor(EARTH, _vehicle(), H_E, -1.0, limit_value=1.0)
