"""fit_lift_program: recovering the paper's Table 3 C_L polynomial, and the other paths."""

import jax
import jax.numpy as jnp
import numpy as np
import optimistix as optx
import pytest
from jax.flatten_util import ravel_pytree

import jaxentry as je
from jaxentry.aero import ParabolicPolar, Polynomial
from jaxentry.programs import ConstantSchedule, LiftProgram, default_parameters
from jaxentry.studies import _fit

TRUE = np.array([0.1, 1.29653e-3, -8.4049e-7])


@pytest.fixture(scope="module")
def table3():
    planet, vehicle, entry, _ = je.paper.case(3)
    alts = np.linspace(300_000.0, 172_000.0, 21)
    target = je.FitTarget.from_trajectory(je.solve_exact(planet, vehicle, entry, altitudes=alts))
    start = je.Vehicle(
        0.5, ParabolicPolar(Polynomial([0.1, 0.0, 0.0], density_scale=1 / planet.radius), 0.4, 0.6)
    )
    return planet, start, entry, target


@pytest.mark.slow
def test_table3_recovers_the_polynomial(table3):
    """From C_L = 0.1 to the paper's coefficients (1e-4 relative asked; LM gets far closer)."""
    planet, start, entry, target = table3
    res = je.fit_lift_program(planet, start, entry, target, max_iterations=40)
    c = np.asarray(res.parameters).ravel()
    np.testing.assert_allclose(c, TRUE, rtol=1e-4)
    assert res.converged and res.iterations < 40
    assert res.loss_history[0] > 1.0 > 1e-16 > res.loss
    assert np.nanmax(np.abs(res.speed_residual)) < 1e-3  # ft/s
    # the fitted vehicle reproduces the target
    tr = je.solve_exact(planet, res.vehicle, entry, altitudes=target.altitudes)
    np.testing.assert_allclose(np.asarray(tr.speed), np.asarray(target.speed), atol=1e-3)


@pytest.mark.slow
def test_series_then_exact(table3):
    """The series stage gets near (its own model error) and the exact stage finishes."""
    planet, start, entry, target = table3
    res = je.fit_lift_program(
        planet, start, entry, target, model="series+exact", series_iterations=8,
        max_iterations=40,
    )  # fmt: skip
    assert [s[0] for s in res.stages] == ["series", "exact"]
    n_series = res.stages[0][2]
    # the series stage lowered its own (series-model) loss from C_L = 0.1
    assert res.loss_history[n_series] < 0.7 * res.loss_history[0]
    np.testing.assert_allclose(np.asarray(res.parameters).ravel(), TRUE, rtol=1e-4)


@pytest.fixture(scope="module")
def case2_series():
    """Case 2 (C_L = 0.1, C_D = 0.406) as a series-model target, from C_L = 0.05."""
    planet, vehicle, entry, _ = je.paper.case(2)
    alts = np.linspace(300_000.0, 200_000.0, 6)
    target = je.FitTarget.from_trajectory(je.solve_series(planet, vehicle, entry, altitudes=alts))
    start = je.Vehicle(1.0, ParabolicPolar(LiftProgram(ConstantSchedule(0.05)), 0.4, 0.6))
    return planet, start, entry, target


def test_lbfgs_on_the_series(case2_series):
    """optax L-BFGS (reverse-mode gradients) recovers C_L = 0.1 of the series' own output."""
    planet, start, entry, target = case2_series
    res = je.fit_lift_program(
        planet, start, entry, target, model="series", method="lbfgs", max_iterations=30
    )
    # with the polar, C_L = 0.1 gives C_D = 0.406: the target's vehicle exactly
    assert float(res.parameters) == pytest.approx(0.1, rel=1e-6)
    assert res.converged and res.iterations < 30


@pytest.mark.slow
def test_adam_reduces_loss_and_reports_not_converged(case2_series):
    planet, start, entry, target = case2_series
    res = je.fit_lift_program(
        planet, start, entry, target, model="series", method="adam", learning_rate=0.1,
        max_iterations=5,
    )  # fmt: skip
    assert len(res.loss_history) == 6
    assert res.loss_history[-1] < res.loss_history[0]
    assert not res.converged and "max_iterations" in res.message


