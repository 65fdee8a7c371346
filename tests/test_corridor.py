"""Corridor bounds: their definitions to 1e-6 deg, skip-and-re-entry, gradients vs FD.

Every corridor here is one call of the same compiled kernel: a batch of seven (entry
speed, L/D, ballistic coefficient) cases, which holds the sub-circular case (no overshoot
bound), the nominal one, a heavier vehicle (a batch over ballistic coefficients) and the
finite-difference neighbours of the nominal one in L/D and in the ballistic coefficient.
The flights at and beside every bound are checked by one independent vmapped
``metrics`` call.
"""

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
LD, BETA = 0.3, 100.0
H_LD, H_BETA = 2e-3, 0.5  # finite-difference steps
# (entry speed [m/s], L/D, ballistic coefficient [kg/m^2])
CASES = np.array(
    [
        (7700.0, LD, BETA),  # 0: sub-circular, every shallow entry is captured
        (V_E, LD, BETA),  # 1: nominal, lunar return
        (V_E, LD, 2 * BETA),  # 2: heavier vehicle
        (V_E, LD + H_LD, BETA),  # 3-6: finite-difference neighbours of 1
        (V_E, LD - H_LD, BETA),
        (V_E, LD, BETA + H_BETA),
        (V_E, LD, BETA - H_BETA),
    ]
)
NOMINAL, HEAVY = 1, 2


def _vehicle(ld, beta):
    return je.Vehicle.from_ballistic_coefficient(beta, aero.Constant(ld, 1.0), nose_radius=0.5)


def _corridor(ld=CASES[:, 1], beta=CASES[:, 2], **kw):
    kw.setdefault("limit_value", N_MAX)
    return je.corridor(
        EARTH, _vehicle(ld, beta), H_E, CASES[:, 0], tol_deg=TOL, in_axes=(None, 0, 0, 0), **kw
    )


@pytest.fixture(scope="module")
def entry():
    return _corridor()


@pytest.fixture(scope="module")
def capture():
    return _corridor(kind="aerocapture", target_apoapsis=2000e3)


@pytest.fixture(scope="module")
def flights(entry, capture):
    """Metrics at each bound and 1e-6 deg either side of it, for the nominal and heavy
    vehicles' entry bounds and the nominal aerocapture bounds (18 flights, one call)."""
    d = 1e-6
    rows = []  # (L/D, beta, lift sign, angle [deg])
    for c, cases in ((entry, (NOMINAL, HEAVY)), (capture, (NOMINAL,))):
        for i in cases:
            for sign, gam in ((-1.0, c.overshoot_deg[i]), (1.0, c.undershoot_deg[i])):
                for off in (-d, 0.0, d):
                    rows.append((CASES[i, 1], CASES[i, 2], sign, float(gam) + off))
    ld, beta, sign, gam = (jnp.asarray(x) for x in np.array(rows).T)

    def one(ld, beta, sign, gam):
        v = _vehicle(ld, beta)
        veh = je.Vehicle(v.area_over_mass, je.LiftSign(v.aero, sign), v.nose_radius)
        return je.metrics(EARTH, veh, je.EntryState(H_E, V_E, jnp.deg2rad(gam)))

    m = jax.vmap(one)(ld, beta, sign, gam)
    # (vehicle case or "capture", bound) -> metrics of the 3 flights (steeper, at, shallower)
    keys = [(NOMINAL, "over"), (NOMINAL, "under"), (HEAVY, "over"), (HEAVY, "under")]
    keys += [("capture", "over"), ("capture", "under")]
    return {k: jax.tree.map(lambda x, j=j: np.asarray(x[3 * j : 3 * j + 3]), m)
            for j, k in enumerate(keys)}  # fmt: skip


@pytest.mark.parametrize("case", [NOMINAL, HEAVY])
def test_entry_bounds_satisfy_their_definitions_to_1e_6_deg(entry, flights, case):
    c = entry
    assert int(c.overshoot_status[case]) == je.CorridorStatus.FOUND
    assert int(c.undershoot_status[case]) == je.CorridorStatus.FOUND
    assert float(c.undershoot[case]) < float(c.overshoot[case]) < 0
    # overshoot, lift down: captured at the bound and 1e-6 deg steeper, not 1e-6 shallower
    m = flights[(case, "over")]
    assert m.outcome[0] == je.Outcome.CAPTURED and m.outcome[1] == je.Outcome.CAPTURED
    # the flight just outside is a skip that re-enters (bound orbit), not counted captured
    assert m.outcome[2] == je.Outcome.SKIP_REENTRY and m.exit_energy[2] < 0
    assert m.status[2] == je.Status.SKIPPED_OUT
    # undershoot, lift up: the peak load is within the limit at the bound, over it beyond
    n = flights[(case, "under")].peak_load_factor
    assert n[0] > N_MAX >= n[1] and n[2] < N_MAX
    np.testing.assert_allclose(n[1], N_MAX, rtol=1e-7)


