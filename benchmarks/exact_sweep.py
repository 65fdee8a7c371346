"""Exact-solver sweep: 10,000 entry angles, jaxentry against a scipy DOP853 loop.

The paper's case 1 (nonlifting, C_D = 0.1, A/m = 0.25 ft^2/slug, 300,000 ft, 30,000 ft/s)
with entry angles 3-8 deg below the horizontal, outputs at Table 1's altitudes. Both
solvers use rtol = 1e-10, atol = 1e-12 on the same dimensionless states. jaxentry runs
``jax.lax.map`` over fixed-size chunks of a vmapped solve; compile time is reported apart.
scipy (one trajectory at a time, the way scripts use it) is timed on a subset and its
per-trajectory cost extrapolated; the maximum difference between the two is reported.

    python benchmarks/exact_sweep.py [--n 10000] [--scipy-n 300] [--batch-size 256]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from _common import timed, write  # noqa: E402
from reference import scipy_entry  # noqa: E402

import jaxentry as je  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=10_000)
    ap.add_argument("--scipy-n", type=int, default=300)
    ap.add_argument("--batch-size", type=int, default=256)
    ap.add_argument("--rtol", type=float, default=1e-10)
    ap.add_argument("--atol", type=float, default=1e-12)
    args = ap.parse_args()

    planet, vehicle, entry, alts = je.paper.case(1)
    altitudes = jnp.asarray(alts)
    angles = -jnp.deg2rad(jnp.linspace(3.0, 8.0, args.n))

    def one(gamma):
        state = je.EntryState(entry.altitude, entry.speed, gamma)
        return je.solve_exact(
            planet,
            vehicle,
            state,
            altitudes=altitudes,
            rtol=args.rtol,
            atol=args.atol,
            kernel="fast",
        )

    sweep = jax.jit(lambda g: jax.lax.map(one, g, batch_size=args.batch_size))
    t0 = time.perf_counter()
    compiled = sweep.lower(angles).compile()
    compile_s = time.perf_counter() - t0
    traj, run_s = timed(compiled, angles, repeat=2)
    jax_per = run_s / args.n

    # scipy DOP853 loop on an evenly spaced subset
    idx = np.linspace(0, args.n - 1, args.scipy_n).astype(int)
    R, mu = float(planet.radius), float(planet.mu)
    atm = planet.atmosphere
    rho0, H = float(atm.rho0), float(atm.scale_height)
    cd = float(vehicle.aero.drag)

    def density(h):
        return rho0 * np.exp(-h / H)

    def coeffs(v, rho, h, ve, rhoe):
        return 0.0, cd

    t0 = time.perf_counter()
    ref = [
        scipy_entry(
            radius=R,
            mu=mu,
            density=density,
            area_over_mass=float(vehicle.area_over_mass),
            coefficients=coeffs,
            altitude=float(entry.altitude),
            speed=float(entry.speed),
            gamma=float(angles[i]),
            altitudes=list(alts),
            rtol=args.rtol,
            atol=args.atol,
        )
        for i in idx
    ]
    scipy_s = time.perf_counter() - t0
    scipy_per = scipy_s / len(idx)
    ref = np.stack(ref)
    speed = np.asarray(traj.speed)[idx]
    both = np.isfinite(ref[..., 1]) & np.isfinite(speed)
    agree_nan = bool(np.all(np.isfinite(ref[..., 1]) == np.isfinite(speed)))
    max_rel_speed = float(np.max(np.abs(speed[both] / ref[..., 1][both] - 1)))
    max_angle = float(
        np.max(np.abs(np.asarray(traj.flight_path_angle)[idx][both] - ref[..., 2][both]))
    )
    status = np.asarray(traj.status)
    payload = {
        "benchmark": "exact_sweep",
        "n": args.n,
        "batch_size": args.batch_size,
        "rtol": args.rtol,
        "atol": args.atol,
        "jaxentry_compile_s": compile_s,
        "jaxentry_run_s": run_s,
        "jaxentry_us_per_trajectory": jax_per * 1e6,
        "jaxentry_trajectories_per_s": 1.0 / jax_per,
        "scipy_subset": len(idx),
        "scipy_ms_per_trajectory": scipy_per * 1e3,
        "scipy_trajectories_per_s": 1.0 / scipy_per,
        "speedup_per_trajectory": scipy_per / jax_per,
        "max_rel_speed_difference": max_rel_speed,
        "max_angle_difference_rad": max_angle,
        "reached_pattern_agrees": agree_nan,
        "status_counts": {
            je.Status(int(c)).name: int((status == c).sum()) for c in np.unique(status)
        },
    }
    path = write("exact_sweep", payload)
    for k, v in payload.items():
        print(f"{k:32s} {v}")
    print(f"written to {path}")


if __name__ == "__main__":
    main()
