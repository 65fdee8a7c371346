"""3-DOF throughput against the planar solve and scipy, in one run (results/three_dof.json).

The same batch of entries (Earth, rotating with J2; 120 km, 7,000-7,800 m/s, -1.5 to -3.5
deg, random latitudes and headings; L/D 0.3 banked 45 deg right; output states at 100 s
and 200 s) solved by:

* jaxentry 3-DOF: ``jax.vmap`` of ``solve_exact`` with an ``EntryState3D``, on the
  diffrax path (the default) and on the fast kernel (``SolverOptions(kernel="fast")``),
  with Tsit5 and with the 8th-order Dopri8 pair (``solver=diffrax.Dopri8()``);
* jaxentry planar: the same entries' planar states (the paper's model: no rotation, no
  bank), the same outputs, for the cost of the three lateral states (both kernels);
* scipy: ``solve_ivp(DOP853)`` per trajectory in the inertial Cartesian frame
  (``tests/reference_three_dof.py``, the test suite's independent reference), a Python
  loop over a subset.

Each at rtol 1e-8 and 1e-10 (jaxentry: the dimensionless state, atol = rtol / 100; scipy:
rtol with atol = rtol scaled by R and sqrt(mu/R)); and by

* heyoka: its Taylor integrator (``taylor_adaptive_batch``, 4 lanes, ``compact_mode=False``,
  the faster to run) in the inertial Cartesian frame (``_heyoka_three_dof.py``), one
  tolerance ``tol = rtol``, its LLVM build timed apart (its disk cache off).

Run: ``python benchmarks/three_dof.py [n]`` (default n = 2,000).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
from _common import timed, write
from _heyoka_three_dof import heyoka_states  # noqa: E402 (the benchmarks folder)

import jaxentry as je

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import reference_three_dof as ref  # noqa: E402

PLANET = je.planets.EARTH
VEHICLE = je.Vehicle(aero=je.aero.Constant(0.3, 1.0), area_over_mass=0.008)
BANK = np.deg2rad(45.0)
TIMES = jnp.array([100.0, 200.0])


def entries(n: int, seed: int = 0) -> je.EntryState3D:
    rng = np.random.default_rng(seed)
    return je.EntryState3D.from_degrees(
        np.full(n, 120e3),
        rng.uniform(7000, 7800, n),
        rng.uniform(-3.5, -1.5, n),
        rng.uniform(-180, 180, n),
        rng.uniform(-60, 60, n),
        rng.uniform(0, 360, n),
    )


def _relative_gap(a, b) -> float:
    a, b = np.asarray(a), np.asarray(b)
    return float(np.nanmax(np.abs(a - b) / np.maximum(np.abs(b), 1e-3)))


def jax_rates(batch, rtol: float) -> dict:
    tol = dict(rtol=rtol, atol=rtol / 100)
    three = jax.jit(
        jax.vmap(lambda e: je.solve_exact(PLANET, VEHICLE, e, bank=BANK, times=TIMES, **tol))
    )
    planar = jax.jit(
        jax.vmap(lambda e: je.solve_exact(PLANET, VEHICLE, e.planar, times=TIMES, **tol))
    )
    fast = je.SolverOptions(kernel="fast", **tol)
    three_fast = jax.jit(
        jax.vmap(lambda e: je.solve_exact(PLANET, VEHICLE, e, bank=BANK, times=TIMES, options=fast))
    )
    planar_fast = jax.jit(
        jax.vmap(lambda e: je.solve_exact(PLANET, VEHICLE, e.planar, times=TIMES, options=fast))
    )
    fast8 = fast.replace(solver=diffrax.Dopri8())
    three_fast8 = jax.jit(
        jax.vmap(
            lambda e: je.solve_exact(PLANET, VEHICLE, e, bank=BANK, times=TIMES, options=fast8)
        )
    )
    n = int(batch.altitude.shape[0])
    out = {}
    for name, fn in (
        ("three_dof", three),
        ("planar", planar),
        ("three_dof_fast_kernel", three_fast),
        ("planar_fast_kernel", planar_fast),
        ("three_dof_fast_kernel_dopri8", three_fast8),
    ):
        t0 = time.perf_counter()
        res = jax.block_until_ready(fn(batch))
        first = time.perf_counter() - t0
        res, best = timed(fn, batch, repeat=3)
        out[name] = {
            "us_per_trajectory": 1e6 * best / n,
            "first_call_s (compilation included)": first,
            "reached_fraction": float(np.mean(np.asarray(res.reached))),
        }
        if name == "three_dof":
            out["_three_dof_states"] = res  # for the comparison with heyoka (not written)
        if name.startswith("three_dof_fast_kernel"):
            keys = ("altitude", "speed", "flight_path_angle", "longitude", "latitude", "heading")
            ref_states = out["_three_dof_states"]
            out[name]["max_relative_difference_from_diffrax_path"] = max(
                _relative_gap(getattr(res, k), getattr(ref_states, k)) for k in keys
            )
            if name == "three_dof_fast_kernel":
                out["_three_dof_fast_states"] = res
    out["three_dof_over_planar"] = (
        out["three_dof"]["us_per_trajectory"] / out["planar"]["us_per_trajectory"]
    )
    return out


def scipy_rate(batch, rtol: float, m: int) -> dict:
    params = dict(
        R=float(PLANET.radius), mu=float(PLANET.mu), omega=float(PLANET.rotation_rate),
        J2=float(PLANET.j2), rho0=float(PLANET.atmosphere.rho0),
        H=float(PLANET.atmosphere.scale_height), area_over_mass=float(VEHICLE.area_over_mass),
        CL=float(VEHICLE.aero.lift), CD=float(VEHICLE.aero.drag),
    )  # fmt: skip
    t0 = time.perf_counter()
    for i in range(m):
        state = [float(getattr(batch, k)[i]) for k in ("altitude", "longitude", "latitude",
                                                       "speed", "flight_path_angle",
                                                       "heading")]  # fmt: skip
        ref.propagate(params, state, np.asarray(TIMES), rtol=rtol, sigma=BANK)
    return {"us_per_trajectory": 1e6 * (time.perf_counter() - t0) / m, "trajectories": m}


def heyoka_rate(batch, rtol: float, reference) -> dict:
    """heyoka on the whole batch, and its largest difference from jaxentry's 3-DOF states
    at the same tolerance (altitude and speed relative, angles absolute [rad])."""
    states, build, solve = heyoka_states(
        PLANET, VEHICLE, batch, BANK, np.asarray(TIMES), rtol, compact_mode=False
    )
    n = int(batch.altitude.shape[0])
    keys = ("altitude", "speed", "flight_path_angle", "longitude", "latitude", "heading")
    ours = np.stack([np.asarray(getattr(reference, k)) for k in keys], -1)
    diff = np.abs(states - ours)
    diff[..., :2] /= np.abs(ours[..., :2])
    return {
        "us_per_trajectory": 1e6 * solve / n,
        "build_s": build,
        "max_difference_from_three_dof": float(np.nanmax(diff)),
    }


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 2000
    batch = entries(n)
    results = {"n": n, "note": __doc__.split("\n\n")[1].replace("\n", " ")}
    for rtol in (1e-8, 1e-10):
        r = jax_rates(batch, rtol)
        r["scipy_dop853"] = scipy_rate(batch, rtol, m=20)
        r["heyoka"] = heyoka_rate(batch, rtol, r.pop("_three_dof_states"))
        r["heyoka_fast_kernel"] = heyoka_rate(batch, rtol, r.pop("_three_dof_fast_states"))
        r["three_dof_over_heyoka"] = (
            r["three_dof"]["us_per_trajectory"] / r["heyoka"]["us_per_trajectory"]
        )
        r["three_dof_fast_kernel_over_heyoka"] = (
            r["three_dof_fast_kernel"]["us_per_trajectory"] / r["heyoka"]["us_per_trajectory"]
        )
        r["three_dof_fast_kernel_dopri8_over_heyoka"] = (
            r["three_dof_fast_kernel_dopri8"]["us_per_trajectory"]
            / r["heyoka"]["us_per_trajectory"]
        )
        r["scipy_over_three_dof"] = (
            r["scipy_dop853"]["us_per_trajectory"] / r["three_dof"]["us_per_trajectory"]
        )
        results[f"rtol_{rtol:g}"] = r
        print(f"rtol {rtol:g}: 3-DOF {r['three_dof']['us_per_trajectory']:.1f} us/traj, "
              f"planar {r['planar']['us_per_trajectory']:.1f}, scipy "
              f"{r['scipy_dop853']['us_per_trajectory']:.0f} "
              f"({r['scipy_over_three_dof']:.0f}x the 3-DOF), heyoka "
              f"{r['heyoka']['us_per_trajectory']:.1f} (build {r['heyoka']['build_s']:.1f} s; "
              f"3-DOF {r['three_dof_over_heyoka']:.1f}x it; max difference "
              f"{r['heyoka']['max_difference_from_three_dof']:.1e}); 3-DOF fast kernel "
              f"{r['three_dof_fast_kernel']['us_per_trajectory']:.1f} us/traj "
              f"({r['three_dof_fast_kernel_over_heyoka']:.1f}x heyoka), with Dopri8 "
              f"{r['three_dof_fast_kernel_dopri8']['us_per_trajectory']:.1f}")  # fmt: skip
    print(write("three_dof", results))


if __name__ == "__main__":
    main()
