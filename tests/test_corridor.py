"""Corridor bounds: their definitions to 1e-6 deg, skip-and-re-entry, gradients vs FD,
the choice among several roots, batched limits.

Every corridor here but one is a call of the same compiled kernel: a batch of seven (entry
speed, L/D, ballistic coefficient) cases, which holds the sub-circular case (no overshoot
bound), the nominal one, a heavier vehicle (a batch over ballistic coefficients) and the
finite-difference neighbours of the nominal one in L/D and in the ballistic coefficient;
and a batch of seven ballistic cases with a limit each, in a narrower bracket whose tolerance
gives the same number of halvings (so the same kernel). The other is the plain bisection
(``scan_points=2, root_find="bisection"``, the algorithm before the scan and the ITP root
find) of both batches. The flights at and
beside every bound, and the ballistic cases' residual on a fine grid, are checked by one
independent vmapped ``metrics`` call.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxentry as je
from jaxentry import aero
from jaxentry.studies._corridor import _find_bounds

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

# Ballistic vehicles (lift 0) at 8.5-9 km/s: the peak load falls as the entry shallows to a
# dip of about 7.45 g, then rises again (to about 8.5 g) just steeper than the capture
# boundary, where a barely captured flight pulls its peak on a late second descent. A
# limit inside the dip's range (7.5 g) crosses it three times: steep side, the rise, and
# the drop at the capture boundary (a skip). The scan (33 points, 0.125 deg apart in this
# bracket) resolves the 0.2-0.25 deg wide band and rise.
# (entry speed [m/s], L/D, ballistic coefficient [kg/m^2], load limit [g])
BALLISTIC = np.array(
    [
        (8500.0, 0.0, 100.0, 7.5),  # 0-2: three sign changes of the load residual
        (8500.0, 0.0, 300.0, 7.5),
        (9000.0, 0.0, 1000.0, 7.5),
        (8500.0, 0.0, 100.0, 9.0),  # 3, 5: above the rise: one, on the steep side
        (8500.0, 0.0, 100.0, 7.0),  # 4, 6: below the dip: one, at the capture boundary
        (8500.0, 0.0, 300.0, 9.0),
        (8500.0, 0.0, 300.0, 7.0),
    ]
)
# 4 / 32 deg cells and 1e-8 deg: 24 halvings, as (-40, -0.01) deg at 1e-7 (one kernel)
B_BRACKET, B_TOL = (-5.0, -1.0), 1e-8
B_FINE = np.linspace(*B_BRACKET, 201)  # the independent check's grid, 0.02 deg
B_CHECKED = (0, 1, 2)  # the cases checked on it


def _vehicle(ld, beta):
    return je.Vehicle.from_ballistic_coefficient(beta, aero.Constant(ld, 1.0), nose_radius=0.5)


def _corridor(ld=CASES[:, 1], beta=CASES[:, 2], **kw):
    kw.setdefault("limit_value", N_MAX)
    return je.corridor(
        EARTH, _vehicle(ld, beta), H_E, CASES[:, 0], tol_deg=TOL, in_axes=(None, 0, 0, 0), **kw
    )


def _ballistic(limit_value=BALLISTIC[:, 3], **kw):
    b = BALLISTIC
    veh = _vehicle(b[:, 1], b[:, 2])
    kw.update(bracket_deg=B_BRACKET, tol_deg=B_TOL, in_axes=(None, 0, 0, 0))
    return je.corridor(EARTH, veh, H_E, b[:, 0], limit_value=limit_value, **kw)


@pytest.fixture(scope="module")
def entry():
    return _corridor()


@pytest.fixture(scope="module")
def capture():
    return _corridor(kind="aerocapture", target_apoapsis=2000e3)


@pytest.fixture(scope="module")
def ballistic():
    return _ballistic()


@pytest.fixture(scope="module")
def ballistic_shared():
    """The ballistic batch with each of its limits shared by every element."""
    return {float(lim): _ballistic(limit_value=lim) for lim in np.unique(BALLISTIC[:, 3])}


@pytest.fixture(scope="module")
def plain():
    """The plain bisection of the bracket (the algorithm before the scan): entry, aerocapture
    and ballistic batches."""
    kw = dict(scan_points=2, root_find="bisection")
    return (_corridor(**kw), _corridor(kind="aerocapture", target_apoapsis=2000e3, **kw),
            _ballistic(**kw))  # fmt: skip


@pytest.fixture(scope="module")
def flights(entry, capture):
    """Metrics at each bound and 1e-6 deg either side of it, for the nominal and heavy
    vehicles' entry bounds and the nominal aerocapture bounds (18 flights), and of the
    checked ballistic cases on the fine grid (lift 0, so lift up or down alike), one call."""
    d = 1e-6
    rows = []  # (speed, L/D, beta, lift sign, angle [deg])
    for c, cases in ((entry, (NOMINAL, HEAVY)), (capture, (NOMINAL,))):
        for i in cases:
            for sign, gam in ((-1.0, c.overshoot_deg[i]), (1.0, c.undershoot_deg[i])):
                for off in (-d, 0.0, d):
                    rows.append((V_E, CASES[i, 1], CASES[i, 2], sign, float(gam) + off))
    for i in B_CHECKED:
        rows += [(*BALLISTIC[i, :3], 1.0, g) for g in B_FINE]
    v, ld, beta, sign, gam = (jnp.asarray(x) for x in np.array(rows).T)

    def one(v, ld, beta, sign, gam):
        veh = _vehicle(ld, beta)
        veh = je.Vehicle(veh.area_over_mass, je.LiftSign(veh.aero, sign), veh.nose_radius)
        return je.metrics(EARTH, veh, je.EntryState(H_E, v, jnp.deg2rad(gam)))

    m = jax.tree.map(np.asarray, jax.vmap(one)(v, ld, beta, sign, gam))
    # (vehicle case or "capture", bound) -> metrics of the 3 flights (steeper, at, shallower)
    keys = [(NOMINAL, "over"), (NOMINAL, "under"), (HEAVY, "over"), (HEAVY, "under")]
    keys += [("capture", "over"), ("capture", "under")]
    out = {k: jax.tree.map(lambda x, j=j: x[3 * j : 3 * j + 3], m) for j, k in enumerate(keys)}
    n = len(B_FINE)
    for j, i in enumerate(B_CHECKED):  # ("fine", ballistic case) -> metrics on B_FINE
        out[("fine", i)] = jax.tree.map(lambda x, j=j: x[18 + n * j : 18 + n * (j + 1)], m)
    return out


@pytest.mark.slow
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
    # one sign change per found bound, none for the missing one
    assert int(c.overshoot_roots[0]) == 0 and np.all(np.asarray(c.overshoot_roots[1:]) == 1)
    assert np.all(np.asarray(c.undershoot_roots) == 1) and not np.any(c.several_roots)
    assert float(c.overshoot[HEAVY]) != float(c.overshoot[NOMINAL])
    assert float(c.undershoot[HEAVY]) != float(c.undershoot[NOMINAL])
    # residuals are on the feasible side
    assert np.all(np.asarray(c.undershoot_residual[1:]) <= 0)
    assert np.all(np.asarray(c.overshoot_residual[1:]) <= 0)
    # another batch length padded to the same size (5 and 7 to 8) runs the same compiled
    # kernel, and each element's bounds are those of the longer batch
    compiled = _find_bounds._cached._cache_size()
    five = je.corridor(EARTH, _vehicle(CASES[:5, 1], CASES[:5, 2]), H_E, CASES[:5, 0],
                       limit_value=N_MAX, tol_deg=TOL, in_axes=(None, 0, 0, 0))  # fmt: skip
    assert _find_bounds._cached._cache_size() == compiled
    assert five.overshoot.shape == (5,)
    for name in ("overshoot", "undershoot", "overshoot_status", "undershoot_roots"):
        np.testing.assert_array_equal(getattr(five, name), getattr(c, name)[:5], err_msg=name)


@pytest.mark.slow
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


@pytest.mark.slow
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


@pytest.mark.slow
@pytest.mark.parametrize("case", B_CHECKED)
def test_several_sign_changes_give_the_bound_the_definition_asks_for(ballistic, flights, case):
    """The load residual of a ballistic entry changes sign three times in the bracket; the
    undershoot is the steepest angle with every angle from it to the shallow end within
    the limit (the sign change nearest the shallow end), checked on an independent fine
    grid of ``metrics``, and the counts say so while the status stays FOUND."""
    c = ballistic
    limit = BALLISTIC[case, 3]
    assert int(c.undershoot_status[case]) == int(c.overshoot_status[case])
    assert int(c.undershoot_status[case]) == je.CorridorStatus.FOUND
    assert int(c.undershoot_roots[case]) == 3 and int(c.overshoot_roots[case]) == 1
    assert bool(c.several_roots[case])
    m = flights[("fine", case)]
    over = m.peak_load_factor > limit
    assert np.all(m.outcome != je.Outcome.FAILED)
    changes = np.flatnonzero(over[1:] != over[:-1])  # between B_FINE[i] and B_FINE[i + 1]
    assert len(changes) == 3 and over[0] and not over[-1]
    j = changes[-1]
    under = float(c.undershoot_deg[case])
    assert B_FINE[j] <= under <= B_FINE[j + 1]
    assert not np.any(over[B_FINE > under])  # all within the limit up to the shallow end
    # that sign change is the capture boundary: the captured flights just steeper pull more
    # than the limit, so no corridor adjoins the overshoot (width about 0) ...
    captured = m.outcome == je.Outcome.CAPTURED
    assert captured[j] and not captured[j + 1] and over[j]
    assert B_FINE[j] <= float(c.overshoot_deg[case]) <= B_FINE[j + 1]
    assert abs(float(c.width_deg[case])) < 1e-4
    # ... and a feasible band lies further steep: the other two sign changes
    band = slice(changes[0] + 1, changes[1] + 1)
    assert not np.any(over[band]) and np.all(captured[band])
    assert B_FINE[changes[1]] - B_FINE[changes[0]] > 0.15


@pytest.mark.slow
def test_one_sign_change_gives_the_plain_bisection_result_to_1e_7_deg(
    entry, capture, ballistic, plain
):
    """Where the scan sees one sign change (or none), bounds and statuses are those of the
    plain bisection of the whole bracket (the algorithm before the scan, and before the
    ITP root find in the scan's cell) to 1e-7 deg."""
    n_one = 0
    for new, old in zip((entry, capture, ballistic), plain, strict=True):
        for bound in ("overshoot", "undershoot"):
            roots = np.asarray(getattr(new, f"{bound}_roots"))
            single = roots <= 1
            n_one += int(np.sum(roots == 1))
            status = np.asarray(getattr(new, f"{bound}_status"))
            np.testing.assert_array_equal(
                status[single], np.asarray(getattr(old, f"{bound}_status"))[single]
            )
            assert np.all((status == je.CorridorStatus.FOUND) == (roots > 0))
            np.testing.assert_allclose(np.asarray(getattr(new, f"{bound}_deg"))[single],
                                       np.asarray(getattr(old, f"{bound}_deg"))[single],
                                       rtol=0, atol=1e-7)  # fmt: skip
    # all 42 bounds but the sub-circular entry's overshoot and aerocapture pair (no sign
    # change) and the three ballistic triples
    assert n_one == 36
    # where there are three, the plain bisection's root depends on its midpoints: in case 2
    # the steep one, a "corridor" of 0.48 deg holding angles over the limit
    assert float(plain[2].undershoot_deg[2]) < float(ballistic.undershoot_deg[2]) - 0.3


@pytest.mark.slow
def test_a_batch_of_limits_equals_calls_with_one_shared_limit(ballistic, ballistic_shared):
    assert len(ballistic_shared) == 3
    for lim, c in ballistic_shared.items():
        rows = BALLISTIC[:, 3] == lim
        for f in ("overshoot_deg", "undershoot_deg"):
            a, b = (np.asarray(getattr(x, f))[rows] for x in (ballistic, c))
            np.testing.assert_allclose(a, b, rtol=0, atol=1e-9)
        for f in ("overshoot_status", "undershoot_status", "overshoot_roots", "undershoot_roots"):
            np.testing.assert_array_equal(
                *(np.asarray(getattr(x, f))[rows] for x in (ballistic, c))
            )
    # each limit's bound: a higher limit allows a steeper entry (single-root cases)
    u = np.asarray(ballistic.undershoot_deg)
    assert u[3] < u[0] and u[5] < u[1]


def test_limit_and_target_lengths_must_match_the_batch():
    v = _vehicle(LD, BETA)
    speeds = np.array([10e3, 11e3, 12e3])
    with pytest.raises(ValueError, match="limit_value has length 2; expected length 3"):
        je.corridor(EARTH, v, H_E, speeds, limit_value=np.array([8.0, 10.0]))
    with pytest.raises(ValueError, match="target_apoapsis has length 4; expected length 3"):
        je.corridor(EARTH, v, H_E, speeds, kind="aerocapture", target_apoapsis=np.full(4, 1e6))
    with pytest.raises(ValueError, match="limit_value must be a scalar or a 1-D array"):
        je.corridor(EARTH, v, H_E, speeds, limit_value=np.full((3, 1), 8.0))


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
    with pytest.raises(ValueError, match="scan_points"):
        je.corridor(EARTH, v, H_E, V_E, limit_value=1.0, scan_points=1)
