"""``jaxentry sweep/corridor --model 3dof``: the 3-DOF model from the command line, checked
against the library calls it stands for, and its flags refused by name where they do not
apply or are out of range (exit code 2, nothing written)."""

from __future__ import annotations

import csv
from types import SimpleNamespace

import jax.numpy as jnp
import numpy as np
import pytest

import jaxentry as je
from jaxentry.cli import main

SWEEP = ["sweep", "--speeds", "7000", "7500", "2", "--angles", "-6", "-4", "2",
         "--lift-to-drag", "0.3", "--altitude", "120000"]  # fmt: skip


def _rows(path):
    return list(csv.DictReader(open(path)))


@pytest.mark.slow
def test_sweep_3dof_without_rotation_equals_planar_and_rotating_equals_library(tmp_path):
    planar, still, turning = (tmp_path / f"{k}.csv" for k in ("p", "s", "t"))
    assert main([*SWEEP, "--output", str(planar)]) == 0
    assert main([*SWEEP, "--model", "3dof", "--no-rotation", "--no-j2",
                 "--output", str(still)]) == 0  # fmt: skip
    args = ["--latitude", "20", "--longitude", "-30", "--heading", "60", "--bank", "40"]
    assert main([*SWEEP, "--model", "3dof", *args, "--output", str(turning)]) == 0
    p, s, t = _rows(planar), _rows(still), _rows(turning)
    assert len(p) == len(s) == len(t) == 4
    # an equatorial, eastward flight over a still, spherical planet is the planar one
    for a, b in zip(p, s, strict=True):
        assert a["status_name"] == b["status_name"]
        for k in ("peak_load_factor", "downrange", "final_speed", "heat_load"):
            assert float(b[k]) == pytest.approx(float(a[k]), rel=1e-7), k
        assert abs(float(b["crossrange"])) < 1e-3  # [m]
    # the rotating, banked sweep is the library's sweep of the same 3-DOF entries
    v, g = np.meshgrid([7000.0, 7500.0], [-6.0, -4.0])
    n = v.size
    entry = je.EntryState3D.from_degrees(
        120e3, v.ravel(), g.ravel(), np.full(n, -30.0), np.full(n, 20.0), np.full(n, 60.0)
    )
    vehicle = je.Vehicle.from_ballistic_coefficient(100.0, je.aero.Constant(0.3, 1.0),
                                                    nose_radius=0.5)  # fmt: skip
    ref = je.sweep(je.planets.EARTH, vehicle, entry, bank=jnp.deg2rad(40.0), rtol=1e-8,
                   atol=1e-10)  # fmt: skip
    for i, row in enumerate(t):
        for k in ("peak_load_factor", "crossrange", "final_latitude", "downrange"):
            want = float(getattr(ref.outputs, k)[i])
            assert float(row[k]) == pytest.approx(want, rel=1e-9, abs=1e-9), k
        # banked right from a heading of 60 deg: the flight ends right of its entry plane
        assert float(row["crossrange"]) > 1e3


def test_corridor_3dof_calls_the_library_with_the_entry_point_in_radians(tmp_path, monkeypatch):
    """The command's part: the flags become ``corridor(..., latitude=, longitude=,
    heading=)`` [rad] over the planet as asked (the 3-DOF corridor itself is checked in
    tests/test_three_dof.py, against the planar one and by metrics on both sides)."""
    import jaxentry.cli._corridor as cli_corridor

    seen = {}

    def spy(planet, vehicle, altitude, speed, **kw):
        seen.update(kw, planet=planet)
        one = np.ones(np.shape(speed))  # a stand-in result: the rows and file are the CLI's
        return SimpleNamespace(
            overshoot_deg=-5.0 * one, undershoot_deg=-7.0 * one, width_deg=2.0 * one,
            overshoot_status=0 * one, undershoot_status=0 * one,
            overshoot_roots=one, undershoot_roots=one,
        )  # fmt: skip

    monkeypatch.setattr(cli_corridor, "corridor", spy)
    out = tmp_path / "c.csv"
    args = ["corridor", "--speeds", "11000", "11000", "1", "--model", "3dof", "--latitude",
            "28.5", "--longitude", "-80.6", "--heading", "45", "--no-rotation",
            "--output", str(out)]  # fmt: skip
    assert main(args) == 0
    assert seen["latitude"] == pytest.approx(np.deg2rad(28.5), rel=1e-15)
    assert seen["longitude"] == pytest.approx(np.deg2rad(-80.6), rel=1e-15)
    assert seen["heading"] == pytest.approx(np.deg2rad(45.0), rel=1e-15)
    assert float(seen["planet"].rotation_rate) == 0.0
    assert float(seen["planet"].j2) == float(je.planets.EARTH.j2)  # kept: no --no-j2
    (row,) = _rows(out)
    assert row["overshoot_status_name"] == "FOUND"
    seen.clear()
    assert main([*args[:-3], "--output", str(out)]) == 0  # rotating (the default)
    assert float(seen["planet"].rotation_rate) == float(je.planets.EARTH.rotation_rate)


@pytest.mark.parametrize(
    "argv, flag",
    [
        (["sweep", "--latitude", "10"], "--latitude"),  # a 3dof flag on the planar model
        (["sweep", "--no-rotation"], "--rotation"),
        (["corridor", "--heading", "45"], "--heading"),
        (["sweep", "--model", "3dof", "--latitude", "95"], "--latitude"),
        (["sweep", "--model", "3dof", "--bank", "200"], "--bank"),
        (["corridor", "--model", "3dof", "--latitude", "-90"], "--latitude"),
    ],
)
def test_model_flags_refused_by_name(argv, flag, tmp_path, capsys):
    out = tmp_path / "out.csv"
    assert main([*argv, "--output", str(out)]) == 2
    err = capsys.readouterr().err
    assert flag in err and "Traceback" not in err
    assert not out.exists()


def test_corridor_has_no_bank_flag(capsys):
    with pytest.raises(SystemExit) as exc:  # full lift up and down: the bank is not a choice
        main(["corridor", "--model", "3dof", "--bank", "30"])
    assert exc.value.code == 2
    assert "--bank" in capsys.readouterr().err