@pytest.mark.slow
def test_fit_along_time():
    """A target at times (not altitudes), exact model, LM."""
    planet, vehicle, entry, _ = je.paper.case(2)
    times = np.linspace(5.0, 60.0, 6)
    target = je.FitTarget.from_trajectory(
        je.solve_exact(planet, vehicle, entry, times=times), at="time"
    )
    start = je.Vehicle(1.0, ParabolicPolar(LiftProgram(ConstantSchedule(0.05)), 0.4, 0.6))
    res = je.fit_lift_program(planet, start, entry, target, max_iterations=30)
    assert float(res.parameters) == pytest.approx(0.1, rel=1e-8)
    assert res.converged


def test_bad_arguments(table3):
    planet, start, entry, target = table3
    with pytest.raises(ValueError, match="model must be one of"):
        je.fit_lift_program(planet, start, entry, target, model="magic")
    with pytest.raises(ValueError, match="method must be one of"):
        je.fit_lift_program(planet, start, entry, target, method="newton")
    with pytest.raises(ValueError, match="max_iterations"):
        je.fit_lift_program(planet, start, entry, target, max_iterations=0)
    with pytest.raises(ValueError, match="exactly one of"):
        je.FitTarget([1.0], [0.0])
    with pytest.raises(ValueError, match="angle_scale"):
        je.FitTarget([1.0], [0.0], altitudes=[1.0], angle_scale=-1.0)
    t_target = je.FitTarget([3e4], [-0.08], times=[1.0])
    with pytest.raises(ValueError, match="series"):
        je.fit_lift_program(planet, start, entry, t_target, model="series")


