"""Sensitivities (forward and reverse vs central differences), Monte Carlo vs linear covariance."""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxentry as je

# every test here compiles a Jacobian of metrics and solve_exact (the cheapest also needs
# the module's forward-mode one): none fits the quick subset
pytestmark = pytest.mark.slow

PARAMS = ["entry.speed", "entry.flight_path_angle", "planet.atmosphere.scale_height",
          "vehicle.aero.lift_model.lift[1,0]"]  # fmt: skip
OUTPUTS = ["peak_load_factor", "heat_load", "speed@200000", "angle@200000"]
FLOOR = 120_000.0


@pytest.fixture(scope="module")
def problem():
    planet, vehicle, entry, _ = je.paper.case(3)
    return planet, je.Vehicle(0.5, vehicle.aero, nose_radius=1.0), entry


@pytest.fixture(scope="module")
def forward(problem):
    return je.sensitivities(
        *problem, parameters=PARAMS, outputs=OUTPUTS, mode="forward", floor_altitude=FLOOR
    )


def _outputs_at(problem, x):
    p = je.set_parameters(problem, PARAMS, np.asarray(x))
    m = je.metrics(*p, floor_altitude=FLOOR)
    tr = je.solve_exact(*p, altitudes=np.array([200_000.0]))
    return np.array(
        [float(m.peak_load_factor), float(m.heat_load), float(tr.speed[0]),
         float(tr.flight_path_angle[0])]
    )  # fmt: skip


def test_forward_jacobian_matches_central_differences(problem, forward):
    x0 = forward.parameters
    steps = 1e-4 * np.abs(x0)  # relative steps; solver error (rtol 1e-10) / 1e-4 is 1e-6
    fd = np.empty_like(forward.jacobian)
    for j, h in enumerate(steps):
        e = np.zeros_like(x0)
        e[j] = h
        fd[:, j] = (_outputs_at(problem, x0 + e) - _outputs_at(problem, x0 - e)) / (2 * h)
    scale = np.max(np.abs(forward.jacobian * x0[None, :]), axis=1, keepdims=True)
    err = np.abs(forward.jacobian - fd) * np.abs(x0)[None, :] / scale
    assert np.max(err) < 1e-4, err
    np.testing.assert_allclose(forward.outputs, _outputs_at(problem, x0), rtol=1e-12)
    # elasticities are the normalised Jacobian
    np.testing.assert_allclose(
        forward.elasticity, forward.jacobian * x0[None, :] / forward.outputs[:, None]
    )
    rows = forward.rows()
    assert [r["output"] for r in rows] == OUTPUTS and set(PARAMS) <= set(rows[0])


def test_reverse_equals_forward(problem, forward):
    rev = je.sensitivities(
        *problem, parameters=PARAMS, outputs=["speed@200000", "angle@200000"], mode="reverse",
        floor_altitude=FLOOR,
    )  # fmt: skip
    np.testing.assert_allclose(rev.jacobian[0], forward.jacobian[2], rtol=1e-7)
    np.testing.assert_allclose(rev.jacobian[1], forward.jacobian[3], rtol=1e-7)


def test_linear_covariance_agrees_with_monte_carlo(problem, forward):
    """Small dispersions: the sample statistics must match N(y0, J S J^T) within sampling error.

    With N = 512 normal samples the sample std has relative standard error
    1/sqrt(2 (N - 1)) = 3.1 %, and the sample mean a standard error std/sqrt(N); we allow
    4 standard errors (fixed seed). Second-order (nonlinear) effects at these dispersions are
    below 1e-3 of the std, far inside the tolerance.
    """
    n = 512
    std = np.array([5.0, np.deg2rad(0.01), 100.0, 2e-5])
    lc = je.linear_covariance(forward, std=std)
    mc = je.monte_carlo(
        *problem, jax.random.key(42), parameters=PARAMS, outputs=OUTPUTS, n=n, std=std,
        floor_altitude=FLOOR,
    )  # fmt: skip
    assert mc.ok.all() and mc.values.shape == (n, 4) and mc.samples.shape == (n, 4)
    se_std = 1.0 / np.sqrt(2 * (n - 1))
    np.testing.assert_allclose(mc.std, lc.std, rtol=4 * se_std)
    assert np.all(np.abs(mc.mean - lc.mean) <= 4 * lc.std / np.sqrt(n))
    # the drawn inputs have the requested spread too
    np.testing.assert_allclose(mc.samples.std(axis=0, ddof=1), std, rtol=4 * se_std)
    assert mc.percentiles[5.0][0] < mc.percentiles[50.0][0] < mc.percentiles[95.0][0]
    assert len(mc.rows()) == 4


