"""Gain tuning by optax on a differentiable guided campaign (results/gain_tuning.json).

Issue 12's example: the two gains of the equilibrium-glide aerocapture guidance
(``EquilibriumGlide``: the altitude-rate gain G_hdot and the dynamic-pressure gain G_q),
tuned by Adam on the campaign's mean delta-v to the target orbit (the periapsis raise and
the apoapsis correction after the exit), over the Mars aerocapture campaign of
``tests/aerocapture_case.py`` (its dispersions; the nominal model onboard).

* The objective is the mean delta-v over ``TRAIN`` dispersed flights, fixed draws (common
  random numbers), plus a penalty on any flight whose exit apoapsis misses the target by
  more than 5 km (the success criterion is 10 km). Its gradient is forward mode through
  every flight (the corrector's implicit-function derivative inside the closed loop),
  checked at the start against a central difference of the whole campaign.
* The gains are optimised in log space (they stay positive); the tuned gains are the
  best step at which every training flight succeeds.
* Judged on ``TEST`` fresh draws the optimiser never saw: the mean and 99th percentile
  of the delta-v, and the success rate, at the start and the tuned gains.

Run: ``python benchmarks/gain_tuning.py`` (about 15 minutes on 2 CPU cores).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import optax
from _common import write

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import aerocapture_case as case  # noqa: E402

from jaxentry.guidance import EquilibriumGlide  # noqa: E402

TRAIN, TEST, STEPS, LEARNING_RATE = 32, 64, 12, 0.03
START = (10.0, 1.0)  # G_hdot [Pa s/m], G_q: docs/guidance.md's values
MISS_OK = 5e3  # m: the penalty starts here (success is within 10 km)


def law(log_gains):
    gains = jnp.exp(log_gains)
    return EquilibriumGlide(case.LAW, altitude_rate_gain=gains[0], pressure_gain=gains[1])


def campaign(log_gains, draws):
    """(delta-v [m/s], |apoapsis error| [m], status) of every dispersed flight."""

    def one(d):
        status, apo, _, _, dv = case.outputs(d, law(log_gains))
        return dv, jnp.abs(apo - case.TARGET_APOAPSIS), status

    return jax.vmap(one)(draws)


def objective(log_gains, draws):
    dv, miss, _ = campaign(log_gains, draws)
    dv = jnp.where(jnp.isfinite(dv), dv, 1e3)
    penalty = jnp.mean(jnp.square(jnp.maximum(miss - MISS_OK, 0.0) / 1e3))
    return jnp.mean(dv) + penalty


def summary(log_gains, draws) -> dict:
    dv, miss, status = (np.asarray(x) for x in jax.jit(campaign)(log_gains, draws))
    ok = (status == 0) & (miss < 10e3) & np.isfinite(dv)
    return {
        "gains": [float(g) for g in np.exp(np.asarray(log_gains))],
        "success_rate": float(np.mean(ok)),
        "delta_v_mean_m_s": float(np.mean(dv[ok])),
        "delta_v_p99_m_s": float(np.percentile(dv[ok], 99)),
        "apoapsis_error_worst_km": float(np.max(miss[ok]) / 1e3),
    }


def main() -> None:
    train = case.DISPERSIONS.draw(jax.random.key(11), np.arange(TRAIN))
    test = case.DISPERSIONS.draw(jax.random.key(12), np.arange(TEST))
    x = jnp.log(jnp.asarray(START))
    value_and_grad = jax.jit(lambda z: (objective(z, train), jax.jacfwd(objective)(z, train)))
    f = jax.jit(objective)
    t0 = time.perf_counter()
    value, grad = value_and_grad(x)
    compile_s = time.perf_counter() - t0
    grad0 = [float(g) for g in np.asarray(grad)]
    # the gradient against central differences of the whole campaign (same draws), at a
    # step that moves discrete events (the phase switch's cycle) and at one that may not
    central = {
        str(h): [
            (float(f(x.at[i].add(h), train)) - float(f(x.at[i].add(-h), train))) / (2 * h)
            for i in range(2)
        ]
        for h in (1e-3, 1e-6)
    }
    opt = optax.adam(LEARNING_RATE)
    state = opt.init(x)
    history = []
    best = (float(value), x)
    t1 = time.perf_counter()
    train_ok = jax.jit(lambda z: campaign(z, train))
    for k in range(STEPS):
        if k:
            value, grad = value_and_grad(x)
        dv, miss, status = (np.asarray(a) for a in train_ok(x))
        success = float(np.mean((status == 0) & (miss < 10e3) & np.isfinite(dv)))
        history.append({"step": k, "objective": float(value), "train_success": success,
                        "gains": [float(g) for g in np.exp(np.asarray(x))]})  # fmt: skip
        print(history[-1], flush=True)
        # the best point among those where every training flight succeeds
        if success == 1.0 and float(value) < best[0]:
            best = (float(value), x)
        updates, state = opt.update(grad, state, x)
        x = optax.apply_updates(x, updates)
    step_s = (time.perf_counter() - t1) / STEPS
    tuned = best[1]
    results = {
        "train_flights": TRAIN,
        "test_flights": TEST,
        "adam_steps": STEPS,
        "learning_rate": LEARNING_RATE,
        "gradient_at_start_forward_mode": grad0,
        "gradient_at_start_central_difference": central,
        "history": history,
        "first_call_s_incl_compile": compile_s,
        "seconds_per_step": step_s,
        "start_on_test": summary(jnp.log(jnp.asarray(START)), test),
        "tuned_on_test": summary(tuned, test),
    }
    write("gain_tuning", results)


if __name__ == "__main__":
    main()
