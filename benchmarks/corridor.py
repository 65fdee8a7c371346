"""Corridor benchmark: a corridor map (entry speeds x L/D), and the time per bound against a
scipy bisection done one bound at a time (the way AMAT-like tools do it), and against scipy's
``brentq``. jaxentry runs the map with its default root find in the scan's cell (ITP), with
the bisection it replaced (the largest bound difference between the two is reported), and
with the 8th-order pair at rtol 1e-10 (scipy's tolerance) and 1e-12.

Run once: ``python benchmarks/corridor.py [n_speeds n_ld]``. Writes
benchmarks/results/corridor.json. The machine's 2 CPU cores were shared with other jobs.
"""

from __future__ import annotations

import json
import math
import platform
import sys
import time

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, minimize_scalar

import jaxentry as je
from jaxentry import aero

EARTH = je.planets.EARTH
H_E, N_MAX, BETA, TOL_DEG, RTOL = 120e3, 10.0, 100.0, 1e-6, 1e-10


def jax_map(n_speeds, n_ld, **options):
    speeds = np.linspace(10500.0, 12500.0, n_speeds)
    lds = np.linspace(0.1, 0.5, n_ld)
    v, ld = (a.ravel() for a in np.meshgrid(speeds, lds))
    veh = je.Vehicle.from_ballistic_coefficient(BETA, aero.Constant(jnp.asarray(ld), 1.0))
    kw = dict(limit_value=N_MAX, tol_deg=TOL_DEG, in_axes=(None, 0, 0, 0), rtol=RTOL, kernel="fast")
    kw.update(options)
    t0 = time.perf_counter()
    c = je.corridor(EARTH, veh, H_E, jnp.asarray(v), **kw)
    jax.block_until_ready(c)
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    c = je.corridor(EARTH, veh, H_E, jnp.asarray(v), **kw)
    jax.block_until_ready(c)
    warm = time.perf_counter() - t0
    found = int(
        np.sum(np.asarray(c.overshoot_status) == 0) + np.sum(np.asarray(c.undershoot_status) == 0)
    )
    names = {int(s): je.CorridorStatus(int(s)).name for s in je.CorridorStatus}
    not_found = [
        dict(speed=float(v[k]), lift_to_drag=float(ld[k]), bound=b, status=names[int(st[k])])
        for b, st in (("overshoot", np.asarray(c.overshoot_status)),
                      ("undershoot", np.asarray(c.undershoot_status)))
        for k in range(v.size) if st[k] != 0
    ]  # fmt: skip
    return (
        dict(
            n_corridors=int(v.size),
            n_bounds=2 * int(v.size),
            bounds_found=found,
            bounds_not_found=not_found,
            seconds_first_call_with_compile=first,
            seconds_warm=warm,
            seconds_per_bound_warm=warm / (2 * v.size),
            example=dict(
                speed=float(v[-1]),
                lift_to_drag=float(ld[-1]),
                overshoot_deg=float(c.overshoot_deg[-1]),
                undershoot_deg=float(c.undershoot_deg[-1]),
            ),
        ),
        c,
        v,
        ld,
    )


