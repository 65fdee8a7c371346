"""Sweeps: chunking without recompilation, NaN isolation, CSV, sharding across devices."""

from __future__ import annotations

import csv
import os
import subprocess
import sys
import textwrap

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxentry as je
from jaxentry import aero
from jaxentry.studies._sweep import _kernel

EARTH = je.planets.EARTH
OPTS = je.MetricsOptions(rtol=1e-8, atol=1e-10, max_events=4)


def _vehicle(lift=0.3):
    return je.Vehicle.from_ballistic_coefficient(100.0, aero.Constant(lift, 1.0), nose_radius=0.5)


def _entries(n, seed=0):
    rng = np.random.default_rng(seed)
    return je.EntryState.from_degrees(120e3, rng.uniform(6500, 7500, n), rng.uniform(-20, -5, n))


def _sweep(vehicle, entry):
    # the vehicle is batched too (in_axes), so that the clean and the poisoned sweeps
    # below share one compiled kernel
    return je.sweep(EARTH, vehicle, entry, in_axes=(None, 0, 0), batch_size=8,
                    chunks_per_call=2, options=OPTS)  # fmt: skip


@pytest.fixture(scope="module")
def clean():
    e = _entries(40)
    return e, _sweep(_vehicle(np.full(40, 0.3)), e)


def test_sweep_equals_elementwise_metrics_and_does_not_recompile(clean):
    e, r = clean
    assert r.n == 40 and r.outputs.peak_load_factor.shape == (40,)
    size = _kernel._cached._cache_size()
    # a different N, not a multiple of the call size: same compiled kernel
    r2 = _sweep(
        _vehicle(np.full(13, 0.3)),
        je.EntryState(e.altitude, e.speed[:13], e.flight_path_angle[:13]),
    )
    assert _kernel._cached._cache_size() == size
    np.testing.assert_array_equal(r2.outputs.peak_load_factor, r.outputs.peak_load_factor[:13])
    # against an independent element-wise metrics call
    i = 7
    m = je.metrics(EARTH, _vehicle(), je.EntryState(120e3, e.speed[i], e.flight_path_angle[i]),
                   options=OPTS)  # fmt: skip
    np.testing.assert_allclose(r.outputs.peak_load_factor[i], float(m.peak_load_factor), rtol=1e-9)
    np.testing.assert_allclose(r.outputs.heat_load[i], float(m.heat_load), rtol=1e-9)


@pytest.mark.slow
def test_one_bad_element_gets_its_status_and_leaves_the_others_bit_identical(clean):
    e, r = clean
    speed = np.array(e.speed)
    speed[5] = np.nan  # invalid input
    lift = np.full(40, 0.3)
    lift[17] = np.nan  # a non-finite aero parameter: invalid input by the one definition
    veh = je.Vehicle(_vehicle().area_over_mass, aero.Constant(lift, 1.0), nose_radius=0.5)
    bad = _sweep(veh, je.EntryState(e.altitude, speed, e.flight_path_angle))
    st = bad.outputs.status
    assert st[5] == je.Status.INVALID_INPUT
    assert st[17] == je.Status.INVALID_INPUT  # (was NONFINITE during the flight)
    assert bad.outputs.outcome[17] == je.Outcome.FAILED
    assert np.isnan(bad.outputs.peak_load_factor[[5, 17]]).all()
    others = np.setdiff1d(np.arange(40), [5, 17])
    for name, leaf in vars(r.outputs).items():
        np.testing.assert_array_equal(
            np.asarray(getattr(bad.outputs, name))[others], np.asarray(leaf)[others], err_msg=name
        )


@pytest.mark.slow
def test_table_and_csv(clean, tmp_path):
    e, r = clean
    cols = r.columns()
    for key in ("entry.speed", "entry.flight_path_angle_deg", "peak_load_factor", "status_name"):
        assert key in cols and len(cols[key]) == 40
    path = tmp_path / "sweep.csv"
    r.to_csv(path)
    with open(path) as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 40
    assert float(rows[3]["peak_load_factor"]) == r.outputs.peak_load_factor[3]
    assert float(rows[3]["entry.speed"]) == float(e.speed[3])
    assert rows[0]["status_name"] == "HIT_FLOOR"
    assert "40 trajectories" in repr(r)


def test_custom_function_and_memory_is_bounded_by_the_call_size():
    """A user function; the kernel sees one call of fixed size whatever N."""
    seen = []

    def fn(planet, vehicle, entry):
        seen.append(entry.speed.shape)
        return {"q": 0.5 * planet.atmosphere.density(entry.altitude) * entry.speed**2}

    e = _entries(1000)
    r = je.sweep(EARTH, _vehicle(), e, fn=fn, batch_size=16, chunks_per_call=4)
    ref = 0.5 * np.asarray(EARTH.atmosphere.density(120e3)) * np.asarray(e.speed) ** 2
    np.testing.assert_allclose(r.outputs["q"], ref, rtol=1e-14)
    # traced once per element shape (scalar): one compilation for 16 calls of 64
    assert seen == [()]


