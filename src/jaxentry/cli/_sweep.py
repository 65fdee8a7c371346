"""``jaxentry sweep``: metrics over a grid of entry speeds and flight-path angles."""

from __future__ import annotations

import numpy as np

from ..models._aero import Constant
from ..models._state import EntryState
from ..models._vehicle import Vehicle
from ..solvers._metrics import MetricsOptions
from ..studies._sweep import sweep
from ._common import apply_config, planet, pyplot


def register(sub) -> None:
    p = sub.add_parser(
        "sweep",
        help="peak loads, heating and capture over a grid of entry states",
        description="Metrics of every entry (speed x flight-path angle grid) of one vehicle; "
        "writes CSV and an altitude-speed map coloured by the peak load factor.",
    )
    p.add_argument("--config", help="TOML file with any of these options (flags win)")
    p.add_argument("--planet", default="earth")
    p.add_argument("--altitude", type=float, default=120e3, help="entry altitude [length]")
    p.add_argument("--speeds", type=float, nargs=3, default=[6000.0, 8000.0, 5],
                   metavar=("MIN", "MAX", "N"), help="entry speeds [length/time]")  # fmt: skip
    p.add_argument("--angles", type=float, nargs=3, default=[-20.0, -2.0, 5],
                   metavar=("MIN", "MAX", "N"), help="flight-path angles [deg]")  # fmt: skip
    p.add_argument("--ballistic-coefficient", type=float, default=100.0, help="m/(C_D A)")
    p.add_argument("--lift-to-drag", type=float, default=0.0)
    p.add_argument("--drag-coefficient", type=float, default=1.0)
    p.add_argument("--nose-radius", type=float, default=0.5, help="[length]")
    p.add_argument("--rtol", type=float, default=1e-8)
    p.add_argument("--batch-size", type=int, default=64)
    p.add_argument("--output", default="sweep.csv", help="CSV path")
    p.add_argument("--figure", default=None, help="PNG path for the altitude-speed map")
    p.set_defaults(func=run, parser=p)


def run(args) -> int:
    apply_config(args, args.parser)
    if args.figure:
        pyplot("--figure")  # fail before the work if matplotlib is missing
    pl = planet(args.planet)
    cd = args.drag_coefficient
    veh = Vehicle.from_ballistic_coefficient(
        args.ballistic_coefficient, Constant(args.lift_to_drag * cd, cd),
        nose_radius=args.nose_radius,
    )  # fmt: skip
    s0, s1, ns = args.speeds
    g0, g1, ng = args.angles
    if int(ns) < 1 or int(ng) < 1:
        raise ValueError("--speeds and --angles need N >= 1")
    v, g = np.meshgrid(np.linspace(s0, s1, int(ns)), np.linspace(g0, g1, int(ng)))
    entry = EntryState.from_degrees(args.altitude, v.ravel(), g.ravel())
    res = sweep(pl, veh, entry, batch_size=args.batch_size,
                options=MetricsOptions(rtol=args.rtol, atol=args.rtol * 1e-2))  # fmt: skip
    res.to_csv(args.output)
    print(f"{res!r}\nwrote {args.output}")
    if args.figure:
        _figure(res, args.figure)
        print(f"wrote {args.figure}")
    return 0


def _figure(res, path: str) -> None:
    plt = pyplot("--figure")

    m = res.outputs
    fig, ax = plt.subplots(figsize=(6, 4.5))
    sc = ax.scatter(m.peak_load_speed, m.peak_load_altitude / 1e3, c=m.peak_load_factor, s=18)
    fig.colorbar(sc, ax=ax, label="peak load factor [g]")
    ax.set_xlabel("speed at peak load [length/time]")
    ax.set_ylabel("altitude at peak load [km of length units / 1e3]")
    ax.set_title("Sweep: where the peak load occurs")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
