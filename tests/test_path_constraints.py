"""Path constraints (a limit at sample times): the node values against the closed forms and
the solver's root-found peaks, the unreached nodes, the argument checks, and a constrained
optimum that must sit where the scanned peak load meets the limit."""

import jax.numpy as jnp
import numpy as np
import pytest
from constant_lift_scan import scan_constant_lift

import jaxentry as je
from jaxentry.aero import ParabolicPolar
from jaxentry.equations._problem import EntryProblem
from jaxentry.programs import ConstantSchedule, LiftProgram
from jaxentry.studies._path_constraints import path_quantity

FLOOR = 100_000.0
NODES = np.arange(0.0, 140.0, 0.5)  # the case-2 flights last ~120 s (they skip out)


def _vehicle(cl):
    return je.Vehicle(
        1.0, ParabolicPolar(LiftProgram(ConstantSchedule(cl)), 0.4, 0.6), nose_radius=1.0
    )


def test_node_values_match_the_closed_forms_and_the_peaks():
    planet, _, entry, _ = je.paper.case(2)
    vehicle = _vehicle(0.45)
    traj = je.solve_exact(planet, vehicle, entry, times=NODES, floor_altitude=FLOOR)
    m = je.metrics(planet, vehicle, entry, floor_altitude=FLOOR)
    problem = EntryProblem(planet, vehicle, entry)
    reached = np.asarray(traj.reached)
    assert reached[0] and not reached[-1]  # the flight ends inside the node range
    q = np.asarray(path_quantity(problem, traj, "heat_rate"))
    n = np.asarray(path_quantity(problem, traj, "load_factor"))
    p = np.asarray(path_quantity(problem, traj, "dynamic_pressure"))
    assert np.all(np.isfinite(q)) and np.all(np.isfinite(n))  # unreached: placeholders
    rho = np.asarray(planet.atmosphere.density(traj.altitude))[reached]
    speed = np.asarray(traj.speed)[reached]
    # Sutton-Graves k sqrt(rho / r_n) V^3 and 0.5 rho V^2, written out here
    k = float(planet.sutton_graves)
    np.testing.assert_allclose(q[reached], k * np.sqrt(rho / 1.0) * speed**3, rtol=1e-12)
    np.testing.assert_allclose(p[reached], 0.5 * rho * speed**2, rtol=1e-12)
    # C_D = 0.4 + 0.6 C_L^2 at C_L = 0.45; load = 0.5 rho V^2 (A/m) sqrt(CL^2+CD^2) / g0
    cl, cd = 0.45, 0.4 + 0.6 * 0.45**2
    load = 0.5 * rho * speed**2 * np.hypot(cl, cd) / float(planet.standard_gravity)
    np.testing.assert_allclose(n[reached], load, rtol=1e-12)
    # the nodes sample the flight: their maximum sits just below the root-found peak
    for nodes, peak in ((n, m.peak_load_factor), (q, m.peak_heat_rate)):
        top = nodes[reached].max()
        assert top <= float(peak) * (1 + 1e-9)
        assert top >= float(peak) * (1 - 1e-3)
    c = je.PathConstraint("n <= 4", "load_factor", 4.0, tuple(NODES))
    g = np.asarray(c.g(jnp.asarray(n), traj.reached))
    np.testing.assert_array_equal(g[~reached], -1.0)  # a node after the end holds
    np.testing.assert_allclose(g[reached], (n[reached] - 4.0) / 4.0)
    lower = je.PathConstraint("n >= 1", "load_factor", 1.0, tuple(NODES), upper=False)
    np.testing.assert_allclose(np.asarray(lower.g(n, traj.reached))[reached], 1.0 - n[reached])


def test_path_constraint_arguments():
    with pytest.raises(ValueError, match="quantity must be one of"):
        je.PathConstraint("x", "mach", 1.0, (0.0, 1.0))
    with pytest.raises(ValueError, match="limit of x must be finite"):
        je.PathConstraint("x", "heat_rate", np.inf, (0.0, 1.0))
    with pytest.raises(ValueError, match="times of x must be strictly increasing"):
        je.PathConstraint("x", "heat_rate", 1.0, (0.0, 2.0, 1.0))
    with pytest.raises(ValueError, match="times of x must be finite and >= 0"):
        je.PathConstraint("x", "heat_rate", 1.0, (-1.0, 2.0))
    with pytest.raises(ValueError, match="scale of x must be > 0"):
        je.PathConstraint("x", "heat_rate", 1.0, (1.0, 2.0), scale=0.0)
    c = je.heat_rate_path(70.0, np.arange(3.0))
    assert c.quantity == "heat_rate" and c.upper and c.times == (0.0, 1.0, 2.0)
    planet, _, entry, _ = je.paper.case(2)
    bare = je.Vehicle(1.0, ParabolicPolar(LiftProgram(ConstantSchedule(0.3)), 0.4, 0.6))
    with pytest.raises(ValueError, match="heat_rate path constraint needs"):
        je.optimise_program(planet, bare, entry, constraints=[c])
    with pytest.raises(TypeError, match="Constraint or PathConstraint"):
        je.optimise_program(planet, bare, entry, constraints=[("peak_load_factor", 5.0)])


