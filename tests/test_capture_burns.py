"""The aerocapture's propulsive burns (issue 12, item 4) against a two-body propagation.

``capture_burns`` uses vis-viva at the apsides. The independent check integrates the
two-body problem in Cartesian coordinates with scipy (DOP853, rtol 1e-12): starting at the
exit apoapsis, the first burn must bring the next periapsis to the target, and the second
burn, applied there, the next apoapsis to the target.
"""

from __future__ import annotations

import jax
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import jaxentry as je

MARS = je.planets.MARS
MU, R = float(MARS.mu), float(MARS.radius)


def _propagate_to_apsis(r0, v0, kind):
    """Two-body flight from the state (r0, v0) in the plane to the next periapsis
    ("min") or apoapsis ("max"); returns (radius, speed) there."""

    def f(t, y):
        r = np.hypot(y[0], y[1])
        return [y[2], y[3], -MU * y[0] / r**3, -MU * y[1] / r**3]

    def radial_speed(t, y):  # r . v: zero at an apsis
        return y[0] * y[2] + y[1] * y[3]

    radial_speed.terminal = True
    radial_speed.direction = 1.0 if kind == "min" else -1.0
    r = np.hypot(*r0)
    period = 2 * np.pi * np.sqrt(r**3 / MU) * 30
    sol = solve_ivp(f, (0.0, period), [*r0, *v0], method="DOP853", rtol=1e-12, atol=1e-6,
                    events=radial_speed)  # fmt: skip
    y = sol.y_events[0][0]
    return np.hypot(y[0], y[1]), np.hypot(y[2], y[3])


@pytest.mark.parametrize(
    ("hp", "ha", "hp_t", "ha_t"),
    [
        (50e3, 2000e3, 250e3, 2000e3),  # periapsis raise only
        (30e3, 4500e3, 300e3, 2000e3),  # apoapsis too high: lowered
        (60e3, 1200e3, 200e3, 33_000e3),  # apoapsis too low: raised
    ],
)
def test_burns_reach_the_target_orbit_in_a_two_body_propagation(hp, ha, hp_t, ha_t):
    b = je.capture_burns(MARS, hp, ha, target_periapsis_altitude=hp_t,
                         target_apoapsis_altitude=ha_t)  # fmt: skip
    assert bool(b.captured)
    rp, ra = R + hp, R + ha
    # on the exit orbit at its apoapsis (x axis), moving along +y
    va = np.sqrt(2 * MU * rp / (ra * (ra + rp)))
    r1, v1 = _propagate_to_apsis((ra, 0.0), (0.0, va + float(b.periapsis_raise)), "min")
    np.testing.assert_allclose(r1 - R, hp_t, rtol=0, atol=1e-2)  # 1 cm
    # at that periapsis (the -x axis), the second burn along the velocity (-y)
    r2, _ = _propagate_to_apsis((-r1, 0.0), (0.0, -(v1 + float(b.apoapsis_correction))), "max")
    np.testing.assert_allclose(r2 - R, ha_t, rtol=0, atol=1e-1)
    np.testing.assert_allclose(
        float(b.total), abs(float(b.periapsis_raise)) + abs(float(b.apoapsis_correction))
    )
    assert float(b.periapsis_raise) > 0
    assert np.sign(float(b.apoapsis_correction)) == np.sign(ha_t - ha)


def test_no_burn_on_the_target_orbit_and_no_capture_when_unbound():
    b = je.capture_burns(MARS, 250e3, 2000e3, target_periapsis_altitude=250e3,
                         target_apoapsis_altitude=2000e3)  # fmt: skip
    assert abs(float(b.total)) < 1e-9
    # default target apoapsis: the exit one (only the periapsis raise)
    c = je.capture_burns(MARS, 50e3, 2000e3, target_periapsis_altitude=250e3)
    assert float(c.apoapsis_correction) == pytest.approx(0.0, abs=1e-9)
    # batched: an unbound exit (+inf apoapsis) is no capture, the others unaffected
    ha = np.array([2000e3, np.inf, 1500e3])
    d = je.capture_burns(MARS, np.array([50e3, 40e3, 30e3]), ha, target_periapsis_altitude=250e3,
                         target_apoapsis_altitude=2000e3)  # fmt: skip
    np.testing.assert_array_equal(np.asarray(d.captured), [True, False, True])
    assert np.isinf(np.asarray(d.total)[1]) and np.all(np.isfinite(np.asarray(d.total)[[0, 2]]))
    np.testing.assert_allclose(np.asarray(d.total)[0], float(c.total), rtol=1e-14)


def test_gradients_match_central_differences():
    def total(x):
        hp, ha, hp_t = x
        return je.capture_burns(MARS, hp, ha, target_periapsis_altitude=hp_t,
                                target_apoapsis_altitude=2000e3).total  # fmt: skip

    x0 = np.array([40e3, 3000e3, 250e3])
    g = np.asarray(jax.grad(total)(x0))
    for j in range(3):
        h = 1e-3 * x0[j]
        e = np.zeros(3)
        e[j] = h
        fd = (float(total(x0 + e)) - float(total(x0 - e))) / (2 * h)
        np.testing.assert_allclose(g[j], fd, rtol=1e-6)
    # unbound: infinite cost, finite (zero) gradient
    gu = np.asarray(jax.grad(total)(np.array([40e3, np.inf, 250e3])))
    assert np.all(np.isfinite(gu))


def test_bad_targets_name_the_argument():
    with pytest.raises(ValueError, match="target_periapsis_altitude must be > 0"):
        je.capture_burns(MARS, 50e3, 2000e3, target_periapsis_altitude=-1.0)
    with pytest.raises(ValueError, match="target_apoapsis_altitude must be finite"):
        je.capture_burns(MARS, 50e3, 2000e3, target_periapsis_altitude=250e3,
                         target_apoapsis_altitude=np.inf)  # fmt: skip
    with pytest.raises(ValueError, match="at least target_periapsis_altitude"):
        je.capture_burns(MARS, 50e3, 2000e3, target_periapsis_altitude=250e3,
                         target_apoapsis_altitude=100e3)  # fmt: skip
