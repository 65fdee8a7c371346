"""Benchmark: the Table 3 lift-program fit, jaxentry vs scipy, and the gradient cost.

Run once:  python benchmarks/fit.py   (writes benchmarks/results/fit.json)

* jaxentry.fit_lift_program (Levenberg-Marquardt, forward-mode Jacobian) through the exact
  solver and through the series (order 2, reduced), from C_L = 0.1, 21 altitudes.
* scipy.optimize.minimize (L-BFGS-B, finite-difference gradients) on the same loss with a
  scipy solve_ivp DOP853 model (rtol 1e-10) of the same full equations (2a), (2b), (3),
  on coefficients scaled by (0.1, 1e-3, 1e-6).
* cost of a reverse-mode gradient of the loss over one forward solve (warm, median).
"""

import json
import os
import platform
import time

import jax
import jax.numpy as jnp
import numpy as np
import scipy
from scipy.integrate import solve_ivp
from scipy.optimize import minimize

import jaxentry as je
from jaxentry.aero import ParabolicPolar, Polynomial

TRUE = np.array([0.1, 1.29653e-3, -8.4049e-7])
planet, vehicle, entry, _ = je.paper.case(3)
alts = np.linspace(300_000.0, 172_000.0, 21)
truth = je.solve_exact(planet, vehicle, entry, altitudes=alts)
target = je.FitTarget.from_trajectory(truth)
start = je.Vehicle(
    0.5, ParabolicPolar(Polynomial([0.1, 0.0, 0.0], density_scale=1 / planet.radius), 0.4, 0.6)
)
out = {
    "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores",
    "jax": jax.__version__,
    "scipy": scipy.__version__,
    "problem": "paper case 3, 21 altitudes 300,000-172,000 ft, start C_L = 0.1",
}


def rel_err(c):
    return float(np.max(np.abs((np.asarray(c).ravel() - TRUE) / TRUE)))


for model, opts in [("exact", {}), ("series", {"series_options": {"order": 2}})]:
    rec = {}
    for run in ("cold", "warm"):  # cold includes compilation
        t0 = time.perf_counter()
        res = je.fit_lift_program(planet, start, entry, target, model=model, **opts)
        rec[f"{run}_seconds"] = time.perf_counter() - t0
    rec |= {
        "iterations": res.iterations,
        "converged": res.converged,
        "message": res.message,
        "max_rel_coefficient_error": rel_err(res.parameters),
        "final_loss": res.loss,
    }
    out[f"jaxentry_{model}_lm"] = rec
    print(model, rec)

# --- scipy baseline ------------------------------------------------------------------
R, mu = float(planet.radius), float(planet.mu)
rho0, H = 2.377e-3, 24_000.0
am = 0.5
rho_e = rho0 * np.exp(-300_000.0 / H)


def rhs(t, y, c):
    h, v, g = y
    rho = rho0 * np.exp(-h / H)
    x = R * (rho - rho_e)
    cl = c[0] + c[1] * x + c[2] * x**2
    cd = 0.4 + 0.6 * cl**2
    r = R + h
    q = 0.5 * rho * v**2 * am
    return [
        v * np.sin(g),
        -q * cd - mu / r**2 * np.sin(g),
        (q * cl - (mu / r**2 - v**2 / r) * np.cos(g)) / v,
    ]


def scipy_model(c):
    events = []
    for hk in alts[1:]:
        ev = lambda t, y, c, hk=hk: y[0] - hk  # noqa: E731
        ev.terminal = bool(hk == alts[-1])
        ev.direction = -1
        events.append(ev)
    sol = solve_ivp(rhs, (0, 2000), [300_000.0, 30_000.0, np.deg2rad(-5.0)], method="DOP853",
                    rtol=1e-10, atol=1e-10, events=events, args=(c,))  # fmt: skip
    ys = [sol.y[:, 0]] + [
        sol.y_events[k][0] if len(sol.y_events[k]) else np.full(3, np.nan)
        for k in range(len(events))
    ]
    ys = np.array(ys)
    return ys[:, 1], ys[:, 2]


tv, tg = np.asarray(target.speed), np.asarray(target.flight_path_angle)
sv, sg = float(target.speed_scale), float(target.angle_scale)
cscale = np.array([0.1, 1e-3, 1e-6])
nfev = [0]


def scipy_loss(z):
    nfev[0] += 1
    v, g = scipy_model(z * cscale)
    r = np.concatenate([(v - tv) / sv, (g - tg) / sg])
    return 0.5 * float(np.sum(np.where(np.isfinite(r), r, 1e3) ** 2))


t0 = time.perf_counter()
sres = minimize(scipy_loss, np.array([1.0, 0.0, 0.0]), method="L-BFGS-B",
                options={"maxiter": 200, "ftol": 1e-15, "gtol": 1e-12})  # fmt: skip
st = time.perf_counter() - t0
out["scipy_lbfgsb_fd"] = {
    "seconds": st,
    "iterations": int(sres.nit),
    "function_evaluations": nfev[0],
    "message": str(sres.message),
    "max_rel_coefficient_error": rel_err(sres.x * cscale),
    "final_loss": float(sres.fun),
}
print("scipy", out["scipy_lbfgsb_fd"])
out["ratio_scipy_over_jaxentry_exact_warm"] = st / out["jaxentry_exact_lm"]["warm_seconds"]
out["ratio_scipy_over_jaxentry_exact_cold"] = st / out["jaxentry_exact_lm"]["cold_seconds"]

# --- reverse-mode gradient cost --------------------------------------------------------
import equinox as eqx  # noqa: E402


def loss(c):
    v = eqx.tree_at(lambda v: v.aero.lift_model.lift, start, c)
    tr = je.solve_exact(planet, v, entry, altitudes=alts)
    r = jnp.concatenate(
        [(tr.speed - target.speed) / sv, (tr.flight_path_angle - target.flight_path_angle) / sg]
    )
    return 0.5 * jnp.sum(r**2)


c0 = start.aero.lift_model.lift
fwd, grad = jax.jit(loss), jax.jit(jax.grad(loss))
fwd(c0).block_until_ready()
grad(c0).block_until_ready()


def median_time(f, n=30):
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        jax.block_until_ready(f(c0))
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


tf, tg_ = median_time(fwd), median_time(grad)
out["gradient_cost"] = {
    "forward_solve_seconds": tf,
    "reverse_gradient_seconds": tg_,
    "ratio": tg_ / tf,
    "target": "<= 3",
}
print(out["gradient_cost"])
os.makedirs("benchmarks/results", exist_ok=True)
with open("benchmarks/results/fit.json", "w") as f:
    json.dump(out, f, indent=1)
