"""``jaxentry montecarlo``: a Monte Carlo campaign of one entry, streamed and resumable."""

from __future__ import annotations

import csv

import jax
import numpy as np

from ..models._aero import Constant
from ..models._state import EntryState
from ..models._vehicle import Vehicle
from ..plot import monte_carlo_hist
from ..solvers._metrics import MetricsOptions
from ..studies._monte_carlo import monte_carlo
from . import _checks as check
from ._cluster import add_stream_flags, check_stream_flags, join_cluster
from ._common import PLANETS, HelpFormatter, apply_config, planet, progress_on, pyplot, units
from ._output import render


def register(sub) -> None:
    p = sub.add_parser(
        "montecarlo",
        formatter_class=HelpFormatter,
        help="Gaussian dispersions of one entry, the metrics of every sample",
        description="A Monte Carlo campaign: the named inputs drawn about the nominal entry "
        "(normal, independent), every sample flown exactly; prints the statistics and writes "
        "the samples as CSV. With --out DIR it is streamed and --resume continues it.",
    )
    p.add_argument("--config", help="TOML file with any of these options (flags win)")
    p.add_argument("--planet", default="earth", choices=sorted(PLANETS),
                   help="planet preset (SI units; earth_1963 is ft-slug-s)")  # fmt: skip
    p.add_argument("--altitude", type=float, default=120e3,
                   help="entry altitude (m; ft for earth_1963)")  # fmt: skip
    p.add_argument("--speed", type=float, default=7500.0,
                   help="nominal entry speed (m/s; ft/s for earth_1963)")  # fmt: skip
    p.add_argument("--angle", type=float, default=-10.0,
                   help="nominal flight-path angle [deg]")  # fmt: skip
    p.add_argument("--ballistic-coefficient", type=float, default=100.0,
                   help="m / (C_D A) (kg/m^2; slug/ft^2 for earth_1963)")  # fmt: skip
    p.add_argument("--lift-to-drag", type=float, default=0.0, help="L/D (< 0: lift down)")
    p.add_argument("--drag-coefficient", type=float, default=1.0, help="C_D, > 0")
    p.add_argument("--nose-radius", type=float, default=0.5, help="(m; ft for earth_1963)")
    p.add_argument("--disperse", nargs=2, action="append", metavar=("NAME", "STD"),
                   help="an input and its standard deviation, in the input's unit (repeat "
                        "the flag; default: entry.speed 50 and entry.flight_path_angle "
                        "0.005 rad)")  # fmt: skip
    p.add_argument("--outputs", nargs="+", default=["peak_load_factor", "peak_heat_rate"],
                   help="metrics of every sample")  # fmt: skip
    p.add_argument("--samples", type=int, default=1000, help="number of samples, >= 2")
    p.add_argument("--seed", type=int, default=0, help="random seed (same seed, same draws)")
    p.add_argument("--rtol", type=float, default=1e-8, help="solver relative tolerance")
    p.add_argument("--batch-size", type=int, default=64, help="samples vmapped together")
    p.add_argument("--output", default="montecarlo.csv",
                   help="CSV path: one row per sample (inputs, outputs, ok)")  # fmt: skip
    p.add_argument("--figure", default=None, help="PNG path for the histograms")
    add_stream_flags(p)
    p.set_defaults(func=run, parser=p)


def _dispersions(values) -> tuple[list[str], list[float]]:
    if not values:
        return ["entry.speed", "entry.flight_path_angle"], [50.0, 0.005]
    names, stds = [], []
    for name, std in values:
        if name in names:
            raise ValueError(f"--disperse {name}: given twice")
        names.append(name)
        stds.append(check.at_least(f"--disperse {name} STD", std, 0.0))
    return names, stds


def run(args) -> int:
    apply_config(args, args.parser)
    pl = planet(args.planet)
    u = units(args.planet)
    check.positive("--altitude", args.altitude, u["length"])
    check.positive("--speed", args.speed, u["speed"])
    check.within("--angle", args.angle, -90.0, 90.0, "deg")
    check.positive("--ballistic-coefficient", args.ballistic_coefficient,
                   f"{u['mass']}/{u['length']}^2")  # fmt: skip
    check.positive("--drag-coefficient", args.drag_coefficient)
    check.within("--lift-to-drag", args.lift_to_drag, -10.0, 10.0)
    check.positive("--nose-radius", args.nose_radius, u["length"])
    n = check.count("--samples", args.samples, lo=2)
    check.count("--seed", args.seed, lo=0)
    check.within("--rtol", args.rtol, 0.0, 1e-2, open_lo=True)
    check.count("--batch-size", args.batch_size)
    check_stream_flags(args)
    names, stds = _dispersions(args.disperse)
    if args.figure:
        pyplot("--figure")
    writer = join_cluster(args)
    cd = args.drag_coefficient
    veh = Vehicle.from_ballistic_coefficient(
        args.ballistic_coefficient, Constant(args.lift_to_drag * cd, cd),
        nose_radius=args.nose_radius,
    )  # fmt: skip
    entry = EntryState.from_degrees(args.altitude, args.speed, args.angle)
    stream = {}
    if args.out is not None:
        stream = dict(out=args.out, resume=args.resume, chunk_size=args.chunk_size)
    try:
        mc = monte_carlo(pl, veh, entry, jax.random.key(args.seed), parameters=names,
                         outputs=args.outputs, n=n, std=stds, batch_size=args.batch_size,
                         options=MetricsOptions(rtol=args.rtol, atol=args.rtol * 1e-2),
                         progress=progress_on(args), **stream)  # fmt: skip
    except ValueError as exc:  # name the flags: parameters / outputs are --disperse / --outputs
        raise ValueError(str(exc).replace("parameter ", "--disperse ").replace(
            "output ", "--outputs ")) from None  # fmt: skip
    if not writer:
        return 0
    _write(mc, args.output)
    print(render(mc.rows(), title=f"Monte Carlo: {n} samples, {int(mc.ok.sum())} ended "
                                  "normally"))  # fmt: skip
    print(f"wrote {args.output}")
    if args.figure:
        plt = pyplot("--figure")
        fig = monte_carlo_hist(mc, planet=pl)
        fig.savefig(args.figure, dpi=120)
        plt.close(fig)
        print(f"wrote {args.figure}")
    return 0


def _write(mc, path: str) -> None:
    """One row per sample: the drawn inputs, the outputs (empty where it failed), ok."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow([*mc.parameter_names, *mc.output_names, "ok"])
        for x, y, ok in zip(mc.samples, mc.values, mc.ok, strict=True):
            outputs = ("" if not np.isfinite(v) else repr(float(v)) for v in y)
            w.writerow([*(repr(float(v)) for v in x), *outputs, bool(ok)])
