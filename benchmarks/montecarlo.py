"""A guided Monte Carlo campaign: jaxentry's batch against a serial scipy loop, in one run.

The case (the test suite's, ``tests/test_guidance.py``): a capsule (C_D A/m = 1/300
m^2/kg, L/D 0.35) entering the rotating, oblate Earth at 120 km, 7.5 km/s, -1.5 deg,
heading 60 deg, guided to 600 m/s by the Apollo-style reference-tracking law
(``je.tracking_reference`` of a 60 deg bank program), a 1 s guidance cycle, bank limits
20 deg/s and 10 deg/s^2, reversals on a 2 km + 5 s x speed deadband. Dispersions
(1 sigma, normal, independent): atmospheric density 10 %, L/D 5 %, entry flight-path
angle 0.05 deg, entry speed 5 m/s.

* jaxentry: the whole campaign is one ``jax.jit`` of ``jax.lax.map`` (chunks of
  ``BATCH`` flights, each chunk a ``jax.vmap``), the tracking law and the open-loop
  program over the same draws;
* scipy: the same flights one after another (``tests/reference_guidance.py``: DOP853 per
  guidance cycle, the serial loop that tools such as AMAT run), on a subset, its rate
  extrapolated;
* the gradient of a campaign statistic (the mean squared range error at the target) with
  respect to the tracking gain by reverse-mode AD through the whole campaign, against
  central differences of the campaign (common random numbers), and its cost.

Run: ``python benchmarks/montecarlo.py [n]`` (default n = 10,000); writes
``results/montecarlo.json``.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from _common import timed, write

import jaxentry as je
from jaxentry.guidance import BankLimits, CrossrangeDeadband

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import reference_guidance as refg  # noqa: E402

EARTH = je.planets.EARTH
VEHICLE = je.Vehicle(area_over_mass=1 / (300 * 1.45), aero=je.aero.Constant(0.35 * 1.45, 1.45))
ENTRY = je.EntryState3D.from_degrees(120e3, 7500.0, -1.5, 0.0, 0.0, 60.0)
BANK = float(np.deg2rad(60.0))
LATERAL = CrossrangeDeadband(2e3, 5.0, initial_sign=1)
LIMITS = BankLimits(np.deg2rad(20.0), np.deg2rad(10.0))
SETTINGS = dict(final_speed=600.0, cycle=1.0, substeps=1, max_time=700.0)
BATCH = 250
SERIAL = 4
GRADIENT_CASES = 1000


def dispersed(rho_scale, ld_scale, dgamma, dspeed):
    planet = eqx.tree_at(lambda p: p.atmosphere.rho0, EARTH, EARTH.atmosphere.rho0 * rho_scale)
    vehicle = eqx.tree_at(lambda v: v.aero.lift, VEHICLE, VEHICLE.aero.lift * ld_scale)
    entry = eqx.tree_at(
        lambda e: (e.flight_path_angle, e.speed),
        ENTRY,
        (ENTRY.flight_path_angle + dgamma, ENTRY.speed + dspeed),
    )
    return planet, vehicle, entry


def draws(n, seed=0):
    """One stream per parameter (``fold_in`` by index): adding a parameter leaves the
    others' draws as they were."""
    key = jax.random.PRNGKey(seed)
    normal = lambda i: jax.random.normal(jax.random.fold_in(key, i), (n,))  # noqa: E731
    return (
        1.0 + 0.10 * normal(0),
        1.0 + 0.05 * normal(1),
        np.deg2rad(0.05) * normal(2),
        5.0 * normal(3),
    )


def campaign_fn(ref):
    @jax.jit
    def campaign(law, *x):
        def one(args):
            f = ref.fly(*dispersed(*args), guidance=law)
            return f.range_error, f.miss_distance, f.heat_load, f.status

        return jax.lax.map(one, x, batch_size=BATCH)

    return campaign


