"""``jaxentry paper``: the paper's Tables 1-4 beside jaxentry's solutions."""

from __future__ import annotations

import time
from collections.abc import Callable

import equinox as eqx
import numpy as np

from .. import paper
from ..models._aero import Constant, ParabolicPolar, Polynomial
from ..models._planet import Planet
from ..models._vehicle import Vehicle
from ..solvers._exact import solve_exact
from ..solvers._series import solve_series_orders
from ._common import HelpFormatter, note
from ._output import FORMATS, render


def register(sub) -> None:
    p = sub.add_parser(
        "paper",
        formatter_class=HelpFormatter,
        help="reproduce the paper's Tables 1-4 (printed vs jaxentry)",
        description="For each of the paper's tables: the printed exact column beside "
        "jaxentry's exact solve, and their difference (deg, ft/s); then the printed series "
        "column beside jaxentry's series of order 2 (the paper's (19)-(20)) and of a higher "
        "order, each with its difference from jaxentry's exact solve.",
    )
    p.add_argument("--format", choices=FORMATS, default="table", help="output format")
    p.add_argument(
        "--variant",
        choices=paper.VARIANTS,
        default="reproduced",
        help="the paper's cases as reproduced (C_D 0.406, x = R (rho - rho_e)) or as printed",
    )
    p.add_argument(
        "--tables", type=int, nargs="+", default=list(paper.CASES), metavar="N",
        help="which of the paper's tables, among 1 2 3 4",
    )  # fmt: skip
    p.add_argument("--order", type=int, default=6, help="the higher series order shown, >= 1")
    p.add_argument(
        "--series-equations",
        choices=("reduced", "full"),
        default="reduced",
        help="equations the series expands: the paper's reduced (7a), (7b), or the full ones",
    )
    p.add_argument("--no-series", action="store_true", help="only the exact columns")
    p.set_defaults(func=run)


_EXACT_KEYS = (
    "table",
    "altitude_ft",
    "printed_theta_deg",
    "exact_theta_deg",
    "d_theta_deg",
    "printed_v_fps",
    "exact_v_fps",
    "d_v_fps",
)


def one_aero_form(vehicle: Vehicle, planet: Planet) -> Vehicle:
    """``vehicle`` with a constant C_L, C_D written in the form of Tables 3 and 4
    (a :class:`~jaxentry.aero.ParabolicPolar` over a 3 x 3 density-speed
    :class:`~jaxentry.aero.Polynomial`: C_L = lift[0, 0], C_D = cd0, k = 0).

    The same coefficients, the same values (adding and multiplying exact zeros), but one
    pytree structure for every case: Tables 2, 3 and 4 (four altitudes each) then run
    one compiled exact solve and one compiled series instead of two each.
    """
    aero = vehicle.aero
    if not isinstance(aero, Constant):
        return vehicle
    lift = np.zeros((3, 3))  # numpy: no eager kernel to compile
    lift[0, 0] = float(aero.lift)
    radius = float(planet.radius)
    poly = Polynomial(
        lift, density_scale=1.0 / radius, speed_scale=float(np.sqrt(float(planet.mu) / radius))
    )
    return eqx.tree_at(lambda v: v.aero, vehicle, ParabolicPolar(poly, aero.drag, 0.0))


#: Every table is solved at this many altitudes (Table 1 has 8, Tables 2-4 have 4): one
#: shape, so the four tables share one compiled exact solve and one compiled series.
PADDED_ALTITUDES = 8


def padded_below(altitudes: np.ndarray, n: int) -> np.ndarray:
    """``altitudes`` followed by ``n - len`` lower ones (down to half the last).

    For the exact solve: each altitude ends its own event-terminated segment, so outputs
    above the added ones are those of the unpadded solve, bit for bit.
    """
    extra = n - altitudes.shape[0]
    low = np.linspace(altitudes[-1], 0.5 * altitudes[-1], extra + 1)[1:]
    return np.concatenate([altitudes, low])


