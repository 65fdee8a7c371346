"""Betts' Space Shuttle maximum-crossrange re-entry with ``optimise_program``
(results/shuttle_crossrange.json).

The problem of :func:`jaxentry.problems.shuttle_max_crossrange` (both controls
piecewise-linear in speed or in time, the final time free, the terminal speed and flight-path angle
as equality constraints), solved at 12 and 20 knots per control from Betts' initial guess,
against Betts' published optimum (final latitude 34.1412 deg at 2,008.59 s); then his
heat-limited problem (leading-edge heat rate <= 70 BTU/ft^2/s along the flight; 30.6255
deg at 2,198.67 s): the limit as a path constraint at nodes every 20 s, solved by SLSQP
(``method="slsqp"``) continued from the 20-knot unconstrained optimum, at 60 knots per
control in speed, then continued again with 60 knots per control in time, over 0-2,300 s,
and once more with the limit backed off to 69.9 at the nodes so that the flight's own
peak, between the nodes, is at most 70 (each run records where it ends, reached or not).
Each optimum's controls are then flown again through Betts' equations as printed, written
with scipy's ``solve_ivp`` (DOP853, rtol 1e-12) in ``tests/reference_betts.py``: an
independent check that jaxentry's 3-DOF model over a non-rotating planet is Betts' model.

Run: ``python benchmarks/shuttle_crossrange.py``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
from _common import write

import jaxentry as je
from jaxentry.problems import shuttle_max_crossrange

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from reference_betts import betts_final_state, betts_peaks  # noqa: E402

HEAT_KNOTS = 60


def run(
    knots: int,
    heat_limit: float | None = None,
    start=None,
    start_name: str = "",
    variable: str = "speed",
    **solve,
) -> tuple:
    """One solve; ``start``: an earlier result whose controls (carried onto this
    problem's knots) are the initial guess (a continuation; ``start_name`` says which),
    else Betts' guess; ``variable``: the controls' independent variable, speed or time."""
    prob = shuttle_max_crossrange(knots, heat_limit=heat_limit, variable=variable)
    if start is not None:
        prob = prob.continued_from(start)
    t0 = time.perf_counter()
    opt = prob.solve(**solve)
    wall = time.perf_counter() - t0
    m = je.metrics(
        prob.planet, opt.vehicle, prob.entry, bank=opt.bank, floor_altitude=prob.floor_altitude,
        exit_altitude=prob.exit_altitude,
    )  # fmt: skip
    where = np.asarray(opt.bank.knots)
    alpha, bank = np.asarray(opt.vehicle.aero.angle.values), np.asarray(opt.bank.values)
    lat, vf, gf, tf = betts_final_state(alpha, bank, where, variable)
    peaks = betts_peaks(alpha, bank, where, variable)
    lat_deg = float(np.rad2deg(opt.objective))
    published = float(np.rad2deg(prob.published))
    out = {
        "knots_per_control": knots,
        "control_variable": variable,
        "heat_limit_btu_ft2_s": heat_limit,
        "method": solve.get("method", "augmented_lagrangian"),
        "initial_guess": "Betts'" if start is None else start_name,
        "peak_heat_rate_btu_ft2_s": float(m.peak_heat_rate),
        "final_latitude_deg": lat_deg,
        "published_deg": published,
        "relative_error": abs(lat_deg - published) / published,
        "time_of_flight_s": float(m.time_of_flight),
        "published_time_s": prob.published_time,
        "final_speed_fps": float(m.final_speed),
        "final_flight_path_angle_deg": float(np.rad2deg(m.final_flight_path_angle)),
        "feasible": bool(opt.feasible),
        "converged": bool(opt.converged),
        "message": str(opt.message),
        "iterations": len(opt.history),
        "wall_s_including_compilation": wall,
        "scipy_betts_equations": {
            "final_latitude_deg": float(np.rad2deg(lat)),
            "time_of_flight_s": tf,
            "final_speed_fps": vf,
            "final_flight_path_angle_deg": float(np.rad2deg(gf)),
            "peak_heat_rate_btu_ft2_s": peaks["heat_rate"],
            "latitude_difference_rad": abs(lat - float(opt.objective)),
        },
        "alpha_deg": np.round(np.rad2deg(np.asarray(opt.vehicle.aero.angle.values)), 3).tolist(),
        "bank_deg": np.round(np.rad2deg(np.asarray(opt.bank.values)), 3).tolist(),
        f"{variable}_knots_{'fps' if variable == 'speed' else 's'}": where.tolist(),
    }
    print(knots, {k: v for k, v in out.items() if not isinstance(v, list)}, flush=True)
    return out, opt


def main() -> None:
    r12, _ = run(12)
    r20, opt20 = run(20)
    # the heat-limited problem (Betts: 30.6255 deg), recorded whether solved or not: by
    # SLSQP continued from the unconstrained optimum (the limit at nodes every 20 s,
    # HEAT_KNOTS knots per control in speed), then continued again with the knots in time
    slsqp = {"method": "slsqp", "max_outer": 150, "max_inner": 1}
    hot, opt_hot = run(HEAT_KNOTS, 70.0, opt20, "the 20-knot unconstrained optimum", **slsqp)
    in_speed = f"the {HEAT_KNOTS}-knot heat-limited optimum in speed"
    timed, opt_timed = run(HEAT_KNOTS, 70.0, opt_hot, in_speed, variable="time", **slsqp)
    # the limit holds at the nodes; between them the rate rises up to 0.14 % above it (at
    # the controls' knots). A back-off, the limit at 69.9 at the nodes, makes the flight's
    # own peak (Betts' equations in scipy) at most 70: what that costs in latitude
    in_time = f"the {HEAT_KNOTS}-knot heat-limited optimum in time"
    backed_off, _ = run(HEAT_KNOTS, 69.9, opt_timed, in_time, variable="time", **slsqp)
    write("shuttle_crossrange", {"runs": [r12, r20, hot, timed, backed_off]})


if __name__ == "__main__":
    main()
