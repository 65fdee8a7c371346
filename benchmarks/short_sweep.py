"""A sweep shorter than one compiled call: the rows it computes, and what that costs.

Run: ``python benchmarks/short_sweep.py``. Writes ``benchmarks/results/short_sweep.json``.

Since the short-call fix, a batch smaller than ``batch_size * chunks_per_call`` runs in
the fewest ``batch_size`` chunks that hold it, rounded up to a power of two; before, it was
padded to the whole call. Three timings of the same N = 256 entries (the paper-like
ballistic entry of ``benchmarks/scaling.py``, rtol 1e-8), each compiled first and then
timed as the best of three calls, in one run:

* ``sweep``: ``batch_size=64``, the default ``chunks_per_call=8``: now one call of 256 rows
  (4 chunks);
* ``sweep_padded``: the same 256 entries padded by hand with copies of the first to the
  512 rows of one whole call, which is what the sweep computed before the fix;
* ``vmap``: ``jax.jit(jax.vmap(metrics))`` of the 256 entries, the floor.
"""

from __future__ import annotations

import time

import jax
import numpy as np
from _common import timed, write

import jaxentry as je
from jaxentry import aero


def main():
    n, batch, chunks = 256, 64, 8
    veh = je.Vehicle.from_ballistic_coefficient(100.0, aero.Constant(0.3, 1.0), nose_radius=0.5)
    opts = je.MetricsOptions(rtol=1e-8, atol=1e-10, max_events=4)
    rng = np.random.default_rng(0)
    speed, angle = rng.uniform(6500, 7500, n), rng.uniform(-20, -5, n)
    entries = je.EntryState.from_degrees(120e3, speed, angle)
    full = batch * chunks
    padded = je.EntryState.from_degrees(
        120e3, np.r_[speed, np.full(full - n, speed[0])], np.r_[angle, np.full(full - n, angle[0])]
    )
    earth = je.planets.EARTH

    def sweep(e):
        return je.sweep(earth, veh, e, batch_size=batch, chunks_per_call=chunks, options=opts)

    @jax.jit
    def vmapped(e):
        def one(v, g):
            return je.metrics(earth, veh, je.EntryState(e.altitude, v, g), options=opts)

        return jax.vmap(one)(e.speed, e.flight_path_angle)

    rows = {}
    for name, fn, arg in (
        ("sweep", sweep, entries),
        ("sweep_padded", sweep, padded),
        ("vmap", vmapped, entries),
    ):
        t = time.perf_counter()
        first = jax.block_until_ready(fn(arg))
        compile_s = time.perf_counter() - t
        _, best = timed(fn, arg, repeat=3)
        rows[name] = dict(
            rows_computed=full if name == "sweep_padded" else n,
            first_call_s=compile_s,
            best_s=best,
            per_trajectory_us=1e6 * best / n,
        )
        print(name, rows[name], flush=True)
        if name == "sweep":
            statuses = np.asarray(first.outputs.status)
    a = np.asarray(sweep(entries).outputs.peak_load_factor)
    b = np.asarray(sweep(padded).outputs.peak_load_factor)[:n]
    rows["bit_identical_to_padded"] = bool(np.array_equal(a, b, equal_nan=True))
    kinds, counts = np.unique(statuses, return_counts=True)
    rows["statuses"] = {int(k): int(c) for k, c in zip(kinds, counts, strict=True)}
    rows["speedup_over_padded"] = rows["sweep_padded"]["best_s"] / rows["sweep"]["best_s"]
    print(write("short_sweep", {"n": n, "batch_size": batch, "chunks_per_call": chunks, **rows}))


if __name__ == "__main__":
    main()
