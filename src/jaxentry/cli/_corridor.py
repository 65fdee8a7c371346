"""``jaxentry corridor``: entry or aerocapture corridor against entry speed."""

from __future__ import annotations

import json
import time

import jax
import jax.numpy as jnp
import numpy as np

from ..core._status import CorridorStatus
from ..models._aero import Constant
from ..models._vehicle import Vehicle
from ..plot import corridor_plot
from ..studies._corridor import KINDS, LIMIT_TABLE, LIMITS, corridor
from . import _checks as check
from ._common import HelpFormatter, apply_config, note, planet, pyplot, units
from ._flags import add_planet_flags, add_rtol_flag, add_vehicle_flags, check_shared
from ._model import add_model_flags, model_setup
from ._output import render


def register(sub) -> None:
    p = sub.add_parser(
        "corridor",
        formatter_class=HelpFormatter,
        help="entry / aerocapture corridor bounds against entry speed and L/D",
        description="Overshoot (lift down) and undershoot (lift up) bounds in entry "
        "flight-path angle for every entry speed, L/D and limit (or target apoapsis); writes "
        "CSV or JSON and a figure.",
    )
    add_planet_flags(p, altitude="interface altitude")
    p.add_argument("--speeds", type=float, nargs=3, default=[10000.0, 12000.0, 3],
                   metavar=("MIN", "MAX", "N"),
                   help="N entry speeds from MIN to MAX (m/s; ft/s for earth_1963)")  # fmt: skip
    p.add_argument("--lift-to-drag", type=float, nargs="+", default=[0.3],
                   help="one or several L/D magnitudes, >= 0")  # fmt: skip
    add_vehicle_flags(p)
    p.add_argument("--kind", choices=KINDS, default="entry", help="corridor kind")
    p.add_argument("--limit", choices=LIMITS, default="load_factor",
                   help="the undershoot's limit (kind entry)")  # fmt: skip
    p.add_argument("--limit-value", type=float, nargs="+", default=None,
                   help="one or several limits (kind entry): load factor [g] (default 10), "
                   "heat rate [W/m^2], heat load [J/m^2], dynamic or stagnation pressure "
                   "[Pa] (no default)")  # fmt: skip
    p.add_argument("--target-apoapsis", type=float, nargs="+", default=None,
                   help="one or several exit apoapsis altitudes (kind aerocapture)")  # fmt: skip
    add_model_flags(p, bank=False)
    p.add_argument("--tol-deg", type=float, default=1e-6, help="bound tolerance [deg]")
    add_rtol_flag(p, 1e-9)
    p.add_argument("--output", default="corridor.csv", help=".csv or .json path")
    p.add_argument("--figure", default=None, help="PNG path: corridor against speed")
    p.set_defaults(func=run, parser=p)


def _check(args) -> None:
    """Every argument, by flag name, before anything compiles."""
    u = units(args.planet)
    check_shared(args, u)
    for x in args.lift_to_drag:
        check.within("--lift-to-drag", x, 0.0, 10.0, "the lift magnitude; the corridor flies "
                     "it down for the overshoot and up for the undershoot")  # fmt: skip
    check.positive("--tol-deg", args.tol_deg, "deg")
    if args.kind == "entry":
        if args.limit_value is None:
            if args.limit != "load_factor":
                raise ValueError(
                    f"--limit {args.limit} needs --limit-value "
                    f"({LIMIT_TABLE[args.limit].unit}), > 0"
                )
            args.limit_value = [10.0]
        for x in np.atleast_1d(args.limit_value):
            check.positive("--limit-value", x)
        if args.target_apoapsis is not None:
            raise ValueError("--target-apoapsis is for --kind aerocapture")
    else:
        if args.target_apoapsis is None:
            raise ValueError(f"--kind aerocapture needs --target-apoapsis ({u['length']}), > 0")
        for x in args.target_apoapsis:
            check.positive("--target-apoapsis", x, u["length"])
        if args.limit_value is not None:
            raise ValueError("--limit-value is for --kind entry")


