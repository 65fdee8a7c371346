"""``jaxentry montecarlo --guidance ...``: guided campaigns from the command line.

The tracking law against open-loop flight of the same program over the same draws (the
range error falls at least tenfold), the aerocapture's burns against ``capture_burns`` of
the written exit orbits, and the guided flags refused by name where they do not apply or
are out of range (exit code 2, before anything compiles).
"""

from __future__ import annotations

import csv

import jax
import numpy as np
import pytest

import jaxentry as je
from jaxentry.cli import main

CAPSULE = ["--model", "3dof", "--altitude", "120e3", "--speed", "7500", "--angle", "-1.5",
           "--heading", "60", "--ballistic-coefficient", "300", "--lift-to-drag", "0.35",
           "--drag-coefficient", "1.45", "--bank", "60", "--final-speed", "600",
           "--cycle", "2", "--max-time", "700", "--samples", "16", "--batch-size", "16",
           "--dispersion", "planet.atmosphere.rho0", "normal", "0.1", "relative",
           "--dispersion", "vehicle.aero.lift", "normal", "0.05", "relative",
           "--dispersion", "entry.flight_path_angle", "normal", "0.000873"]  # fmt: skip
MARS = ["--planet", "mars", "--model", "3dof", "--guidance", "aerocapture",
        "--target-apoapsis", "2000e3", "--capture-periapsis", "250e3", "--altitude", "125e3",
        "--speed", "5600", "--angle", "-9.4", "--heading", "80",
        "--ballistic-coefficient", "130", "--lift-to-drag", "0.25", "--drag-coefficient",
        "1.5", "--nose-radius", "1", "--cycle", "2", "--max-time", "700",
        "--dispersion", "entry.flight_path_angle", "normal", "0.00117",
        "--density-profile", "0.1", "10000", "--samples", "8", "--batch-size", "8"]  # fmt: skip


def _column(path, name):
    return np.array([float(r[name]) for r in csv.DictReader(open(path))])


@pytest.mark.slow
def test_tracking_campaign_beats_open_loop_tenfold(tmp_path):
    closed, opened, fig = (tmp_path / n for n in ("closed.csv", "open.csv", "fp.png"))
    assert main(["montecarlo", *CAPSULE, "--guidance", "tracking", "--output", str(closed),
                 "--footprint", str(fig)]) == 0  # fmt: skip
    assert main(["montecarlo", *CAPSULE, "--guidance", "open-loop",
                 "--output", str(opened)]) == 0  # fmt: skip
    assert fig.stat().st_size > 10_000
    for path in (closed, opened):
        rows = list(csv.DictReader(open(path)))
        assert len(rows) == 16 and all(r["ok"] == "True" for r in rows)
    rms = lambda x: float(np.sqrt(np.mean(x**2)))  # noqa: E731
    e_closed, e_open = _column(closed, "range_error"), _column(opened, "range_error")
    assert rms(e_open) > 20e3  # really dispersed
    assert rms(e_closed) <= rms(e_open) / 10
    # the same draws: the inputs' columns agree
    np.testing.assert_array_equal(_column(closed, "planet.atmosphere.rho0"),
                                  _column(opened, "planet.atmosphere.rho0"))  # fmt: skip


@pytest.mark.slow
def test_aerocapture_campaign_meets_its_apoapsis_and_writes_its_burns(tmp_path, capsys):
    out = tmp_path / "mc.csv"
    assert main(["montecarlo", *MARS, "--output", str(out)]) == 0
    assert "guidance aerocapture" in capsys.readouterr().out
    apo = _column(out, "exit_apoapsis_altitude")
    peri = _column(out, "exit_periapsis_altitude")
    assert np.all(np.abs(apo - 2000e3) < 10e3)
    burns = je.capture_burns(je.planets.MARS, peri, apo, target_periapsis_altitude=250e3,
                             target_apoapsis_altitude=2000e3)  # fmt: skip
    np.testing.assert_allclose(_column(out, "delta_v"), np.asarray(burns.total), rtol=1e-12)


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--guidance", "tracking", "--final-speed", "600"], "add --model 3dof"),
        (["--gain", "3"], "--gain is for a guided campaign (--guidance)"),
        (["--model", "3dof", "--guidance", "tracking"], "needs --final-speed"),
        (["--model", "3dof", "--guidance", "tracking", "--final-speed", "8000"],
         "--final-speed must be below --speed"),
        (["--model", "3dof", "--guidance", "tracking", "--final-speed", "600",
          "--target-apoapsis", "2e6"], "--target-apoapsis is for --guidance aerocapture"),
        (["--model", "3dof", "--guidance", "aerocapture"], "needs --target-apoapsis"),
        (["--model", "3dof", "--guidance", "aerocapture", "--target-apoapsis", "2e6",
          "--footprint", "f.png"], "--footprint is for --guidance open-loop or tracking"),
        (["--model", "3dof", "--guidance", "aerocapture", "--target-apoapsis", "2e6",
          "--capture-periapsis", "3e6"], "--capture-periapsis must be <= --target-apoapsis"),
        (["--model", "3dof", "--guidance", "open-loop", "--final-speed", "600",
          "--cycle", "0"], "--cycle"),
        (["--model", "3dof", "--guidance", "open-loop", "--final-speed", "600",
          "--bank-limits", "20", "-1"], "--bank-limits ACCELERATION"),
        (["--model", "3dof", "--guidance", "open-loop", "--final-speed", "600",
          "--footprint", "f.png", "--outputs", "heat_load"], "--footprint needs range_error"),
    ],
)  # fmt: skip
def test_guided_flags_are_refused_by_name(argv, words, tmp_path, capsys):
    out = tmp_path / "mc.csv"
    assert main(["montecarlo", *argv, "--output", str(out)]) == 2
    assert words in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.slow
def test_unguided_3dof_campaign_is_the_library_campaign(tmp_path):
    """``--model 3dof`` without ``--guidance``: the bank held at ``--bank``, as
    ``monte_carlo(..., bank=)``."""
    out = tmp_path / "mc.csv"
    argv = ["--model", "3dof", "--heading", "45", "--latitude", "10", "--bank", "30",
            "--lift-to-drag", "0.3", "--angle", "-5", "--samples", "6", "--batch-size", "6",
            "--dispersion", "entry.speed", "normal", "30"]  # fmt: skip
    assert main(["montecarlo", *argv, "--output", str(out)]) == 0
    vehicle = je.Vehicle.from_ballistic_coefficient(100.0, je.aero.Constant(0.3, 1.0),
                                                    nose_radius=0.5)  # fmt: skip
    entry = je.EntryState3D.from_degrees(120e3, 7500.0, -5.0, 0.0, 10.0, 45.0)
    mc = je.monte_carlo(
        je.planets.EARTH, vehicle, entry, jax.random.key(0), bank=np.deg2rad(30.0),
        dispersions={"entry.speed": je.dispersions.Normal(30.0)}, n=6, batch_size=6,
        outputs=("peak_load_factor", "peak_heat_rate"), rtol=1e-8, atol=1e-10,
    )  # fmt: skip
    np.testing.assert_allclose(_column(out, "peak_load_factor"), mc.values[:, 0], rtol=1e-9)
    np.testing.assert_allclose(_column(out, "entry.speed"), mc.samples[:, 0], rtol=1e-12)
