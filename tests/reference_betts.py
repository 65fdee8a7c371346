"""Betts' Space Shuttle re-entry model as printed, in plain numpy and scipy (tests and
benchmarks only).

Betts, *Practical Methods for Optimal Control Using Nonlinear Programming*, the maximum
crossrange re-entry: states (h, longitude, latitude, v, gamma, psi) in ft, slug, s over a
spherical, non-rotating Earth with an exponential atmosphere; the lift and drag
coefficients quadratic in the angle of attack (in degrees). Written again here, from the
book's equations rather than from jaxentry's 3-DOF model or ``jaxentry.problems``' aero,
so that flying an optimum's controls through it checks that jaxentry poses Betts' problem.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

#: Earth radius [ft], mu [ft^3/s^2], sea-level density [slug/ft^3], scale height [ft]
RADIUS, MU, RHO0, SCALE_HEIGHT = 20_902_900.0, 0.14076539e17, 0.002378, 23_800.0
#: the vehicle's mass [slug] and reference area [ft^2]
MASS, AREA = 203_000.0 / 32.174, 2_690.0
#: the entry state (h, longitude, latitude, v, gamma, psi) and the terminal altitude [ft]
ENTRY = (260_000.0, 0.0, 0.0, 25_600.0, np.deg2rad(-1.0), np.deg2rad(90.0))
FINAL_ALTITUDE = 80_000.0


def betts_coefficients(alpha):
    """(C_L, C_D) at the angle of attack ``alpha`` [rad]."""
    deg = np.rad2deg(alpha)
    return -0.20704 + 0.029244 * deg, 0.07854 - 0.61592e-2 * deg + 0.621408e-3 * deg**2


def betts_heat_rate(h, v, alpha):
    """Betts' wing leading-edge heat rate [BTU/ft^2/s] at altitude ``h`` [ft], speed ``v``
    [ft/s] and angle of attack ``alpha`` [rad]: q_a(alpha [deg]) 17700 sqrt(rho)
    (1e-4 v)^3.07, q_a = 1.0672181 - 0.019213774 a + 2.1286289e-4 a^2 - 1.0117249e-6 a^3."""
    a = np.rad2deg(alpha)
    q_a = 1.0672181 - 0.19213774e-1 * a + 0.21286289e-3 * a**2 - 0.10117249e-5 * a**3
    return q_a * 17_700.0 * np.sqrt(RHO0 * np.exp(-h / SCALE_HEIGHT)) * (1e-4 * v) ** 3.07


def _schedule_variable(variable):
    """The schedules' variable of (t, state): speed [ft/s] or time [s]."""
    if variable == "speed":
        return lambda t, y: y[3]
    if variable == "time":
        return lambda t, y: t
    raise ValueError(f"variable must be 'speed' or 'time'; got {variable!r}")


def _fly(alpha, bank, knots, variable="speed"):
    """The flight from the entry to 80,000 ft with the heat load as a 7th state, by DOP853
    at rtol 1e-12 with dense output; the controls piecewise-linear in ``variable``."""
    x_of = _schedule_variable(variable)

    def rhs(t, y):
        h, _, lat, v, gam, psi, _ = y
        x = x_of(t, y)
        a = np.interp(x, knots, alpha)
        cl, cd = betts_coefficients(a)
        b = np.interp(x, knots, bank)
        r = RADIUS + h
        g = MU / r**2
        q = 0.5 * RHO0 * np.exp(-h / SCALE_HEIGHT) * v**2 * AREA
        return [
            v * np.sin(gam),
            v * np.cos(gam) * np.sin(psi) / (r * np.cos(lat)),
            v * np.cos(gam) * np.cos(psi) / r,
            -q * cd / MASS - g * np.sin(gam),
            q * cl * np.cos(b) / (MASS * v) + np.cos(gam) * (v / r - g / v),
            q * cl * np.sin(b) / (MASS * v * np.cos(gam))
            + v * np.cos(gam) * np.sin(psi) * np.tan(lat) / r,
            betts_heat_rate(h, v, a),
        ]

    def floor(t, y):
        return y[0] - FINAL_ALTITUDE

    floor.terminal, floor.direction = True, -1
    return solve_ivp(
        rhs,
        (0, 4000),
        [*ENTRY, 0.0],
        method="DOP853",
        rtol=1e-12,
        atol=1e-9,
        events=floor,
        dense_output=True,
    )


def betts_final_state(alpha, bank, knots, variable="speed"):
    """Fly the controls ``alpha``, ``bank`` [rad] (piecewise-linear over the ``knots`` of
    ``variable``: speed [ft/s] or time [s]) from the entry to 80,000 ft, by DOP853 at rtol
    1e-12: the final (latitude [rad], speed [ft/s], flight-path angle [rad], time [s])."""
    sol = _fly(alpha, bank, knots, variable)
    yf = sol.y_events[0][0]
    return float(yf[2]), float(yf[3]), float(yf[4]), float(sol.t_events[0][0])


def _peak(f, tf):
    """The largest value of ``f`` on [0, tf] and its time: the best of 20,001 samples,
    refined by a bounded scalar maximisation between its neighbours."""
    ts = np.linspace(0.0, tf, 20_001)
    i = int(np.argmax(f(ts)))
    lo, hi = ts[max(i - 1, 0)], ts[min(i + 1, ts.size - 1)]
    best = minimize_scalar(lambda t: -f(t), bounds=(lo, hi), method="bounded",
                           options={"xatol": 1e-10})  # fmt: skip
    return float(f(best.x)), float(best.x)


def betts_peaks(alpha, bank, knots, variable="speed"):
    """The same flight's peaks from its dense output: ``heat_rate`` [BTU/ft^2/s] and
    ``dynamic_pressure`` [lbf/ft^2] with their times (``*_time`` [s]), and ``heat_load``
    [BTU/ft^2]."""
    sol = _fly(alpha, bank, knots, variable)
    tf = float(sol.t_events[0][0])
    x_of = _schedule_variable(variable)

    def q(t):
        y = sol.sol(t)
        return betts_heat_rate(y[0], y[3], np.interp(x_of(t, y), knots, alpha))

    def q_dyn(t):
        y = sol.sol(t)
        return 0.5 * RHO0 * np.exp(-y[0] / SCALE_HEIGHT) * y[3] ** 2

    out = {"heat_load": float(sol.y_events[0][0][6])}
    for name, f in (("heat_rate", q), ("dynamic_pressure", q_dyn)):
        out[name], out[f"{name}_time"] = _peak(f, tf)
    return out
