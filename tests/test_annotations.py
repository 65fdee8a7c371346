"""The annotations are checked: jaxtyping's import hook with beartype decorates every
function and dataclass of jaxentry, then representative calls of every public entry point
run (in a fresh interpreter, since the hook must be installed before the import). A call
whose argument or return value contradicts its annotation (type, dtype or shape) raises.

The pure-JAX entry points (the solves, the metrics, the guided flight) run under
``jax.eval_shape``: they are traced with their real arguments, so every annotation is
checked on arrays of the true shapes and dtypes, but nothing is compiled. The host-side
studies (sweep, corridor, sensitivities) run for real.
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest

pytest.importorskip("beartype")

SCRIPT = textwrap.dedent(
    """
    import jaxtyping
    with jaxtyping.install_import_hook("jaxentry", "beartype.beartype"):
        import jaxentry as je
    import jax
    import jax.numpy as jnp
    import numpy as np
    from jaxentry import paper

    planet, vehicle, entry, alts = paper.case(1)
    shape = jax.eval_shape  # traced with the real arguments, not compiled
    shape(lambda: je.solve_exact(planet, vehicle, entry, altitudes=alts,
                                 times=jnp.array([1.0, 2.0]), dense=3))
    shape(lambda: je.solve_series(planet, vehicle, entry, altitudes=alts))
    shape(lambda: je.series_terms(planet, vehicle, entry, altitudes=alts, order=3))
    shape(lambda: je.metrics(planet, vehicle, entry, limits=je.Limits(floor_altitude=1e3)))
    v = je.Vehicle(0.004, je.aero.Constant(0.3, 1.0), nose_radius=1.0)
    e = je.EntryState(120e3, 7500.0, np.deg2rad(-3.0))
    angles = jnp.deg2rad(jnp.linspace(-4.0, -2.0, 4))
    shape(jax.vmap(lambda g: je.metrics(je.planets.EARTH, v, je.EntryState(120e3, 7500.0, g))),
          angles)
    je.sweep(je.planets.EARTH, v, je.EntryState(120e3, 7500.0, angles), batch_size=4)
    je.corridor(je.planets.EARTH, v, 120e3, 11000.0, limit_value=10.0, tol_deg=1e-2,
                scan_points=3, bracket_deg=(-12.0, -1.0))
    je.sensitivities(je.planets.EARTH, v, e, parameters=["entry.speed"],
                     outputs=["peak_load_factor"])
    je.load_factor(je.planets.EARTH, v, 1e-4, 7000.0, 0.3, 1.0)
    e3 = je.EntryState3D.from_hyperbolic(je.planets.EARTH, 3000.0, 40e3, 120e3, latitude=0.3)
    je.EntryState3D.from_inertial(je.planets.EARTH, *e3.to_inertial(je.planets.EARTH, 10.0), 10.0)
    je.EntryState3D.from_b_plane(je.planets.MARS, np.array([-2500.0, 1200.0, -400.0]), 4.2e6,
                                 -1.5e6, 125e3, time=10.0)
    shape(lambda: je.solve_exact(je.planets.EARTH, v, e3, bank=0.5, times=jnp.array([1.0, 2.0]),
                                 altitudes=jnp.array([100e3])))
    shape(lambda: je.metrics(je.planets.EARTH, v, e3, bank=0.5, floor_altitude=40e3))
    n = jnp.linspace(0.0, 1.0, 5)
    law = je.guidance.ReferenceTracking(
        energy=-6e7 + 3e7 * n, u_ref=0.5 + 0 * n, drag_ref=10 * n, altitude_rate_ref=-50 + 0 * n,
        range_ref=1e6 * n, f1=-1e4 + 0 * n, f2=100 + 0 * n, f3=1e6 + 0 * n, gain=2.0)
    shape(lambda: je.fly_guided(je.planets.EARTH, v, e3, law, target=(0.1, 0.05),
                                final_speed=2000.0,
                                lateral=je.guidance.CrossrangeDeadband(1e3, 2.0),
                                bank_limits=je.guidance.BankLimits(0.2, 0.1), max_time=30.0))
    je.capture_burns(je.planets.MARS, 50e3, 2000e3, target_periapsis_altitude=250e3)
    from jaxentry import dispersions as dsp
    draws = dsp.Dispersions({"entry.speed": dsp.Normal(5.0),
                             "planet.atmosphere": dsp.DensityProfile(0.05, 1e4, [0.0, 1e5])}
                            ).draw(jax.random.key(0), np.arange(8))
    dsp.smooth_quantile(draws["entry.speed"], 0.9)
    dsp.tail_expectation(draws["entry.speed"], 0.1)
    dsp.bootstrap_interval(np.asarray(draws["entry.speed"]), "p90", resamples=200)
    je.radiative_heat_rate("earth", 0.5, jnp.array([3e-4]), jnp.array([11000.0]))
    je.stagnation_pressure(jnp.array([3e-4]), jnp.array([7000.0]))
    je.atmosphere.us76().mach(jnp.array([50e3]), jnp.array([3000.0]))
    je.keplerian_apsides(je.planets.EARTH, 120e3, 7500.0, -0.05)
    print("annotations held")
    # the checker is on: a string where an array is annotated is refused
    try:
        je.heat_rate(je.planets.EARTH, v, "dense", 7000.0)
    except Exception as err:  # beartype's violation (or jaxtyping's TypeCheckError)
        kind = type(err).__name__.lower()
        assert "violation" in kind or "check" in kind, err
        print("violation caught")
    """
)


@pytest.mark.extended
def test_public_entry_points_keep_their_annotations():
    out = subprocess.run(
        [sys.executable, "-c", SCRIPT], capture_output=True, text=True, timeout=1200
    )
    assert out.returncode == 0, out.stderr[-4000:]
    assert "annotations held" in out.stdout and "violation caught" in out.stdout
