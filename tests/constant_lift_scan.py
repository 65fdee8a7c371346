"""A brute-force scan for the optimiser tests: the peak load factor and the final speed of
paper case 2 on a grid of constant C_L, one jitted, vmapped metrics call."""

import jax
import jax.numpy as jnp
import numpy as np

import jaxentry as je


def scan_constant_lift(vehicle_of, grid, floor_altitude):
    """(planet, entry, peak load [g], final speed [ft/s]) of case 2 with
    ``vehicle_of(cl)`` at each C_L of ``grid``, flown to ``floor_altitude`` [ft]."""
    planet, _, entry, _ = je.paper.case(2)

    @jax.jit
    @jax.vmap
    def f(cl):
        m = je.metrics(planet, vehicle_of(cl), entry, floor_altitude=floor_altitude)
        return m.peak_load_factor, m.final_speed

    peak, vfin = f(jnp.asarray(grid))
    return planet, entry, np.asarray(peak), np.asarray(vfin)
