"""``jaxentry fit``: fit a C_L polynomial to a paper case's exact trajectory."""

from __future__ import annotations

import numpy as np

from .. import paper
from ..models._aero import ParabolicPolar, Polynomial
from ..models._vehicle import Vehicle
from ..solvers._exact import solve_exact
from ..studies._fit import METHODS, MODELS, FitTarget, fit_lift_program
from ._common import HelpFormatter
from ._output import FORMATS, render


def register(sub) -> None:
    p = sub.add_parser(
        "fit",
        formatter_class=HelpFormatter,
        help="fit a C_L polynomial in (rho - rho_e) to a paper case's exact trajectory",
        description="Solve paper case 3 exactly at N altitudes, then fit the "
        "coefficients of C_L = c0 + c1 x + c2 x^2 (x = R (rho - rho_e)), starting from a "
        "constant C_L, and print fitted beside true coefficients.",
    )
    p.add_argument("--case", type=int, choices=(3,), default=3)
    p.add_argument("--n-altitudes", type=int, default=21, help="targets, >= 3 (default 21)")
    p.add_argument("--bottom", type=float, default=172_000.0, help="lowest altitude [ft]")
    p.add_argument("--start", type=float, default=0.1, help="starting constant C_L")
    p.add_argument("--model", choices=MODELS, default="exact")
    p.add_argument("--method", choices=METHODS, default="lm")
    p.add_argument("--max-iterations", type=int, default=50)
    p.add_argument("--format", choices=FORMATS, default="table")
    p.set_defaults(func=run)


def fit_rows(args) -> tuple[list[dict], object]:
    """Rows (one per coefficient) and the FitResult, for ``args`` as parsed."""
    if args.n_altitudes < 3:
        raise ValueError(f"--n-altitudes must be >= 3; got {args.n_altitudes}")
    planet, vehicle, entry, _ = paper.case(args.case)
    top = float(entry.altitude)
    if not 0 < args.bottom < top:
        raise ValueError(f"--bottom must lie in (0, {top}) ft; got {args.bottom}")
    alts = np.linspace(top, args.bottom, args.n_altitudes)
    target = FitTarget.from_trajectory(solve_exact(planet, vehicle, entry, altitudes=alts))
    lift = Polynomial([args.start, 0.0, 0.0], density_scale=1.0 / planet.radius)
    start = Vehicle(vehicle.area_over_mass, ParabolicPolar(lift, 0.4, 0.6))
    res = fit_lift_program(
        planet, start, entry, target, model=args.model, method=args.method,
        max_iterations=args.max_iterations,
    )  # fmt: skip
    true = np.asarray(vehicle.aero.lift_model.lift)[:, 0]
    fitted = np.asarray(res.parameters).ravel()
    rows = [
        {
            "coefficient": f"c{i}",
            "true": float(true[i]),
            "fitted": float(fitted[i]),
            "rel_error": float(abs(fitted[i] - true[i]) / abs(true[i])),
        }
        for i in range(3)
    ]
    return rows, res


def run(args) -> int:
    rows, res = fit_rows(args)
    if args.format == "table":
        title = (
            f"Fit of case {args.case} ({args.model}, {args.method}): {res.iterations} "
            f"iterations, loss {res.loss:.3g}, max |dv| {np.nanmax(np.abs(res.speed_residual)):.3g}"
            f" ft/s; {res.message}"
        )
        shown = [
            {k: (f"{v:.6e}" if isinstance(v, float) else v) for k, v in r.items()} for r in rows
        ]
        print(render(shown, "table", title=title), end="")
    else:
        print(render(rows, args.format), end="")
    return 0 if res.converged else 1