def scipy_undershoot(v_e, ld, lo=-40.0, hi=-0.01, root_find="bisection"):
    """One bound (steepest entry within N_MAX, full lift up), DOP853 rtol 1e-10: bisection,
    each step flying 3 trajectories (the bracket's quarter points, AMAT-style), or
    scipy's ``brentq`` (``root_find="brentq"``)."""
    R, mu = float(EARTH.radius), float(EARTH.mu)
    rho0, H = float(EARTH.atmosphere.rho0), float(EARTH.atmosphere.scale_height)
    am = 1.0 / BETA
    cl, cd = ld, 1.0

    def peak_load(gam_deg):
        def rhs(t, s):
            h, v, g = s
            r = R + h
            d = rho0 * math.exp(-h / H)
            q = 0.5 * d * v * v * am
            return [v * math.sin(g), -q * cd - mu / r**2 * math.sin(g),
                    (q * cl - mu / r**2 * math.cos(g) + v * v * math.cos(g) / r) / v]  # fmt: skip

        def ground(t, s):
            return s[0]

        def out(t, s):
            return s[0] - H_E - 1.0

        ground.terminal = True
        out.terminal, out.direction = True, 1
        sol = solve_ivp(rhs, (0, 5000), [H_E, v_e, math.radians(gam_deg)], method="DOP853",
                        rtol=RTOL, atol=1e-6, events=(ground, out), dense_output=True)  # fmt: skip

        def load(t):
            h, v = sol.sol(t)[:2]
            return 0.5 * rho0 * np.exp(-h / H) * v**2 * am * math.hypot(cl, cd) / 9.80665

        # the peak refined on the dense output (equal precision with jaxentry's root-found
        # peak), bracketed by the steps around the largest step value
        i = int(np.argmax(load(sol.t)))
        a, b = sol.t[max(i - 1, 0)], sol.t[min(i + 1, len(sol.t) - 1)]
        pk = minimize_scalar(lambda t: -load(t), bounds=(a, b), method="bounded",
                             options=dict(xatol=1e-9 * max(b, 1.0)))  # fmt: skip
        return float(max(-pk.fun, load(sol.t[i]))) - N_MAX

    if root_find == "brentq":
        calls = []

        def counted(g):
            calls.append(g)
            return peak_load(g)

        # brentq's xtol is absolute: the bound to TOL_DEG, as the bisection's
        root = brentq(counted, lo, hi, xtol=TOL_DEG, rtol=4 * np.finfo(float).eps)
        return root, len(calls)
    a, b, n_traj = lo, hi, 0
    while b - a > TOL_DEG:
        pts = np.linspace(a, b, 5)[1:4]
        f = [peak_load(g) for g in pts]
        n_traj += 3
        # the root lies where f changes sign (f > 0 steep side)
        if f[0] <= 0:
            b = pts[0]
        elif f[1] <= 0:
            a, b = pts[0], pts[1]
        elif f[2] <= 0:
            a, b = pts[1], pts[2]
        else:
            a = pts[2]
    return 0.5 * (a + b), n_traj


def _difference(c, ref):
    return float(
        max(
            np.nanmax(np.abs(np.asarray(c.overshoot_deg) - np.asarray(ref.overshoot_deg))),
            np.nanmax(np.abs(np.asarray(c.undershoot_deg) - np.asarray(ref.undershoot_deg))),
        )
    )


def main():
    n_speeds = int(sys.argv[1]) if len(sys.argv) > 1 else 20
    n_ld = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    res, c, v, ld = jax_map(n_speeds, n_ld)  # the default: Tsit5, the ITP root find
    scipy = {}
    for method in ("bisection", "brentq"):
        t0 = time.perf_counter()
        g_sp, n_traj = scipy_undershoot(float(v[-1]), float(ld[-1]), root_find=method)
        t_sp = time.perf_counter() - t0
        scipy[method] = dict(
            seconds=t_sp, trajectories=n_traj, undershoot_deg=g_sp,
            jaxentry_undershoot_deg=float(c.undershoot_deg[-1]),
            difference_deg=abs(g_sp - float(c.undershoot_deg[-1])),
        )  # fmt: skip
    res["scipy_bisection_one_bound"] = scipy["bisection"]
    res["scipy_brentq_one_bound"] = scipy["brentq"]
    t_sp = scipy["bisection"]["seconds"]

    def ratios(r):
        r["speedup_per_bound_vs_scipy"] = t_sp / r["seconds_per_bound_warm"]
        r["speedup_per_bound_vs_scipy_brentq"] = (
            scipy["brentq"]["seconds"] / r["seconds_per_bound_warm"]
        )

    ratios(res)
    # the algorithm before the ITP root find: the same scan, then bisection of the cell
    res_b, c_b, _, _ = jax_map(n_speeds, n_ld, root_find="bisection")
    res_b["max_bound_difference_from_itp_deg"] = _difference(c_b, c)
    ratios(res_b)
    res["bisection"] = res_b
    # the 8th-order pair at the same rtol 1e-10 as scipy's DOP853 (fewer, longer steps:
    # about half the cost of Tsit5 on these flights), and at rtol 1e-12
    for key, kw in (
        ("dopri8_rtol_1e-10", dict(solver=diffrax.Dopri8())),
        ("dopri8_rtol_1e-12", dict(solver=diffrax.Dopri8(), rtol=1e-12, atol=1e-14)),
    ):
        res8, c8, _, _ = jax_map(n_speeds, n_ld, **kw)
        res8["max_bound_difference_from_tsit5_deg"] = _difference(c8, c)
        ratios(res8)
        res[key] = res8
    res["settings"] = dict(tol_deg=TOL_DEG, rtol=RTOL, limit_g=N_MAX, ballistic_coefficient=BETA,
                           note="2 CPU cores shared with other agents' jobs; one run")  # fmt: skip
    res["device"] = str(jax.devices()[0]) + " / " + platform.processor()
    print(json.dumps(res, indent=1))
    with open("benchmarks/results/corridor.json", "w") as f:
        json.dump(res, f, indent=1)


if __name__ == "__main__":
    main()
