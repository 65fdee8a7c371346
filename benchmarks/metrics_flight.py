"""The metrics flight on both kernels: a batch of lifting entries to the ground (the
planar model, then the same entries as 3-DOF entries over the rotating, oblate Earth).

2,000 entry angles -6..-1 deg at 120 km, 7.8 km/s, L/D 0.3, beta 100 kg/m^2, every peak,
apsis and terminal event of the flight (``metrics``), vmapped in one call, rtol 1e-10. The
diffrax path restarts a ``diffeqsolve`` at each extremum; the fast kernel integrates once.
Reports microseconds per trajectory (warm), compile time, and the largest relative
difference of the peak load factor between the two.

    python benchmarks/metrics_flight.py [--n 2000]

Writes benchmarks/results/metrics_flight.json.
"""

from __future__ import annotations

import argparse
import time

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
from _common import timed, write

import jaxentry as je
from jaxentry import aero


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=2000)
    args = ap.parse_args()
    earth = je.planets.EARTH
    veh = je.Vehicle.from_ballistic_coefficient(100.0, aero.Constant(0.3, 1.0), nose_radius=0.5)
    gammas = jnp.deg2rad(jnp.linspace(-6.0, -1.0, args.n))
    out, peaks = {"benchmark": "metrics_flight", "n": args.n}, {}
    for kernel, opts in (
        ("fast", je.SolverOptions(kernel="fast")),
        ("diffrax", je.SolverOptions(kernel="diffrax")),
        # the 8th-order pair at rtol 1e-12: more accurate than Tsit5 at the default 1e-10
        (
            "fast_dopri8_rtol_1e-12",
            je.SolverOptions(kernel="fast", solver=diffrax.Dopri8(), rtol=1e-12, atol=1e-14),
        ),
    ):

        def one(g, opts=opts):
            e = je.EntryState(jnp.asarray(120e3), jnp.asarray(7800.0), g)
            return je.metrics(earth, veh, e, options=opts).peak_load_factor

        f = jax.jit(jax.vmap(one))
        t0 = time.perf_counter()
        compiled = f.lower(gammas).compile()
        compile_s = time.perf_counter() - t0
        peaks[kernel], s = timed(compiled, gammas, repeat=2)
        out[kernel] = {"us_per_trajectory": s / args.n * 1e6, "compile_s": compile_s}
    out["diffrax_over_fast"] = (
        out["diffrax"]["us_per_trajectory"] / out["fast"]["us_per_trajectory"]
    )
    out["max_rel_peak_load_difference"] = float(
        np.max(np.abs(np.asarray(peaks["fast"]) / np.asarray(peaks["diffrax"]) - 1))
    )
    out["dopri8_max_rel_peak_load_difference"] = float(
        np.max(
            np.abs(np.asarray(peaks["fast_dopri8_rtol_1e-12"]) / np.asarray(peaks["diffrax"]) - 1)
        )
    )
    out["fast_over_dopri8"] = (
        out["fast"]["us_per_trajectory"] / out["fast_dopri8_rtol_1e-12"]["us_per_trajectory"]
    )
    # the same entries over the rotating, oblate Earth (the 3-DOF model, bank 0): the
    # metrics flight on both kernels
    peaks3 = {}
    for kernel in ("fast", "diffrax"):

        def one3(g, kernel=kernel):
            e = je.EntryState3D(jnp.asarray(120e3), jnp.asarray(7800.0), g)
            return je.metrics(earth, veh, e, bank=0.0, kernel=kernel).peak_load_factor

        compiled = jax.jit(jax.vmap(one3)).lower(gammas).compile()
        peaks3[kernel], s = timed(compiled, gammas, repeat=2)
        out[f"three_dof_{kernel}"] = {"us_per_trajectory": s / args.n * 1e6}
    out["three_dof_diffrax_over_fast"] = (
        out["three_dof_diffrax"]["us_per_trajectory"] / out["three_dof_fast"]["us_per_trajectory"]
    )
    out["three_dof_max_rel_peak_load_difference"] = float(
        np.max(np.abs(np.asarray(peaks3["fast"]) / np.asarray(peaks3["diffrax"]) - 1))
    )
    for k, v in out.items():
        print(f"{k:30s} {v}")
    print(f"written to {write('metrics_flight', out)}")


if __name__ == "__main__":
    main()
