"""The series solution: the paper's terms, convergence with order and eps, batching, gradients.

Reference ("exact solve of the same equations"): scipy DOP853 at rtol 1e-13 of the
log-density equations written again here in numpy -- (7a), (7b) for "reduced", (4a), (4b)
for "full" -- with only the aero coefficients taken from jaxentry. It is checked against
``solve_exact`` (time form, diffrax) below.

Accuracy floor of the comparison (series quadrature ~1e-15 relative, DOP853 at rtol 1e-13):
1e-6 ft/s in speed and 1e-9 deg in angle; monotonic decrease is asserted above it.
"""

from __future__ import annotations

import functools

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import jaxentry
from jaxentry import EntryProblem, EntryState, Status, paper
from jaxentry.aero import Constant
from jaxentry.atmosphere import Exponential, Tabulated

SPEED_FLOOR = 1e-6  # ft/s
ANGLE_FLOOR = 1e-9  # deg


@functools.cache
def _coefficients_fn():
    return jax.jit(lambda p, v, rho, r: p.coefficients(v, rho, r, 0.0, -0.1))


def reference(planet, vehicle, entry, altitudes, equations):
    """(v, cos theta, t, phi, w) at ``altitudes`` by DOP853 in s = log(rho/rho_e)."""
    p = EntryProblem(planet, vehicle, entry)
    eps, r_e, rho_e = float(p.eps), float(p.r_entry), float(p.rho_entry)
    coef = _coefficients_fn()
    s_out = (float(entry.altitude) - np.asarray(altitudes)) / float(planet.atmosphere.scale_height)

    def rhs(s, y):
        v, c = y[0], y[1]
        rho = rho_e * np.exp(s)
        r = r_e - eps * s
        cl, cd = (float(x) for x in coef(p, v, rho, r))
        one_r = 1.0 + r if equations == "full" else 1.0
        sn = np.sqrt(1.0 - c * c)
        return [
            eps * (2.0 / one_r**2 - cd * rho * v * v / sn) / (2.0 * v),
            eps * (0.5 * cl * rho - c / (v * v * one_r**2) + c / one_r),
            eps / (v * sn),
            eps * c / (sn * one_r),
            eps * np.sqrt(rho) * v * v / sn,
        ]

    y0 = [float(p.v_entry), float(np.cos(entry.flight_path_angle)), 0.0, 0.0, 0.0]
    sol = solve_ivp(
        rhs, (0.0, s_out[-1]), y0, method="DOP853", rtol=1e-13, atol=1e-15, t_eval=s_out
    )
    assert sol.success
    return sol.y.T


@functools.cache
def paper_case(n):
    return paper.case(n)


@functools.cache
def terms6(n, equations):
    planet, vehicle, entry, alts = paper_case(n)
    return jaxentry.series_terms(
        planet, vehicle, entry, altitudes=alts, order=6, equations=equations
    )


@functools.cache
def reference_case(n, equations):
    planet, vehicle, entry, alts = paper_case(n)
    return reference(planet, vehicle, entry, alts, equations)


# -- the paper's (19a)-(20b) ------------------------------------------------------------------
@pytest.mark.parametrize("n", paper.CASES)
def test_order_two_equals_paper_terms(n):
    planet, vehicle, entry, alts = paper_case(n)
    general = jaxentry.series_terms(planet, vehicle, entry, altitudes=alts, order=2)
    printed = jaxentry.series_terms_paper(planet, vehicle, entry, altitudes=alts)
    t = np.asarray(general.terms)
    for got, want in [
        (t[1, :, 0], printed.f1),
        (t[1, :, 1], printed.h1),
        (t[2, :, 0], printed.f2),
        (t[2, :, 1], printed.h2),
    ]:
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12 * np.max(np.abs(want)))
    assert np.max(np.abs(printed.f2)) > 1.0  # the second-order terms are not trivially zero


def test_solve_series_is_the_partial_sum():
    planet, vehicle, entry, alts = paper_case(1)
    st = terms6(1, "reduced")
    vc = float(planet.circular_speed)
    for order in (2, 6):
        tr = jaxentry.solve_series(planet, vehicle, entry, altitudes=alts, order=order)
        y = np.asarray(st.partial_sum(order))
        np.testing.assert_allclose(np.asarray(tr.speed), y[:, 0] * vc, rtol=1e-13)
        np.testing.assert_allclose(
            np.cos(np.asarray(tr.flight_path_angle)), y[:, 1], rtol=1e-13, atol=1e-15
        )
        assert int(tr.status) == Status.REACHED and bool(np.all(tr.reached))