def test_bad_names_and_dispersions(problem, forward):
    with pytest.raises(ValueError, match="must look like"):
        je.sensitivities(*problem, parameters=["speed"], outputs=["heat_load"])
    with pytest.raises(ValueError, match="has no"):
        je.sensitivities(*problem, parameters=["entry.mass"], outputs=["heat_load"])
    with pytest.raises(ValueError, match="give an index"):
        je.sensitivities(*problem, parameters=["vehicle.aero.lift_model.lift"], outputs=["x"])
    with pytest.raises(ValueError, match="output 'peak_g'"):
        je.sensitivities(*problem, parameters=["entry.speed"], outputs=["peak_g"])
    with pytest.raises(ValueError, match="mode"):
        je.sensitivities(*problem, parameters=["entry.speed"], outputs=["heat_load"], mode="x")
    with pytest.raises(ValueError, match="exactly one of std"):
        je.linear_covariance(forward)
    with pytest.raises(ValueError, match="positive semi-definite"):
        je.linear_covariance(forward, covariance=-np.eye(4))


@pytest.mark.extended
def test_speed_at_altitude_uses_every_solver_option(problem):
    """``speed@H`` / ``angle@H`` are solved with all of the user's options, not just rtol/atol.

    Otherwise one Jacobian mixes two solver set-ups: the metrics with the user's and the
    ``@H`` outputs with the defaults.
    """
    kw = dict(equations="reduced", solver=diffrax.Dopri5(), rtol=1e-6, atol=1e-8, max_steps=512)
    names, alts = ["entry.speed", "entry.flight_path_angle"], np.array([200_000.0])
    sens = je.sensitivities(
        *problem, parameters=names, outputs=["speed@200000", "angle@200000", "final_speed"],
        floor_altitude=FLOOR, options=je.MetricsOptions(dtmax=0.5, **kw),
    )  # fmt: skip

    def at(x, **options):
        tr = je.solve_exact(*je.set_parameters(problem, names, x), altitudes=alts, **options)
        return jnp.stack([tr.speed[0], tr.flight_path_angle[0]])

    x0 = sens.parameters
    same = np.asarray(at(x0, dtmax=0.5, **kw))
    default = np.asarray(at(x0, rtol=kw["rtol"], atol=kw["atol"]))
    assert abs(same[0] - default[0]) > 0.1  # the set-ups differ measurably (reduced vs full)
    np.testing.assert_allclose(sens.outputs[:2], same, rtol=1e-12)
    jac = jax.jacfwd(lambda x: at(x, dtmax=0.5, adjoint=diffrax.ForwardMode(), **kw))(x0)
    np.testing.assert_allclose(sens.jacobian[:2], np.asarray(jac), rtol=1e-10)