@pytest.mark.slow
def test_cli_fit(capsys):
    import json

    from jaxentry.cli import main

    assert main(["fit", "--n-altitudes", "20", "--format", "json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["coefficient"] for r in rows] == ["c0", "c1", "c2"]
    np.testing.assert_allclose([r["fitted"] for r in rows], TRUE, rtol=1e-4)
    assert main(["fit", "--n-altitudes", "2"]) == 2
    assert "--n-altitudes must be >= 3" in capsys.readouterr().err


@pytest.mark.extended
def test_vmapped_fit_core_recovers_16_programs():
    """16 vehicles, 16 targets, one jax.vmap of the LM core: each fit recovers its own
    program (the programs are 2% apart or more, so a mixed-up batch fails by far) and
    matches the single fit_lift_program call from the same start."""
    planet, _, entry, _ = je.paper.case(3)
    alts = np.linspace(300_000.0, 200_000.0, 6)
    n = 16
    k = np.arange(n)
    spread = np.stack([k, (5 * k) % n, (3 * k + 7) % n], axis=1)  # a different order each
    true = TRUE * (0.8 + 0.4 * spread / (n - 1))
    gaps = np.abs(true[:, None, :] / true[None, :, :] - 1).max(axis=-1) + np.eye(n)
    assert gaps.min() > 0.02
    start = true * np.stack(
        [1 + 0.1 * np.cos(k), 1 - 0.2 * np.sin(2 * k), 1 + 0.3 * np.cos(3 * k)], 1
    )

    def vehicle(c):
        lift = Polynomial(c, density_scale=1 / planet.radius)
        return je.Vehicle(0.5, ParabolicPolar(lift, 0.4, 0.6))

    def stack(trees):
        return jax.tree.map(lambda *leaves: jnp.stack(leaves), *trees)

    targets = [
        je.FitTarget.from_trajectory(je.solve_exact(planet, vehicle(c), entry, altitudes=alts))
        for c in true
    ]
    starts = [vehicle(c) for c in start]
    x0 = jnp.stack([ravel_pytree(default_parameters(v.aero))[0] for v in starts])
    _, unravel = ravel_pytree(default_parameters(starts[0].aero))
    args = _fit._Args(planet, stack(starts), entry, stack(targets))

    def core(x0, a):
        return _fit.fit_core(
            x0, a, where=default_parameters, unravel=unravel, model="exact", max_iterations=30
        )

    out = jax.vmap(core, in_axes=(0, _fit._Args(None, 0, None, 0)))(x0, args)
    assert out.x.shape == (n, 3) and out.loss_history.shape[0] == n
    assert bool(jnp.all(out.result == optx.RESULTS.successful))
    assert all(int(r) in _fit._CONVERGED_REASONS for r in out.reason)
    assert np.all(np.asarray(out.loss) < 1e-20) and np.all(np.asarray(out.iterations) < 30)
    assert len(set(np.asarray(out.iterations).tolist())) > 1  # each stops on its own test
    np.testing.assert_allclose(np.asarray(out.x), true, rtol=1e-5)  # its own program
    hist, its = np.asarray(out.loss_history), np.asarray(out.iterations)
    for i in range(n):
        # its own history: finite up to its last step, NaN after (frozen once it stopped)
        assert np.all(np.isfinite(hist[i, : its[i] + 1])) and np.all(
            np.isnan(hist[i, its[i] + 1 :])
        )
        assert hist[i, its[i]] == float(out.loss[i])
        single = je.fit_lift_program(planet, starts[i], entry, targets[i], max_iterations=30)
        assert single.converged
        assert single.loss_history[0] == pytest.approx(hist[i, 0], rel=1e-9)  # same start
        np.testing.assert_allclose(
            np.asarray(out.x[i]), np.asarray(single.parameters).ravel(), rtol=1e-6
        )


# ---------------------------------------------------------------- the 3-DOF model: a bank fit

EARTH = je.planets.EARTH
CAPSULE = je.Vehicle(1 / (300 * 1.45), je.aero.Constant(0.35 * 1.45, 1.45), nose_radius=0.6)
ENTRY_3D = je.EntryState3D.from_degrees(120e3, 7500.0, -1.5, 0.0, 0.0, 60.0)


def _reversal(magnitude_deg, switch_s):
    from jaxentry.programs import Reversals

    return Reversals(ConstantSchedule(np.deg2rad(magnitude_deg)), jnp.array([switch_s]),
                     variable="time", width=5.0)  # fmt: skip


@pytest.mark.slow
def test_3dof_bank_fit_recovers_magnitude_and_reversal_time():
    """A 3-DOF target flown with a 50 deg bank reversed at 120 s over the rotating, oblate
    Earth (speeds, flight-path angles and headings at 15 times): from 40 deg and 100 s the
    fit finds both, the aerodynamics left as they were."""
    truth = je.solve_exact(EARTH, CAPSULE, ENTRY_3D, bank=_reversal(50.0, 120.0),
                           times=jnp.linspace(20.0, 300.0, 15))  # fmt: skip
    target = je.FitTarget.from_trajectory(truth, at="time")
    assert target.heading is not None  # a Trajectory3D gives its headings
    res = je.fit_lift_program(EARTH, CAPSULE, ENTRY_3D, target, bank=_reversal(40.0, 100.0))
    assert res.converged, res.message
    assert float(res.bank.magnitude.value) == pytest.approx(np.deg2rad(50.0), abs=1e-9)
    assert float(res.bank.switches[0]) == pytest.approx(120.0, abs=1e-6)
    assert np.max(np.abs(res.speed_residual)) < 1e-6  # m/s
    assert np.max(np.abs(res.angle_residual)) < 1e-9  # rad
    assert np.max(np.abs(res.heading_residual)) < 1e-9  # rad
    assert float(res.vehicle.aero.lift) == float(CAPSULE.aero.lift)


def test_3dof_fit_arguments_are_checked_before_compiling():
    planet, vehicle, entry, _ = je.paper.case(1)
    target = je.FitTarget([7000.0, 6900.0], [-0.1, -0.1], altitudes=[100e3, 90e3])
    with pytest.raises(ValueError, match="3-DOF entry"):
        je.fit_lift_program(planet, vehicle, entry, target, bank=0.3)
    with pytest.raises(ValueError, match="3-DOF entry"):
        je.fit_lift_program(planet, vehicle, entry, target, bank_parameters=lambda b: b.value)
    lateral = je.FitTarget([7000.0, 6900.0], [-0.1, -0.1], altitudes=[100e3, 90e3],
                           heading=[1.0, 1.0])  # fmt: skip
    with pytest.raises(ValueError, match="headings needs a 3-DOF entry"):
        je.fit_lift_program(planet, vehicle, entry, lateral)
    with pytest.raises(ValueError, match="exact solve only"):
        je.fit_lift_program(EARTH, CAPSULE, ENTRY_3D, target, bank=0.3, model="series")
    with pytest.raises(ValueError, match="nothing to fit"):
        je.fit_lift_program(EARTH, CAPSULE, ENTRY_3D, target, bank=0.3,
                            bank_parameters=lambda b: ())  # fmt: skip
    with pytest.raises(ValueError, match="heading must have the shape"):
        je.FitTarget([7000.0, 6900.0], [-0.1, -0.1], altitudes=[100e3, 90e3], heading=[1.0])
    with pytest.raises(ValueError, match="heading_scale"):
        je.FitTarget([7000.0], [-0.1], altitudes=[100e3], heading=[1.0], heading_scale=0.0)