# -- the printed tables ----------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("n", paper.CASES)
def test_printed_series_speeds_within_035_percent(n):
    planet, vehicle, entry, alts = paper_case(n)
    tr = jaxentry.solve_series(planet, vehicle, entry, altitudes=alts, order=2)
    printed = paper.table(n).series_speed
    # (Table 2's second row, 29,843, is almost surely a misprint of 29,943; it still passes.)
    rel = np.abs(np.asarray(tr.speed) - printed) / printed
    assert np.max(rel) < 3.5e-3, rel


# -- convergence with order --------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("equations", ["reduced", "full"])
@pytest.mark.parametrize("n", paper.CASES)
def test_error_falls_with_order_at_every_altitude(n, equations):
    planet = paper_case(n)[0]
    vc = float(planet.circular_speed)
    st = terms6(n, equations)
    ref = reference_case(n, equations)
    dv, dth = [], []
    for order in range(1, 7):
        y = np.asarray(st.partial_sum(order))
        dv.append(np.abs(y[:, 0] - ref[:, 0]) * vc)
        dth.append(np.degrees(np.abs(np.arccos(y[:, 1]) - np.arccos(ref[:, 1]))))
    dv, dth = np.array(dv), np.array(dth)  # (order, altitude)
    for err, floor in ((dv, SPEED_FLOOR), (dth, ANGLE_FLOOR)):
        above = err[:-1] > floor
        assert np.all((err[1:] < err[:-1]) | ~above), err
    # and it is a real decrease: at the lowest row, order 6 beats order 1 at least 4-fold
    assert dv[-1, -1] < dv[0, -1] / 4 and dth[-1, -1] < dth[0, -1] / 4


@pytest.mark.slow
@pytest.mark.parametrize("equations", ["reduced", "full"])
def test_reference_is_the_exact_solver(equations):
    """The scipy log-density reference and solve_exact (time form) are the same system."""
    planet, vehicle, entry, alts = paper_case(3)
    tr = jaxentry.solve_exact(planet, vehicle, entry, altitudes=alts, equations=equations)
    ref = reference_case(3, equations)
    vc = float(planet.circular_speed)
    np.testing.assert_allclose(np.asarray(tr.speed), ref[:, 0] * vc, rtol=1e-8)
    np.testing.assert_allclose(np.cos(np.asarray(tr.flight_path_angle)), ref[:, 1], rtol=1e-8)
    np.testing.assert_allclose(
        np.asarray(tr.time)[1:], ref[1:, 2] * float(planet.time_scale), rtol=1e-7
    )


@pytest.mark.slow
def test_time_downrange_heat_come_out_of_the_expansion():
    """t, phi and w converge with order too (more slowly than v: they integrate 1/sin(theta))."""
    planet, vehicle, entry, alts = paper_case(1)
    ex = jaxentry.solve_exact(planet, vehicle, entry, altitudes=alts, equations="reduced")
    tr = jaxentry.solve_series(planet, vehicle, entry, altitudes=alts, order=6)
    st = terms6(1, "reduced")
    p = EntryProblem(planet, vehicle, entry)
    scales = {
        "time": float(p.time_scale),
        "downrange": float(p.length_scale),
        "heat_integral": float(np.sqrt(p.density_scale) * p.speed_scale**3 * p.time_scale),
    }
    for comp, (name, scale) in enumerate(scales.items(), start=2):
        want = np.asarray(getattr(ex, name))[1:]
        errs = np.array(
            [
                np.abs(np.asarray(st.partial_sum(k))[1:, comp] * scale - want) / want
                for k in range(1, 7)
            ]
        )
        assert np.all(errs[1:] < errs[:-1]), (name, errs)
        assert np.all(errs[-1][:3] < 2e-5), (name, errs[-1])
        np.testing.assert_allclose(
            np.asarray(getattr(tr, name))[1:],
            np.asarray(st.partial_sum(6))[1:, comp] * scale,
            rtol=1e-13,
        )


