"""Corridors of a few nearby batch lengths: the compilations the padding saves.

Run: ``python benchmarks/corridor_batch_lengths.py``. Writes
``benchmarks/results/corridor_batch_lengths.json``.

A user refining a corridor against entry speed calls ``corridor`` with 5, then 6, 7, 8
and 12 speeds. Since the batch-length padding (``studies/_padding.py``) a batch runs at the
next of a few compiled lengths (5 to 8 as 8, 12 as 16): two compilations for the five
calls. Before, each length compiled its own kernel. Both in one run, each call timed once
(its first call, compilation included), with the compilation caches cleared between the
two: ``padded`` is the library as it is, ``unpadded`` the same calls with the padding
switched off (``padded_length`` replaced by the identity), which is the old behaviour.
The bounds of the two are compared (``bounds_bit_identical``, the largest difference).
"""

from __future__ import annotations

import time

import jax
import numpy as np
from _common import write

import jaxentry as je
from jaxentry import aero
from jaxentry.studies import _corridor

LENGTHS = (5, 6, 7, 8, 12)


def calls() -> tuple[list[float], list[np.ndarray]]:
    veh = je.Vehicle.from_ballistic_coefficient(100.0, aero.Constant(0.3, 1.0), nose_radius=0.5)
    seconds, bounds = [], []
    for n in LENGTHS:
        speeds = np.linspace(9000.0, 12000.0, n)
        t = time.perf_counter()
        c = je.corridor(je.planets.EARTH, veh, 120e3, speeds, limit_value=10.0, tol_deg=1e-6)
        jax.block_until_ready(c)
        seconds.append(time.perf_counter() - t)
        bounds.append(np.stack([np.asarray(c.overshoot), np.asarray(c.undershoot)]))
        print(n, f"{seconds[-1]:.2f} s", flush=True)
    return seconds, bounds


def main():
    rows = {}
    original = _corridor.padded_length
    for name in ("padded", "unpadded"):
        jax.clear_caches()
        _corridor.padded_length = original if name == "padded" else (lambda n: n)
        try:
            seconds, bounds = calls()
        finally:
            _corridor.padded_length = original
        rows[name] = dict(seconds=seconds, total_s=sum(seconds), bounds=bounds)
    same = all(
        np.array_equal(a, b, equal_nan=True)
        for a, b in zip(rows["padded"]["bounds"], rows["unpadded"]["bounds"], strict=True)
    )
    diff = max(
        float(np.nanmax(np.abs(a - b)))
        for a, b in zip(rows["padded"]["bounds"], rows["unpadded"]["bounds"], strict=True)
    )
    for r in rows.values():
        r.pop("bounds")
    payload = {
        "lengths": list(LENGTHS),
        "compiled_lengths_padded": sorted({original(n) for n in LENGTHS}),
        **rows,
        "bounds_bit_identical": same,
        "bounds_max_difference_rad": diff,
        "speedup_of_the_five_calls": rows["unpadded"]["total_s"] / rows["padded"]["total_s"],
    }
    print(write("corridor_batch_lengths", payload))


if __name__ == "__main__":
    main()