@pytest.mark.extended
def test_declared_dispersions_by_rounds_equal_one_block(problem):
    """A campaign of declared dispersions (normal, truncated normal, relative uniform and
    a density profile) run by rounds until the heat load's mean is known to 0.25 % (95 %
    BCa interval): it stops at the first round that meets the target, and its samples and
    outputs are, bit for bit, the first ones of the same campaign run as one block. One
    sample's outputs equal a direct solve of the dispersed problem."""
    from jaxentry.dispersions import (  # noqa: PLC0415
        Convergence,
        DensityProfile,
        Dispersions,
        Normal,
        TruncatedNormal,
        Uniform,
    )

    disp = Dispersions(
        {
            "entry.speed": Normal(20.0),
            "entry.flight_path_angle": TruncatedNormal(2e-4, -6e-4, 6e-4),
            "vehicle.area_over_mass": Uniform(-0.03, 0.03, relative=True),
            "planet.atmosphere": DensityProfile(0.05, 60e3, np.linspace(0.0, 600e3, 11)),
        }
    )
    until = Convergence("heat_load", half_width=2.5e-3, batch=32, min_samples=32)
    kw = dict(outputs=["peak_load_factor", "heat_load"], dispersions=disp, floor_altitude=FLOOR)
    key = jax.random.key(7)
    rounds = je.monte_carlo(*problem, key, n=256, until=until, **kw)
    hist = np.array(rounds.convergence)
    half = 0.5 * (hist[:, 3] - hist[:, 2])
    assert rounds.converged and 2 <= len(hist) < 8
    assert np.all(half[:-1] > 2.5e-3 * np.abs(hist[:-1, 1])) and half[-1] <= 2.5e-3 * hist[-1, 1]
    m = int(hist[-1, 0])
    assert rounds.values.shape == (m, 2) and rounds.ok.all()
    block = je.monte_carlo(*problem, key, n=m + 32, **kw)
    np.testing.assert_array_equal(rounds.samples, block.samples[:m])
    np.testing.assert_array_equal(rounds.values, block.values[:m])
    assert rounds.parameter_names == block.parameter_names
    assert rounds.parameter_names[3] == "planet.atmosphere@0"
    # the statistic at the stop, and its interval, are those the result reports
    est, lo, hi = rounds.interval("heat_load")
    np.testing.assert_allclose([est, lo, hi], hist[-1, 1:], rtol=1e-12)
    # sample 5 flown directly: the draws applied by hand to the problem
    draws = {k: v[5] for k, v in disp.draw(key, np.arange(6)).items()}
    pl, veh, ent, _ = disp.apply((*problem, None), draws)
    direct = je.metrics(pl, veh, ent, floor_altitude=FLOOR)
    np.testing.assert_allclose(
        rounds.values[5], [float(direct.peak_load_factor), float(direct.heat_load)], rtol=1e-9
    )
    np.testing.assert_allclose(rounds.samples[5, 0], float(ent.speed), rtol=1e-15)


def test_gradient_of_a_campaign_statistic_with_common_random_numbers(problem):
    """A differentiable campaign: 24 dispersed entries (speed, and a density profile) flown
    under ``jax.vmap`` with the draws held fixed, and the derivative of the Harrell-Davis
    90th percentile of their heat load with respect to the nominal area over mass, by
    forward mode through the solver, against central differences of the whole campaign."""
    from jaxentry.dispersions import DensityProfile, Dispersions, Normal, smooth_quantile

    disp = Dispersions(
        {
            "entry.speed": Normal(20.0),
            "planet.atmosphere": DensityProfile(0.05, 60e3, np.linspace(0.0, 600e3, 11)),
        }
    )
    draws = disp.draw(jax.random.key(3), np.arange(24))  # common random numbers
    planet, vehicle, entry = problem

    def p90(area_over_mass):
        veh = eqx.tree_at(lambda v: v.area_over_mass, vehicle, area_over_mass)

        def one(d):
            pl, ve, en, _ = disp.apply((planet, veh, entry, None), d)
            m = je.metrics(pl, ve, en, floor_altitude=FLOOR, adjoint=diffrax.ForwardMode())
            return m.heat_load, m.ok

        heat, ok = jax.vmap(one)(draws)
        return smooth_quantile(heat, 0.9, ok)

    # one compiled program gives the value and the slope (the differences use its values)
    g = jax.jit(lambda x: jax.jvp(p90, (x,), (jnp.ones_like(x),)))
    x0 = jnp.asarray(vehicle.area_over_mass)
    _, slope = g(x0)
    h = 1e-4 * float(x0)
    fd = (float(g(x0 + h)[0]) - float(g(x0 - h)[0])) / (2 * h)
    assert np.isfinite(float(slope)) and float(slope) != 0.0
    np.testing.assert_allclose(float(slope), fd, rtol=1e-5)
