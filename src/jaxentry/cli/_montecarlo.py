"""``jaxentry montecarlo``: a Monte Carlo campaign of one entry, streamed and resumable.

Dispersions are Gaussian (``--disperse NAME STD``) or declared laws (``--dispersion NAME
normal|uniform|truncnormal ... [relative]``, ``--density-profile``), and a campaign of
declared laws can stop when a statistic has converged (``--until``).
"""

from __future__ import annotations

import csv

import jax
import numpy as np

from ..models._aero import Constant
from ..models._vehicle import Vehicle
from ..plot import footprint, monte_carlo_convergence, monte_carlo_hist
from ..solvers._metrics import MetricsOptions
from ..studies._bootstrap import Convergence
from ..studies._distributions import DensityProfile, Normal, TruncatedNormal, Uniform
from ..studies._monte_carlo import monte_carlo
from . import _checks as check
from ._cluster import add_stream_flags, check_stream_flags, join_cluster
from ._common import HelpFormatter, apply_config, planet, progress_on, pyplot, units
from ._flags import add_planet_flags, add_rtol_flag, add_vehicle_flags, check_shared
from ._guided import add_guided_flags, guided_setup
from ._model import add_model_flags, model_setup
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
    add_planet_flags(p)
    p.add_argument("--speed", type=float, default=7500.0,
                   help="nominal entry speed (m/s; ft/s for earth_1963)")  # fmt: skip
    p.add_argument("--angle", type=float, default=-10.0,
                   help="nominal flight-path angle [deg]")  # fmt: skip
    add_vehicle_flags(p)
    p.add_argument("--lift-to-drag", type=float, default=0.0, help="L/D (< 0: lift down)")
    p.add_argument("--disperse", nargs=2, action="append", metavar=("NAME", "STD"),
                   help="an input and its standard deviation, in the input's unit (repeat "
                        "the flag; default: entry.speed 50 and entry.flight_path_angle "
                        "0.005 rad)")  # fmt: skip
    p.add_argument("--dispersion", nargs="+", action="append",
                   metavar=("NAME", "LAW"),
                   help="an input and its declared law, its own random stream: "
                        "'NAME normal STD', 'NAME uniform LOW HIGH' or 'NAME truncnormal STD "
                        "LOW HIGH', in the input's unit, or as fractions of the nominal "
                        "with a last word 'relative' (repeat the flag; not with "
                        "--disperse)")  # fmt: skip
    p.add_argument("--density-profile", nargs=2, type=float, metavar=("STD", "LENGTH"),
                   help="disperse the density: log-density std (0.05 ~ 5 %%) correlated over "
                        "LENGTH (m; ft for earth_1963), nodes every LENGTH/4 from 0 to "
                        "--altitude (with --dispersion laws or alone)")  # fmt: skip
    p.add_argument("--until", nargs=3, metavar=("OUTPUT", "STATISTIC", "HALF_WIDTH"),
                   help="run by rounds of --round-size samples until the 95 %% bootstrap "
                        "interval of STATISTIC (mean, std, median, p99, ...) of OUTPUT has a "
                        "half-width <= HALF_WIDTH x |estimate| (--samples caps the "
                        "campaign; not with --disperse or --out)")  # fmt: skip
    p.add_argument("--round-size", type=int, default=256,
                   help="samples per round with --until, >= 2")  # fmt: skip
    p.add_argument("--outputs", nargs="+", default=None,
                   help="metrics of every sample (default: peak_load_factor "
                   "peak_heat_rate; guided: the flight's end values, e.g. range_error "
                   "crossrange_error miss_distance heat_load, or for an aerocapture "
                   "exit_apoapsis_altitude exit_periapsis_altitude heat_load "
                   "delta_v)")  # fmt: skip
    p.add_argument("--samples", type=int, default=1000, help="number of samples, >= 2")
    p.add_argument("--seed", type=int, default=0, help="random seed (same seed, same draws)")
    add_rtol_flag(p, 1e-8)
    p.add_argument("--batch-size", type=int, default=64, help="samples vmapped together")
    p.add_argument("--output", default="montecarlo.csv",
                   help="CSV path: one row per sample (inputs, outputs, ok); a path ending "
                        "in .parquet writes Parquet (needs pyarrow)")  # fmt: skip
    p.add_argument("--figure", default=None, help="PNG path for the histograms")
    p.add_argument("--convergence-figure", default=None,
                   help="PNG path: the --until statistic and its interval against the "
                        "number of samples")  # fmt: skip
    add_model_flags(p)
    add_guided_flags(p)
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


