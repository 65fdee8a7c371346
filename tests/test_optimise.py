"""optimise_program: a one-parameter optimum checked by a brute-force scan and stationarity,
and a constrained one that must sit on its (independently located) active constraint."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from constant_lift_scan import scan_constant_lift

import jaxentry as je
from jaxentry.aero import ParabolicPolar
from jaxentry.programs import ConstantSchedule, LiftProgram

FLOOR = 100_000.0


def _vehicle(cl):
    return je.Vehicle(1.0, ParabolicPolar(LiftProgram(ConstantSchedule(cl)), 0.4, 0.6))


@pytest.fixture(scope="module")
def scan():
    """Peak load and final speed on a grid of constant C_L (C_D = 0.4 + 0.6 C_L^2)."""
    grid = np.linspace(0.3, 0.9, 61)
    planet, entry, peak, vfin = scan_constant_lift(_vehicle, grid, FLOOR)
    return planet, entry, grid, peak, vfin


@pytest.mark.slow
def test_unconstrained_optimum_matches_brute_force_scan(scan):
    planet, entry, grid, peak, _ = scan
    res = je.optimise_program(planet, _vehicle(0.1), entry, floor_altitude=FLOOR)
    cl = float(res.parameters)
    # brute force: the grid minimum, refined by the parabola through its neighbours
    i = int(np.argmin(peak))
    assert 0 < i < len(grid) - 1  # an interior minimum
    a, b, _ = np.polyfit(grid[i - 1 : i + 2], peak[i - 1 : i + 2], 2)
    cl_scan = -b / (2 * a)
    assert cl == pytest.approx(cl_scan, abs=2e-3)  # grid spacing 0.01
    assert res.objective <= peak.min() + 1e-9
    assert res.converged and res.feasible and res.gradient_norm < 1e-6


@pytest.mark.slow
def test_constrained_optimum_sits_on_the_active_constraint(scan):
    planet, entry, grid, peak, vfin = scan
    lo = grid <= 0.6
    assert np.all(np.diff(vfin[lo]) > 0)  # final speed at the floor grows with C_L up to 0.6
    # require final speed <= its value at C_L = 0.45: then C_L <= 0.45, and peak load
    # falls with C_L there, so the optimum is C_L = 0.45 with the upper limit active
    limit = float(np.interp(0.45, grid, vfin))
    cons = je.final_speed_window(1000.0, limit)
    res = je.optimise_program(
        planet, _vehicle(0.1), entry, constraints=cons, floor_altitude=FLOOR, max_outer=12
    )
    assert float(res.parameters) == pytest.approx(0.45, abs=2e-3)
    low, high = res.constraints
    assert low["holds"] and high["holds"] and res.feasible
    assert high["value"] == pytest.approx(limit, rel=1e-5)
    assert res.multipliers[0] == 0 and res.multipliers[1] > 0  # inactive / active
    # penalty method reaches the same point
    pen = je.optimise_program(
        planet, _vehicle(0.1), entry, constraints=cons, floor_altitude=FLOOR,
        method="penalty", penalty=1e3, max_outer=6,
    )  # fmt: skip
    assert float(pen.parameters) == pytest.approx(0.45, abs=5e-3)


def test_bad_arguments():
    planet, _, entry, _ = je.paper.case(2)
    with pytest.raises(ValueError, match="objective must be one of"):
        je.optimise_program(planet, _vehicle(0.1), entry, objective="comfort")
    with pytest.raises(ValueError, match="method"):
        je.optimise_program(planet, _vehicle(0.1), entry, method="sqp")
    with pytest.raises(ValueError, match="metric must be one of"):
        je.Constraint("x", "mass", 1.0)
    c = je.max_load_factor(5.0)
    assert c.metric == "peak_load_factor" and c.upper
    assert je.no_skip_out(1000.0, 1e5).limit == -1000.0
    assert je.max_heat_rate(1e3).metric == "peak_heat_rate"
    assert [k.metric for k in je.final_altitude_window(1.0, 2.0)] == ["final_altitude"] * 2


# -- the 3-DOF model: a bank program --------------------------------------------------------
ENTRY_3D = je.EntryState3D.from_degrees(120e3, 7500.0, -2.0, 0.0, 10.0, 90.0)
LIFTER = je.Vehicle(aero=je.aero.Constant(0.3, 1.0), area_over_mass=0.008)


@pytest.mark.slow
def test_maximum_crossrange_bank_matches_brute_force_scan():
    """Maximise the crossrange at a 30 km floor over a constant bank angle (rotating,
    oblate Earth): the optimum of a scan of the bank, refined by a parabola."""
    earth = je.planets.EARTH

    @jax.jit
    @jax.vmap
    def crossrange(sigma):
        m = je.metrics(earth, LIFTER, ENTRY_3D, bank=sigma, floor_altitude=30e3)
        return m.crossrange

    grid = jnp.deg2rad(jnp.linspace(20.0, 80.0, 61))
    cr = np.asarray(crossrange(grid))
    i = int(np.argmax(cr))
    assert 0 < i < len(grid) - 1  # an interior maximum
    a, b, _ = np.polyfit(np.asarray(grid[i - 1 : i + 2]), cr[i - 1 : i + 2], 2)
    sigma_scan = -b / (2 * a)
    res = je.optimise_program(
        earth, LIFTER, ENTRY_3D, bank=np.deg2rad(30.0), objective="crossrange", maximise=True,
        floor_altitude=30e3,
    )  # fmt: skip
    sigma = float(res.bank.value)
    assert sigma == pytest.approx(sigma_scan, abs=np.deg2rad(0.02))  # grid spacing 1 deg
    assert res.objective >= cr.max() - 1e-6 * abs(cr.max())
    assert res.converged, res.message
    assert res.vehicle is LIFTER  # the aerodynamics stay fixed with a bank program
    _, bank_x = res.parameters
    assert float(bank_x) == sigma


def test_lateral_metrics_and_bank_parameters_need_a_3dof_entry():
    planet, vehicle, entry, _ = je.paper.case(2)
    with pytest.raises(ValueError, match="3-DOF"):
        je.optimise_program(planet, vehicle, entry, objective="crossrange", maximise=True)
    with pytest.raises(ValueError, match="bank_parameters needs a bank"):
        je.optimise_program(planet, vehicle, entry, bank_parameters=lambda b: b.value)
    with pytest.raises(ValueError, match="nothing to optimise"):
        je.optimise_program(je.planets.EARTH, LIFTER, ENTRY_3D, bank=0.5,
                            bank_parameters=lambda b: ())  # fmt: skip
