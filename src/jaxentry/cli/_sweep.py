"""``jaxentry sweep``: metrics over a grid of entry speeds and flight-path angles."""

from __future__ import annotations

import numpy as np

from ..models._aero import Constant
from ..models._vehicle import Vehicle
from ..plot import sweep_map
from ..solvers._metrics import MetricsOptions
from ..studies._sweep import sweep
from . import _checks as check
from ._cluster import add_stream_flags, check_stream_flags, join_cluster
from ._common import HelpFormatter, apply_config, planet, progress_on, pyplot, units
from ._flags import add_planet_flags, add_rtol_flag, add_vehicle_flags, check_shared
from ._model import add_model_flags, model_setup


def register(sub) -> None:
    p = sub.add_parser(
        "sweep",
        formatter_class=HelpFormatter,
        help="peak loads, heating and capture over a grid of entry states",
        description="Metrics of every entry (speed x flight-path angle grid) of one vehicle; "
        "writes CSV and an altitude-speed map coloured by the peak load factor.",
    )
    add_planet_flags(p)
    p.add_argument("--speeds", type=float, nargs=3, default=[6000.0, 8000.0, 5],
                   metavar=("MIN", "MAX", "N"),
                   help="N entry speeds from MIN to MAX (m/s; ft/s for earth_1963)")  # fmt: skip
    p.add_argument("--angles", type=float, nargs=3, default=[-20.0, -2.0, 5],
                   metavar=("MIN", "MAX", "N"),
                   help="N flight-path angles from MIN to MAX [deg]")  # fmt: skip
    add_vehicle_flags(p)
    p.add_argument("--lift-to-drag", type=float, default=0.0, help="L/D (< 0: lift down)")
    add_model_flags(p)
    add_rtol_flag(p, 1e-8)
    p.add_argument("--batch-size", type=int, default=64, help="trajectories vmapped together")
    p.add_argument("--output", default="sweep.csv", help="CSV path")
    p.add_argument("--figure", default=None, help="PNG path for the altitude-speed map")
    add_stream_flags(p)
    p.set_defaults(func=run, parser=p)


def run(args) -> int:
    apply_config(args, args.parser)
    pl = planet(args.planet)
    u = units(args.planet)
    # every argument checked before anything compiles, by flag name
    speeds = check.grid("--speeds", args.speeds, 0.0, np.inf, u["speed"], open_lo=True)
    angles = check.grid("--angles", args.angles, -90.0, 90.0, "deg")
    check_shared(args, u)
    check.within("--lift-to-drag", args.lift_to_drag, -10.0, 10.0)
    check.count("--batch-size", args.batch_size)
    check_stream_flags(args)
    model = model_setup(args, pl)
    pl = model.planet
    if args.figure:
        pyplot("--figure")  # fail before the work if matplotlib is missing
    cd = args.drag_coefficient
    veh = Vehicle.from_ballistic_coefficient(
        args.ballistic_coefficient, Constant(args.lift_to_drag * cd, cd),
        nose_radius=args.nose_radius,
    )  # fmt: skip
    v, g = np.meshgrid(speeds, angles)
    entry = model.entry(args.altitude, v.ravel(), g.ravel())
    writer = join_cluster(args)
    stream = {}
    if args.out is not None or args.distributed:
        stream = dict(out=args.out, resume=args.resume, chunk_size=args.chunk_size)
    res = sweep(pl, veh, entry, bank=model.bank, batch_size=args.batch_size,
                progress=progress_on(args),
                options=MetricsOptions(rtol=args.rtol, atol=args.rtol * 1e-2),
                **stream)  # fmt: skip
    if not writer:  # another process of the cluster writes the tables
        return 0
    res.to_csv(args.output)
    print(f"{model.describe()}\n{res!r}\nwrote {args.output}")
    if args.out is not None:
        res = res.load()
    if args.figure:
        _figure(res, pl, args.figure)
        print(f"wrote {args.figure}")
    return 0


def _figure(res, pl, path: str) -> None:
    """The altitude-speed map (:func:`jaxentry.plot.sweep_map`), coloured by peak load."""
    plt = pyplot("--figure")
    fig = sweep_map(res, planet=pl, color="peak_load_factor",
                    title="Sweep: where the peak load occurs")  # fmt: skip
    fig.savefig(path, dpi=120)
    plt.close(fig)
