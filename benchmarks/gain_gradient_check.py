"""The gain-tuning campaign's gradient checked flight by flight
(results/gain_gradient_check.json).

``benchmarks/gain_tuning.py`` differentiates the mean delta-v of 32 dispersed Mars
aerocaptures flown by ``EquilibriumGlide`` in its two log-gains, by forward mode through
every closed-loop flight. Central differences of the mean disagree with it and depend on
the step. This script finds out why: at the start gains it compares each flight's
forward-mode derivative of its delta-v with that flight's own central difference, at two
steps (1e-5 and 1e-7 in the log-gain), and records for each flight the relative
disagreement and the change of its delta-v across the step.

A smooth flight agrees at both steps. A flight whose difference grows as the step shrinks
has a discrete event inside the step (the cycle the law switches to its exit phase, or
the corrector's bracket), where the flight is not differentiable.

Run: ``python benchmarks/gain_gradient_check.py`` (about 5 minutes on 2 CPU cores).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
from _common import write

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import aerocapture_case as case  # noqa: E402
import gain_tuning as tuning  # noqa: E402

STEPS = (1e-5, 1e-7)
AGREE = 1e-3  # relative


def main() -> None:
    train = case.DISPERSIONS.draw(jax.random.key(11), np.arange(tuning.TRAIN))
    x = jnp.log(jnp.asarray(tuning.START))

    def delta_v(z):
        return tuning.campaign(z, train)[0]

    t0 = time.perf_counter()
    forward = np.asarray(jax.jit(jax.jacfwd(delta_v))(x))  # (flights, 2)
    seconds = time.perf_counter() - t0
    f = jax.jit(delta_v)
    gains = {}
    for i, name in enumerate(("altitude_rate_gain", "pressure_gain")):
        rows = {}
        for h in STEPS:
            change = np.asarray(f(x.at[i].add(h))) - np.asarray(f(x.at[i].add(-h)))
            central = change / (2 * h)
            rel = np.abs(central - forward[:, i]) / np.maximum(np.abs(forward[:, i]), 1e-12)
            off = np.flatnonzero(rel > AGREE)
            rows[str(h)] = {
                "flights_within_1e-3": int(np.sum(rel <= AGREE)),
                "mean_forward": float(np.mean(forward[:, i])),
                "mean_central": float(np.mean(central)),
                "flights_off": [
                    {
                        "flight": int(k),
                        "forward": float(forward[k, i]),
                        "central": float(central[k]),
                        "relative": float(rel[k]),
                        "delta_v_change_m_s": float(change[k]),
                    }
                    for k in off
                ],  # fmt: skip
            }
            print(name, h, rows[str(h)], flush=True)
        gains[name] = rows
    write("gain_gradient_check", {
        "flights": tuning.TRAIN,
        "start_gains": list(tuning.START),
        "steps_in_log_gain": list(STEPS),
        "forward_mode_s_incl_compile": seconds,
        "gains": gains,
    })  # fmt: skip


if __name__ == "__main__":
    main()
