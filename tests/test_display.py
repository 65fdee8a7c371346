"""Readable results: reprs with values and status names, tables, full-precision CSV."""

from __future__ import annotations

import csv
import dataclasses
import io

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxentry as je
from jaxentry.cli._output import render
from jaxentry.core._display import SMALL_BATCH
from jaxentry.studies._sweep import SweepResult

rng = np.random.default_rng(7)


def _metrics(n: int | None) -> je.Metrics:
    shape = () if n is None else (n,)
    values = {}
    for f in dataclasses.fields(je.Metrics):
        if f.name == "status":
            values[f.name] = rng.choice([2, 1, 5], size=shape).astype(np.int32)
        elif f.name in ("outcome", "n_skips"):
            values[f.name] = rng.integers(0, 3, size=shape).astype(np.int32)
        elif f.name in ("complete", "heating", "exit_bound", "pressure_peaks"):
            values[f.name] = rng.random(shape) < 0.5
        else:
            values[f.name] = rng.normal(size=shape) * 1e3
    return je.Metrics(**values)


def _field_line(text: str, name: str) -> str:
    (line,) = [ln for ln in text.splitlines() if ln.strip().startswith(name + "=")]
    return line


def test_a_single_flight_prints_its_values_and_status_by_name():
    m = _metrics(None)
    text = repr(m)
    assert _field_line(text, "status").strip() == f"status={je.Status(int(m.status)).name},"
    assert (
        _field_line(text, "outcome")
        .strip()
        .startswith(f"outcome={je.Outcome(int(m.outcome)).name}")
    )
    shown = float(_field_line(text, "peak_load_factor").split("=")[1].rstrip(","))
    assert shown == pytest.approx(float(m.peak_load_factor), rel=1e-5)
    assert "f64[" not in text  # values, not shapes


def test_a_small_batch_prints_every_value():
    m = _metrics(SMALL_BATCH)
    line = _field_line(repr(m), "status")
    names = [je.Status(int(s)).name for s in m.status]
    assert line.count(",") >= len(names) - 1
    for name in set(names):
        assert line.count(name) == names.count(name)


def test_a_large_batch_prints_a_summary():
    m = _metrics(500)
    text = repr(m)
    assert "batch of 500" in text
    (status,) = [ln for ln in text.splitlines() if ln.strip().startswith("status:")]
    for code in np.unique(m.status):
        assert f"{je.Status(int(code)).name} {int((m.status == code).sum())}" in status
    (load,) = [ln for ln in text.splitlines() if ln.strip().startswith("peak_load_factor:")]
    lo, med, hi = (float(part.split()[-1]) for part in load.split(":")[1].split(","))
    x = np.asarray(m.peak_load_factor)
    assert lo == pytest.approx(x.min(), rel=1e-5)
    assert med == pytest.approx(np.median(x), rel=1e-5)
    assert hi == pytest.approx(x.max(), rel=1e-5)


def test_non_finite_values_are_counted_in_a_summary():
    m = _metrics(40)
    load = np.asarray(m.peak_load_factor).copy()
    load[:3] = np.nan
    m = dataclasses.replace(m, peak_load_factor=load)
    (line,) = [ln for ln in repr(m).splitlines() if ln.strip().startswith("peak_load_factor:")]
    assert "(3 non-finite)" in line


def test_repr_inside_jit_does_not_fail():
    seen = []

    @jax.jit
    def f(x):
        seen.append(repr(dataclasses.replace(_metrics(None), peak_load_factor=x)))
        return x

    f(jnp.float64(1.0))
    assert "peak_load_factor=f64[]" in seen[0]


def test_metrics_table_has_the_values_and_the_names():
    pytest.importorskip("pandas")
    m = _metrics(12)
    df = m.to_pandas()
    assert len(df) == 12
    np.testing.assert_array_equal(df["peak_heat_rate"].to_numpy(), np.asarray(m.peak_heat_rate))
    assert list(df["status_name"]) == [je.Status(int(s)).name for s in m.status]
    assert list(df["outcome_name"]) == [je.Outcome(int(s)).name for s in m.outcome]


def _trajectory(batch: tuple, n: int) -> je.Trajectory:
    def arr(*shape):
        return rng.normal(size=shape)

    return je.Trajectory(
        altitude=arr(*batch, n),
        speed=arr(*batch, n),
        flight_path_angle=arr(*batch, n),
        time=arr(*batch, n),
        downrange=arr(*batch, n),
        heat_integral=arr(*batch, n),
        reached=rng.random((*batch, n)) < 0.5,
        status=rng.choice([0, 1], size=batch).astype(np.int32),
        final_altitude=arr(*batch),
        final_speed=arr(*batch),
        final_flight_path_angle=arr(*batch),
        final_time=arr(*batch),
        final_downrange=arr(*batch),
    )


def test_trajectory_table_is_one_row_per_output_point():
    pytest.importorskip("pandas")
    tr = _trajectory((2, 3), 4)
    df = tr.to_pandas()
    assert len(df) == 2 * 3 * 4
    np.testing.assert_array_equal(df["speed"].to_numpy(), np.asarray(tr.speed).ravel())
    row = df.iloc[4 * 4 + 2]  # trajectory (1, 1), point 2
    assert (row["trajectory"], row["point"]) == (4, 2)
    assert row["altitude"] == tr.altitude[1, 1, 2]
    assert row["status_name"] == je.Status(int(tr.status[1, 1])).name
    finals = tr.final_states()
    assert len(finals) == 6 and "final_speed" in finals and "altitude" not in finals