@pytest.mark.slow
def test_error_scales_as_eps_to_the_order_plus_one():
    """Holding rho/rho_e (s) fixed and rho_e fixed, vary eps = H/R: err_N ~ eps^(N+1)."""
    planet0, vehicle, entry, alts = paper_case(3)
    h_e = float(entry.altitude)
    H0 = float(planet0.atmosphere.scale_height)
    rho_e = float(planet0.atmosphere.density(h_e))
    s = (h_e - np.asarray(alts)) / H0
    factors = np.array([0.25, 0.35, 0.5, 0.7, 1.0])
    errs = []
    for f in factors:
        H = f * H0
        atm = Exponential(rho_e * np.exp(h_e / H), H)
        planet = eqx.tree_at(lambda p: p.atmosphere, planet0, atm)
        hk = h_e - H * s
        st = jaxentry.series_terms(planet, vehicle, entry, altitudes=hk, order=6)
        ref = reference(planet, vehicle, entry, hk, "reduced")
        errs.append([np.abs(np.asarray(st.partial_sum(k))[2] - ref[2])[:2] for k in range(1, 7)])
    errs = np.array(errs)  # (factor, order, component v/c) at s = 4.40 (Table 3, row 3)
    for k in range(6):
        for comp in range(2):
            slope = np.polyfit(np.log(factors), np.log(errs[:, k, comp]), 1)[0]
            assert abs(slope - (k + 2)) < 0.35, (k + 1, comp, slope)


# -- batching, jit, gradients -------------------------------------------------------------------
@pytest.mark.slow
def test_vmap_over_1000_entry_states_equals_single_evaluations():
    planet, vehicle, _, _ = paper_case(2)
    rng = np.random.default_rng(0)
    n = 1000
    angles = -np.deg2rad(rng.uniform(3.0, 8.0, n))
    speeds = rng.uniform(26_000.0, 34_000.0, n)
    angles[7] = 0.1  # ascending: invalid
    speeds[11] = -5.0  # invalid
    alts = np.array([300_000.0, 250_000.0, 220_000.0, 200_000.0])

    def one(speed, angle):
        return jaxentry.solve_series(
            planet, vehicle, EntryState(300_000.0, speed, angle), altitudes=alts, order=1
        )

    batch = jax.jit(jax.vmap(one))(jnp.asarray(speeds), jnp.asarray(angles))
    status = np.asarray(batch.status)
    assert status[7] == Status.INVALID_INPUT and status[11] == Status.INVALID_INPUT
    assert np.all(np.isnan(np.asarray(batch.speed)[[7, 11]]))
    # shallow entries of this lifting vehicle pull up: the series flags them, others unaffected
    assert np.sum(status == Status.SERIES_INVALID) > 10 and np.sum(status == Status.REACHED) > 500
    single = jax.jit(one)
    for i in range(n):
        tr = single(speeds[i], angles[i])
        assert int(tr.status) == status[i]
        for name in ("speed", "flight_path_angle", "time"):
            np.testing.assert_allclose(
                np.asarray(getattr(batch, name)[i]), np.asarray(getattr(tr, name)), rtol=1e-13
            )


@pytest.mark.slow
def test_vmap_over_vehicles_and_jit():
    planet, vehicle, entry, alts = paper_case(3)
    k = jnp.array([0.5, 0.6, 0.7])
    am = jnp.array([0.4, 0.5, 0.6])

    def run(k, am):
        v = eqx.tree_at(lambda x: (x.aero.k, x.area_over_mass), vehicle, (k, am))
        return jaxentry.solve_series(planet, v, entry, altitudes=alts).speed

    batch = jax.vmap(run)(k, am)
    for i in range(3):
        v = eqx.tree_at(lambda x: (x.aero.k, x.area_over_mass), vehicle, (k[i], am[i]))
        want = jaxentry.solve_series(planet, v, entry, altitudes=alts).speed
        np.testing.assert_allclose(np.asarray(batch[i]), np.asarray(want), rtol=1e-13)
    assert len(set(np.round(np.asarray(batch[:, -1]), 3))) == 3  # the vehicles differ


def _outputs(planet, vehicle, entry, alts, order):
    tr = jaxentry.solve_series(planet, vehicle, entry, altitudes=alts, order=order)
    return jnp.concatenate([tr.speed, tr.flight_path_angle, tr.time])


