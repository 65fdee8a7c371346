"""Writes notebooks/01_paper_reproduction.ipynb without outputs: python notebooks/make_01.py

Then ``python notebooks/refresh.py 01`` executes it and stores its outputs.
"""

from pathlib import Path

import nbformat as nbf

cells = [
    nbf.v4.new_markdown_cell(
        "# Reproducing the paper: Tables 1-4, the series to higher orders, and the classical "
        "approximations\n\n"
        "The four numerical examples of *Series Solution of Equations for Re-Entry Vehicles "
        "with Variable Lift and Drag Coefficients*: the printed exact and series columns beside "
        "jaxentry's exact solve and its series of order 2 (the paper's (19)-(20)) and 6; the "
        "error of orders 1-6 along altitude; and the paper's comparison with Loh's (21) and "
        "Wang and Ting's (23), redone as figures. Case definitions: `jaxentry.paper.describe`."
    ),
    nbf.v4.new_code_cell(
        "import matplotlib.pyplot as plt\n"
        "import numpy as np\n\n"
        "import jaxentry as je\n"
        "import jaxentry.plot as jp\n"
        "from jaxentry import approximations as ap\n"
        "from jaxentry import paper"
    ),
    nbf.v4.new_markdown_cell(
        "## The four tables\n\n"
        "`exact` is jaxentry's solve of the full equations (as the paper's exact column); "
        "`series 2` and `series 6` are jaxentry's series of the reduced equations (7a), (7b). "
        "The printed series angles at the lowest rows do not follow from (19)-(20) (see the "
        "project's `docs/paper-conventions.md`): they are shown as the paper's, not as a "
        "target."
    ),
    nbf.v4.new_code_cell(
        "# One grid per case: the table's altitudes plus interior points, 44 in all (one\n"
        "# compile serves every case); one order-6 expansion gives orders 1-6 (partial sums).\n"
        "def grid_of(alts, size=44):\n"
        "    inner = np.linspace(alts[0], alts[-1], size - len(alts) + 2)[1:-1]\n"
        "    return np.sort(np.concatenate([alts, inner]))[::-1]\n\n\n"
        "runs = {}\n"
        "for n in paper.CASES:\n"
        "    planet, vehicle, entry, alts = paper.case(n)\n"
        "    grid = grid_of(alts)\n"
        "    runs[n] = dict(\n"
        "        grid=grid,\n"
        "        rows=np.searchsorted(-grid, -alts),\n"
        "        full=je.solve_exact(planet, vehicle, entry, altitudes=grid),\n"
        "        reduced=je.solve_exact(\n"
        "            planet, vehicle, entry, altitudes=grid, equations='reduced'\n"
        "        ),\n"
        "        terms=je.series_terms(planet, vehicle, entry, altitudes=grid, order=6),\n"
        "        vc=float(planet.circular_speed),\n"
        "    )\n\n\n"
        "def series(run, k):\n"
        "    y = np.asarray(run['terms'].partial_sum(k))\n"
        "    return np.degrees(np.arccos(y[:, 1])), y[:, 0] * run['vc']\n\n\n"
        "for n, run in runs.items():\n"
        "    tab, i = paper.table(n), run['rows']\n"
        "    ex = run['full']\n"
        "    print(paper.describe(n))\n"
        "    head = ('alt ft', 'printed', 'exact', 'pr.series', 'series 2', 'series 6')\n"
        "    print(('{:>9} ' + '{:>19} ' * 5).format(*head))\n"
        "    cols = [\n"
        "        (tab.exact_theta_deg, tab.exact_speed),\n"
        "        (np.asarray(ex.theta_deg)[i], np.asarray(ex.speed)[i]),\n"
        "        (tab.series_theta_deg, tab.series_speed),\n"
        "        tuple(c[i] for c in series(run, 2)),\n"
        "        tuple(c[i] for c in series(run, 6)),\n"
        "    ]\n"
        "    for r, h in enumerate(tab.altitude):\n"
        "        cells = ''.join(f'{th[r]:8.2f} deg {v[r]:7.0f} ' for th, v in cols)\n"
        "        print(f'{h:9.0f} ' + cells)\n"
        "    print()"
    ),
    nbf.v4.new_markdown_cell(
        "## Error against the exact solve of the same equations, orders 1-6\n\n"
        "One expansion to order 6 gives every lower order as a partial sum "
        "(`SeriesTerms.partial_sum`). The reference is `solve_exact(equations='reduced')`, the "
        "time form of the same reduced equations. The error falls with order everywhere, fast "
        "high up and slowly at the bottom rows, where eps*rho is no longer small."
    ),
    nbf.v4.new_code_cell(
        "# one column per case: speed error (top) and angle error (bottom) against altitude;\n"
        "# jaxentry.plot.series_convergence reuses the expansion and the exact solve above\n"
        "fig, axes = plt.subplots(2, 4, figsize=(16, 7), sharey='col')\n"
        "for j, (n, run) in enumerate(runs.items()):\n"
        "    planet, vehicle, entry, _ = paper.case(n)\n"
        "    jp.series_convergence(\n"
        "        planet, vehicle, entry, run['grid'], orders=range(1, 7), terms=run['terms'],\n"
        "        exact=run['reduced'], axes=axes[:, j], title=f'case {n}',\n"
        "    )\n"
        "for ax in axes[0, 1:]:  # one legend is enough\n"
        "    ax.get_legend().remove()\n"
        "fig.tight_layout()\n"
        "plt.show()"
    ),
    nbf.v4.new_markdown_cell(
        "## Comparison with Loh (21) and Wang and Ting (23)\n\n"
        "Case 2 (constant C_L = 0.1, C_D = 0.406). The paper compares the forms of cos(theta): "
        "Loh's (21) agrees with the first-order series (22) except that "
        "(1 - 1/v^2) cos(theta) (rho - rho_e)/rho replaces (1 - 1/v_e^2) cos(theta_e) "
        "log(rho/rho_e), so it is correct to O(eps); Wang and Ting's (23) agrees with the "
        "second-order series (24) up to O(eps^2) terms. Loh's form is shown with v = v_e and "
        "with the exact local speed."
    ),
    nbf.v4.new_code_cell(
        "planet, vehicle, entry, alts = paper.case(2)\n"
        "grid, ex = runs[2]['grid'], runs[2]['reduced']\n"
        "theta = lambda c: np.degrees(np.arccos(np.asarray(c)))\n"
        "forms = {\n"
        "    '(22) series, 1st order': theta(ap.cos_theta_22(planet, vehicle, entry, grid)),\n"
        "    '(24) series, 2nd order': theta(ap.cos_theta_24(planet, vehicle, entry, grid)),\n"
        "    '(21) Loh, v = v_e': theta(ap.loh_cos_theta(planet, vehicle, entry, grid)),\n"
        "    '(21) Loh, exact local v': theta(\n"
        "        ap.loh_cos_theta(planet, vehicle, entry, grid, speed=ex.speed)\n"
        "    ),\n"
        "    '(23) Wang & Ting': theta(ap.wang_ting_cos_theta(planet, vehicle, entry, grid)),\n"
        "}\n"
        "fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.5))\n"
        "a1.plot(np.asarray(ex.theta_deg), grid / 1e3, 'k', lw=3, alpha=0.4, label='exact')\n"
        "for name, th in forms.items():\n"
        "    a1.plot(th, grid / 1e3, label=name)\n"
        "    a2.semilogx(np.abs(th - np.asarray(ex.theta_deg))[1:], grid[1:] / 1e3, label=name)\n"
        "a1.set_xlabel('theta, deg below horizontal')\n"
        "a1.set_ylabel('altitude, 1000 ft')\n"
        "a2.set_xlabel('|theta - exact (reduced equations)|, deg')\n"
        "a1.legend(fontsize=8)\n"
        "fig.tight_layout()\n"
        "plt.show()"
    ),
    nbf.v4.new_markdown_cell(
        "## Speed: the series against Allen and Eggers\n\n"
        "Case 1 (nonlifting). Allen and Eggers neglect gravity and hold the path straight; the "
        "series keeps gravity (the s / v_e term of (19a)), which is why the speed first rises."
    ),
    nbf.v4.new_code_cell(
        "planet, vehicle, entry, alts = paper.case(1)\n"
        "grid, ex = runs[1]['grid'], runs[1]['full']\n"
        "fig, ax = plt.subplots(figsize=(6, 4.5))\n"
        "ax.plot(np.asarray(ex.speed), grid / 1e3, 'k', lw=3, alpha=0.4, label='exact')\n"
        "ax.plot(np.asarray(ap.speed_series(planet, vehicle, entry, grid)), grid / 1e3,\n"
        "        label='series, order 2 (closed form)')\n"
        "ax.plot(np.asarray(ap.allen_eggers_speed(planet, vehicle, entry, grid)), grid / 1e3,\n"
        "        label='Allen & Eggers')\n"
        "ax.plot(paper.table(1).series_speed, alts / 1e3, 'o', label='printed series')\n"
        "ax.set_xlabel('speed, ft/s')\n"
        "ax.set_ylabel('altitude, 1000 ft')\n"
        "ax.legend(fontsize=8)\n"
        "plt.show()"
    ),
]

nb = nbf.v4.new_notebook(cells=cells)
nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
out = Path(__file__).resolve().parent / "01_paper_reproduction.ipynb"
nbf.write(nb, out)
print(f"wrote {out}")