def run(args) -> int:
    apply_config(args, args.parser)
    pl = planet(args.planet)
    speeds = check.grid("--speeds", args.speeds, 0.0, np.inf, units(args.planet)["speed"],
                        open_lo=True)  # fmt: skip
    _check(args)
    model = model_setup(args, pl)
    pl = model.planet
    where = {}
    if model.three_dof:  # the bounds flown on the 3-DOF model from this entry point
        where = {k: float(np.deg2rad(getattr(model, k)))
                 for k in ("latitude", "longitude", "heading")}  # fmt: skip
    if args.figure:
        pyplot("--figure")  # fail before the work if matplotlib is missing
    lds = np.asarray(args.lift_to_drag, float)
    # every speed x L/D x limit (or target apoapsis): the limits are batched like the rest
    key = "limit_value" if args.kind == "entry" else "target_apoapsis"
    given = getattr(args, key)
    values = np.atleast_1d(np.asarray(np.nan if given is None else given, float))
    v, ld, val = (a.ravel() for a in np.meshgrid(speeds, lds, values, indexing="ij"))
    cd = args.drag_coefficient
    veh = Vehicle.from_ballistic_coefficient(
        args.ballistic_coefficient, Constant(jnp.asarray(ld * cd), cd), nose_radius=args.nose_radius
    )
    batched = None if given is None else jnp.asarray(val)
    note(args, f"corridor: {v.size} corridors, 2 bounds each (compiling, then solving) ...")
    t0 = time.perf_counter()
    c = corridor(
        pl, veh, args.altitude, jnp.asarray(v), kind=args.kind, limit=args.limit,
        **{key: batched}, tol_deg=args.tol_deg, in_axes=(None, 0, 0, 0), rtol=args.rtol,
        atol=args.rtol * 1e-2, **where,
    )  # fmt: skip
    note(args, f"corridor: done in {time.perf_counter() - t0:.1f} s")
    rows = [
        {
            "speed": float(v[i]),
            "lift_to_drag": float(ld[i]),
            key: float(val[i]),
            "overshoot_deg": float(c.overshoot_deg[i]),
            "undershoot_deg": float(c.undershoot_deg[i]),
            "width_deg": float(c.width_deg[i]),
            "overshoot_status": int(c.overshoot_status[i]),
            "undershoot_status": int(c.undershoot_status[i]),
            "overshoot_status_name": CorridorStatus(int(c.overshoot_status[i])).name,
            "undershoot_status_name": CorridorStatus(int(c.undershoot_status[i])).name,
            # sign changes seen by the scan (> 1: the bound is the one its definition asks
            # for, among several)
            "overshoot_roots": int(c.overshoot_roots[i]),
            "undershoot_roots": int(c.undershoot_roots[i]),
        }
        for i in range(v.size)
    ]
    with open(args.output, "w") as f:
        if args.output.endswith(".json"):
            json.dump(json.loads(render(rows, "json")), f, indent=1)
        else:
            f.write(render(rows, "csv"))
    print(model.describe())
    print(render(rows, "table"), end="")
    print(f"wrote {args.output}")
    if args.figure:
        _figure(c, v, ld, val, args, pl, veh, args.figure)
        print(f"wrote {args.figure}")
    return 0


def _figure(c, v, ld, val, args, pl, veh, path: str) -> None:
    """Bounds against speed (:func:`jaxentry.plot.corridor_plot`), one curve per L/D and
    limit (or target apoapsis)."""
    plt = pyplot("--figure")
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    key = "limit_value" if args.kind == "entry" else "target_apoapsis"
    several = np.unique(val).size > 1
    for one_ld, one_val in sorted(set(zip(ld.tolist(), val.tolist(), strict=True))):
        sel = (ld == one_ld) & ((val == one_val) | (np.isnan(val) & np.isnan(one_val)))
        label = f"L/D {one_ld:g}" + (f", {key} {one_val:g}" if several else "")
        corridor_plot(
            v[sel], jax.tree_util.tree_map(lambda x, s=sel: np.asarray(x)[s], c),
            limit=args.limit, limit_value=val if args.kind == "entry" else None,
            kind=args.kind, target_apoapsis=val if args.kind == "aerocapture" else None,
            vehicle=veh, planet=pl, label=label, ax=ax,
        )  # fmt: skip
    fig.savefig(path, dpi=120)
    plt.close(fig)