@pytest.mark.slow
@pytest.mark.parametrize(("mode", "order", "n"), [("fwd", 2, 4), ("rev", 4, 1)])
def test_gradients_match_central_differences(mode, order, n):
    """Entry values and aero parameters; order 4 takes the Picard-loop path."""
    planet, vehicle, entry, alts = paper_case(n)
    alts = alts[1:3]  # below the entry altitude, which is perturbed
    lifting = n == 4
    x0 = [float(entry.speed), float(entry.flight_path_angle), float(entry.altitude)]
    x0 += [float(vehicle.area_over_mass)]
    if lifting:
        x0 += [float(vehicle.aero.lift_model.lift[1, 0]), float(vehicle.aero.lift_model.lift[0, 2])]
        x0 += [float(vehicle.aero.cd0)]
    else:
        x0 += [float(vehicle.aero.drag)]
    x0 = jnp.array(x0)

    def f(x):
        e = EntryState(x[2], x[0], x[1])
        if lifting:
            lift = vehicle.aero.lift_model.lift.at[1, 0].set(x[4]).at[0, 2].set(x[5])
            v = eqx.tree_at(
                lambda u: (u.area_over_mass, u.aero.lift_model.lift, u.aero.cd0),
                vehicle,
                (x[3], lift, x[6]),
            )
        else:
            v = eqx.tree_at(lambda u: (u.area_over_mass, u.aero.drag), vehicle, (x[3], x[4]))
        return _outputs(planet, v, e, alts, order)

    jac = np.asarray((jax.jacfwd if mode == "fwd" else jax.jacrev)(f)(x0))
    fd = np.zeros_like(jac)
    for i in range(x0.size):
        h = 1e-5 * max(abs(float(x0[i])), 1e-3)
        fd[:, i] = (np.asarray(f(x0.at[i].add(h))) - np.asarray(f(x0.at[i].add(-h)))) / (2 * h)
    scale = np.max(np.abs(fd), axis=1, keepdims=True)  # per output: relative to its largest
    np.testing.assert_allclose(jac / scale, fd / scale, rtol=0, atol=1e-6)
    assert np.all(np.abs(fd[:, 4]) > 0)  # the aero parameter matters


# -- validity ----------------------------------------------------------------------------------
def test_skip_gives_series_invalid_and_diagnostics():
    planet = paper_case(1)[0]
    vehicle = jaxentry.Vehicle(1.0, Constant(0.6, 0.4))
    entry = EntryState.from_degrees(300_000.0, 30_000.0, -1.0)  # shallow and lifting: skips
    alts = np.linspace(300_000.0, 200_000.0, 11)
    tr = jaxentry.solve_series(planet, vehicle, entry, altitudes=alts, order=2)
    assert int(tr.status) == Status.SERIES_INVALID
    reached = np.asarray(tr.reached)
    assert reached[0] and not reached[-1]
    k = int(np.argmin(reached))
    assert np.all(~reached[k:]) and np.all(np.isnan(np.asarray(tr.speed)[k:]))
    assert np.all(np.isfinite(np.asarray(tr.speed)[:k]))
    d = tr.diagnostics
    assert np.asarray(d.sin_theta)[k] < 1e-2 and not np.asarray(d.valid)[k]
    assert float(tr.final_altitude) == alts[k - 1]


def test_eps_rho_flag_and_truncation_estimate():
    planet, vehicle, entry, alts = paper_case(1)
    tr = jaxentry.solve_series(planet, vehicle, entry, altitudes=alts, order=3, max_eps_rho=0.01)
    d = tr.diagnostics
    eps_rho = np.asarray(d.eps_rho)
    assert int(tr.status) == Status.REACHED  # the eps*rho flag does not end the solution
    np.testing.assert_array_equal(np.asarray(d.valid), eps_rho <= 0.01)
    assert eps_rho[-1] > 0.01 > eps_rho[0]
    # the last term estimates the error: within a factor 3 of the true error of order 2
    st = terms6(1, "reduced")
    ref = reference_case(1, "reduced")
    vc = float(planet.circular_speed)
    err2 = np.abs(np.asarray(st.partial_sum(2))[1:, 0] - ref[1:, 0]) * vc
    est = np.asarray(d.speed_truncation)[1:]
    assert np.all((est > err2 / 3) & (est < 3 * err2)), (est, err2)
    assert np.all(np.asarray(d.angle_truncation)[1:] > 0)


