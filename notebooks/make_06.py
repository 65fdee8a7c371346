"""Writes notebooks/06_guided_monte_carlo.ipynb without outputs: python notebooks/make_06.py

Then ``python notebooks/refresh.py 06`` executes it and stores its outputs, and
``ruff format notebooks/06_guided_monte_carlo.ipynb`` formats its cells (the CI's format
check).
"""

from pathlib import Path

import nbformat as nbf

cells = [
    nbf.v4.new_markdown_cell(
        "# Guided Monte Carlo: closed-loop entry and aerocapture campaigns, differentiated\n\n"
        "Entry analysis is closed loop: a guidance law commands the bank from the navigated "
        "state once per guidance cycle, and the design is judged by a campaign of dispersed "
        "flights. In jaxentry the law is a pytree inside the compiled flight "
        "(`je.fly_guided`), the campaign is one batched call (`je.monte_carlo(..., "
        "guidance=...)`), and a campaign statistic is differentiable with respect to the "
        "law's gains. Three parts:\n\n"
        "1. an Apollo-style reference-tracking entry at Earth against open-loop flight of "
        "the same bank program, over the same dispersions: the footprints;\n"
        "2. the gradient of a campaign statistic with respect to the tracking gain, against "
        "central differences of the whole campaign (common random numbers);\n"
        "3. a predictor-corrector aerocapture at Mars: the exit apoapsis and the delta-v to "
        "the target orbit."
    ),
    nbf.v4.new_code_cell(
        "import time\n\n"
        "import equinox as eqx\n"
        "import jax\n"
        "import jax.numpy as jnp\n"
        "import matplotlib.pyplot as plt\n"
        "import numpy as np\n\n"
        "import jaxentry as je\n"
        "import jaxentry.plot as jp\n"
        "from jaxentry.dispersions import DensityProfile, Dispersions, Normal\n"
        "from jaxentry.guidance import ApoapsisTargeting, BankLimits, CrossrangeDeadband\n\n"
        "t_start = time.perf_counter()\n"
        "earth = je.planets.EARTH  # rotating, J2\n"
        "# a capsule: C_D 1.45, L/D 0.35, m / (C_D A) = 300 kg/m^2, nose radius 0.6 m\n"
        "capsule = je.Vehicle(area_over_mass=1 / (300 * 1.45),\n"
        "                     aero=je.aero.Constant(0.35 * 1.45, 1.45), nose_radius=0.6)\n"
        "entry = je.EntryState3D.from_degrees(120e3, 7500.0, -1.5, 0.0, 0.0, 60.0)"
    ),
    nbf.v4.new_markdown_cell(
        "## 1. Reference tracking against open loop\n\n"
        "`je.tracking_reference` flies a 60 deg bank program to 600 m/s (a 2 s guidance "
        "cycle, bank rate and acceleration limits of 20 deg/s and 10 deg/s^2, reversals on "
        "a crossrange deadband of 2 km + 5 s x speed) and builds the tracking law from it: "
        "the reference's drag, altitude rate and range, and the range's sensitivities to "
        "them along the reference. With no dispersions the guided flight is the reference."
    ),
    nbf.v4.new_code_cell(
        "ref = je.tracking_reference(\n"
        "    earth, capsule, entry, np.deg2rad(60.0), final_speed=600.0,\n"
        "    lateral=CrossrangeDeadband(2e3, 5.0, initial_sign=1),\n"
        "    bank_limits=BankLimits(np.deg2rad(20.0), np.deg2rad(10.0)),\n"
        "    cycle=2.0, substeps=1, max_time=700.0,\n"
        ")\n"
        "nominal = ref.fly(earth, capsule, entry)\n"
        'print(f"reference: {float(ref.flight.final_time):.0f} s to 600 m/s, range error of "\n'
        '      f"the undispersed guided flight {float(nominal.range_error):.2e} m")'
    ),
    nbf.v4.new_markdown_cell(
        "The dispersions (1 sigma, each input its own random stream, so adding one leaves "
        "the others' draws as they are): the density scale 10 %, the lift coefficient "
        "(L/D) 5 %, the entry flight-path angle 0.05 deg and speed 5 m/s. The same 300 "
        "draws are flown by the tracking law and by the open-loop program."
    ),
    nbf.v4.new_code_cell(
        "dispersions = Dispersions({\n"
        '    "planet.atmosphere.rho0": Normal(0.10, relative=True),\n'
        '    "vehicle.aero.lift": Normal(0.05, relative=True),\n'
        '    "entry.flight_path_angle": Normal(np.deg2rad(0.05)),\n'
        '    "entry.speed": Normal(5.0),\n'
        "})\n"
        'outputs = ["range_error", "crossrange_error", "miss_distance", "heat_load"]\n'
        "campaigns = {}\n"
        'for name, law in (("tracking", ref.guidance), ("open loop", ref.open_loop)):\n'
        "    t0 = time.perf_counter()\n"
        "    campaigns[name] = je.monte_carlo(\n"
        "        earth, capsule, entry, jax.random.key(0), guidance=law,\n"
        "        flight=ref.flight_keywords(), dispersions=dispersions, outputs=outputs,\n"
        "        n=300, batch_size=100,\n"
        "    )\n"
        "    mc = campaigns[name]\n"
        '    err = np.abs(mc.values[mc.ok, outputs.index("range_error")]) / 1e3\n'
        '    print(f"{name:9s}: {int(mc.ok.sum())}/300 reached 600 m/s; |range error| median "\n'
        '          f"{np.median(err):6.2f} km, p99 {np.percentile(err, 99):6.2f} km "\n'
        '          f"({time.perf_counter() - t0:.0f} s with compilation)")'
    ),
    nbf.v4.new_markdown_cell(
        "The tracking law holds the range; the crossrange stays inside the reversal "
        "deadband (2 km + 5 s x 600 m/s = 5 km at the end), which is what the footprint's "
        "offset to the side shows."
    ),
    nbf.v4.new_code_cell(
        "fig, axs = plt.subplots(1, 2, figsize=(11, 4.8))\n"
        "for ax, (name, mc) in zip(axs, campaigns.items()):\n"
        "    jp.footprint(mc, planet=earth, ax=ax)\n"
        '    ax.set_title(f"{name}: " + ax.get_title(), fontsize=9)\n'
        "fig.tight_layout()"
    ),
    nbf.v4.new_markdown_cell(
        "The statistics carry bootstrap intervals: the 99th percentile of the heat load of "
        "the guided campaign, with its 95 % BCa interval."
    ),
    nbf.v4.new_code_cell(
        'est, lo, hi = campaigns["tracking"].interval("heat_load", "p99")\n'
        'print(f"p99 heat load {est / 1e7:.3f} kJ/cm^2, 95 % interval "\n'
        '      f"[{lo / 1e7:.3f}, {hi / 1e7:.3f}]")\n'
        'fig = jp.monte_carlo_hist(campaigns["tracking"], outputs=["heat_load", "range_error"],\n'
        "                          planet=earth)"
    ),
    nbf.v4.new_markdown_cell(
        "## 2. The derivative of a campaign statistic\n\n"
        "The same flights as a function of the tracking gain: the derivative of the mean "
        "squared range error of 64 dispersed flights, through the whole batched campaign "
        "(`jax.jacfwd` of the flights' range errors, in one batched forward pass), against "
        "central differences of the campaign with the same draws (common random "
        "numbers).\n\n"
        "A bank reversal is a discrete event: where a change of gain moves a flight's "
        "reversal to another guidance cycle, that flight's end jumps, and no derivative "
        "sees the jump. Such flights are found from their bank histories at the three gains "
        "and left out of the comparison. At this step none of the 64 moves; at a step "
        "of 1e-3 two do, and the campaign's central difference then has the wrong sign "
        "(-4.3e4 m^2); at 1e-2, 13 do. "
        "In a campaign of a thousand flights some move within any step."
    ),
    nbf.v4.new_code_cell(
        "draws = dispersions.draw(jax.random.key(1), np.arange(64))\n\n\n"
        "@jax.jit\n"
        "def flights(gain):\n"
        "    law = eqx.tree_at(lambda g: g.gain, ref.guidance, gain)\n\n"
        "    def one(d):\n"
        "        planet, vehicle, e, _ = dispersions.apply((earth, capsule, entry, None), d)\n"
        "        f = ref.fly(planet, vehicle, e, guidance=law)\n"
        "        return f.range_error, jnp.sign(f.bank)\n\n"
        "    return jax.vmap(one)(draws)\n\n\n"
        "gain, h = jnp.asarray(4.0), 1e-4\n"
        "errors, signs = flights(gain)\n"
        "derivative = jax.jit(jax.jacfwd(lambda g: flights(g)[0]))(gain)  # per flight [m]\n"
        "(hi, s_hi), (lo, s_lo) = flights(gain + h), flights(gain - h)\n"
        "same = lambda a, b: np.all((np.asarray(a) == np.asarray(b)) | np.isnan(a), axis=1)\n"
        "smooth = same(signs, s_hi) & same(signs, s_lo)  # no reversal moved\n"
        "grad = np.mean(2 * errors[smooth] * derivative[smooth])\n"
        "central = np.mean((hi[smooth] ** 2 - lo[smooth] ** 2) / (2 * h))\n"
        'print(f"{int((~smooth).sum())} of 64 flights move a reversal within +-{h:g}")\n'
        'print(f"over the other {int(smooth.sum())}: d(mean squared range error)/d(gain) = "\n'
        '      f"{grad:.6e} m^2 (forward mode), {central:.6e} m^2 (central difference)")'
    ),
    nbf.v4.new_markdown_cell(
        "## 3. Aerocapture at Mars: the predictor-corrector\n\n"
        "A lifting aeroshell (m / (C_D A) = 130 kg/m^2, L/D 0.25) enters Mars at 5.6 km/s, "
        "-9.4 deg, and must leave on an orbit of 2,000 km apoapsis. "
        "`ApoapsisTargeting` predicts the exit orbit from the navigated state at a constant "
        "bank with its onboard model, and corrects the bank to null the predicted miss, "
        "every guidance cycle; it scales its model by the sensed drag and lift and remembers "
        "the drag ratio as a density profile. The campaign's outputs add the two burns from "
        "the exit orbit to the 250 km x 2,000 km target orbit (`je.capture_burns`). "
        "Dispersions (1 sigma): entry flight-path angle 0.067 deg, speed 3 m/s, C_L 3.3 %, "
        "C_D 1.7 %, and a 10 % density profile correlated over 10 km."
    ),
    nbf.v4.new_code_cell(
        "mars = je.planets.MARS\n"
        "aeroshell = je.Vehicle.from_ballistic_coefficient(\n"
        "    130.0, je.aero.Constant(0.25 * 1.5, 1.5), nose_radius=1.0)\n"
        "arrival = je.EntryState3D.from_degrees(125e3, 5600.0, -9.4, 0.0, 0.0, 80.0)\n"
        "law = ApoapsisTargeting(mars, aeroshell, 2000e3, exit_altitude=125e3, step=6.0)\n"
        "capture = je.monte_carlo(\n"
        "    mars, aeroshell, arrival, jax.random.key(2026), guidance=law,\n"
        "    flight=dict(final_speed=None, cycle=2.0, substeps=1, max_time=700.0),\n"
        "    dispersions={\n"
        '        "entry.flight_path_angle": Normal(np.deg2rad(0.067)),\n'
        '        "entry.speed": Normal(3.0),\n'
        '        "vehicle.aero.lift": Normal(0.033, relative=True),\n'
        '        "vehicle.aero.drag": Normal(0.017, relative=True),\n'
        '        "planet.atmosphere": DensityProfile(0.10, 10e3, np.linspace(0, 130e3, 27)),\n'
        "    },\n"
        '    outputs=["exit_apoapsis_altitude", "delta_v", "heat_load"],\n'
        "    capture_orbit=(250e3, 2000e3), n=200, batch_size=100,\n"
        ")\n"
        "apo_error = (capture.values[:, 0] - 2000e3) / 1e3\n"
        'print(f"{int(capture.ok.sum())}/200 captured; apoapsis within 10 km: "\n'
        '      f"{np.mean(np.abs(apo_error) <= 10.0):.1%}, worst "\n'
        '      f"{np.nanmax(np.abs(apo_error)):.2f} km")\n'
        'est, lo, hi = capture.interval("delta_v", "mean")\n'
        'print(f"delta-v mean {est:.2f} m/s (95 % interval [{lo:.2f}, {hi:.2f}]), p99 "\n'
        '      f"{capture.percentiles[99.0][1]:.2f} m/s")\n'
        'fig = jp.monte_carlo_hist(capture, outputs=["exit_apoapsis_altitude", "delta_v"],\n'
        "                          planet=mars)\n"
        'print(f"notebook ran in {time.perf_counter() - t_start:.0f} s")'
    ),
    nbf.v4.new_markdown_cell(
        "The same campaigns run from the command line: `jaxentry montecarlo --model 3dof "
        "--guidance tracking|open-loop|aerocapture ...` (with `--footprint`), or from a "
        "TOML file with `--config`; the *Guidance* page of the docs has the laws, their "
        "checks and the benchmark of the 2,000-run aerocapture campaign."
    ),
]

nb = nbf.v4.new_notebook(cells=cells)
nb.metadata["kernelspec"] = {"display_name": "Python 3", "language": "python", "name": "python3"}
nbf.write(nb, Path(__file__).resolve().parent / "06_guided_monte_carlo.ipynb")
