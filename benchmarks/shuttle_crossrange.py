"""Betts' Space Shuttle maximum-crossrange re-entry with ``optimise_program``
(results/shuttle_crossrange.json).

The problem of :func:`jaxentry.problems.shuttle_max_crossrange` (both controls
piecewise-linear in speed, the final time free, the terminal speed and flight-path angle
as equality constraints), solved at 12 and 20 knots per control from Betts' initial guess,
against Betts' published optimum (final latitude 34.1412 deg at 2,008.59 s). Each optimum's
controls are then flown again through Betts' equations as printed, written here with
scipy's ``solve_ivp`` (DOP853, rtol 1e-12): an independent check that jaxentry's 3-DOF
model over a non-rotating planet is Betts' model.

Run: ``python benchmarks/shuttle_crossrange.py``.
"""

from __future__ import annotations

import time

import numpy as np
from _common import write
from scipy.integrate import solve_ivp

import jaxentry as je
from jaxentry.problems import shuttle_aero, shuttle_max_crossrange


def betts_flight(alpha, bank, knots):
    """Betts' equations (h, longitude, latitude, v, gamma, psi) with the controls
    interpolated in speed; the final (latitude [rad], time [s], v [ft/s], gamma [rad])."""
    re_, mu, rho0, hs = 20_902_900.0, 0.14076539e17, 0.002378, 23_800.0
    m, area = 203_000.0 / 32.174, 2_690.0

    def rhs(t, y):
        h, _, lat, v, gam, psi = y
        a = np.interp(v, knots, alpha)
        b = np.interp(v, knots, bank)
        cl, cd = (float(c) for c in shuttle_aero(a))
        r = re_ + h
        g = mu / r**2
        q = 0.5 * rho0 * np.exp(-h / hs) * v**2 * area
        lift, drag = q * cl, q * cd
        return [
            v * np.sin(gam),
            v * np.cos(gam) * np.sin(psi) / (r * np.cos(lat)),
            v * np.cos(gam) * np.cos(psi) / r,
            -drag / m - g * np.sin(gam),
            lift * np.cos(b) / (m * v) + np.cos(gam) * (v / r - g / v),
            lift * np.sin(b) / (m * v * np.cos(gam))
            + v * np.cos(gam) * np.sin(psi) * np.tan(lat) / r,
        ]

    def floor(t, y):
        return y[0] - 80_000.0

    floor.terminal, floor.direction = True, -1
    y0 = [260_000.0, 0.0, 0.0, 25_600.0, np.deg2rad(-1.0), np.deg2rad(90.0)]
    sol = solve_ivp(rhs, (0, 4000), y0, method="DOP853", rtol=1e-12, atol=1e-9, events=floor)
    yf = sol.y_events[0][0]
    return float(yf[2]), float(sol.t_events[0][0]), float(yf[3]), float(yf[4])


def run(knots: int) -> dict:
    prob = shuttle_max_crossrange(knots)
    t0 = time.perf_counter()
    opt = prob.solve()
    wall = time.perf_counter() - t0
    m = je.metrics(
        prob.planet, opt.vehicle, prob.entry, bank=opt.bank, floor_altitude=prob.floor_altitude
    )
    speeds = np.asarray(opt.bank.knots)
    lat, tf, vf, gf = betts_flight(
        np.asarray(opt.vehicle.aero.angle.values), np.asarray(opt.bank.values), speeds
    )
    lat_deg = float(np.rad2deg(opt.objective))
    out = {
        "knots_per_control": knots,
        "final_latitude_deg": lat_deg,
        "published_deg": 34.1412,
        "relative_error": abs(lat_deg - 34.1412) / 34.1412,
        "time_of_flight_s": float(m.time_of_flight),
        "published_time_s": prob.published_time,
        "final_speed_fps": float(m.final_speed),
        "final_flight_path_angle_deg": float(np.rad2deg(m.final_flight_path_angle)),
        "feasible": bool(opt.feasible),
        "converged": bool(opt.converged),
        "message": str(opt.message),
        "outer_iterations": len(opt.history),
        "wall_s_including_compilation": wall,
        "scipy_betts_equations": {
            "final_latitude_deg": float(np.rad2deg(lat)),
            "time_of_flight_s": tf,
            "final_speed_fps": vf,
            "final_flight_path_angle_deg": float(np.rad2deg(gf)),
            "latitude_difference_rad": abs(lat - float(opt.objective)),
        },
        "alpha_deg": np.round(np.rad2deg(np.asarray(opt.vehicle.aero.angle.values)), 3).tolist(),
        "bank_deg": np.round(np.rad2deg(np.asarray(opt.bank.values)), 3).tolist(),
        "speed_knots_fps": speeds.tolist(),
    }
    print(knots, {k: v for k, v in out.items() if not isinstance(v, list)}, flush=True)
    return out


def main() -> None:
    write("shuttle_crossrange", {"runs": [run(12), run(20)]})


if __name__ == "__main__":
    main()
