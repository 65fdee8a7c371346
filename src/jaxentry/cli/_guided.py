"""``jaxentry montecarlo --guidance ...``: the flags of a guided campaign, checked by name.

Three laws: ``open-loop`` (the ``--bank`` program, flown as it is), ``tracking`` (the
Apollo-style law tracking that program, :func:`jaxentry.tracking_reference`) and
``aerocapture`` (the predictor-corrector to ``--target-apoapsis``,
:class:`jaxentry.guidance.ApoapsisTargeting`). The first two fly to ``--final-speed`` and
aim at the nominal flight's end point (with ``--deadband`` reversals, the point on the
entry's great circle at the nominal's range); the aerocapture ends at the exit.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from ..guidance import ApoapsisTargeting, BankLimits, CrossrangeDeadband, OpenLoop
from ..solvers._guided import fly_guided
from ..studies._reference import tracking_reference
from . import _checks as check

GUIDANCE = ("open-loop", "tracking", "aerocapture")
_FLAGS = ("final_speed", "gain", "target_apoapsis", "capture_periapsis", "cycle", "max_time",
          "deadband", "bank_limits", "footprint")  # fmt: skip
_ENTRY_LAWS = ("open-loop", "tracking")


def add_guided_flags(p: argparse.ArgumentParser) -> None:
    """``--guidance`` and the flags of the guided flight."""
    p.add_argument("--guidance", choices=GUIDANCE, default=None,
                   help="fly every sample closed loop (with --model 3dof): open-loop (the "
                   "--bank program), tracking (the Apollo-style law tracking it) or "
                   "aerocapture (the predictor-corrector to --target-apoapsis)")  # fmt: skip
    p.add_argument("--final-speed", type=float, default=None,
                   help="open-loop, tracking: the flight ends at this speed (m/s; ft/s for "
                   "earth_1963), below --speed; the nominal flight's end point is the "
                   "target")  # fmt: skip
    p.add_argument("--gain", type=float, default=None,
                   help="tracking: the law's over-control gain, > 0 (default 4)")  # fmt: skip
    p.add_argument("--target-apoapsis", type=float, default=None,
                   help="aerocapture: the exit orbit's apoapsis altitude (m; ft for "
                   "earth_1963)")  # fmt: skip
    p.add_argument("--capture-periapsis", type=float, default=None,
                   help="aerocapture: the final orbit's periapsis altitude; adds the "
                   "capture burns' delta_v to the outputs (m; ft for earth_1963)")  # fmt: skip
    p.add_argument("--cycle", type=float, default=None,
                   help="guidance cycle (s), > 0 (default 1)")  # fmt: skip
    p.add_argument("--max-time", type=float, default=None,
                   help="the longest flight (s), > --cycle (default 1000)")  # fmt: skip
    p.add_argument("--deadband", nargs=2, type=float, default=None,
                   metavar=("WIDTH", "SLOPE"),
                   help="open-loop, tracking: bank reversals when the crossrange to the "
                   "target exceeds WIDTH + SLOPE x speed (m and s; ft for earth_1963)")  # fmt: skip
    p.add_argument("--bank-limits", nargs=2, type=float, default=None,
                   metavar=("RATE", "ACCELERATION"),
                   help="the actuator's bank rate (deg/s) and acceleration (deg/s^2), "
                   "> 0")  # fmt: skip
    p.add_argument("--footprint", default=None,
                   help="open-loop, tracking: PNG path for the footprint of the end points "
                   "about the target")  # fmt: skip


@dataclasses.dataclass(frozen=True)
class GuidedSetup:
    """A guided campaign's law, ``flight=`` keywords, capture orbit and default outputs."""

    guidance: object
    flight: dict
    capture_orbit: tuple[float, float] | None
    outputs: tuple[str, ...]
    describe: str


