"""The predictor-corrector aerocapture campaign (issue 12's must-show), in one run.

The case and its dispersions are ``tests/aerocapture_case.py``'s: a lifting aeroshell
(m / (C_D A) = 130 kg/m^2, L/D 0.25) aerocaptured at Mars from 5.6 km/s, -9.4 deg into
an exit orbit of 2,000 km apoapsis, dispersed in entry flight-path angle (0.067 deg),
speed (3 m/s), C_L (3.3 %), C_D (1.7 %) and the density profile (10 %, correlated over
10 km), all 1 sigma. Guidance: ``ApoapsisTargeting`` (the nominal model onboard, 2 s
guidance cycle, 6 s predictor step, 6 secant iterations, the sensed drag ratio
remembered as an altitude profile).

Reported, for the same draws:

* the predictor-corrector: the fraction of runs whose exit apoapsis is within 10 km of
  the target, percentiles of the apoapsis error, the delta-v to the target orbit (250 km
  x 2,000 km) by ``capture_burns``, the heat load;
* the same law without the remembered profile (``profile_nodes=0``, on the first 500
  draws), and the open-loop flight of the nominal bank (the predictor-corrector's first
  command for the nominal entry), the baselines;
* the campaign's cost: its compilation, and runs per second of one run of the whole
  batched campaign (one ``jax.jit`` of ``jax.lax.map`` over chunks of ``BATCH``
  ``vmap``-ped flights).

Run: ``python benchmarks/aerocapture.py [n]`` (default n = 2,000); writes
``results/aerocapture.json``.
"""

from __future__ import annotations

import dataclasses
import sys
import time
from pathlib import Path

import jax
import numpy as np
from _common import timed, write

import jaxentry as je

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import aerocapture_case as case  # noqa: E402

BATCH = 500
SUBSET = 500


def campaign(guidance, draws):
    """The outputs of the campaign, its compilation time and its run time (one run: a
    run of the 2,000-case campaign takes minutes)."""
    run = jax.jit(lambda d: jax.lax.map(lambda x: case.outputs(x, guidance), d, batch_size=BATCH))
    t0 = time.perf_counter()
    compiled = run.lower(draws).compile()
    compile_s = time.perf_counter() - t0
    out, wall = timed(compiled, draws)
    return [np.asarray(x) for x in out], compile_s, wall


def summary(out, n, first, wall) -> dict:
    status, apo, peri, heat, dv = out
    err = np.abs(apo - case.TARGET_APOAPSIS) / 1e3
    err = np.where(np.isfinite(err), err, np.inf)
    ok = (status == je.Status.REACHED) & np.isfinite(dv)
    return {
        "runs": n,
        "reached_and_captured": int(ok.sum()),
        "within_10_km": float(np.mean(err <= 10.0)),
        "apoapsis_error_km": {
            f"p{q}": float(np.percentile(err, q)) for q in (50, 90, 99, 99.5, 100)
        },
        "delta_v_m_s": {
            "mean": float(np.mean(dv[ok])),
            **{f"p{q}": float(np.percentile(dv[ok], q)) for q in (50, 90, 99, 100)},
        },
        "exit_periapsis_km": {
            f"p{q}": float(np.percentile(peri[ok] / 1e3, q)) for q in (0, 50, 100)
        },
        "heat_load_MJ_m2": {
            f"p{q}": float(np.percentile(heat[ok] / 1e6, q)) for q in (50, 99, 100)
        },
        "compile_s": first,
        "campaign_s": wall,
        "runs_per_s": n / wall,
    }


def main(n: int) -> None:
    draws = case.DISPERSIONS.draw(jax.random.PRNGKey(2026), np.arange(n))
    nominal = je.fly_guided(case.MARS, case.VEHICLE, case.ENTRY, case.LAW, **case.SETTINGS)
    bank = float(nominal.bank_command[0])
    results = {}
    subset = {k: v[:SUBSET] for k, v in draws.items()}
    for name, law, d in (
        ("predictor_corrector", case.LAW, draws),
        # the baselines: the law without its remembered profile (on the first SUBSET
        # draws), and open loop at the nominal solution's bank
        (
            "predictor_corrector_without_profile",
            dataclasses.replace(case.LAW, profile_nodes=0),
            subset,
        ),
        ("open_loop_nominal_bank", je.guidance.OpenLoop(bank), draws),
    ):
        m = len(d["entry.speed"])
        out, first, wall = campaign(law, d)
        results[name] = summary(out, m, first, wall)
        print(name, results[name], flush=True)
    payload = {
        "case": "tests/aerocapture_case.py (Mars, 130 kg/m^2, L/D 0.25, 5.6 km/s, -9.4 deg, "
        "target apoapsis 2000 km)",
        "dispersions_1_sigma": {
            "entry_flight_path_angle_deg": 0.067,
            "entry_speed_m_s": 3.0,
            "lift_coefficient_relative": 0.033,
            "drag_coefficient_relative": 0.017,
            "density_profile": "10 % log-density, squared-exponential correlation 10 km",
        },
        "nominal": {
            "exit_apoapsis_km": float(nominal.exit_apoapsis_altitude) / 1e3,
            "first_bank_deg": float(np.rad2deg(bank)),
        },
        **results,
    }
    print(write("aerocapture", payload))


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 2000)