def test_batch_over_ballistic_coefficient_and_speed(entry):
    """Sub-circular entries have no overshoot bound (NaN with its status, not an error);
    every element uses its own vehicle (the heavy one's bounds, checked against their
    definitions above, differ from the nominal ones)."""
    c = entry
    assert c.overshoot.shape == (len(CASES),)
    assert int(c.overshoot_status[0]) == je.CorridorStatus.NO_SIGN_CHANGE
    assert np.isnan(float(c.overshoot[0])) and np.isnan(float(c.width[0]))
    assert int(c.undershoot_status[0]) == je.CorridorStatus.FOUND
    assert np.all(np.asarray(c.overshoot_status[1:]) == je.CorridorStatus.FOUND)
    assert float(c.overshoot[HEAVY]) != float(c.overshoot[NOMINAL])
    assert float(c.undershoot[HEAVY]) != float(c.undershoot[NOMINAL])
    # residuals are on the feasible side
    assert np.all(np.asarray(c.undershoot_residual[1:]) <= 0)
    assert np.all(np.asarray(c.overshoot_residual[1:]) <= 0)


def test_width_gradient_in_ld_and_ballistic_coefficient_matches_fd(entry):
    def width(ld, beta):
        lds = jnp.asarray(CASES[:, 1]).at[NOMINAL].set(ld)
        betas = jnp.asarray(CASES[:, 2]).at[NOMINAL].set(beta)
        return _corridor(lds, betas).width_deg[NOMINAL]

    g_ld, g_beta = (float(g) for g in jax.grad(width, argnums=(0, 1))(LD, BETA))
    w = np.asarray(entry.width_deg)
    np.testing.assert_allclose(float(width(LD, BETA)), w[NOMINAL], rtol=1e-14)
    fd_ld = (w[3] - w[4]) / (2 * H_LD)
    fd_beta = (w[5] - w[6]) / (2 * H_BETA)
    np.testing.assert_allclose(g_ld, fd_ld, rtol=2e-3)
    np.testing.assert_allclose(g_beta, fd_beta, rtol=2e-3)
    assert g_ld > 0  # more lift widens the corridor


def test_aerocapture_bounds_reach_the_target_apoapsis(entry, capture, flights):
    target = 2000e3
    c = capture
    i = NOMINAL
    assert int(c.overshoot_status[i]) == int(c.undershoot_status[i]) == je.CorridorStatus.FOUND
    assert float(c.undershoot[i]) < float(c.overshoot[i])
    for bound in ("over", "under"):
        m = flights[("capture", bound)]
        exited = m.status == je.Status.SKIPPED_OUT
        apo = m.exit_apoapsis_altitude
        # steeper: apoapsis below the target (or no exit); at the bound: at most the
        # target; shallower: above it
        assert (not exited[0]) or apo[0] < target
        assert (not exited[1]) or apo[1] <= target
        assert exited[2] and apo[2] > target
    # a higher target apoapsis needs a shallower entry than the entry corridor's overshoot
    # (whose "target" is the interface itself)
    assert float(c.overshoot[i]) > float(entry.overshoot[i])


def test_bad_arguments_raise():
    v = _vehicle(LD, BETA)
    with pytest.raises(ValueError, match="kind"):
        je.corridor(EARTH, v, H_E, V_E, kind="orbit", limit_value=1.0)
    with pytest.raises(ValueError, match="limit_value"):
        je.corridor(EARTH, v, H_E, V_E)
    with pytest.raises(ValueError, match="target_apoapsis"):
        je.corridor(EARTH, v, H_E, V_E, kind="aerocapture")
    with pytest.raises(ValueError, match="bracket_deg"):
        je.corridor(EARTH, v, H_E, V_E, limit_value=1.0, bracket_deg=(-1.0, -5.0))
    with pytest.raises(ValueError, match="entry_speed"):
        je.corridor(EARTH, v, H_E, -1.0, limit_value=1.0)