def _trajectory_3d(batch: tuple, n: int, mach: bool) -> je.Trajectory3D:
    fields = {f.name for f in dataclasses.fields(je.Trajectory3D)} - {"reached", "status", "mach"}
    values = {
        name: rng.normal(size=batch if name.startswith("final_") else (*batch, n))
        for name in fields
    }
    return je.Trajectory3D(
        **values,
        reached=rng.random((*batch, n)) < 0.5,
        status=rng.choice([0, 2], size=batch).astype(np.int32),
        mach=rng.normal(size=(*batch, n)) if mach else None,
    )


@pytest.mark.parametrize("mach", [False, True])
def test_trajectory_3d_table_repr_and_summary(mach):
    pytest.importorskip("pandas")
    tr = _trajectory_3d((3,), 5, mach)
    df = tr.to_pandas()
    assert len(df) == 15 and ("mach" in df) == mach
    for name in ("crossrange", "latitude", "heading", "dynamic_pressure"):
        np.testing.assert_array_equal(df[name].to_numpy(), np.asarray(getattr(tr, name)).ravel())
    np.testing.assert_allclose(df["flight_path_angle_deg"], np.rad2deg(df["flight_path_angle"]))
    row = df.iloc[2 * 5 + 3]  # trajectory 2, point 3
    assert (row["trajectory"], row["point"]) == (2, 3)
    assert row["status_name"] == je.Status(int(tr.status[2])).name
    assert set(tr.final_states()) >= {"final_crossrange", "status_name"}
    text = repr(tr)
    assert text.startswith("Trajectory3D(") and "crossrange=" in text
    assert je.Status(int(tr.status[0])).name in text
    counts = {
        name: int(np.sum(tr.status == code)) for code, name in ((0, "REACHED"), (2, "HIT_FLOOR"))
    }
    expected = ", ".join(f"{k}: {v}" for k, v in counts.items() if v)
    assert tr.summary() == f"Trajectory3D(3 trajectories; {expected})"


def test_corridor_repr_and_table_show_degrees_and_status_names():
    c = je.Corridor(
        overshoot=np.deg2rad([-5.0, np.nan]),
        undershoot=np.deg2rad([-7.5, -6.0]),
        overshoot_status=np.array([0, 1], np.int32),
        undershoot_status=np.array([0, 0], np.int32),
        overshoot_residual=np.array([-1e-7, np.nan]),
        undershoot_residual=np.array([-2e-7, -1e-7]),
        overshoot_roots=np.array([1, 0], np.int32),
        undershoot_roots=np.array([1, 1], np.int32),
    )
    text = repr(c)
    assert "overshoot_status=[FOUND, NO_SIGN_CHANGE]" in text
    assert "width_deg=[2.5, nan]" in text.replace(" ", "").replace("2.5,", "2.5, ")
    pytest.importorskip("pandas")
    df = c.to_pandas()
    assert list(df["overshoot_status_name"]) == ["FOUND", "NO_SIGN_CHANGE"]
    assert df["width_deg"].iloc[0] == pytest.approx(2.5, rel=1e-12)


def _sweep_result(n: int) -> SweepResult:
    speeds = np.repeat([7e3, 7.5e3, 8e3], n // 3)
    entry = je.EntryState(np.full(n, 120e3), speeds, np.linspace(-0.1, -0.05, n))
    return SweepResult(_metrics(n), (None, None, entry), n=n, seconds=0.5)


def test_sweep_grids_to_xarray_in_c_order():
    pytest.importorskip("xarray")
    r = _sweep_result(12)
    ds = r.to_xarray({"speed": [7e3, 7.5e3, 8e3], "angle": np.arange(4)})
    assert ds["peak_load_factor"].shape == (3, 4)
    np.testing.assert_array_equal(
        ds["peak_load_factor"].values, np.asarray(r.outputs.peak_load_factor).reshape(3, 4)
    )
    np.testing.assert_array_equal(ds["entry.speed"].values[:, 0], [7e3, 7.5e3, 8e3])
    assert ds["status_name"].values[2, 1] == je.Status(int(r.outputs.status[9])).name
    with pytest.raises(ValueError, match="grid.*multiply to 15.*n = 12"):
        r.to_xarray({"speed": np.arange(3), "angle": np.arange(5)})
    assert r.to_pandas().shape[0] == 12


def test_csv_keeps_every_digit_and_the_table_rounds():
    rows = [{"c2": -1.234567890123e-5, "x": 1 / 3, "big": 123456.789012345, "s": "FOUND"}]
    back = next(csv.DictReader(io.StringIO(render(rows, "csv"))))
    assert float(back["c2"]) == rows[0]["c2"]
    assert float(back["x"]) == rows[0]["x"]
    assert float(back["big"]) == rows[0]["big"]
    assert back["s"] == "FOUND"
    table = render(rows, "table")
    assert "0.3333" in table and "0.333333333" not in table
