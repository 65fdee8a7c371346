"""Gradients of the state at an altitude: forward and reverse mode vs central differences."""

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxentry as je

ALTS = jnp.array([250e3, 200e3, 180e3])


def _case3_output(params, adjoint=None):
    """Speed and angle at the altitudes as a function of (gamma_e, v_e, c1, c2)."""
    gamma, speed, c1, c2 = params
    planet, vehicle, entry, _ = je.paper.case(3)
    poly = vehicle.aero.lift_model
    lift = poly.lift.at[1, 0].set(c1).at[2, 0].set(c2)
    vehicle = je.Vehicle(
        vehicle.area_over_mass,
        je.aero.ParabolicPolar(
            je.aero.Polynomial(
                lift, density_scale=poly.density_scale, speed_scale=poly.speed_scale
            ),
            vehicle.aero.cd0,
            vehicle.aero.k,
        ),
    )
    entry = je.EntryState(entry.altitude, speed, gamma)
    tr = je.solve_exact(
        planet, vehicle, entry, altitudes=ALTS, adjoint=adjoint, rtol=1e-12, atol=1e-14
    )
    return jnp.concatenate([tr.speed / 3e4, tr.flight_path_angle, tr.time / 100])


P0 = jnp.array([np.deg2rad(-5.0), 30e3, 1.29653e-3, -8.4049e-7])
STEPS = jnp.array([1e-5, 1.0, 1e-5, 1e-8])


def _central_differences():
    cols = []
    for i in range(4):
        e = jnp.zeros(4).at[i].set(STEPS[i])
        cols.append((_case3_output(P0 + e) - _case3_output(P0 - e)) / (2 * STEPS[i]))
    return jnp.stack(cols, axis=1)


@pytest.fixture(scope="module")
def fd():
    return np.asarray(_central_differences())


def _compare(jac, fd):
    # 1e-5 relative per entry, against the scale of each column
    scale = np.maximum(np.abs(fd), 1e-3 * np.abs(fd).max(axis=0, keepdims=True))
    assert np.all(np.abs(jac - fd) / scale < 1e-5), np.max(np.abs(jac - fd) / scale)


def test_reverse_mode_matches_finite_differences(fd):
    jac = np.asarray(jax.jacrev(_case3_output)(P0))
    _compare(jac, fd)


@pytest.mark.slow
def test_forward_mode_matches_finite_differences(fd):
    jac = np.asarray(jax.jacfwd(lambda p: _case3_output(p, diffrax.ForwardMode()))(P0))
    _compare(jac, fd)
