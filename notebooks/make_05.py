"""Writes notebooks/05_three_dof.ipynb without outputs: python notebooks/make_05.py

Then ``python notebooks/refresh.py 05`` executes it and stores its outputs, and
``ruff format notebooks/05_three_dof.ipynb`` formats its cells (the CI's format check).
"""

from pathlib import Path

import nbformat as nbf

cells = [
    nbf.v4.new_markdown_cell(
        "# A Mars entry in 3-DOF: the rotating planet, bank reversals, a landing footprint\n\n"
        "The paper's model is planar. Here a lifting capsule enters Mars (rotating, with J2) "
        "from a hyperbolic approach, flies a bank program with reversals, and a Monte Carlo "
        "of its entry state and bank program gives the footprint at parachute altitude, "
        "10 km. Every number below comes from one compiled, batched solve; the equations "
        "and their checks are on the docs site's *3-DOF entry* page."
    ),
    nbf.v4.new_code_cell(
        "import time\n\n"
        "import jax\n"
        "import jax.numpy as jnp\n"
        "import matplotlib.pyplot as plt\n"
        "import numpy as np\n\n"
        "import jaxentry as je\n"
        "import jaxentry.plot as jp\n"
        "from jaxentry.programs import ConstantSchedule, Reversals\n\n"
        "t_start = time.perf_counter()\n"
        "mars = je.planets.MARS  # rotation 7.088e-5 rad/s, J2 1.96e-3\n"
        "# a capsule of L/D 0.24 and ballistic coefficient 120 kg/m^2\n"
        "vehicle = je.Vehicle(aero=je.aero.Constant(0.24, 1.45), area_over_mass=1 / 120.0,\n"
        "                     nose_radius=0.6)\n"
        "# the approach: v_inf 2.9 km/s, vacuum periapsis 20 km, 125 km interface at 18.5 N,\n"
        "# heading 80 deg (inertial; the entry state is planet-relative)\n"
        "entry = je.EntryState3D.from_hyperbolic(\n"
        "    mars, 2_900.0, 20e3, 125e3, latitude=np.deg2rad(18.5), heading=np.deg2rad(80.0)\n"
        ")\n"
        'print(f"interface: {float(entry.speed):.1f} m/s at "\n'
        '      f"{float(entry.flight_path_angle_deg):.2f} deg, heading "\n'
        '      f"{np.rad2deg(float(entry.heading)):.2f} deg (planet-relative)")'
    ),
    nbf.v4.new_markdown_cell(
        "## Three bank programs, one compiled solve\n\n"
        "A bank of 60 deg to the right, reversed to the left at the switch times (smoothed "
        "over 2 s, so that the flight is differentiable in them). Programs with the same "
        "structure batch: `jax.vmap` over the switch times flies no reversal (a switch after "
        "the flight ends), one, and two."
    ),
    nbf.v4.new_code_cell(
        "switches = jnp.array([[1e4, 2e4], [90.0, 2e4], [70.0, 140.0]])  # [s]\n"
        'labels = ["no reversal", "one reversal (90 s)", "two reversals (70 s, 140 s)"]\n\n\n'
        "def fly(s):\n"
        "    bank = Reversals(ConstantSchedule(np.deg2rad(60.0)), s, width=2.0)\n"
        "    return je.solve_exact(mars, vehicle, entry, bank=bank, dense=200,\n"
        "                          floor_altitude=10e3)\n\n\n"
        "traj = jax.vmap(fly)(switches)\n"
        "for k, lab in enumerate(labels):\n"
        '    print(f"{lab:28s} crossrange at 10 km "\n'
        '          f"{float(traj.final_crossrange[k]) / 1e3:7.1f} km, "\n'
        '          f"downrange {float(traj.final_downrange[k]) / 1e3:6.1f} km, "\n'
        '          f"{je.Status(int(traj.status[k])).name}")'
    ),
    nbf.v4.new_code_cell(
        "fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))\n"
        "for k, lab in enumerate(labels):\n"
        "    a.plot(traj.longitude_deg[k], traj.latitude_deg[k], label=lab)\n"
        "    b.plot(traj.speed[k] / 1e3, traj.altitude[k] / 1e3, label=lab)\n"
        'a.set_xlabel("longitude [deg]")\n'
        'a.set_ylabel("latitude [deg]")\n'
        'a.set_title("ground tracks (the entry great circle heads 80 deg)")\n'
        'b.set_xlabel("planet-relative speed [km/s]")\n'
        'b.set_ylabel("altitude [km]")\n'
        'b.set_title("altitude against speed")\n'
        "a.legend(fontsize=8)  # the reversals move the lift's side, hardly the descent\n"
        "fig.tight_layout()"
    ),
    nbf.v4.new_markdown_cell(
        "## What the rotation does\n\n"
        "The same entry over a still Mars (rotation rate set to 0, J2 kept), one reversal: "
        "the planet turning beneath the vehicle shifts where it arrives."
    ),
    nbf.v4.new_code_cell(
        "import equinox as eqx\n\n"
        "still = eqx.tree_at(lambda p: p.rotation_rate, mars, jnp.asarray(0.0))\n"
        "bank = Reversals(ConstantSchedule(np.deg2rad(60.0)), jnp.array([90.0, 2e4]), width=2.0)\n"
        'for name, pl in (("rotating", mars), ("still", still)):\n'
        "    m = je.metrics(pl, vehicle, entry, bank=bank, floor_altitude=10e3)\n"
        '    print(f"{name:9s} final latitude {np.rad2deg(float(m.final_latitude)):.3f} deg, "\n'
        '          f"longitude {np.rad2deg(float(m.final_longitude)):.3f} deg, "\n'
        '          f"crossrange {float(m.crossrange) / 1e3:.1f} km, peak heat rate "\n'
        '          f"{float(m.peak_heat_rate) / 1e4:.1f} W/cm^2")'
    ),
    nbf.v4.new_markdown_cell(
        "## The footprint: a Monte Carlo of the entry state and the bank program\n\n"
        "Dispersions (1 sigma) of the entry flight-path angle (0.1 deg), heading (0.05 deg), "
        "speed (2 m/s), the bank magnitude (3 deg) and the reversal time (3 s); 300 samples, "
        "each an exact 3-DOF solve to 10 km, the dashed ellipses the samples' own covariance."
    ),
    nbf.v4.new_code_cell(
        'names = ["entry.flight_path_angle", "entry.heading", "entry.speed",\n'
        '         "bank.magnitude.value", "bank.switches[0]"]\n'
        "std = [np.deg2rad(0.1), np.deg2rad(0.05), 2.0, np.deg2rad(3.0), 3.0]\n"
        "mc = je.monte_carlo(\n"
        "    mars, vehicle, entry, jax.random.key(0), bank=bank, parameters=names,\n"
        '    outputs=["final_longitude", "final_latitude", "crossrange",\n'
        '             "peak_heat_rate"],\n'
        "    std=std, n=300, floor_altitude=10e3,\n"
        ")\n"
        'print(f"{int(mc.ok.sum())} of {len(mc.ok)} samples ended normally")\n'
        "# shown in degrees, km and W/cm^2 (the results are in radians and SI)\n"
        'scale = {"final_longitude": (np.rad2deg(1.0), "deg"),\n'
        '         "final_latitude": (np.rad2deg(1.0), "deg"), "crossrange": (1e-3, "km"),\n'
        '         "peak_heat_rate": (1e-4, "W/cm^2")}\n'
        "for row in mc.rows():\n"
        '    k, unit = scale[row["output"]]\n'
        "    print(f\"{row['output']:16s} mean {k * row['mean']:9.3f} {unit:6s} \"\n"
        "          f\"std {k * row['std']:.3f} {unit}\")\n"
        'fig = jp.monte_carlo_scatter(mc, "final_longitude", "final_latitude", planet=mars)\n'
        'print(f"notebook ran in {time.perf_counter() - t_start:.0f} s")'
    ),
]

nb = nbf.v4.new_notebook(cells=cells)
nb.metadata["kernelspec"] = {"display_name": "Python 3", "language": "python", "name": "python3"}
nbf.write(nb, Path(__file__).resolve().parent / "05_three_dof.ipynb")