def test_bad_input_raises():
    planet, vehicle, entry, alts = paper_case(1)
    up = EntryState.from_degrees(300_000.0, 30_000.0, 2.0)
    with pytest.raises(ValueError, match="descending entry"):
        jaxentry.solve_series(planet, vehicle, up, altitudes=alts)
    with pytest.raises(ValueError, match="descending entry"):
        jaxentry.solve_series(planet, vehicle, EntryState(3e5, 3e4, 0.0), altitudes=alts)
    with pytest.raises(ValueError, match="order"):
        jaxentry.solve_series(planet, vehicle, entry, altitudes=alts, order=0)
    with pytest.raises(ValueError, match="strictly descending"):
        jaxentry.solve_series(planet, vehicle, entry, altitudes=alts[::-1])
    with pytest.raises(ValueError, match="at most the entry altitude"):
        jaxentry.solve_series(planet, vehicle, entry, altitudes=[3.1e5, 2e5])
    with pytest.raises(ValueError, match="equations"):
        jaxentry.solve_series(planet, vehicle, entry, altitudes=alts, equations="exact")
    with pytest.raises(ValueError, match="entry.speed"):
        jaxentry.solve_series(planet, vehicle, EntryState(3e5, -1.0, -0.1), altitudes=alts)
    tab = Tabulated(
        np.array([0.0, 1e5, 2e5, 4e5]), 2.377e-3 * np.exp(-np.array([0, 1e5, 2e5, 4e5]) / 24e3)
    )
    with pytest.raises(ValueError, match="Exponential"):
        jaxentry.solve_series(
            eqx.tree_at(lambda p: p.atmosphere, planet, tab), vehicle, entry, altitudes=alts
        )


# -- several orders from one expansion -------------------------------------------------------
@pytest.mark.parametrize(
    "vehicle, entry, alts",
    [  # Table 4 (C_L a polynomial in density and speed); a shallow lifting entry that skips
        (paper.case(4)[1], paper.ENTRY, paper.case(4)[3]),
        pytest.param(
            jaxentry.Vehicle(1.0, Constant(0.6, 0.4)),
            EntryState.from_degrees(300e3, 30e3, -1.0),
            np.linspace(300e3, 200e3, 11),
            marks=pytest.mark.slow,
        ),
    ],
    ids=["case4", "skip"],
)
def test_orders_from_one_expansion_equal_each_order_solved_alone(vehicle, entry, alts):
    # in the skip, the status and the point where the outputs stop are per order
    planet = paper_case(1)[0]
    orders = (3, 1, 6, 2)
    together = jaxentry.solve_series_orders(planet, vehicle, entry, altitudes=alts, orders=orders)
    assert len(together) == len(orders)
    statuses = set()
    for k, tr in zip(orders, together, strict=True):
        alone = jaxentry.solve_series(planet, vehicle, entry, altitudes=alts, order=k, nodes=48)
        assert int(tr.status) == int(alone.status)
        np.testing.assert_array_equal(np.asarray(tr.reached), np.asarray(alone.reached))
        for name in ("speed", "flight_path_angle", "time", "downrange", "heat_integral"):
            a, b = np.asarray(getattr(tr, name)), np.asarray(getattr(alone, name))
            np.testing.assert_allclose(a, b, rtol=1e-12, atol=0, err_msg=f"{name}, order {k}")
        np.testing.assert_allclose(
            np.asarray(tr.diagnostics.speed_truncation),
            np.asarray(alone.diagnostics.speed_truncation),
            rtol=1e-9,
            atol=1e-9,
        )
        statuses.add(int(tr.status))
    if entry is paper.ENTRY:
        assert statuses == {Status.REACHED}
    else:
        assert Status.SERIES_INVALID in statuses


@pytest.mark.parametrize("orders", [(), (0, 2), (2, 2.5), (True,), 3])
def test_orders_are_checked(orders):
    planet, vehicle, entry, alts = paper.case(1)
    with pytest.raises(ValueError, match="orders"):
        jaxentry.solve_series_orders(planet, vehicle, entry, altitudes=alts, orders=orders)