def padded_between(altitudes: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """``altitudes`` with midpoints of their widest gaps inserted up to ``n`` in all, and
    where the originals are in it.

    For the series: the expansion's interval ends at the lowest altitude, which this
    keeps, so each original output is the unpadded one (to round-off).
    """
    alts = [float(a) for a in altitudes]
    original = [True] * len(alts)
    while len(alts) < n and len(alts) > 1:
        i = int(np.argmax(-np.diff(alts)))
        alts.insert(i + 1, 0.5 * (alts[i] + alts[i + 1]))
        original.insert(i + 1, False)
    return np.asarray(alts), np.flatnonzero(original)


def paper_rows(
    n: int,
    variant: str = "reproduced",
    *,
    series: bool = True,
    order: int = 6,
    series_equations: str = "reduced",
    on_exact: Callable[[list[dict]], None] | None = None,
) -> list[dict]:
    """Rows of table ``n``: printed exact column, jaxentry's exact solve, differences.

    With ``series``: the printed series column and jaxentry's series (of
    ``series_equations``) of order 2 and ``order``, each with its difference from
    jaxentry's exact solve (``d_*`` = column - exact). Both orders come from one
    expansion (:func:`jaxentry.solve_series_orders`, at the higher order's default
    Chebyshev degree). Every table is solved at :data:`PADDED_ALTITUDES` altitudes
    (:func:`padded_below`, :func:`padded_between`) so that all four share two compiled
    programs. ``on_exact`` is called with the exact columns' rows as soon as they are
    solved, before the series is expanded (``jaxentry paper`` prints them then: the
    exact solve compiles in about 2 s, the series in about 4).
    """
    if not isinstance(order, int) or order < 1:
        raise ValueError(f"order must be an int >= 1; got {order!r}")
    planet, vehicle, entry, altitudes = paper.case(n, variant=variant)
    vehicle = one_aero_form(vehicle, planet)
    altitudes = np.asarray(altitudes, dtype=float)
    m = altitudes.shape[0]
    tab = paper.table(n)
    size = max(PADDED_ALTITUDES, m)

    def exact():
        tr = solve_exact(planet, vehicle, entry, altitudes=padded_below(altitudes, size))
        return np.asarray(tr.theta_deg)[:m], np.asarray(tr.speed)[:m]

    def series_columns():
        # both columns from one expansion (one compiled program, not one per order)
        orders = tuple(dict.fromkeys((2, order)))
        alts, keep = padded_between(altitudes, size)
        solved = solve_series_orders(
            planet, vehicle, entry, altitudes=alts, orders=orders, equations=series_equations
        )
        return {
            k: (np.asarray(sr.theta_deg)[keep], np.asarray(sr.speed)[keep])
            for k, sr in zip(orders, solved, strict=True)
        }

    theta, speed = exact()
    rows = [
        {
            "table": n,
            "altitude_ft": float(h),
            "printed_theta_deg": float(tab.exact_theta_deg[i]),
            "exact_theta_deg": float(theta[i]),
            "d_theta_deg": float(theta[i] - tab.exact_theta_deg[i]),
            "printed_v_fps": float(tab.exact_speed[i]),
            "exact_v_fps": float(speed[i]),
            "d_v_fps": float(speed[i] - tab.exact_speed[i]),
        }
        for i, h in enumerate(altitudes)
    ]
    if on_exact is not None:
        on_exact([dict(r) for r in rows])
    if not series:
        return rows
    series_cols = series_columns()
    for i, row in enumerate(rows):
        row["printed_series_theta_deg"] = float(tab.series_theta_deg[i])
        row["printed_series_v_fps"] = float(tab.series_speed[i])
        row["d_printed_series_theta_deg"] = float(tab.series_theta_deg[i] - theta[i])
        row["d_printed_series_v_fps"] = float(tab.series_speed[i] - speed[i])
        for k, (th, v) in series_cols.items():
            row[f"series{k}_theta_deg"] = float(th[i])
            row[f"series{k}_v_fps"] = float(v[i])
            row[f"d_series{k}_theta_deg"] = float(th[i] - theta[i])
            row[f"d_series{k}_v_fps"] = float(v[i] - speed[i])
    return rows


def run(args) -> int:
    """Each table is printed as soon as it is solved (the first within seconds)."""
    for n in args.tables:
        if n not in paper.CASES:
            raise ValueError(f"--tables must be among {list(paper.CASES)}; got {n}")
    if args.order < 1:
        raise ValueError(f"--order must be an integer >= 1; got {args.order}")
    all_rows = []
    t0 = time.perf_counter()
    for n in args.tables:
        note(args, f"paper: solving table {n} (the first solve of a run compiles) ...")

        def exact_table(rows, n=n):  # printed as soon as the exact solve is done
            if args.format == "table":
                title = f"\nTable {n}. {paper.describe(n, args.variant)}"
                print(render(rows, "table", title=title), end="", flush=True)

        rows = paper_rows(
            n,
            args.variant,
            series=not args.no_series,
            order=args.order,
            series_equations=args.series_equations,
            on_exact=exact_table,
        )
        note(args, f"paper: table {n} done at {time.perf_counter() - t0:.1f} s")
        all_rows += rows
        if args.format == "table" and not args.no_series:
            keys = ["altitude_ft"] + [k for k in rows[0] if k not in _EXACT_KEYS]
            title = (
                f"Table {n}, series ({args.series_equations} equations; "
                "d_* = column - jaxentry exact):"
            )
            text = render([{k: r[k] for k in keys} for r in rows], "table", title=title)
            print(text, end="", flush=True)
    if args.format != "table":
        print(render(all_rows, args.format), end="")
    return 0