def campaign_gradient(campaign, ref, xg, cutoff) -> dict:
    """Reverse mode against central differences of the whole campaign (common random
    numbers), and the flights whose own difference quotient leaves their derivative."""
    law0 = eqx.tree_at(lambda g: g.cutoff_speed, ref.guidance, jnp.asarray(cutoff))

    @jax.jit
    def errors(gain):
        return campaign(eqx.tree_at(lambda g: g.gain, law0, gain), *xg)[0]

    statistic = jax.jit(lambda gain: jnp.mean(errors(gain) ** 2))
    gain0 = jnp.asarray(4.0)
    grad = jax.jit(jax.grad(statistic))
    per_flight = np.asarray(jax.jit(jax.jacfwd(errors))(gain0))
    jax.block_until_ready(grad(gain0))
    jax.block_until_ready(statistic(gain0))
    g, grad_time = timed(grad, gain0)
    value, stat_time = timed(statistic, gain0)
    differences = []
    for h in (1e-2, 1e-3, 1e-4):
        hi, lo = np.asarray(errors(gain0 + h)), np.asarray(errors(gain0 - h))
        quotient = (hi - lo) / (2 * h)
        off = np.abs(quotient - per_flight) > 1e-3 * np.abs(per_flight) + 1.0
        differences.append(
            {
                "h": h,
                "central_difference": float((np.mean(hi**2) - np.mean(lo**2)) / (2 * h)),
                "flights_with_a_jump": int(off.sum()),
            }
        )
    return {
        "value": float(value),
        "reverse_mode": float(g),
        "median_abs_flight_derivative_m": float(np.median(np.abs(per_flight))),
        "central_differences": differences,
        "gradient_s": grad_time,
        "campaign_s": stat_time,
        "gradient_over_campaign": grad_time / stat_time,
    }