_LAWS = {"normal": (Normal, 1), "uniform": (Uniform, 2), "truncnormal": (TruncatedNormal, 3)}


def _declared(args) -> dict | None:
    """The ``--dispersion`` laws and ``--density-profile`` as a dispersions mapping (None
    when neither is given), checked by flag."""
    if not args.dispersion and args.density_profile is None:
        return None
    if args.disperse:
        raise ValueError("--disperse (Gaussian) and --dispersion/--density-profile "
                         "(declared laws) do not mix; use --dispersion NAME normal "
                         "STD")  # fmt: skip
    out = {}
    for spec in args.dispersion or []:
        name, rest = spec[0], [w.lower() for w in spec[1:]]
        flag = f"--dispersion {name}"
        relative = bool(rest) and rest[-1] == "relative"
        rest = rest[:-1] if relative else rest
        if not rest or rest[0] not in _LAWS:
            raise ValueError(f"{flag}: the law must be one of {sorted(_LAWS)}; got {rest[:1]}")
        law, count = _LAWS[rest[0]]
        if len(rest) - 1 != count:
            raise ValueError(f"{flag} {rest[0]} takes {count} number(s); got {rest[1:]}")
        try:
            values = [float(v) for v in rest[1:]]
        except ValueError:
            raise ValueError(f"{flag} {rest[0]}: not numbers: {rest[1:]}") from None
        if name in out:
            raise ValueError(f"{flag}: given twice")
        try:
            out[name] = law(*values, relative=relative)
        except ValueError as exc:
            raise ValueError(f"{flag}: {exc}") from None
    if args.density_profile is not None:
        std, length = args.density_profile
        check.positive("--density-profile STD", std)
        check.positive("--density-profile LENGTH", length)
        nodes = np.arange(0.0, args.altitude + length / 4, length / 4)
        out["planet.atmosphere"] = DensityProfile(std, length, nodes)
    return out


def _until(args, declared) -> Convergence | None:
    if args.until is None:
        return None
    if declared is None:
        raise ValueError("--until needs declared laws (--dispersion or --density-profile): "
                         "they give every sample its own random key")  # fmt: skip
    if args.out is not None:
        raise ValueError("--until runs in memory by rounds; it does not take --out")
    output, statistic, half = args.until
    half = check.positive("--until HALF_WIDTH", float(half))
    batch = check.count("--round-size", args.round_size, lo=2)
    try:
        return Convergence(output, statistic, half_width=half, relative=True, batch=batch,
                           min_samples=min(batch, 64))  # fmt: skip
    except ValueError as exc:
        raise ValueError(f"--until: {exc}") from None


