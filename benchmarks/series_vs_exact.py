"""Series vs exact: throughput and accuracy over 10,000 trajectories.

The paper's case 3 (C_L a polynomial in density, C_D = 0.4 + 0.6 C_L^2, A/m = 0.5) with
entry angles 3-8 deg below the horizontal, outputs at Table 3's altitudes. The exact sweep
is ``solve_exact`` (full equations, Tsit5, rtol 1e-10) under ``jax.vmap`` inside
``jax.lax.map`` chunks; the series (reduced equations, the paper's) of order 2 and 6 run the
same way. Compile time is reported apart; each run is the best of 2. Accuracy: the largest
difference from the exact sweep over the trajectories that both reach every output.

    python benchmarks/series_vs_exact.py [--n 10000] [--batch-size 256]

Run once on a machine whose 2 CPU cores were shared with other jobs: timings are indicative.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import timed, write  # noqa: E402

import jaxentry as je  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=10_000)
    ap.add_argument("--batch-size", type=int, default=256)
    ap.add_argument("--orders", type=int, nargs="+", default=[2, 6])
    args = ap.parse_args()

    planet, vehicle, entry, alts = je.paper.case(3)
    altitudes = jnp.asarray(alts)
    angles = -jnp.deg2rad(jnp.linspace(3.0, 8.0, args.n))

    def state(g):
        return je.EntryState(entry.altitude, entry.speed, g)

    def exact(g):
        return je.solve_exact(planet, vehicle, state(g), altitudes=altitudes)

    def series(order, nodes=None):
        def one(g):
            return je.solve_series(
                planet, vehicle, state(g), altitudes=altitudes, order=order, nodes=nodes
            )

        return one

    runs = {"exact": exact} | {f"series_order_{k}": series(k) for k in args.orders}
    # twice the default quadrature degree at order 2: the default's quadrature error
    runs["series_order_2_nodes_48"] = series(2, 48)
    results, trajs = {}, {}
    for name, fn in runs.items():
        sweep = jax.jit(lambda g, fn=fn: jax.lax.map(fn, g, batch_size=args.batch_size))
        t0 = time.perf_counter()
        compiled = sweep.lower(angles).compile()
        compile_s = time.perf_counter() - t0
        traj, run_s = timed(compiled, angles, repeat=2)
        trajs[name] = traj
        status = np.asarray(traj.status)
        results[name] = {
            "compile_s": compile_s,
            "run_s": run_s,
            "us_per_trajectory": run_s / args.n * 1e6,
            "trajectories_per_s": args.n / run_s,
            "status_counts": {
                je.Status(int(c)).name: int((status == c).sum()) for c in np.unique(status)
            },
        }
        print(f"{name}: compile {compile_s:.1f} s, run {run_s:.3f} s", flush=True)

    ex = trajs["exact"]
    for name in results:
        if name == "exact":
            continue
        tr = trajs[name]
        both = np.asarray(ex.ok & tr.ok)
        dv = np.abs(np.asarray(tr.speed) - np.asarray(ex.speed))[both]
        dth = np.degrees(
            np.abs(np.asarray(tr.flight_path_angle) - np.asarray(ex.flight_path_angle))
        )[both]
        r = results[name]
        r["speedup_vs_exact"] = results["exact"]["run_s"] / r["run_s"]
        r["compared_trajectories"] = int(both.sum())
        r["max_speed_error_fps_per_altitude"] = dv.max(axis=0).tolist()
        r["max_angle_error_deg_per_altitude"] = dth.max(axis=0).tolist()
        r["max_speed_error_fps"] = float(dv.max())
        r["max_angle_error_deg"] = float(dth.max())

    if "series_order_2" in trajs:
        a, b = trajs["series_order_2"], trajs["series_order_2_nodes_48"]
        both = np.asarray(a.ok & b.ok)
        results["series_order_2"]["max_speed_difference_from_48_nodes_fps"] = float(
            np.abs(np.asarray(a.speed) - np.asarray(b.speed))[both].max()
        )

    payload = {
        "benchmark": "series_vs_exact",
        "case": 3,
        "n": args.n,
        "batch_size": args.batch_size,
        "entry_angles_deg": [3.0, 8.0],
        "altitudes_ft": [float(a) for a in alts],
        "exact": "solve_exact, full equations, Tsit5, rtol 1e-10, atol 1e-12",
        "series": "solve_series, reduced equations (the paper's), default Chebyshev degree "
        "12 + 6 * order (24 at order 2, 48 at order 6) unless named otherwise",
        "note": "2 CPU cores; best of 2 repeats",
        "results": results,
    }
    path = write("series_vs_exact", payload)
    print(
        f"\n{'method':18s} {'compile s':>10s} {'us/traj':>10s} {'speedup':>8s} "
        f"{'max dv ft/s':>12s} {'max dtheta deg':>15s}"
    )
    for name, r in results.items():
        print(
            f"{name:18s} {r['compile_s']:10.1f} {r['us_per_trajectory']:10.2f} "
            f"{r.get('speedup_vs_exact', 1.0):8.1f} {r.get('max_speed_error_fps', 0.0):12.3f} "
            f"{r.get('max_angle_error_deg', 0.0):15.4f}"
        )
    print(f"written to {path}")


if __name__ == "__main__":
    main()
