"""What a gradient costs against the solve it differentiates, on both kernels.

A batch of 256 lifting entries (120 km, 7.8 km/s, 2-8 deg, L/D 0.3); for each, the scalar
loss peak load factor + heat load / 1e8 from ``metrics``, and the speed at 60 km from
``solve_exact``. Reported per kernel: the forward solve, ``jax.grad`` of the batch's summed
loss with respect to (entry angle, L/D) per element (reverse mode, checkpointed), and
``jax.jacfwd`` (forward mode, ``diffrax.ForwardMode()``), as ratios to the forward solve.

    python benchmarks/gradient_cost.py

Writes benchmarks/results/gradient_cost.json.
"""

from __future__ import annotations

import time

import diffrax
import jax
import jax.numpy as jnp
from _common import timed, write

import jaxentry as je
from jaxentry import aero

EARTH = je.planets.EARTH
N = 256


def _problem(q):
    veh = je.Vehicle.from_ballistic_coefficient(100.0, aero.Constant(q[1], 1.0), nose_radius=0.5)
    return veh, je.EntryState(jnp.asarray(120e3), jnp.asarray(7800.0), q[0])


def _metrics_loss(p, opts):
    def one(q):
        m = je.metrics(EARTH, *_problem(q), options=opts)
        return m.peak_load_factor + m.heat_load / 1e8

    return jax.vmap(one)(p)


def _exact_loss(p, opts):
    def one(q):
        tr = je.solve_exact(EARTH, *_problem(q), altitudes=jnp.array([60e3]), options=opts)
        return tr.speed[0] / 7800.0

    return jax.vmap(one)(p)


def main() -> None:
    p = jnp.stack([jnp.deg2rad(jnp.linspace(-8.0, -2.0, N)), jnp.full(N, 0.3)], axis=1)
    out = {"benchmark": "gradient_cost", "n": N}
    for name, loss in (("metrics", _metrics_loss), ("solve_exact", _exact_loss)):
        for kernel in ("fast", "diffrax"):
            rev_opts = je.SolverOptions(kernel=kernel)
            fwd_opts = je.SolverOptions(kernel=kernel, adjoint=diffrax.ForwardMode())
            fns = {
                "solve": jax.jit(lambda q, o=rev_opts, f=loss: f(q, o)),
                "grad": jax.jit(jax.grad(lambda q, o=rev_opts, f=loss: jnp.sum(f(q, o)))),
                # each element depends on its own row only: a jvp per parameter column
                "jacfwd": jax.jit(
                    lambda q, o=fwd_opts, f=loss: [
                        jax.jvp(lambda x: f(x, o), (q,), (jnp.zeros_like(q).at[:, i].set(1),))[1]
                        for i in range(2)
                    ]
                ),
            }
            row = {}
            for k, f in fns.items():
                t0 = time.perf_counter()
                jax.block_until_ready(f(p))
                row[f"{k}_compile_s"] = time.perf_counter() - t0
                _, s = timed(f, p, repeat=3)
                row[f"{k}_s"] = s
            row["grad_over_solve"] = row["grad_s"] / row["solve_s"]
            row["jacfwd_over_solve"] = row["jacfwd_s"] / row["solve_s"]
            out[f"{name}_{kernel}"] = row
            print(name, kernel, {k: round(v, 4) for k, v in row.items()})
    print(f"written to {write('gradient_cost', out)}")


if __name__ == "__main__":
    main()