def main(n: int) -> None:
    t0 = time.perf_counter()
    ref = je.tracking_reference(
        EARTH, VEHICLE, ENTRY, BANK, lateral=LATERAL, bank_limits=LIMITS, **SETTINGS
    )
    build = time.perf_counter() - t0
    x = draws(n)
    campaign = campaign_fn(ref)
    t0 = time.perf_counter()
    jax.block_until_ready(campaign(ref.guidance, *(a[:BATCH] for a in x)))
    first = time.perf_counter() - t0
    (closed, run_closed) = timed(campaign, ref.guidance, *x)
    (opened, run_open) = timed(campaign, ref.open_loop, *x)
    ok = np.asarray(closed[3]) == je.Status.REACHED
    ok_open = np.asarray(opened[3]) == je.Status.REACHED

    # the serial scipy loop on the first SERIAL draws
    law = ref.guidance
    table = dict(
        energy=np.asarray(law.energy),
        u_ref=np.asarray(law.u_ref),
        drag_ref=np.asarray(law.drag_ref),
        hdot_ref=np.asarray(law.altitude_rate_ref),
        range_ref=np.asarray(law.range_ref),
        F1=np.asarray(law.f1),
        F2=np.asarray(law.f2),
        F3=np.asarray(law.f3),
        gain=float(law.gain),
        cutoff_speed=float(law.cutoff_speed),
    )
    t0 = time.perf_counter()
    serial_miss = []
    for i in range(SERIAL):
        planet, vehicle, entry = dispersed(*(float(a[i]) for a in x))
        params = dict(
            R=float(planet.radius),
            mu=float(planet.mu),
            omega=float(planet.rotation_rate),
            J2=float(planet.j2),
            rho0=float(planet.atmosphere.rho0),
            H=float(planet.atmosphere.scale_height),
            area_over_mass=float(vehicle.area_over_mass),
            CL=float(vehicle.aero.lift),
            CD=float(vehicle.aero.drag),
        )
        state0 = [
            float(entry.altitude),
            float(entry.longitude),
            float(entry.latitude),
            float(entry.speed),
            float(entry.flight_path_angle),
            float(entry.heading),
        ]
        got = refg.fly_guided_reference(
            params,
            state0,
            table,
            cycle=1.0,
            final_speed=600.0,
            target=[float(t) for t in ref.target],
            deadband=(2e3, 5.0),
            initial_sign=1,
            bank_rate=float(LIMITS.rate),
            bank_acceleration=float(LIMITS.acceleration),
            max_time=700.0,
        )
        serial_miss.append(got["range_to_go"])
    serial = (time.perf_counter() - t0) / SERIAL
    agreement = float(np.max(np.abs(np.asarray(closed[1])[:SERIAL] - np.asarray(serial_miss))))

    # the gradient of the campaign's mean squared range error in the gain, with the
    # tracking law's cutoff (the default) and without it (cutoff_speed = 0)
    xg = tuple(a[:GRADIENT_CASES] for a in x)
    gradients = {}
    for label, cutoff in (("cutoff", ref.guidance.cutoff_speed), ("no_cutoff", 0.0)):
        gradients[label] = campaign_gradient(campaign, ref, xg, cutoff)

    pct = lambda v, m: np.percentile(np.abs(np.asarray(v)[m]), [50, 99]).tolist()  # noqa: E731
    payload = {
        "case": __doc__.split("\n\n")[1],
        "n": n,
        "reference_build_s": build,
        "first_call_s": first,
        "jaxentry": {
            "closed_loop_s": run_closed,
            "runs_per_s": n / run_closed,
            "open_loop_s": run_open,
            "reached": int(ok.sum()),
            "reached_open_loop": int(ok_open.sum()),
            "range_error_abs_p50_p99_m": pct(closed[0], ok),
            "range_error_abs_p50_p99_open_loop_m": pct(opened[0], ok_open),
            "range_error_rms_m": float(np.sqrt(np.mean(np.asarray(closed[0])[ok] ** 2))),
            "range_error_rms_open_loop_m": float(
                np.sqrt(np.mean(np.asarray(opened[0])[ok_open] ** 2))
            ),
        },
        "scipy_serial": {
            "flights": SERIAL,
            "s_per_flight": serial,
            "runs_per_s": 1.0 / serial,
            "campaign_s_extrapolated": serial * n,
            "max_miss_difference_m": agreement,
        },
        "speedup": serial * n / run_closed,
        "gradient": {
            "cases": GRADIENT_CASES,
            "statistic": "mean squared range error [m^2], in the gain at 4",
            "cutoff_speed_m_s": float(ref.guidance.cutoff_speed),
            **gradients,
        },
    }
    path = write("montecarlo", payload)
    j, s = payload["jaxentry"], payload["scipy_serial"]
    print(f"reference built in {build:.1f} s; first call (compile) {first:.1f} s")
    print(
        f"jaxentry: {n} guided flights in {run_closed:.2f} s ({j['runs_per_s']:.0f}/s); "
        f"reached {j['reached']}/{n}"
    )
    print(
        f"scipy serial: {s['s_per_flight']:.2f} s per flight, {n} would take "
        f"{s['campaign_s_extrapolated'] / 3600:.1f} h (x{payload['speedup']:.0f}); "
        f"max miss difference {agreement:.3f} m"
    )
    print(
        f"range error |p50|, |p99|: closed {j['range_error_abs_p50_p99_m']} m, open "
        f"{j['range_error_abs_p50_p99_open_loop_m']} m"
    )
    for label, gg in gradients.items():
        print(
            f"{label}: d(mean sq. range error)/d(gain) reverse {gg['reverse_mode']:.6g} "
            f"({gg['gradient_over_campaign']:.1f} x a campaign's time)"
        )
        for d in gg["central_differences"]:
            print(
                f"  central difference h={d['h']:g}: {d['central_difference']:.6g} "
                f"({d['flights_with_a_jump']} of {GRADIENT_CASES} flights off)"
            )
    print(f"wrote {path}")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10_000)
