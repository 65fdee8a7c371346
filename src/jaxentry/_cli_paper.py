"""``jaxentry paper``: the paper's Tables 1-4 beside jaxentry's solutions."""

from __future__ import annotations

import numpy as np

from . import paper
from ._exact import solve_exact
from ._output import FORMATS, render


def register(sub) -> None:
    p = sub.add_parser(
        "paper",
        help="reproduce the paper's Tables 1-4 (printed vs jaxentry)",
        description="For each of the paper's tables: the printed exact column beside "
        "jaxentry's exact solve, and their difference (deg, ft/s).",
    )
    p.add_argument("--format", choices=FORMATS, default="table")
    p.add_argument("--variant", choices=paper.VARIANTS, default="reproduced")
    p.add_argument("--tables", type=int, nargs="+", default=list(paper.CASES), metavar="N")
    p.set_defaults(func=run)


def paper_rows(n: int, variant: str = "reproduced") -> list[dict]:
    """Rows of table ``n``: printed exact column, jaxentry's exact solve, differences."""
    planet, vehicle, entry, altitudes = paper.case(n, variant=variant)
    tab = paper.table(n)
    tr = solve_exact(planet, vehicle, entry, altitudes=altitudes)
    theta = np.asarray(tr.theta_deg)
    speed = np.asarray(tr.speed)
    rows = []
    for i, h in enumerate(altitudes):
        rows.append(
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
        )
    return rows


def run(args) -> int:
    out = []
    all_rows = []
    for n in args.tables:
        rows = paper_rows(n, args.variant)
        all_rows += rows
        if args.format == "table":
            title = f"\nTable {n}. {paper.describe(n, args.variant)}"
            out.append(render(rows, "table", title=title))
    if args.format != "table":
        out.append(render(all_rows, args.format))
    print("".join(out), end="")
    return 0