@pytest.mark.slow
def test_load_limited_optimum_sits_where_the_scanned_peak_meets_the_limit():
    """Minimise the final (exit) speed with C_L constant: it falls with C_L, and the peak
    load rises as C_L falls, so a load limit L at the nodes puts the optimum where the
    nodes' maximum equals L -- located here by a scan and a root find of the peak."""
    grid = np.linspace(0.3, 0.6, 31)
    planet, entry, peak, vfin = scan_constant_lift(_vehicle, grid, FLOOR)
    assert np.all(np.diff(vfin) > 0) and np.all(np.diff(peak) < 0)
    limit = float(np.interp(0.4, grid, peak))  # the peak at C_L = 0.4
    cons = [je.PathConstraint("load <= limit", "load_factor", limit, tuple(NODES))]
    res = je.optimise_program(
        planet, _vehicle(0.5), entry, objective="final_speed", constraints=cons,
        floor_altitude=FLOOR, max_outer=12,
    )  # fmt: skip
    cl = float(res.parameters)
    # where the root-found peak equals the limit (the nodes sit within 0.5 s of it)
    lo, hi = 0.35, 0.45
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        p = float(je.metrics(planet, _vehicle(mid), entry, floor_altitude=FLOOR).peak_load_factor)
        lo, hi = (lo, mid) if p < limit else (mid, hi)
    assert cl == pytest.approx(0.5 * (lo + hi), abs=2e-3)
    (row,) = res.constraints
    assert res.feasible and row["holds"] and row["metric"] == "load_factor"
    assert row["value"] == pytest.approx(limit, rel=1e-5)  # active at its worst node
    assert res.multipliers.shape == (len(NODES),) and res.multipliers.max() > 0
    assert int(np.sum(res.multipliers > 0)) <= 3  # only the nodes around the peak bind
    # scipy's SLSQP on the same values and Jacobian: the same optimum
    sq = je.optimise_program(
        planet, _vehicle(0.5), entry, objective="final_speed", constraints=cons,
        floor_altitude=FLOOR, method="slsqp",
    )  # fmt: skip
    assert sq.converged and sq.feasible, sq.message
    assert float(sq.parameters) == pytest.approx(cl, abs=1e-6)
    assert sq.constraints[0]["value"] == pytest.approx(limit, rel=1e-8)
    assert sq.kkt_residual < 1e-6 and 0 < int(np.sum(sq.multipliers > 0)) <= 3


def test_slsqp_multipliers_solve_the_stationarity_of_the_active_rows():
    from jaxentry.studies._optimise_slsqp import multipliers_and_kkt

    # minimise -x - 2y subject to x <= 1, y <= 1 (both active), x + y <= 5 (inactive)
    df = np.array([-1.0, -2.0])
    dg = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    g = np.array([0.0, 0.0, -3.0])
    lam, kkt, gnorm = multipliers_and_kkt(df, dg, g, 1e-8)
    np.testing.assert_allclose(lam, [1.0, 2.0, 0.0], atol=1e-14)
    assert kkt < 1e-14 and gnorm < 1e-14
    # the wrong side: a multiplier would have to be negative, so stationarity fails
    lam, kkt, _ = multipliers_and_kkt(-df, dg, g, 1e-8)
    np.testing.assert_array_equal(lam, 0.0)
    assert kkt == pytest.approx(2.0)


def test_slsqp_stopped_on_an_infeasible_iterate_returns_the_best_feasible_one(monkeypatch):
    """At the iteration limit on a point that misses a constraint, the best feasible
    iterate is returned (and said so); a feasible last point, or a converged run, is kept."""
    import scipy.optimize

    from jaxentry.studies import _optimise_slsqp as module

    def evaluate(z):  # maximise x subject to x <= 1
        return np.array([z[0], z[0] - 1.0]), np.array([[1.0], [1.0]])

    def scripted(points, success):
        def minimize(fun, x0, jac, constraints, method, callback, options):
            for p in points:
                callback(np.array([p]))
            return scipy.optimize.OptimizeResult(
                x=np.array([points[-1]]), success=success, message="Iteration limit reached"
            )

        return minimize

    def run(points, success=False):
        monkeypatch.setattr(module.scipy.optimize, "minimize", scripted(points, success))
        return module.slsqp(evaluate, 1, 1, -1.0, 1.0, len(points), 1e-10, 1e-6)

    out = run([0.5, 0.9, 0.99, 1.2, 1.01])  # the last two miss x <= 1
    assert out.z[0] == 0.99 and out.y[0] == 0.99
    assert "best feasible one is returned (iteration 3 of 5)" in out.message
    assert out.history == [0.5, 0.9, 0.99, 1.2, 1.01]
    out = run([0.5, 0.9, 1.0 + 5e-7])  # within constraint_tol: kept
    assert out.z[0] == 1.0 + 5e-7 and "best feasible" not in out.message
    out = run([1.5, 1.2])  # nothing feasible: the last point, as scipy left it
    assert out.z[0] == 1.2 and "best feasible" not in out.message
    out = run([0.5, 1.2], success=True)  # scipy's own answer when it converged
    assert out.z[0] == 1.2