def test_a_short_batch_is_not_padded_to_a_whole_call(monkeypatch):
    """A batch smaller than one call (or a last call's remainder) runs in the fewest
    chunks that hold it, rounded up to a power of two, not padded to the whole call: the
    kernel's row counts, and the outputs equal to the elementwise values."""
    from jaxentry.studies import _sweep

    rows, kernel = [], _sweep._kernel

    def counting(fn, shared, xs, batch_size):
        rows.append(int(jax.tree_util.tree_leaves(xs)[0].shape[0]))
        return kernel(fn, shared, xs, batch_size)

    monkeypatch.setattr(_sweep, "_kernel", counting)

    def fn(planet, vehicle, entry):
        return {"v2": entry.speed**2}

    for n, expected in ((20, [32]), (40, [64]), (64, [64]), (150, [128, 32]), (3, [16])):
        rows.clear()
        e = _entries(n)
        r = je.sweep(EARTH, _vehicle(), e, fn=fn, batch_size=16, chunks_per_call=8)
        assert rows == expected, (n, rows)
        np.testing.assert_array_equal(r.outputs["v2"], np.asarray(e.speed) ** 2)


def test_bad_sweep_arguments():
    with pytest.raises(ValueError, match="leading axis"):
        je.sweep(EARTH, _vehicle(jnp.ones(3)), _entries(4), in_axes=(None, 0, 0))
    with pytest.raises(ValueError, match="nothing to sweep"):
        je.sweep(EARTH, _vehicle(), je.EntryState(120e3, 7000.0, -0.1))
    with pytest.raises(ValueError, match="batch_size"):
        je.sweep(EARTH, _vehicle(), _entries(4), batch_size=0)


_SHARDED = textwrap.dedent(
    """
    import numpy as np, jax
    import jaxentry as je
    from jaxentry import aero
    from jaxentry.dispersions import DensityProfile, Normal, Uniform
    assert len(jax.devices()) == 4, jax.devices()
    rng = np.random.default_rng(1)
    n = 50
    e = je.EntryState.from_degrees(120e3, rng.uniform(6500, 7500, n), rng.uniform(-20, -5, n))
    veh = je.Vehicle.from_ballistic_coefficient(100.0, aero.Constant(0.3, 1.0), nose_radius=0.5)
    opts = je.MetricsOptions(rtol=1e-8, atol=1e-10, max_events=4)
    a = je.sweep(je.planets.EARTH, veh, e, batch_size=4, chunks_per_call=2, options=opts)
    b = je.sweep(je.planets.EARTH, veh, e, batch_size=4, chunks_per_call=2, options=opts,
                 devices=jax.devices()[:1])
    # every output bit-identical: each device runs the one-device program on its slice
    for k, v in vars(a.outputs).items():
        np.testing.assert_array_equal(np.asarray(v), np.asarray(getattr(b.outputs, k)),
                                      err_msg=k)
    # a dispersed campaign (declared laws, a density profile; 45 samples: a last call
    # padded differently on 1 and 4 devices), the same seed on 4 devices and on 1
    disp = {
        "entry.flight_path_angle": Normal(np.deg2rad(0.5)),
        "entry.speed": Uniform(-50.0, 50.0),
        "planet.atmosphere": DensityProfile(0.1, 10e3, np.linspace(0.0, 120e3, 7)),
    }
    entry = je.EntryState.from_degrees(120e3, 7000.0, -12.0)
    outs = ["peak_load_factor", "peak_heat_rate", "heat_load", "downrange"]
    kw = dict(outputs=outs, dispersions=disp, n=45, batch_size=4, options=opts)
    key = jax.random.key(7)
    c = je.monte_carlo(je.planets.EARTH, veh, entry, key, **kw)
    d = je.monte_carlo(je.planets.EARTH, veh, entry, key, devices=jax.devices()[:1], **kw)
    assert c.ok.all(), c.ok
    for k in ("samples", "values", "ok", "mean", "std", "covariance"):
        np.testing.assert_array_equal(getattr(c, k), getattr(d, k), err_msg=k)
    print("SHARDED_OK", len(jax.devices()), len(vars(a.outputs)), c.values.shape)
    """
)


@pytest.mark.slow
def test_sweep_and_campaign_on_4_devices_are_bit_identical_to_1():
    env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=4")
    env["JAX_PLATFORMS"] = "cpu"
    out = subprocess.run(
        [sys.executable, "-c", _SHARDED], env=env, capture_output=True, text=True, timeout=300
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert "SHARDED_OK 4" in out.stdout
    print(out.stdout)


def test_progress_bar(capsys):
    def fn(planet, vehicle, entry):
        return {"v": entry.speed}

    je.sweep(EARTH, _vehicle(), _entries(64), fn=fn, batch_size=4, chunks_per_call=2,
             progress=True)  # fmt: skip
    err = capsys.readouterr().err
    assert "64/64" in err and "sweep: compiling" in err and "first call done" in err
    assert jax.devices()  # the sweep leaves the default devices in place
