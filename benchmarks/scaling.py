"""Sweep scaling: throughput against N, and against the number of (forced host) devices.

Run once: ``python benchmarks/scaling.py [max_exponent]`` (default 4: N = 1e2 .. 1e4),
after one compile call; ``python benchmarks/scaling.py devices`` reruns only the device
rows and updates them in scaling.json.
Peak RSS of the process is recorded after the largest N. Device counts use
XLA_FLAGS=--xla_force_host_platform_device_count in subprocesses (host "devices" share
the same CPU cores, so this checks the sharded path's overhead, not a speedup).
Writes benchmarks/results/scaling.json. 2 CPU cores shared with other agents' jobs.

With ``SCALING_BASELINE_SRC=<a jaxentry checkout>/src`` the device rows are also run on
that checkout in the same run (``throughput_vs_devices_baseline``), e.g. a commit before
the per-device dispatch (146a157: one partitioned SPMD program across the devices).
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import time

import numpy as np

CHILD = """
import json, sys, time, numpy as np, jax
import jaxentry as je
from jaxentry import aero
n = int(sys.argv[1])
rng = np.random.default_rng(0)
e = je.EntryState.from_degrees(120e3, rng.uniform(6500, 7500, n), rng.uniform(-20, -5, n))
veh = je.Vehicle.from_ballistic_coefficient(100.0, aero.Constant(0.3, 1.0), nose_radius=0.5)
opts = je.MetricsOptions(rtol=1e-8, atol=1e-10, max_events=4)
t = time.perf_counter()
je.sweep(je.planets.EARTH, veh, e, batch_size=64, chunks_per_call=4, options=opts)  # compile
first = time.perf_counter() - t
t = time.perf_counter()
r = je.sweep(je.planets.EARTH, veh, e, batch_size=64, chunks_per_call=4, options=opts)
dt = time.perf_counter() - t
print(json.dumps(dict(devices=len(jax.devices()), n=n, seconds=dt, per_s=n / dt,
                      first_call_s=first)))
"""


def device_rows():
    """The sweep of 2048 entries on 1, 2 and 4 forced host devices (subprocesses), on this
    checkout and, with SCALING_BASELINE_SRC, on that one."""
    baseline = os.environ.get("SCALING_BASELINE_SRC")
    dev_rows, base_rows = [], []
    for d in (1, 2, 4):
        for src, into in ((None, dev_rows), (baseline, base_rows)):
            if src is None and into is base_rows:
                continue
            env = dict(os.environ, XLA_FLAGS=f"--xla_force_host_platform_device_count={d}")
            if src is not None:
                env["PYTHONPATH"] = src
            out = subprocess.run([sys.executable, "-c", CHILD, "2048"], env=env,
                                 capture_output=True, text=True, check=True)  # fmt: skip
            into.append(json.loads(out.stdout.strip().splitlines()[-1]))
            print("baseline" if src else "this checkout", into[-1], flush=True)
    return dev_rows, base_rows, baseline


def main():
    import jax

    import jaxentry as je
    from jaxentry import aero

    if sys.argv[1:] == ["devices"]:
        dev_rows, base_rows, baseline = device_rows()
        with open("benchmarks/results/scaling.json") as f:
            res = json.load(f)
        res["throughput_vs_devices"] = dev_rows
        res["throughput_vs_devices_baseline"] = (
            dict(src=baseline, rows=base_rows) if baseline else None
        )
        with open("benchmarks/results/scaling.json", "w") as f:
            json.dump(res, f, indent=1)
        return
    top = int(sys.argv[1]) if len(sys.argv) > 1 else 4
    veh = je.Vehicle.from_ballistic_coefficient(100.0, aero.Constant(0.3, 1.0), nose_radius=0.5)
    opts = je.MetricsOptions(rtol=1e-8, atol=1e-10, max_events=4)
    rng = np.random.default_rng(0)
    kw = dict(batch_size=64, chunks_per_call=4, options=opts)
    earth = je.planets.EARTH
    # compile first (one call of the fixed call size), so that no N below pays for it
    t = time.perf_counter()
    je.sweep(earth, veh, je.EntryState.from_degrees(120e3, 7000.0 * np.ones(1), -10.0), **kw)
    t_compile = time.perf_counter() - t
    rows = []
    for k in range(2, top + 1):
        n = 10**k
        e = je.EntryState.from_degrees(120e3, rng.uniform(6500, 7500, n), rng.uniform(-20, -5, n))
        t = time.perf_counter()
        r = je.sweep(earth, veh, e, **kw)
        dt = time.perf_counter() - t
        rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        rows.append(dict(n=n, seconds=dt, per_s=n / dt, peak_rss_mib=rss,
                         ok=int(np.sum(r.outputs.status == je.Status.HIT_FLOOR))))  # fmt: skip
        print(rows[-1], flush=True)
    # NaN robustness cost: 10,000 trajectories with one bad element, against the same
    # (batched-vehicle) kernel on the clean batch; compiled first, then each timed once
    n = 10_000
    e = je.EntryState.from_degrees(120e3, rng.uniform(6500, 7500, n), rng.uniform(-20, -5, n))
    lift = np.full(n, 0.3)
    lift[n // 2] = np.nan
    bad_veh = je.Vehicle(veh.area_over_mass, aero.Constant(lift, 1.0), nose_radius=0.5)
    clean_veh = je.Vehicle(veh.area_over_mass, aero.Constant(np.full(n, 0.3), 1.0), nose_radius=0.5)
    je.sweep(earth, clean_veh, e, in_axes=(None, 0, 0), **kw)  # compile
    times = {}
    for name, v in (("clean", clean_veh), ("one_nan", bad_veh), ("clean_again", clean_veh)):
        t = time.perf_counter()
        out = je.sweep(earth, v, e, in_axes=(None, 0, 0), **kw)
        times[name] = time.perf_counter() - t
        if name == "clean":
            clean = out
        if name == "one_nan":
            bad = out
    others = np.arange(n) != n // 2
    identical = all(
        np.array_equal(np.asarray(getattr(bad.outputs, k))[others], np.asarray(x)[others],
                       equal_nan=True)
        for k, x in vars(clean.outputs).items()
    )  # fmt: skip
    t_clean = 0.5 * (times["clean"] + times["clean_again"])
    nan_row = dict(
        n=n, seconds_clean=times["clean"], seconds_clean_again=times["clean_again"],
        seconds_one_nan=times["one_nan"], extra_fraction=times["one_nan"] / t_clean - 1.0,
        bad_status=je.Status(int(bad.outputs.status[n // 2])).name,
        others_bit_identical_all_fields=bool(identical),
    )  # fmt: skip
    print(nan_row, flush=True)
    dev_rows, base_rows, baseline = device_rows()
    res = dict(
        throughput_vs_n=rows, nan_robustness=nan_row, throughput_vs_devices=dev_rows,
        throughput_vs_devices_baseline=dict(src=baseline, rows=base_rows) if baseline else None,
        seconds_compile=t_compile,
        settings=dict(rtol=1e-8, atol=1e-10, max_events=4, batch_size=64, chunks_per_call=4,
                      first_n_includes_compile=False,
                      note="2 CPU cores shared with other agents' jobs; one run each"),
        device=str(jax.devices()[0]),
    )  # fmt: skip
    with open("benchmarks/results/scaling.json", "w") as f:
        json.dump(res, f, indent=1)


if __name__ == "__main__":
    main()
