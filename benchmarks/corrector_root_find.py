"""The corrector's root finder: Illinois regula falsi against optimistix's bisection
(results/corrector_root_find.json).

Issue 12 names optimistix for the predictor-corrector's root find. Each evaluation of the
miss function is one onboard prediction (a 3-DOF flight to the end of the phase), the
cost of the law, so the solver that reaches a given accuracy in fewer evaluations wins.
optimistix's bracketed root finder is ``optx.Bisection``; the corrector runs a fixed
number of Illinois iterations (``ApoapsisTargeting(iterations=6)``). Both are run on the
first guidance cycle of the nominal Mars aerocapture (``tests/aerocapture_case.py``),
against the root found by 30 Illinois iterations: the lift fraction's error and the miss
(exit apoapsis minus target) left, against the number of predictions.

Run: ``python benchmarks/corrector_root_find.py`` (about a minute on 2 CPU cores).
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import optimistix as optx
from _common import write

import jaxentry as je
from jaxentry.solvers._guided import navigation

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import aerocapture_case as case  # noqa: E402


def main() -> None:
    entry = case.ENTRY
    problem = je.EntryProblem(case.MARS, case.VEHICLE, entry)
    y0 = jnp.stack([problem.r_entry, problem.v_entry, entry.flight_path_angle,
                    entry.longitude, entry.latitude, entry.heading, 0.0])  # fmt: skip
    nav = navigation(problem, y0, jnp.asarray(0.0), (0.0, 0.0))
    law = case.LAW
    lo, hi = jnp.cos(law.max_bank), jnp.cos(law.min_bank)

    def miss(u, _=None):
        return law.miss(nav, u, differentiable=False)

    f = jax.jit(miss)

    def secant(iterations):
        fixed = dataclasses.replace(law, iterations=iterations)
        return float(jax.jit(lambda: fixed._secant(nav, None))())

    root = secant(30)
    rows = {"illinois": [], "optimistix_bisection": []}
    for iterations in (2, 4, 6, 8):
        u = secant(iterations)
        rows["illinois"].append({"iterations": iterations, "predictions": iterations + 2,
                                 "lift_fraction_error": abs(u - root),
                                 "miss_m": float(f(u))})  # fmt: skip
    for steps in (4, 6, 8, 12, 16, 20):

        def solve(steps=steps):
            return optx.root_find(miss, optx.Bisection(rtol=0.0, atol=1e-14),
                                  0.5 * (lo + hi), options=dict(lower=lo, upper=hi),
                                  max_steps=steps, throw=False)  # fmt: skip

        sol = jax.jit(solve)()
        u = float(sol.value)
        # each step evaluates the miss once; its initialisation evaluates both bounds
        rows["optimistix_bisection"].append({"max_steps": steps, "predictions": steps + 2,
                                             "lift_fraction_error": abs(u - root),
                                             "miss_m": float(f(u))})  # fmt: skip
    for name, r in rows.items():
        for row in r:
            print(name, row)
    write("corrector_root_find", {"case": "nominal Mars aerocapture, first guidance cycle",
                                  "root_lift_fraction": root, **rows})  # fmt: skip


if __name__ == "__main__":
    main()