def guided_setup(args, planet, vehicle, entry, bank: float | None) -> GuidedSetup | None:
    """Check the guided flags by name and build the campaign's law (None without
    ``--guidance``; a guided flag without it is refused by name).

    Raises:
        ValueError: a flag that does not apply, or a value out of range.
    """
    given = [k for k in _FLAGS if getattr(args, k, None) is not None]
    if args.guidance is None:
        if given:
            raise ValueError(f"{_flag(given[0])} is for a guided campaign (--guidance)")
        return None
    if args.model != "3dof":
        raise ValueError(f"--guidance {args.guidance} flies the 3-DOF model: add --model 3dof")
    law = args.guidance
    only = {"final_speed": _ENTRY_LAWS, "deadband": _ENTRY_LAWS, "footprint": _ENTRY_LAWS,
            "gain": ("tracking",), "target_apoapsis": ("aerocapture",),
            "capture_periapsis": ("aerocapture",)}  # fmt: skip
    for k in given:
        if k in only and law not in only[k]:
            raise ValueError(f"{_flag(k)} is for --guidance {' or '.join(only[k])}")
    cycle = check.positive("--cycle", 1.0 if args.cycle is None else args.cycle, "s")
    max_time = 1000.0 if args.max_time is None else args.max_time
    check.at_least("--max-time", max_time, cycle, "s")
    limits = None
    if args.bank_limits is not None:
        rate = check.positive("--bank-limits RATE", args.bank_limits[0], "deg/s")
        accel = check.positive("--bank-limits ACCELERATION", args.bank_limits[1], "deg/s^2")
        limits = BankLimits(np.deg2rad(rate), np.deg2rad(accel))
    settings = dict(bank_limits=limits, cycle=float(cycle), substeps=1, max_time=float(max_time))
    if law == "aerocapture":
        if args.target_apoapsis is None:
            raise ValueError("--guidance aerocapture needs --target-apoapsis")
        apo = check.positive("--target-apoapsis", args.target_apoapsis)
        orbit = None
        if args.capture_periapsis is not None:
            rp = check.positive("--capture-periapsis", args.capture_periapsis)
            if rp > apo:
                raise ValueError(
                    f"--capture-periapsis must be <= --target-apoapsis ({apo:g}); got {rp:g}"
                )
            orbit = (rp, apo)
        guidance = ApoapsisTargeting(planet, vehicle, apo, exit_altitude=args.altitude)
        outputs = ("exit_apoapsis_altitude", "exit_periapsis_altitude", "heat_load")
        outputs += ("delta_v",) if orbit else ()
        return GuidedSetup(guidance, settings | dict(final_speed=None), orbit, outputs,
                           f"guidance aerocapture: target apoapsis {apo:g}, cycle {cycle:g} "
                           "s")  # fmt: skip
    if args.final_speed is None:
        raise ValueError(f"--guidance {law} needs --final-speed (the flight ends there)")
    v_end = check.positive("--final-speed", args.final_speed)
    if v_end >= args.speed:
        raise ValueError(f"--final-speed must be below --speed ({args.speed:g}); got {v_end:g}")
    lateral = None
    if args.deadband is not None:
        width = check.at_least("--deadband WIDTH", args.deadband[0], 0.0)
        slope = check.at_least("--deadband SLOPE", args.deadband[1], 0.0, "s")
        lateral = CrossrangeDeadband(width, slope, initial_sign=1 if bank >= 0 else -1)
    gain = check.positive("--gain", 4.0 if args.gain is None else args.gain)
    target = None  # with reversals: on the entry's great circle at the nominal's range
    if lateral is None:  # no reversals: the bank turns the flight; aim at where it ends
        nominal = fly_guided(planet, vehicle, entry, OpenLoop(abs(bank)), final_speed=v_end,
                             **settings)  # fmt: skip
        target = (nominal.final_longitude, nominal.final_latitude)
    try:
        ref = tracking_reference(planet, vehicle, entry, abs(bank), final_speed=v_end,
                                 lateral=lateral, gain=gain, target=target,
                                 **settings)  # fmt: skip
    except ValueError as exc:
        raise ValueError(f"the nominal flight (--bank, --final-speed): {exc}") from None
    guidance = ref.guidance if law == "tracking" else ref.open_loop
    lon, lat = (float(np.rad2deg(x)) for x in ref.target)
    describe = (f"guidance {law}: bank {np.rad2deg(bank):g} deg to {v_end:g}, target "
                f"longitude {lon:.6g} deg, latitude {lat:.6g} deg, cycle {cycle:g} s")  # fmt: skip
    outputs = ("range_error", "crossrange_error", "miss_distance", "heat_load")
    return GuidedSetup(guidance, ref.flight_keywords(), None, outputs, describe)


def _flag(dest: str) -> str:
    return "--" + dest.replace("_", "-")