def run(args) -> int:
    apply_config(args, args.parser)
    pl = planet(args.planet)
    u = units(args.planet)
    check_shared(args, u)
    check.positive("--speed", args.speed, u["speed"])
    check.within("--angle", args.angle, -90.0, 90.0, "deg")
    check.within("--lift-to-drag", args.lift_to_drag, -10.0, 10.0)
    n = check.count("--samples", args.samples, lo=2)
    check.count("--seed", args.seed, lo=0)
    check.count("--batch-size", args.batch_size)
    check_stream_flags(args)
    declared = _declared(args)
    until = _until(args, declared)
    names, stds = _dispersions(args.disperse) if declared is None else (None, None)
    if args.convergence_figure and until is None:
        raise ValueError("--convergence-figure needs --until")
    if args.figure or args.convergence_figure:
        pyplot("--figure" if args.figure else "--convergence-figure")
    if args.output.endswith(".parquet"):
        _pyarrow_for("--output")
    model = model_setup(args, pl)
    pl = model.planet
    cd = args.drag_coefficient
    veh = Vehicle.from_ballistic_coefficient(
        args.ballistic_coefficient, Constant(args.lift_to_drag * cd, cd),
        nose_radius=args.nose_radius,
    )  # fmt: skip
    entry = model.entry(args.altitude, args.speed, args.angle)
    if args.footprint:
        pyplot("--footprint")
        if args.outputs is not None and not {"range_error", "crossrange_error"} <= set(
            args.outputs
        ):
            raise ValueError("--footprint needs range_error and crossrange_error in --outputs")
    guided = guided_setup(args, pl, veh, entry, model.bank)
    if guided is not None:
        run_with = dict(guidance=guided.guidance, flight=guided.flight,
                        capture_orbit=guided.capture_orbit)  # fmt: skip
        default_outputs = guided.outputs
    else:
        run_with = dict(bank=model.bank, options=MetricsOptions(rtol=args.rtol,
                        atol=args.rtol * 1e-2))  # fmt: skip
        default_outputs = ("peak_load_factor", "peak_heat_rate")
    outputs = list(default_outputs if args.outputs is None else args.outputs)
    if until is not None and until.output not in outputs:
        raise ValueError(f"--until OUTPUT must be one of --outputs {outputs}; got "
                         f"{until.output!r}")  # fmt: skip
    writer = join_cluster(args)
    stream = {}
    if args.out is not None:
        stream = dict(out=args.out, resume=args.resume, chunk_size=args.chunk_size)
    try:
        mc = monte_carlo(pl, veh, entry, jax.random.key(args.seed), parameters=names,
                         outputs=outputs, n=n, std=stds, dispersions=declared,
                         until=until, batch_size=args.batch_size,
                         progress=progress_on(args), **run_with, **stream)  # fmt: skip
    except ValueError as exc:  # name the flags: parameters / outputs are --disperse / --outputs
        flag = "--disperse " if declared is None else "--dispersion "
        raise ValueError(str(exc).replace("parameter ", flag).replace(
            "output ", "--outputs ")) from None  # fmt: skip
    if not writer:
        return 0
    _write(mc, args.output)
    n_run = mc.values.shape[0]
    if guided is not None:
        print(guided.describe)
    print(render(mc.rows(), title=f"Monte Carlo: {n_run} samples, {int(mc.ok.sum())} ended "
                                  "normally"))  # fmt: skip
    if until is not None:
        m, est, lo, hi = mc.convergence[-1]
        state = "converged" if mc.converged else "not converged (--samples reached)"
        print(f"{until.statistic} of {until.output}: {est:.6g}, 95 % interval [{lo:.6g}, "
              f"{hi:.6g}] after {m} samples: {state}")  # fmt: skip
    print(f"wrote {args.output}")
    figures = (
        ("--figure", args.figure, lambda: monte_carlo_hist(mc, planet=pl)),
        ("--footprint", args.footprint, lambda: footprint(mc, planet=pl)),
        ("--convergence-figure", args.convergence_figure,
         lambda: monte_carlo_convergence(mc, statistic=until.statistic, output=until.output)),
    )  # fmt: skip
    for flag, path, draw in figures:
        if path:
            plt = pyplot(flag)
            fig = draw()
            fig.savefig(path, dpi=120)
            plt.close(fig)
            print(f"wrote {path}")
    return 0


def _pyarrow_for(flag: str):
    """pyarrow and its parquet module, or a ValueError naming ``flag`` (checked before
    any compilation)."""
    try:
        import pyarrow  # noqa: PLC0415
        import pyarrow.parquet  # noqa: F401, PLC0415
    except ImportError:
        raise ValueError(f"{flag} *.parquet needs pyarrow, which is not installed: pip install "
                         '"jaxentry[store]" (or write a .csv)') from None  # fmt: skip
    return pyarrow


def _write(mc, path: str) -> None:
    """One row per sample: the drawn inputs, the outputs (empty where it failed), ok; a
    ``.parquet`` path writes the same table as Parquet (float64 columns, a failed output
    null, ``ok`` boolean)."""
    if path.endswith(".parquet"):
        pa = _pyarrow_for("--output")
        columns = {name: pa.array(mc.samples[:, i], pa.float64())
                   for i, name in enumerate(mc.parameter_names)}  # fmt: skip
        for j, name in enumerate(mc.output_names):
            v = np.asarray(mc.values[:, j], np.float64)
            columns[name] = pa.array(v, pa.float64(), mask=~np.isfinite(v))
        columns["ok"] = pa.array(np.asarray(mc.ok, bool), pa.bool_())
        pa.parquet.write_table(pa.table(columns), path)
        return
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow([*mc.parameter_names, *mc.output_names, "ok"])
        for x, y, ok in zip(mc.samples, mc.values, mc.ok, strict=True):
            outputs = ("" if not np.isfinite(v) else repr(float(v)) for v in y)
            w.writerow([*(repr(float(v)) for v in x), *outputs, bool(ok)])
