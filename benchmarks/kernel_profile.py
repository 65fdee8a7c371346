"""Where a fast-kernel trajectory's microseconds go: XLA's own per-operation profile.

The peers problem (paper case 1, entry angles 3-8 deg, to Table 1's lowest altitude,
``benchmarks/peers.py``) solved by ``solve_exact`` on the fast kernel, once per pair
(Tsit5 at rtol 1e-8, Dopri8 at 1e-10), under ``jax.profiler``. Every XLA operation
(a "thunk": one fused kernel) is timed by the runtime itself; each is put in a class by
how often it ran:

* ``step``: once per loop iteration (the Runge-Kutta stages, fused with the right-hand
  side, the error norm, the controller, the hook);
* ``root find``: the Illinois iterations of the crossings after the loop;
* ``once``: once per chunk of lanes (set-up, the steps rebuilt after the loop, the
  outputs; and the loop's own bookkeeping, which XLA books to the while operation).

Beside it, the floor: the right-hand side alone, evaluated in a loop under ``vmap``
(ns per lane and evaluation), and what the loop's evaluations (iterations x new stages
per step x lanes) cost at that floor: the share of the time that is the vector field's
own arithmetic.

    python benchmarks/kernel_profile.py

Writes benchmarks/results/kernel_profile.json and kernel_profile.md.
"""

from __future__ import annotations

import collections
import glob
import gzip
import json
import shutil
import tempfile
import time

import diffrax
import jax
import jax.numpy as jnp
from _common import RESULTS, write
from peers import _problem

import jaxentry as je
from jaxentry.equations._dynamics import time_vector_field
from jaxentry.equations._problem import EntryProblem
from jaxentry.solvers._kernel import tableau_for

N, BATCH = 10_240, 256  # 40 chunks, no remainder


def _solver(planet, vehicle, entry, h_low, rtol, solver):
    opts = je.SolverOptions(rtol=rtol, atol=rtol / 100, kernel="fast", solver=solver)

    def one(gamma):
        s = je.EntryState(entry.altitude, entry.speed, gamma)
        tr = je.solve_exact(planet, vehicle, s, altitudes=jnp.array([h_low]), options=opts)
        return tr.final_speed

    return jax.jit(lambda g: jax.lax.map(one, g, batch_size=BATCH))


def _events(fn, angles):
    """The XLA operations of one run of ``fn``: (name, start, duration) in us."""
    fn(angles).block_until_ready()
    out = tempfile.mkdtemp()
    with jax.profiler.trace(out, create_perfetto_trace=True):
        fn(angles).block_until_ready()
    (path,) = glob.glob(f"{out}/**/*.trace.json.gz", recursive=True)
    events = json.load(gzip.open(path))["traceEvents"]
    shutil.rmtree(out, ignore_errors=True)
    skip = ("$", "ThunkExecutor", "Threadpool", "end:")
    return [
        (e["name"], e["ts"], e["dur"])
        for e in events
        if e.get("ph") == "X" and not e.get("name", "").startswith(skip)
    ]


def _classify(events, chunks):
    """(us per class, loop iterations in all). Operations are classed by how often they
    ran: once per chunk; the loop body's (the class, of those that ran more often, with
    the most distinct operations: every stage, the controller, the hook); the others
    (the crossings' Illinois iterations)."""
    total, calls = collections.Counter(), collections.Counter()
    for name, _, dur in events:
        if not name.startswith("while"):  # a loop's event spans its body's operations
            total[name] += dur
            calls[name] += 1
    by_calls = collections.defaultdict(list)
    for name, n in calls.items():
        by_calls[n].append(name)
    frequent = [n for n in by_calls if n > chunks]
    body = max(frequent, key=lambda n: len(by_calls[n]))
    classes = {"step": 0.0, "root find": 0.0, "once": 0.0}
    for name, us in total.items():
        n = calls[name]
        key = "step" if n == body else "once" if n <= chunks else "root find"
        classes[key] += us
    return classes, body


def _floor(planet, vehicle, entry, angles, evals=200):
    """ns per lane and evaluation of the vector field alone, vmapped over BATCH lanes."""

    def one(gamma):
        e = je.EntryState(entry.altitude, entry.speed, gamma)
        p = EntryProblem(planet, vehicle, e)
        y0 = jnp.stack([p.r_entry, p.v_entry, gamma, 0.0, 0.0])
        return jax.lax.fori_loop(
            0, evals, lambda i, y: y + 1e-9 * time_vector_field(0.0, y, p), y0
        )[1]

    f = jax.jit(jax.vmap(one))
    a = angles[:BATCH]
    f(a).block_until_ready()
    best = float("inf")
    for _ in range(20):
        t0 = time.perf_counter()
        f(a).block_until_ready()
        best = min(best, time.perf_counter() - t0)
    return best / (BATCH * evals) * 1e9


def main() -> None:
    planet, vehicle, entry, h_low, _ = _problem()
    angles = -jnp.deg2rad(jnp.linspace(3.0, 8.0, N))
    chunks = -(-N // BATCH)
    payload = {"benchmark": "kernel_profile", "n": N, "batch_size": BATCH}
    payload["rhs_ns_per_lane_eval"] = _floor(planet, vehicle, entry, angles)
    rows = []
    for label, rtol, solver in (
        ("Tsit5", 1e-8, diffrax.Tsit5()),
        ("Dopri8", 1e-10, diffrax.Dopri8()),
    ):
        events = _events(_solver(planet, vehicle, entry, h_low, rtol, solver), angles)
        classes, step_calls = _classify(events, chunks)
        total = sum(classes.values())
        shares = {k: v / total for k, v in classes.items()}
        evals = tableau_for(solver).stages - 1  # new evaluations per step (FSAL)
        floor_us = step_calls * evals * BATCH * payload["rhs_ns_per_lane_eval"] / 1e3
        res = dict(
            rtol=rtol,
            profiled_us_per_trajectory=total / N,
            iterations_per_chunk=step_calls / chunks,
            evaluations_per_step=evals,
            shares=shares,
            rhs_floor_share=floor_us / total,
        )
        payload[label] = res
        rows.append((label, rtol, res))
        print(label, json.dumps(res, indent=1))
    path = write("kernel_profile", payload)
    md = [
        "# Where a fast-kernel trajectory's time goes",
        "",
        "`python benchmarks/kernel_profile.py`: XLA's per-operation profile (`jax.profiler`)"
        f" of `solve_exact` on the peers problem, {N} trajectories in chunks of {BATCH}"
        " (profiling inflates the total a little).",
        "",
        "| pair | rtol | us / trajectory (profiled) | loop iterations / chunk "
        "| evaluations / step | loop body | root finds | the rest (once per chunk) "
        "| the loop's evaluations at the vector field's floor |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for label, rtol, r in rows:
        s = r["shares"]
        md.append(
            f"| {label} | {rtol:g} | {r['profiled_us_per_trajectory']:.1f} "
            f"| {r['iterations_per_chunk']:.1f} | {r['evaluations_per_step']} "
            f"| {s['step']:.0%} | {s['root find']:.0%} | {s['once']:.0%} "
            f"| {r['rhs_floor_share']:.0%} |"
        )
    md += [
        "",
        f"The right-hand side alone: {payload['rhs_ns_per_lane_eval']:.0f} ns per lane and"
        " evaluation (an exp, a sine, a cosine, a square root and the divisions of the"
        " planar equations, vmapped).",
    ]
    (RESULTS / "kernel_profile.md").write_text("\n".join(md) + "\n")
    print(f"written to {path}")


if __name__ == "__main__":
    main()
