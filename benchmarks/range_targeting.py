"""A range-targeting Monte Carlo campaign (results/range_targeting.json).

Issue 12's entry predictor-corrector as a campaign, in one ``monte_carlo`` call: the
guidance guide's Earth capsule (C_D A/m = 1/300 m^2/kg, L/D 0.35, nose radius 0.6 m)
entering the rotating, oblate Earth at 120 km, 7.5 km/s, -1.5 deg, heading 60 deg, to
600 m/s; the target is where the nominal 60 deg bank program ends. Dispersions (1 sigma,
normal, independent, one stream each): atmospheric density 10 %, C_L 5 %, entry
flight-path angle 0.05 deg, entry speed 5 m/s. The same draws (same seed, same streams)
are flown

* by ``RangeTargeting`` (the nominal model onboard, a 4 s predictor step, 6 secant
  iterations, the final phase below 1,500 m/s at the last command), and
* open loop on the 60 deg program,

both with bank reversals on a 2 km + 5 s x speed crossrange deadband, 2 s guidance cycles.
Recorded: the miss distance's percentiles and worst case, the range and crossrange
errors, the heat load, the statuses, and the campaign's time (its first call, compilation
included, and its rate).

Run: ``python benchmarks/range_targeting.py [n]`` (default n = 256; about 10 minutes on 2
CPU cores).
"""

from __future__ import annotations

import sys
import time

import jax
import numpy as np
from _common import write

import jaxentry as je
from jaxentry.dispersions import Dispersions, Normal
from jaxentry.guidance import CrossrangeDeadband, OpenLoop, RangeTargeting

EARTH = je.planets.EARTH
CAPSULE = je.Vehicle(
    area_over_mass=1 / (300 * 1.45), aero=je.aero.Constant(0.35 * 1.45, 1.45), nose_radius=0.6
)
ENTRY = je.EntryState3D.from_degrees(120e3, 7500.0, -1.5, 0.0, 0.0, 60.0)
PROGRAM = OpenLoop(np.deg2rad(60.0))
FLIGHT = dict(final_speed=600.0, cycle=2.0, substeps=2, max_time=700.0,
              lateral=CrossrangeDeadband(2e3, 5.0, initial_sign=1))  # fmt: skip
LAW = RangeTargeting(EARTH, CAPSULE, 600.0, cutoff_speed=1500.0, step=4.0)
DISPERSIONS = Dispersions(
    {
        "planet.atmosphere.rho0": Normal(0.10, relative=True),
        "vehicle.aero.lift": Normal(0.05, relative=True),
        "entry.flight_path_angle": Normal(np.deg2rad(0.05)),
        "entry.speed": Normal(5.0),
    }
)
OUTPUTS = ("miss_distance", "range_error", "crossrange_error", "heat_load", "reversals")
KEY = jax.random.key(2026)


def campaign(guidance, flight, n):
    t0 = time.perf_counter()
    mc = je.monte_carlo(EARTH, CAPSULE, ENTRY, KEY, guidance=guidance, flight=flight,
                        dispersions=DISPERSIONS, outputs=OUTPUTS, n=n, batch_size=32)  # fmt: skip
    seconds = time.perf_counter() - t0
    miss = mc.values[:, 0] / 1e3
    ok = mc.ok
    summary = {
        "flights": n,
        "normal_ends": int(ok.sum()),
        "seconds_incl_compile": seconds,
        "miss_km": {
            "p50": float(np.percentile(miss[ok], 50)),
            "p90": float(np.percentile(miss[ok], 90)),
            "p99": float(np.percentile(miss[ok], 99)),
            "max": float(np.max(miss[ok])),
        },
        "range_error_km_std": float(np.std(mc.values[ok, 1]) / 1e3),
        "crossrange_error_km_std": float(np.std(mc.values[ok, 2]) / 1e3),
        "heat_load_MJ_m2_mean": float(np.mean(mc.values[ok, 3]) / 1e6),
        "reversals_mean": float(np.mean(mc.values[ok, 4])),
    }
    print(summary, flush=True)
    return summary, mc


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 256
    nominal = je.fly_guided(EARTH, CAPSULE, ENTRY, PROGRAM, target=(0.0, 0.0), **FLIGHT)
    target = (float(nominal.final_longitude), float(nominal.final_latitude))
    flight = FLIGHT | {"target": target}
    guided, g = campaign(LAW, flight, n)
    opened, o = campaign(PROGRAM, flight, n)
    same_draws = bool(np.array_equal(g.samples, o.samples))
    ratio = guided["miss_km"]["p99"] / opened["miss_km"]["p99"]
    print("same draws", same_draws, "p99 miss ratio", ratio)
    write("range_targeting", {
        "case": "Earth capsule, L/D 0.35, 120 km, 7.5 km/s, -1.5 deg, to 600 m/s",
        "dispersions_1_sigma": {"density": "10 %", "C_L": "5 %",
                                "flight_path_angle_deg": 0.05, "speed_m_s": 5.0},
        "target_lon_lat_rad": list(target),
        "range_targeting": guided,
        "open_loop_60_deg": opened,
        "same_draws": same_draws,
        "p99_miss_guided_over_open_loop": ratio,
    })  # fmt: skip


if __name__ == "__main__":
    main()
