"""Independent scipy reference for the exact solver (tests and benchmarks only).

The planar entry equations are written again here, dimensionally and in plain numpy, on
purpose: they check jaxentry's own vector field rather than reuse it.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp


def scipy_entry(
    *,
    radius,
    mu,
    density,
    area_over_mass,
    coefficients,
    altitude,
    speed,
    gamma,
    altitudes,
    rtol=1e-12,
    atol=None,
    t_max=None,
    method="DOP853",
):
    """First crossings of ``altitudes`` by the full planar equations (2a), (2b), (3).

    ``density(h)`` and ``coefficients(v, rho, h, v_e, rho_e) -> (C_L, C_D)`` are plain
    Python callables in the caller's units. Returns an array (n, 4) of (h, v, gamma, t) at
    each altitude (NaN rows where not reached).
    The state is integrated in dimensionless form for tolerance parity with jaxentry.
    """
    vc = math.sqrt(mu / radius)
    T = math.sqrt(radius**3 / mu)
    rho_e = density(altitude)

    def rhs(t, y):
        r, v, g = y
        h = r * radius
        V = v * vc
        rho_bar = density(h)
        cl, cd = coefficients(V, rho_bar, h, speed, rho_e)
        # dimensional accelerations, then scaled by T / vc
        drag = 0.5 * cd * rho_bar * V**2 * area_over_mass
        lift = 0.5 * cl * rho_bar * V**2 * area_over_mass
        grav = mu / (radius + h) ** 2
        dV = -drag - grav * math.sin(g)
        dg = (lift - grav * math.cos(g) + V**2 * math.cos(g) / (radius + h)) / V
        return [V * math.sin(g) * T / radius, dV * T / vc, dg * T]

    events = []
    for hk in altitudes:
        rk = hk / radius

        def ev(t, y, rk=rk):
            return y[0] - rk

        ev.direction = -1
        events.append(ev)

    def ground(t, y):
        return y[0]

    ground.terminal = True
    ground.direction = -1
    low = min(altitudes) / radius

    def lowest(t, y):
        return y[0] - low

    lowest.terminal = True
    lowest.direction = -1
    r_e = altitude / radius

    def skip(t, y):
        return y[0] - r_e - 1e-12

    skip.terminal = True
    skip.direction = 1
    y0 = [r_e, speed / vc, gamma]
    sol = solve_ivp(
        rhs,
        (0.0, 20.0 if t_max is None else t_max / T),
        y0,
        method=method,
        rtol=rtol,
        atol=rtol * 1e-2 if atol is None else atol,
        events=events + [ground, lowest, skip],
    )
    out = np.full((len(altitudes), 4), np.nan)
    for k, hk in enumerate(altitudes):
        if abs(hk - altitude) <= 1e-9 * max(1.0, altitude):
            out[k] = [altitude, speed, gamma, 0.0]
        elif len(sol.t_events[k]):
            r, v, g = sol.y_events[k][0]
            out[k] = [r * radius, v * vc, g, sol.t_events[k][0] * T]
    return out
